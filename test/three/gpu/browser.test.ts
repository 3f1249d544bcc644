/**
 * The GPU path in a real browser: headless Chromium, WebGL2 on SwiftShader
 * (IEEE float32 arithmetic in software). One Vite server for this folder's
 * page, the run's shared browser (test/helpers/browser.ts), one page (test/three/gpu/page.ts does the drawing and
 * returns plain data; the assertions are here).
 *
 * Checks:
 * - what the vertex shader computes (read back from a float render target)
 *   agrees with gpuReferenceVertex on the same uploaded arrays, for every
 *   vertex of the built-in character in a stretched pose (and of a rig with
 *   up to 3 lattices per vertex at degree [8, 2, 3], and with 8 skin
 *   influences per vertex); the tolerance is 1e-4
 *   of the character's height (positions) and 1e-4 (unit normals): float32 on
 *   both sides, same operations; a GPU may fuse multiply-adds or round sqrt
 *   and division differently, an ulp at a time (~1e-7 relative);
 * - and with the core's CPU path (the same bound: the reference is within
 *   ~1e-6 of it, test/three/gpu/reference.test.ts);
 * - the patched MeshStandardMaterial (and its shadow depth material) draws
 *   the same image as the CPU CharacterMesh;
 * - shader errors surface as ElasticFFDError with the log and the line.
 */
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import { mkdirSync } from 'node:fs';
import { join } from 'node:path';
import type { Browser, Page } from 'playwright-core';
import type { ViteDevServer } from 'vite';
import { browserAvailable, outputDir, root, sharedBrowser } from '../../helpers/browser.ts';

const d = browserAvailable ? describe : describe.skip;

interface ErrorInfo { name: string; where: string; message: string }
interface DeformCase {
  name: string; vertices: number; influences: number; maxLatticesPerVertex: number; stretch: number[]; degrees: number[][]; boxes: number[];
  gpuP: number[]; gpuN: number[]; refP: number[]; refN: number[]; cpuP: number[]; cpuN: number[];
}
interface Result {
  info: { webgl2: boolean; renderer: string };
  errors: { good: ErrorInfo | null; broken: ErrorInfo | null; material: ErrorInfo | null };
  cases: DeformCase[];
  push: DeformCase & { depthBefore: number; colliders: number };
  image: { pixels: number; covered: number; differing: number; maxDiff: number; meanDiff: number; compileError: ErrorInfo | null };
}

/** Largest distance between corresponding 3-vectors of a and b, and where. */
function maxDist(a: number[], b: number[]): { max: number; at: number } {
  let max = 0, at = -1;
  for (let v = 0; v < a.length / 3; v++) {
    const e = Math.hypot(a[3 * v] - b[3 * v], a[3 * v + 1] - b[3 * v + 1], a[3 * v + 2] - b[3 * v + 2]);
    if (!(e <= max)) { max = e; at = v; } // NaN counts as the worst
  }
  return { max, at };
}

function heightOf(p: number[]): number {
  let lo = Infinity, hi = -Infinity;
  for (let i = 1; i < p.length; i += 3) { lo = Math.min(lo, p[i]); hi = Math.max(hi, p[i]); }
  return hi - lo;
}

