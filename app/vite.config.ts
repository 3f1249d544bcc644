// Vite configuration of the web app (root: app/). `npm start` runs app/serve.mjs,
// which uses this file; `npm run build:app` builds it into app/dist.
import { defineConfig } from 'vite';
import { fileURLToPath } from 'node:url';

const appDir = fileURLToPath(new URL('.', import.meta.url));

/**
 * Cross-origin isolation (`crossOriginIsolated`, which SharedArrayBuffer needs
 * for deforming on worker threads): the page and its workers are served with
 * COOP same-origin and COEP require-corp. Everything the app loads is its own
 * (same origin), or a Blob URL it made; a `?model=URL` on another origin loads
 * only if that server answers CORS (fetch) or sends Cross-Origin-Resource-Policy.
 */
export const ISOLATION_HEADERS = {
  'Cross-Origin-Opener-Policy': 'same-origin',
  'Cross-Origin-Embedder-Policy': 'require-corp',
};

export default defineConfig({
  root: appDir,
  // Relative paths so the built app works from any folder or sub-path.
  base: './',
  clearScreen: false,
  // The pre-bundled dependencies are cached next to the app (git-ignored), not in
  // node_modules/.vite: checkouts sharing one node_modules (worktrees) would otherwise
  // rewrite one another's cache under a running server, whose module fetches then fail.
  cacheDir: fileURLToPath(new URL('./.vite', import.meta.url)),
  server: {
    host: '127.0.0.1',
    // The app imports ../src (the library): allow the repository root.
    fs: { allow: [fileURLToPath(new URL('..', import.meta.url))] },
    headers: ISOLATION_HEADERS,
  },
  preview: { headers: ISOLATION_HEADERS },
  // Pre-bundle the dependencies up front so that the first page load does not
  // discover them and reload the page (which would also upset the browser tests).
  optimizeDeps: {
    // @gltf-transform/core: the bake worker's (bake-worker.ts).
    include: ['three', 'three/addons/controls/OrbitControls.js', 'three/addons/loaders/GLTFLoader.js', 'lil-gui', '@gltf-transform/core'],
  },
  // The bake worker is an ES module worker (`new Worker(new URL(...), { type: 'module' })`).
  worker: { format: 'es' },
  build: {
    outDir: 'dist',
    emptyOutDir: true,
    target: 'es2022',
    // three.js alone is ~700 kB minified; the glTF loader is split into its own chunk.
    chunkSizeWarningLimit: 1000,
  },
});
