/**
 * The app's worker threads (app/deform-pool.ts) in Chromium: a built-in
 * character of 74,482 vertices (`?segments=96&forearmRings=240`, above the
 * pool's minVertices of 50,000) on a cross-origin isolated page is skinned and
 * deformed by the deform pool on module workers (here 2 workers and the page's
 * thread), and what the pool writes equals, bit for bit, the single-thread
 * output of the same pose (the character's own DeformJob: `deformCheck()`) all
 * through a reach; the WASM kernels run inside the workers. The same page
 * served without COOP/COEP (the document's headers stripped by a route) is not
 * isolated: it deforms on one thread and says why (state().deform.reason, the
 * notice), and the reach still works. The body colliders toggled on get a new
 * pool that pushes the reaching limb's vertices out in its workers, still bit
 * for bit; a lattice rebuild gets a new pool.
 * The default built-in (2,682 vertices) staying on the page's thread is checked
 * on test/app/app.test.ts's page (the same character and server, no page of its own).
 *
 * Driven (test/helpers/browser.ts): Playwright's clock is paused and frames run
 * only through `step` / `waitForState` (simulated frames); the workers start
 * on their own (their 'ready' message is no timer), polled by frames.
 */
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import type { Page } from 'playwright-core';
import { browserAvailable, openApp, state, step, waitForState, type AppPage, type Session } from '../helpers/browser.ts';
import type { AppState, DeformCheck } from '../../app/inspect.ts';

const BIG = '?segments=96&forearmRings=240&dt=0.0166667&aa=0&ui=0';

const d = browserAvailable ? describe : describe.skip;

const deformCheck = (page: Page) => page.evaluate(() => (window as unknown as { elasticFFD: { deformCheck(): DeformCheck | null } }).elasticFFD.deformCheck());

/**
 * Clicks the object that needs the most stretch among those no limb reaches for
 * (a click on a targeted one lets it go) and returns the limb sent to it.
 */
async function reachFar(page: Page): Promise<string> {
  const st = await state<AppState>(page);
  const o = st.objects.filter((x) => x.kind === 'stretch' && !x.targetedBy).sort((a, b) => b.plannedStretch - a.plannedStretch)[0];
  if (!o) throw new Error('no object left to reach for');
  await page.mouse.click(o.screen[0], o.screen[1]);
  const after = await step<AppState>(page, 1);
  const limb = after.objects.find((x) => x.name === o.name)!.targetedBy;
  if (!limb) throw new Error(`the click on ${o.name} sent no limb`);
  return limb;
}

