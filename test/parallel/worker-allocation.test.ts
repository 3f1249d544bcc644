// The worker path allocates nothing per frame in steady state (issue 14): a
// character deformed by the pool (src/core/parallel/deform-pool.ts) on 2
// worker_threads and the calling thread, reaching for a moving target, in a
// child Node process. Measured per isolate with V8's sampling heap profiler
// (node:inspector; objects collected by either garbage collector counted, so
// nothing hides in a scavenge): on the main thread the bytes allocated under
// DeformPool.update (the pool's copying and part 0), and in each worker every
// byte its isolate allocates, read from the pool's own worker loop through
// its `frame` hook (test/helpers/pool-alloc-worker.ts). Three windows of
// 500 frames each (1,000 until 2026-12-18; at 500 the best windows read
// 0-4.4 B a frame against the bound of 64 and the plant below 181-182, on
// the default character), the smallest counts (as test/core/wasm/allocation.test.ts:
// a late tier-up or a deopt landing in one window is a one-time event, an
// allocation per frame shows in all three. Seen: a worker on the JS kernels
// at 1.9 and 6.3 kB a frame in its first two windows and 0 in the third, and
// 4-19 B in every window of the next run; most likely the JS kernel
// optimised late on the loaded machine, its unoptimised code boxing floats
// meanwhile: not verified).
//
// Why not heap growth: test/core/character/allocation.test.ts reads heapUsed
// with --max-semi-space-size=512, but that flag caps the young generation, it
// does not size it; V8 starts it at a few MB and scavenges when it is full
// (--trace-gc shows scavenges every ~8 MB in such a run), so allocation
// between scavenges is not seen. With --min-semi-space-size=512 too, the same
// child measured Character.update at ~98 kB a frame on 2026-12-18 (CCD float
// boxes: Math.hypot, stepJoint, quat.fromUnitVectors, slerp, as this profiler
// attributes them; the main path's allocation is another test's), which is why
// the whole frame is printed here but bounded only for the pool.
//
// Bound: 64 B a frame (the WASM paths' bound, test/core/wasm/allocation.test.ts)
// for the pool on the main thread and for each worker. A planted
// Float64Array(16) per frame in each worker (~200 B) is seen failing it: in
// the WASM case's own child, after its windows, each worker turns the plant on,
// lets 1,000 frames pass and samples three more windows (one child process and
// its 5,000 frames fewer than a planted child of its own).
//
// The character: the default built-in (2,682 vertices), reaching; until
// 2026-12-18 the paper workload's (`forearmRings: 60`, 4,602 vertices). What
// allocates is code, not vertex count (test/core/character/allocation.test.ts
// says the same of the single thread), and the pool runs the same code on
// both: the same parts, one per range, each range of the same lattice or of
// none, and the same limbs with vertices to push (the first test checks it).
// The frames cost about half: `npx vitest run` of the JS case alone, 2-core
// AMD EPYC, load 10-12, 2026-12-18: 17.5 s with the paper workload, 9.0 s
// with the default (CPU 11.1 and 7.6 s).
import { describe, expect, it } from 'vitest';
import { execFileSync } from 'node:child_process';
import { join } from 'node:path';
import { BUILTIN_RIG, createBuiltinCharacter } from '../../src/core/builtin/index.ts';
import { Character } from '../../src/core/character/index.ts';
import { poolRanges } from '../../src/core/parallel/deform-pool.ts';

const root = join(import.meta.dirname, '../..');
const WARM = 2000, FRAMES = 500, WINDOWS = 3, INTERVAL = 256, PLANT_SETTLE = 1000;

interface Measured {
  /** Main thread, bytes per window of FRAMES frames: under DeformPool.update, and the whole frame (Character.update too). */
  pool: number[];
  frame: number[];
  /** Per worker part, bytes its isolate allocated per window (the same frames); `planted`: the windows after the plant (empty without). */
  workers: { part: number; bytes: number[]; planted: number[] }[];
  parts: number;
  kernel: string;
  /** With colliders: frames (of the measured windows) in which the pool's push moved a vertex. */
  pushed: number;
}

