/**
 * Frame times of the CPU path and the GPU path in headless Chromium
 * (SwiftShader: software WebGL2 on the CPU). Not a test: run it by hand,
 *   npx tsx test/three/gpu/measure.ts [--frames 120] [--json]
 * SwiftShader runs the "GPU" on the same CPU cores, so these are CPU
 * timings of the two paths; they say nothing about a real GPU.
 * Paths: 'cpu' = Character.update (with skinning + FFD) + CharacterMesh.sync;
 * 'gpu' = Character.update without its skinning + FFD (the hook the core does
 * not have yet is emulated) + GPUCharacterMesh.update; 'gpu+cpu' = the GPU
 * path as it is today (the core still skins and deforms on the CPU too);
 * '-idle': the character stands still (nothing to skin on the CPU; lattices at
 * rest: the shader only skins). Each path runs twice, in turn.
 */
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { createServer } from 'vite';
import { launchBrowser, root } from '../../helpers/browser.ts';

const args = process.argv.slice(2);
const frames = Number(args[args.indexOf('--frames') + 1]) || 120;
const server = await createServer({
  configFile: false, root: import.meta.dirname, logLevel: 'error', cacheDir: join(tmpdir(), 'elastic-ffd-gpu-measure-vite'),
  optimizeDeps: { noDiscovery: true, include: [] },
  server: { host: '127.0.0.1', port: 0, hmr: false, watch: null, fs: { allow: [root] } },
});
await server.listen();
const address = server.httpServer!.address();
const port = typeof address === 'object' && address ? address.port : 0;
const browser = await launchBrowser();
try {
  const page = await browser.newPage({ viewport: { width: 1000, height: 700 } });
  await page.goto(`http://127.0.0.1:${port}/measure.html`, { waitUntil: 'load' });
  await page.waitForFunction(() => (window as any).gpuMeasure?.ready === true);
  const res = await page.evaluate((f) => (window as any).gpuMeasure.measure({ frames: f, width: 1000, height: 700, models: [{}, { segments: 96, forearmRings: 240 }] }), frames);
  if (args.includes('--json')) console.log(JSON.stringify(res, null, 1));
  else {
    console.log(`${res.renderer}, ${res.size.join('x')}, no antialiasing, median of ${frames} frames (ms)`);
    console.log('vertices  deformed  shadows  path      update  sync/upload  render+finish  frame');
    for (const r of res.results) {
      console.log(`${String(r.vertices).padStart(8)}  ${String(r.deformed).padStart(8)}  ${String(r.shadows).padEnd(7)}  ${r.path.padEnd(8)}  ${r.updateMs.toFixed(2).padStart(6)}  ${r.syncMs.toFixed(2).padStart(11)}  ${r.renderMs.toFixed(2).padStart(13)}  ${r.frameMs.toFixed(2).padStart(5)}`);
    }
  }
} finally {
  await browser.close();
  await server.close();
}