d('worker threads in the app (deform pool on module workers)', { timeout: 240_000 }, () => {
  let s: Session;

  beforeAll(async () => {
    // one page for the pool's tests (with the panel, for the colliders, degree and GPU toggles)
    s = await openApp(`${BIG.replace('&ui=0', '')}&workers=2`, { width: 900, height: 560 }, { driven: true });
  }, 180_000);

  afterAll(async () => {
    await s?.close();
  });

  it('a 74,482-vertex character on an isolated page is deformed on 3 threads, bit for bit the single-thread output through a reach', async () => {
    const p = s.page;
    expect(await p.evaluate(() => crossOriginIsolated)).toBe(true);
    const ready = await waitForState<AppState>(p, (x) => x.deform.path !== 'starting', 'the pool workers to start', { framesPerPoll: 1, maxFrames: 200 });
    expect(ready.vertices).toBe(74_482);
    expect(ready.deform).toMatchObject({ path: 'pool', parts: 3, workers: 2, reason: null, crossOriginIsolated: true, minVertices: 50_000 });
    // the workers compiled and run the WebAssembly kernels, as the page does
    expect(ready.kernels).toBe('wasm');
    expect(ready.deform.workerKernels).toEqual(['wasm', 'wasm']);
    const limb = await reachFar(p);
    let stretch = 1;
    for (let k = 0; k < 6; k++) {
      const st = await step<AppState>(p, 8);
      stretch = Math.max(stretch, st.limbs.find((l) => l.name === limb)!.stretch);
      const check = await deformCheck(p);
      expect(check, `after ${st.frames} frames`).toMatchObject({ parts: 3, vertices: 74_482, differing: 0, maxDiff: 0 });
    }
    expect(stretch).toBeGreaterThan(1.3); // the lattices deformed: the comparison covers them
    const st = await state<AppState>(p);
    expect(st.deform.runs).toBeGreaterThan(0); // the drawn frames ran the pool
    expect(st.render.path).toBe('cpu');
    expect(s.errors).toEqual([]);
  });

  it('the same page without COOP/COEP is not cross-origin isolated: one thread, the reason in state and a notice, and the reach still works', async () => {
    let page: AppPage | null = null;
    try {
      page = await s.openPage(BIG, {
        driven: true,
        viewport: { width: 480, height: 360 },
        // serve the document without its isolation headers
        beforeLoad: async (pg) => { await pg.route((u) => u.pathname === '/', async (route) => {
          const r = await route.fetch();
          const headers = { ...r.headers() };
          delete headers['cross-origin-opener-policy'];
          delete headers['cross-origin-embedder-policy'];
          await route.fulfill({ response: r, headers });
        }); },
      });
      const p = page.page;
      expect(await p.evaluate(() => crossOriginIsolated)).toBe(false);
      const st = await state<AppState>(p);
      expect(st.vertices).toBe(74_482);
      expect(st.deform).toMatchObject({ path: 'single', parts: 1, crossOriginIsolated: false });
      expect(st.deform.reason).toMatch(/not cross-origin isolated .*Cross-Origin-Opener-Policy: same-origin.*Cross-Origin-Embedder-Policy: require-corp/);
      expect(st.message?.text).toMatch(/^74482 vertices on one thread: the page is not cross-origin isolated/);
      expect(await deformCheck(p)).toBeNull();
      const limb = await reachFar(p);
      let stretch = 1;
      for (let k = 0; k < 4; k++) stretch = Math.max(stretch, (await step<AppState>(p, 8)).limbs.find((l) => l.name === limb)!.stretch);
      expect(stretch).toBeGreaterThan(1.3);
      expect((await state<AppState>(p)).deform.path).toBe('single');
      // A document fulfilled by a route is refused the dev server's WebSocket (Vite's client logs
      // it: Chromium's local-network checks); nothing else may fail.
      expect(page.errors.filter((e) => !/WebSocket|\[vite\]/.test(e))).toEqual([]);
    } finally {
      await page?.close();
    }
  });

  it('with the panel: body colliders on get a new pool (the workers push the reaching limb out of the colliders), bit for bit, and off again; a lattice rebuild gets a new pool, still bit for bit; GPU path and back', async () => {
    const p = s.page;
    {
      const wait = (pred: (x: AppState) => boolean, what: string) => waitForState<AppState>(p, pred, what, { framesPerPoll: 1, maxFrames: 200 });
      await wait((x) => x.deform.path === 'pool', 'the pool');
      const box = p.getByRole('checkbox', { name: 'body colliders', exact: true });
      let started = (await state<AppState>(p)).deform.started;
      await box.click();
      let st = await wait((x) => x.options.colliders === 'auto' && x.deform.started > started && x.deform.path === 'pool', 'colliders on, a new pool');
      expect(st.deform).toMatchObject({ parts: 3, reason: null });
      const limb = await reachFar(p);
      for (let k = 0; k < 3; k++) {
        await step(p, 8);
        // the pool's output (its workers' push included) against the page's thread (deform step, then the push)
        expect(await deformCheck(p)).toMatchObject({ parts: 3, vertices: 74_482, differing: 0, maxDiff: 0 });
      }
      expect((await state<AppState>(p)).limbs.find((l) => l.name === limb)!.target).not.toBeNull();
      started = (await state<AppState>(p)).deform.started;
      await box.click();
      st = await wait((x) => x.options.colliders === 'none' && x.deform.started > started && x.deform.path === 'pool', 'colliders off, a new pool');
      expect(st.deform).toMatchObject({ parts: 3, reason: null });
      // a new degree along the bone rebuilds the lattices: the old pool cannot serve them
      started = st.deform.started;
      const along = p.getByRole('textbox', { name: 'degree along bone' });
      await along.fill('5');
      await along.press('Enter');
      st = await wait((x) => (x.options.degree as number[] | null)?.[0] === 5 && x.deform.started > started && x.deform.path === 'pool', 'lattices rebuilt, a new pool');
      if (!st.limbs.some((l) => l.target)) await reachFar(p); // (the first test's reach goes on, when it ran)
      await step(p, 20);
      expect(await deformCheck(p)).toMatchObject({ parts: 3, vertices: 74_482, differing: 0, maxDiff: 0 });
      // the GPU path draws from the vertex shader (the pool idles); back on the CPU path the pool draws again
      const gpu = p.getByRole('checkbox', { name: 'GPU path (vertex shader)' });
      await gpu.click();
      st = await wait((x) => x.render.path === 'gpu', 'the GPU path');
      expect(st.options.cpuDeform).toBe(false);
      await gpu.click();
      st = await wait((x) => x.render.path === 'cpu', 'the CPU path again');
      expect(st.deform.path).toBe('pool');
      expect(st.options.cpuDeform).toBe(false); // the pool deforms, not the core
      const runs = st.deform.runs;
      st = await step<AppState>(p, 5);
      expect(st.deform.runs).toBeGreaterThan(runs); // the drawn frames run the pool again
      expect(await deformCheck(p)).toMatchObject({ parts: 3, differing: 0 });
      expect(s.errors).toEqual([]);
    }
  });
});