function measure(kernel: 'wasm' | 'js', plant = 0, colliders: 'none' | 'auto' = 'none'): Measured {
  const script = `
    import { createRequire } from 'node:module';
    import { Session } from 'node:inspector';
    import { pathToFileURL } from 'node:url';
    import { Worker } from 'node:worker_threads';
    import { BUILTIN_RIG, createBuiltinCharacter } from './src/core/builtin/index.ts';
    import { Character } from './src/core/character/index.ts';
    import { DeformPool } from './src/core/parallel/deform-pool.ts';
    const WARM = ${WARM}, FRAMES = ${FRAMES}, WINDOWS = ${WINDOWS};
    const ch = new Character(createBuiltinCharacter(), BUILTIN_RIG, { cpuDeform: false, kernel: '${kernel}', colliders: '${colliders}' });
    // node.ts's way of starting a worker from the TypeScript sources, with the measuring worker script
    const tsx = pathToFileURL(createRequire(import.meta.url).resolve('tsx/esm/api').replace(/\\.cjs$/, '.mjs')).href;
    const entry = pathToFileURL('./test/helpers/pool-alloc-worker.ts').href;
    const reports = [], errors = [];
    const pool = new DeformPool(ch, (shared, part) => {
      const w = new Worker('import(' + JSON.stringify(tsx) + ').then((t) => { t.register(); return import(' + JSON.stringify(entry) + '); });', {
        eval: true, workerData: { shared, part, warm: WARM, frames: FRAMES, windows: WINDOWS, plant: ${plant}, plantSettle: ${PLANT_SETTLE}, interval: ${INTERVAL} } });
      w.on('message', (m) => reports.push(m));
      w.on('error', (e) => errors.push(e));
      return w;
    }, { workers: 2, minVertices: 0 });
    while (!pool.ready) { if (errors.length) throw errors[0]; await new Promise((r) => setImmediate(r)); }
    const root = ch.chainRoot([0, 0, 0], 0);
    const r = ch.restReach(0) * 1.6;
    const target = new Float64Array(3);
    let t = 0, pushed = 0, counting = false;
    const frame = () => {
      t += 1 / 60;
      // a moving target keeps IK, stretch, springs and every lattice busy each frame
      target[0] = root[0] + r * Math.cos(t); target[1] = root[1] + 0.2 * Math.sin(3 * t); target[2] = root[2] + r * Math.sin(t);
      ch.reach(0, target);
      ch.update(1 / 60);
      pool.update();
      if (counting && pool.depthBefore > 0) pushed++;
    };
    // frame k of the main thread is pool generation k of the workers: both sample the same windows of frames
    for (let i = 0; i < WARM; i++) frame();
    const s = new Session();
    s.connect();
    counting = true;
    const poolBytes = [], frameBytes = [];
    for (let w = 0; w < WINDOWS; w++) {
      s.post('HeapProfiler.startSampling', { samplingInterval: ${INTERVAL}, includeObjectsCollectedByMajorGC: true, includeObjectsCollectedByMinorGC: true });
      for (let i = 0; i < FRAMES; i++) frame();
      let profile = null;
      s.post('HeapProfiler.stopSampling', (e, res) => { if (e) throw e; profile = res.profile; });
      let inPool = 0, all = 0;
      const walk = (n, under) => {
        const here = under || (n.callFrame.functionName === 'update' && n.callFrame.url.endsWith('deform-pool.ts'));
        all += n.selfSize;
        if (here) inPool += n.selfSize;
        for (const c of n.children) walk(c, here);
      };
      walk(profile.head, false);
      poolBytes.push(inPool); frameBytes.push(all);
    }
    // the workers close their last window on the next generation; with a plant they go on for
    // PLANT_SETTLE frames and WINDOWS more windows (test/helpers/pool-alloc-worker.ts)
    for (let i = 0, n = ${plant} > 0 ? ${PLANT_SETTLE + 1} + WINDOWS * FRAMES : 1; i < n; i++) frame();
    while (reports.length < pool.parts - 1) { if (errors.length) throw errors[0]; await new Promise((r) => setImmediate(r)); }
    pool.close();
    console.log(JSON.stringify({ pool: poolBytes, frame: frameBytes, workers: reports.map((m) => ({ part: m.part, bytes: m.bytes, planted: m.planted })), parts: pool.threads, kernel: ch.options.kernel, pushed }));
  `;
  const out = execFileSync(process.execPath, ['--import', 'tsx', '--input-type=module', '-e', script], { cwd: root, encoding: 'utf8' });
  const m = JSON.parse(out.trim().split('\n').pop()!) as Measured;
  const per = (b: number[]) => `${(Math.min(...b) / FRAMES).toFixed(1)} [${b.map((x) => (x / FRAMES).toFixed(0)).join(' ')}]`;
  console.log(`[worker allocation] ${kernel}${colliders !== 'none' ? ` colliders ${colliders} (push in ${m.pushed} of the measured frames)` : ''}: main thread under DeformPool.update ${per(m.pool)} B/frame (whole frame with Character.update ${per(m.frame)}), workers ${m.workers.map((w) => `part ${w.part} ${per(w.bytes)}`).join(', ')} B/frame` +
    (plant ? `; then a planted Float64Array(${plant}) per frame in each worker: ${m.workers.map((w) => `part ${w.part} ${per(w.planted)}`).join(', ')} B/frame` : ''));
  return m;
}