d('GPU path in Chromium (WebGL2, SwiftShader)', () => {
  let server: ViteDevServer;
  let browser: Browser;
  let page: Page;
  let result: Result;
  const consoleErrors: string[] = [];

  beforeAll(async () => {
    const { createServer } = await import('vite');
    server = await createServer({
      configFile: false,
      root: import.meta.dirname,
      logLevel: 'error',
      cacheDir: join(root, '.vite', 'gpu-test'), // this checkout's own (git-ignored): not shared with other checkouts
      // three is served as the ES modules it ships (no pre-bundling, no reload on discovery)
      optimizeDeps: { noDiscovery: true, include: [] },
      server: { host: '127.0.0.1', port: 0, hmr: false, watch: null, fs: { allow: [root] } },
    });
    await server.listen();
    const address = server.httpServer!.address();
    const port = typeof address === 'object' && address ? address.port : 0;
    browser = await sharedBrowser(); // the run's shared Chromium (its own context here)
    page = await browser.newPage({ viewport: { width: 320, height: 240 } });
    page.on('pageerror', (e) => consoleErrors.push(`pageerror: ${e.message}`));
    page.on('console', (m) => { if (m.type() === 'error') consoleErrors.push(m.text()); });
    await page.goto(`http://127.0.0.1:${port}/page.html`, { waitUntil: 'load', timeout: 60_000 });
    await page.waitForFunction(() => (window as any).gpuTest?.ready === true, null, { timeout: 60_000 });
    result = (await page.evaluate(() => (window as any).gpuTest.run())) as Result;
    mkdirSync(outputDir, { recursive: true });
    await page.screenshot({ path: join(outputDir, 'gpu-character-mesh.png') });
  }, 120_000);

  afterAll(async () => {
    await browser?.close().catch(() => {});
    await server?.close();
  });

  it('runs on WebGL2', () => {
    expect(result.info.webgl2).toBe(true);
    console.log(`[gpu test] renderer: ${result.info.renderer}`);
  });

  it('the shader agrees with gpuReferenceVertex and with the core for every vertex of the stretched character', () => {
    expect(result.cases.length).toBe(3);
    for (const c of result.cases) {
      const h = heightOf(c.cpuP);
      expect(h).toBeGreaterThan(1);
      expect(c.gpuP.length).toBe(3 * c.vertices);
      // the pose is really stretched
      expect(Math.max(...c.stretch)).toBeGreaterThan(1.5);
      const pRef = maxDist(c.gpuP, c.refP), nRef = maxDist(c.gpuN, c.refN);
      const pCpu = maxDist(c.gpuP, c.cpuP), nCpu = maxDist(c.gpuN, c.cpuN);
      console.log(`[gpu test] ${c.name}: ${c.vertices} vertices, up to ${c.maxLatticesPerVertex} lattices/vertex; GPU vs reference: positions ${pRef.max.toExponential(2)} (${(pRef.max / h).toExponential(2)} of the height), normals ${nRef.max.toExponential(2)}; GPU vs core: positions ${pCpu.max.toExponential(2)}, normals ${nCpu.max.toExponential(2)}`);
      expect(pRef.max, `positions, vertex ${pRef.at}`).toBeLessThan(1e-4 * h);
      expect(nRef.max, `normals, vertex ${nRef.at}`).toBeLessThan(1e-4);
      expect(pCpu.max, `positions vs core, vertex ${pCpu.at}`).toBeLessThan(1e-4 * h);
      expect(nCpu.max, `normals vs core, vertex ${nCpu.at}`).toBeLessThan(1e-4);
    }
    expect(result.cases[1].maxLatticesPerVertex).toBe(3);
    expect(result.cases[1].degrees.every((dg) => dg[0] === 8)).toBe(true);
    expect(result.cases.map((c) => c.influences)).toEqual([4, 4, 8]);
  });

  it('body colliders (issue 10): the shader pushes the reaching arm out of them as gpuReferenceVertex and the core do', () => {
    const c = result.push, h = heightOf(c.cpuP);
    expect(c.colliders).toBeGreaterThan(0);
    expect(c.depthBefore).toBeGreaterThan(0.005); // the core's push moved vertices (metres)
    const pRef = maxDist(c.gpuP, c.refP), pCpu = maxDist(c.gpuP, c.cpuP), nRef = maxDist(c.gpuN, c.refN);
    console.log(`[gpu test] ${c.name}: ${c.colliders} colliders, depth before the push ${c.depthBefore.toExponential(2)} m; GPU vs reference: positions ${pRef.max.toExponential(2)}, normals ${nRef.max.toExponential(2)}; GPU vs core: positions ${pCpu.max.toExponential(2)}`);
    expect(pRef.max, `positions, vertex ${pRef.at}`).toBeLessThan(1e-4 * h);
    expect(nRef.max, `normals, vertex ${nRef.at}`).toBeLessThan(1e-4);
    expect(pCpu.max, `positions vs core, vertex ${pCpu.at}`).toBeLessThan(1e-4 * h);
    expect(pCpu.max).toBeLessThan(0.1 * c.depthBefore); // a shader without the push would be off by about the depth
  });

  it('the patched material draws the same image as the CPU CharacterMesh (shadow included)', () => {
    const im = result.image;
    console.log(`[gpu test] image: ${im.covered} of ${im.pixels} pixels show the character or its shadow; ${im.differing} differ by more than 16/255 (max ${im.maxDiff}, mean ${im.meanDiff.toFixed(4)})`);
    expect(im.covered).toBeGreaterThan(0.05 * im.pixels);
    expect(im.differing).toBeLessThan(0.002 * im.covered);
    expect(im.compileError).toBeNull();
  });

  it('shader errors surface as ElasticFFDError with the log and the offending line', () => {
    const e = result.errors;
    expect(e.good).toBeNull();
    expect(e.broken?.name).toBe('ElasticFFDError');
    expect(e.broken?.where).toBe('elastic-ffd GPU deformation shader');
    expect(e.broken?.message).toMatch(/effdNotDeclared/);
    expect(e.broken?.message).toMatch(/line \d+: gl_Position = vec4\(effdPosition, 1\.0\) \* effdNotDeclared;/);
    expect(e.material?.name).toBe('ElasticFFDError');
    expect(e.material?.where).toMatch(/broken-on-purpose/);
    expect(e.material?.message).toMatch(/effdNotDeclared/);
    // three.js logs the broken program too; nothing else went wrong on the page
    expect(consoleErrors.filter((m) => !/effdNotDeclared|Shader Error|broken-on-purpose/.test(m))).toEqual([]);
  });
});
