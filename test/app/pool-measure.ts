/**
 * Measures, in headless Chromium, what app/deform-pool.ts's design note rests
 * on (a measurement script, not a test: `npx tsx test/app/pool-measure.ts`;
 * wall-clock time on an undriven page, so run it on a quiet machine and read
 * the ratios):
 * 1. How the page's main thread learns that a worker finished: spinning on
 *    Atomics.load against Atomics.waitAsync, one worker doing the same fixed
 *    work each round (~2 ms), interleaved rounds: with the page waiting at
 *    once, and with the page doing ~2 ms of its own first (as the pool's part
 *    0 does), the time of a round.
 * 2. The pool against the single thread on the app's 74,482-vertex built-in
 *    character, reaching: `elasticFFD.deformCheck()` times a pool run and the
 *    character's own single-thread DeformJob on the same pose (1 and 2 workers).
 * Prints medians.
 */
import { openApp, state, type Session } from '../helpers/browser.ts';

const ROUNDS = 200;
const median = (a: number[]) => { const s = [...a].sort((x, y) => x - y); return s[Math.floor(s.length / 2)]; };

async function wake(s: Session): Promise<void> {
  const r = await s.page.evaluate(async (rounds) => {
    const sab = new SharedArrayBuffer(16), ctl = new Int32Array(sab);
    // the worker: waits for [0] to change, works ~2 ms, sets [1] = 1 and notifies
    const src = `onmessage = (e) => { const c = new Int32Array(e.data); let seen = 0; postMessage('up');
      for (;;) { Atomics.wait(c, 0, seen); seen = Atomics.load(c, 0); if (seen < 0) return;
        const t = performance.now(); let x = 0; while (performance.now() - t < 2) x += Math.sqrt(x + 1);
        Atomics.store(c, 1, 1); Atomics.notify(c, 1); } };`;
    const w = new Worker(URL.createObjectURL(new Blob([src], { type: 'text/javascript' })));
    await new Promise((res) => { w.onmessage = res; w.postMessage(sab); });
    const spin: number[] = [], wa: number[] = [], spinOwn: number[] = [], waOwn: number[] = [];
    const waitAsync = (Atomics as unknown as { waitAsync(a: Int32Array, i: number, v: number): { async: boolean; value: Promise<string> | string } }).waitAsync;
    let gen = 0;
    for (let i = 0; i < rounds; i++) {
      for (const own of [false, true]) {
        for (const mode of i % 2 ? ['spin', 'async'] : ['async', 'spin']) {
          Atomics.store(ctl, 1, 0);
          const t0 = performance.now();
          Atomics.store(ctl, 0, ++gen); Atomics.notify(ctl, 0);
          if (own) { const t = performance.now(); let x = 0; while (performance.now() - t < 2) x += Math.sqrt(x + 1); ctl[3] = x; } // the page's own part, as the pool's part 0
          if (mode === 'spin') { while (Atomics.load(ctl, 1) === 0); (own ? spinOwn : spin).push(performance.now() - t0); }
          else { const r = waitAsync(ctl, 1, 0); if (r.async) await r.value; (own ? waOwn : wa).push(performance.now() - t0); }
        }
      }
    }
    Atomics.store(ctl, 0, -1); Atomics.notify(ctl, 0);
    return { spin, wa, spinOwn, waOwn };
  }, ROUNDS);
  const ms = median(r.spin), ma = median(r.wa);
  const mso = median(r.spinOwn), mao = median(r.waOwn);
  console.log(`wake, worker works ~2 ms, page waits at once (${ROUNDS} rounds each, interleaved): spin ${ms.toFixed(3)} ms, waitAsync ${ma.toFixed(3)} ms`);
  console.log(`wake, worker and page work ~2 ms each, then the page waits: spin ${mso.toFixed(3)} ms, waitAsync ${mao.toFixed(3)} ms`);
}

async function poolVsSingle(s: Session, workers: number): Promise<void> {
  const app = await s.openPage(`?segments=96&forearmRings=240&aa=0&ui=0&workers=${workers}`, { viewport: { width: 480, height: 360 } });
  try {
    const p = app.page;
    for (let i = 0; i < 200 && (await state(p)).deform.path === 'starting'; i++) await new Promise((r) => setTimeout(r, 100));
    const st = await state(p);
    if (st.deform.path !== 'pool') throw new Error(`no pool: ${JSON.stringify(st.deform)}`);
    const o = st.objects.filter((x: { kind: string }) => x.kind === 'stretch')[0];
    await p.mouse.click(o.screen[0], o.screen[1]);
    await new Promise((r) => setTimeout(r, 1500)); // the arm stretches (the lattices are off rest)
    const r = await p.evaluate((n) => {
      const e = (window as unknown as { elasticFFD: { advance(f: number): unknown; deformCheck(): { poolMs: number; singleMs: number; differing: number } } }).elasticFFD;
      const pool: number[] = [], single: number[] = [];
      let differing = 0;
      for (let i = 0; i < n; i++) { const c = e.deformCheck(); pool.push(c.poolMs); single.push(c.singleMs); differing += c.differing; }
      return { pool, single, differing };
    }, 60);
    const mp = median(r.pool), msg = median(r.single);
    const stretch = Math.max(...(await state(p)).limbs.map((l: { stretch: number }) => l.stretch));
    console.log(`74,482 vertices (arm stretch ${stretch.toFixed(2)}), ${st.deform.parts} threads (${workers} workers + page): pool ${mp.toFixed(2)} ms, single thread ${msg.toFixed(2)} ms, ratio ${(msg / mp).toFixed(2)}x (differing vertices over all runs: ${r.differing})`);
  } finally {
    await app.close();
  }
}

const s = await openApp('?aa=0&ui=0&paused=1', { width: 480, height: 360 });
try {
  await wake(s);
  for (const w of [1, 2]) await poolVsSingle(s, w);
  await wake(s);
} finally {
  await s.close();
}