/** Bytes a frame in the window that allocated least. */
const perFrame = (b: number[]) => Math.min(...b) / FRAMES;

/**
 * What decides which code the pool runs for a character on 3 threads: the
 * kinds of range its parts get (one DeformPart a range), as the classes of
 * their vertices (the lattices they are in, -1 for none), over all threads and
 * per thread; and which limbs have vertices for the colliders' push.
 */
function poolShape(options: { forearmRings?: number }) {
  const ch = new Character(createBuiltinCharacter(options), BUILTIN_RIG, { cpuDeform: false, colliders: 'auto' });
  const cls = new Int32Array(ch.vertexCount).fill(-1);
  ch.lattices.forEach((l, k) => { for (const v of l.selection.indices) cls[v] = k; });
  const ranges = poolRanges(ch.vertexCount, ch.lattices.map((l) => l.selection.indices), 3);
  const kinds = ranges.map((r) => {
    const out = new Set<string>();
    for (let i = 0; i < r.length; i += 2) out.add([...new Set(cls.subarray(r[i], r[i + 1]))].sort().join('+'));
    return out;
  });
  return {
    vertices: ch.vertexCount,
    kinds: [...new Set(kinds.flatMap((k) => [...k]))].sort(),
    latticesPerThread: kinds.map((k) => ch.lattices.map((_, l) => [...k].some((x) => x.split('+').includes(String(l))))),
    pushLimbs: ch.collision?.limbs.map((lc) => (lc ? lc.vertices.length > 0 : null)),
  };
}

describe('worker path: allocation per frame', () => {
  it('the default built-in character the cases run on splits like the paper workload (forearmRings 60): the same kinds of part, every thread a share of every lattice, the same limbs to push', () => {
    const small = poolShape({}), paper = poolShape({ forearmRings: 60 });
    expect(small.vertices).toBeLessThan(0.6 * paper.vertices);
    expect(small.latticesPerThread.flat().every(Boolean)).toBe(true);
    expect({ ...small, vertices: 0 }).toEqual({ ...paper, vertices: 0 });
  });

  // The WASM child also measures the planted allocation, after its own windows (for the last test).
  let wasm: Measured | null = null;
  const measureWasm = () => (wasm ??= measure('wasm', 16));
  for (const kernel of ['wasm', 'js'] as const) {
    it(`${kernel} kernels: each worker allocates less than 64 B a frame, and so does DeformPool.update on the main thread (best of ${WINDOWS} windows of ${FRAMES} frames)`, () => {
      const m = kernel === 'wasm' ? measureWasm() : measure(kernel);
      expect(m.parts).toBe(3);
      expect(m.kernel).toBe(kernel);
      expect(m.workers.map((w) => w.part).sort()).toEqual([1, 2]);
      for (const w of m.workers) expect(perFrame(w.bytes), `worker part ${w.part}: ${w.bytes.join(', ')} bytes per window of ${FRAMES} frames`).toBeLessThan(64);
      expect(perFrame(m.pool), `main thread under DeformPool.update: ${m.pool.join(', ')} bytes per window of ${FRAMES} frames`).toBeLessThan(64);
      m.frame.forEach((f, i) => expect(f).toBeGreaterThanOrEqual(m.pool[i])); // the attribution is a part of what the main thread allocated
    }, 240_000);
  }

  // The colliders' vertex push in every part (src/core/parallel/pool-collide.ts): its barriers,
  // box merge and projection allocate nothing either. The circling target takes the hand behind
  // and across the body, so the push runs in the measured frames (counted, and required).
  it(`wasm kernels, body colliders on: each worker and DeformPool.update allocate less than 64 B a frame, with the push running (best of ${WINDOWS} windows of ${FRAMES} frames)`, () => {
    const m = measure('wasm', 0, 'auto');
    expect(m.parts).toBe(3);
    expect(m.pushed).toBeGreaterThan(0);
    for (const w of m.workers) expect(perFrame(w.bytes), `worker part ${w.part}: ${w.bytes.join(', ')} bytes per window of ${FRAMES} frames`).toBeLessThan(64);
    expect(perFrame(m.pool), `main thread under DeformPool.update: ${m.pool.join(', ')} bytes per window of ${FRAMES} frames`).toBeLessThan(64);
  }, 240_000);

  it('the measurement sees a planted allocation in a worker: a Float64Array(16) per frame fails the 64 B bound', () => {
    const m = measureWasm();
    expect(m.workers.length).toBe(2);
    for (const w of m.workers) {
      expect(w.planted.length, `worker part ${w.part}: planted windows`).toBe(WINDOWS);
      expect(perFrame(w.planted), `worker part ${w.part}: ${w.planted.join(', ')} bytes per window of ${FRAMES} frames`).toBeGreaterThanOrEqual(64);
    }
  }, 240_000);
});
