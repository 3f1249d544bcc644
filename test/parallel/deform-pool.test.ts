// The deform pool (src/core/parallel, Node adapter src/parallel/node.ts): the
// vertices split over worker threads give the same positions and normals, bit
// for bit, as the single-thread Character (cpuDeform: true) over a reach, hold
// and release (the lattice shift of issue 11 included), with the default deform tolerance and with 0
// (the pool makes the deform step's per-lattice decisions, the offset bound's included: it reads the margin
// from the shared kept results; a stale relative-matrix scratch in its decisions, planted once, failed at frame 7); small characters stay
// on the calling thread; the character's kernel option is followed; options are
// checked; the pool follows what moved (a dropped control-point change in its decisions, planted
// once, fails the "following what moved" test at the first jiggling frame).
import { afterAll, describe, expect, it } from 'vitest';
import { BUILTIN_RIG, createBuiltinCharacter } from '../../src/core/builtin/index.ts';
import { CHARACTER_DEFAULTS, Character } from '../../src/core/character/index.ts';
import { DEFORM_POOL_DEFAULTS, DeformPool, DeformThread, partRange, POOL_SEGMENTS, poolRanges, splitRange, workersFor, type DeformShared } from '../../src/core/parallel/deform-pool.ts';
import { availableParallelism } from 'node:os';
import { createNodeDeformPool } from '../../src/parallel/node.ts';
import { createVolume, type FFDJob } from '../../src/core/bezier/index.ts';
import { faceMargin, joinMargin } from '../../src/core/deformer/offset-bound.ts';

const pools: DeformPool[] = [];
afterAll(() => pools.forEach((p) => p.close()));

/** Vertices whose position or normal differ (exactly) between two outputs. */
function differing(a: { positions: Float32Array; normals: Float32Array }, b: { positions: Float32Array; normals: Float32Array }): number {
  let k = 0;
  for (let i = 0; i < a.positions.length; i += 3) {
    for (let c = 0; c < 3; c++) if (a.positions[i + c] !== b.positions[i + c] || a.normals[i + c] !== b.normals[i + c]) { k++; break; }
  }
  return k;
}

/**
 * Lattices whose offset-bound margin (OffsetBound.margin: the last FFD's inputs' min distance to the box faces and max
 * radius) differs between the pool (the min/max over its ranges' margin slots) and the single thread's deform step.
 */
function marginsDiffering(pool: DeformPool, reference: Character): number {
  const a = (pool as unknown as { bounds: { margin: Float64Array }[] }).bounds;
  const b = (reference.deformJob as unknown as { bounds: { margin: Float64Array }[] }).bounds;
  expect(a.length).toBe(b.length);
  let k = 0;
  for (let l = 0; l < a.length; l++) if (!Object.is(a[l].margin[0], b[l].margin[0]) || !Object.is(a[l].margin[1], b[l].margin[1])) k++;
  return k;
}

/**
 * A pool whose worker threads run in this process (its startWorker hands it DeformThreads that the calling thread's
 * run drives, one after another): their parts' counts can be read.
 */
function inProcessPool(split: Character, workers: number): { pool: DeformPool; threads: DeformThread[] } {
  const threads: DeformThread[] = [];
  let control: Int32Array | null = null;
  const pool = new DeformPool(split, (shared: DeformShared, thread: number) => {
    threads[thread] = new DeformThread(shared, thread);
    control = new Int32Array(shared.control);
    Atomics.add(control, 3, 1); // [READY]
    return { terminate() {} };
  }, { workers, minVertices: 0 });
  pools.push(pool);
  const own = (pool as unknown as { own: DeformThread }).own;
  threads[0] = own;
  const ownRun = own.run.bind(own);
  own.run = () => { ownRun(); for (let k = 1; k < threads.length; k++) threads[k].run(); if (control) Atomics.store(control, 1, 0); }; // [LEFT]
  return { pool, threads };
}

describe('deform pool', () => {
  it("joinMargin over any cut of the inputs into parts gives faceMargin's numbers over all of them in one pass, a NaN in any part included", () => {
    const volume = createVolume({ degree: [3, 2, 2], origin: [-0.4, 0.1, -0.3], size: [0.9, 1.1, 0.7] });
    let seed = 7;
    const r = (): number => { seed = (seed * 16807) % 2147483647; return seed / 2147483647; };
    const n = 400, P = new Float32Array(3 * n);
    for (let i = 0; i < P.length; i++) P[i] = 2 * r() - 1;
    const all = Uint32Array.from({ length: n }, (_, v) => 3 * v);
    const whole = new Float64Array(2), part = new Float64Array(2), acc = new Float64Array(2);
    let nanCuts = 0;
    for (let t = 0; t < 300; t++) {
      const Q = P.slice();
      if (t % 3 === 1) Q[3 * Math.floor(r() * n) + Math.floor(r() * 3)] = NaN; // one NaN coordinate, anywhere
      faceMargin(whole, Q, all, volume);
      // cut at random places (empty parts included), joined in a random order (the pool's slots are not the vertex order)
      const cuts = [0, ...Array.from({ length: 1 + Math.floor(r() * 6) }, () => Math.floor(r() * (n + 1))).sort((a, b) => a - b), n];
      const parts = cuts.slice(1).map((e, k) => all.subarray(cuts[k], e)).sort(() => r() - 0.5);
      acc[0] = Infinity; acc[1] = 0;
      for (const at of parts) { faceMargin(part, Q, at, volume); joinMargin(acc, part[0], part[1]); }
      if (Number.isNaN(whole[0])) nanCuts++;
      expect(acc[0] === whole[0] || (Number.isNaN(acc[0]) && Number.isNaN(whole[0])), `cut ${t}: ${acc[0]} vs ${whole[0]}`).toBe(true);
      expect(Object.is(acc[1], whole[1]), `cut ${t}: radius ${acc[1]} vs ${whole[1]}`).toBe(true);
    }
    expect(nanCuts).toBe(100);
  });

  it('splitRange cuts n items into contiguous, covering, nearly equal ranges (partRange: its deprecated old name)', () => {
    expect(partRange).toBe(splitRange);
    for (const [n, parts] of [[10, 3], [2682, 3], [1, 4], [0, 2], [1_000_000, 7]]) {
      let next = 0;
      for (let k = 0; k < parts; k++) {
        const [s, e] = splitRange([0, 0], n, parts, k);
        expect(s).toBe(next);
        expect(e - s).toBeGreaterThanOrEqual(Math.floor(n / parts));
        expect(e - s).toBeLessThanOrEqual(Math.ceil(n / parts));
        next = e;
      }
      expect(next).toBe(n);
    }
  });

  it("poolRanges: each thread's ranges ascending and disjoint, all together every vertex once; every thread the same share (to a vertex a segment) of each lattice and of the rest when they lie in blocks", () => {
    const block = (a: number, n: number) => Uint32Array.from({ length: n }, (_, i) => a + i);
    const scattered = Uint32Array.from({ length: 300 }, (_, i) => 7 * i + 3); // short runs: gathered into mixed segments
    const cases: [number, Uint32Array[], number][] = [
      [1_000_000, [block(0, 100_000), block(100_000, 100_000), block(200_000, 100_000)], 2],
      [1_000_000, [block(0, 100_000), block(100_000, 100_000), block(200_000, 100_000)], 3],
      [50_000, [block(20_000, 5_000), block(45_000, 5_000)], 4],
      [2_682, [scattered], 3],
      [10, [], 4],
      [0, [], 2],
      [0, [], 1],
      [2, [], 3],
      [5, [block(0, 5)], 1],
    ];
    for (const [n, sels, T] of cases) {
      const r = poolRanges(n, sels, T);
      expect(r.length).toBe(T);
      const seen = new Uint8Array(n);
      for (const rr of r) {
        for (let i = 0; i < rr.length; i += 2) {
          expect(rr[i]).toBeLessThan(rr[i + 1]); // not empty (a DeformPart per range)
          if (i > 0) expect(rr[i]).toBeGreaterThan(rr[i - 1]); // ascending, not adjacent (adjacent ones are merged)
          for (let v = rr[i]; v < rr[i + 1]; v++) seen[v]++;
        }
      }
      expect(seen.every((k) => k === 1), `${n} vertices, ${T} threads`).toBe(true);
      if (T === 1) expect(r[0]).toEqual(n > 0 ? [0, n] : []);
    }
    // blocks: thread t's share of each class (lattice l, or none) is the class's size / T (to within a vertex a segment, fewer than POOL_SEGMENTS here)
    for (const [n, sels, T] of cases.slice(0, 3)) {
      const cls = new Int32Array(n).fill(-1);
      sels.forEach((s, l) => s.forEach((v) => { cls[v] = l; }));
      const sizes = new Array(sels.length + 1).fill(0);
      cls.forEach((c) => sizes[c + 1]++);
      for (const rr of poolRanges(n, sels, T)) {
        const share = new Array(sels.length + 1).fill(0);
        for (let i = 0; i < rr.length; i += 2) for (let v = rr[i]; v < rr[i + 1]; v++) share[cls[v] + 1]++;
        share.forEach((k, c) => expect(Math.abs(k - sizes[c] / T), `class ${c - 1}`).toBeLessThanOrEqual(POOL_SEGMENTS));
      }
    }
    // the equal contiguous split gave one thread every lattice vertex (the design note's case)
    const [s0, e0] = splitRange([0, 0], 1_000_000, 2, 0);
    expect(s0).toBe(0); expect(e0).toBeGreaterThan(300_000);
  });

  it('the default worker count is the cores but one (the calling thread works too), 1 to DEFORM_POOL_DEFAULTS.workers; the Node adapter uses it when workers is left out', async () => {
    expect([1, 2, 3, 4, 16, NaN].map(workersFor)).toEqual([1, 1, 2, 2, 2, 1]);
    expect(DEFORM_POOL_DEFAULTS.workers).toBe(2);
    const pool = await createNodeDeformPool(new Character(createBuiltinCharacter(), BUILTIN_RIG, { cpuDeform: false }), { minVertices: 0 });
    pools.push(pool);
    expect(pool.threads).toBe(1 + Math.max(1, Math.min(2, availableParallelism() - 1)));
  });

  // deformTolerance: the default (1e-5 of the height: the pool makes the deform step's decisions, so a
  // lattice whose control points stay within it keeps its result in both; checked: the reference skipped
  // FFDs that an exact twin ran) and 0 (exact).
  it.each([[CHARACTER_DEFAULTS.deformTolerance], [0]])('split over 2 worker threads and the calling one: the same output as the single-thread Character, bit for bit, every frame of a reach, hold and release (deformTolerance %s)', async (tol) => {
    const model = createBuiltinCharacter({ forearmRings: 60 });
    const reference = new Character(model, BUILTIN_RIG, { deformTolerance: tol });
    const exact = new Character(model, BUILTIN_RIG, { deformTolerance: 0 });
    const split = new Character(model, BUILTIN_RIG, { cpuDeform: false, deformTolerance: tol });
    const pool = await createNodeDeformPool(split, { workers: 2, minVertices: 0 });
    pools.push(pool);
    expect(pool.threads).toBe(3);
    const limb = reference.limbs.findIndex((l) => l.name === 'arm.L');
    const target = new Float64Array(3);
    reference.handPosition(target, limb);
    target[0] += 0.35; target[1] += 0.45; target[2] += 0.3;
    let stretched = 1, staleWhileHeld = 0, ffds = 0, exactFFDs = 0, keptByOffset = 0;
    for (let f = 0; f < 240; f++) {
      if (f === 5) for (const c of [reference, exact, split]) c.reach(limb, target);
      if (f === 120) for (const c of [reference, exact, split]) c.reach(limb, null);
      reference.update(1 / 60);
      exact.update(1 / 60);
      split.update(1 / 60);
      pool.update();
      ffds += reference.deformJob.deformedLattices; exactFFDs += exact.deformJob.deformedLattices; keptByOffset += reference.deformJob.keptByOffset;
      stretched = Math.max(stretched, reference.limbs[limb].stretch);
      expect(differing(pool, reference), `frame ${f}`).toBe(0);
      // the offset bound's margin, the min/max over the ranges' slots, is the single thread's (planted: every thread
      // numbering its margin slots from 0 passed every other test of this file; this fails it at frame 5. The in-process
      // resident test below does not see that plant: its threads run one after another and the builtin's sensitive
      // vertices lie in one range a lattice)
      if (tol > 0) expect(marginsDiffering(pool, reference), `frame ${f}: margins`).toBe(0);
      if (f === 100) staleWhileHeld = differing(split, reference);
    }
    expect(stretched).toBeGreaterThan(1.3); // the lattices really worked
    // The core's own arrays were not written (cpuDeform: false): the pool's output is its own.
    // (Checked while the arm is held: after the release the reference is back on the rest pose,
    // which the stale arrays still hold.)
    expect(staleWhileHeld).toBeGreaterThan(0);
    if (tol > 0) {
      expect(ffds).toBeLessThan(exactFFDs - 20); // the tolerance did skip FFDs (the pool too: the same output)
      expect(keptByOffset).toBeGreaterThan(20); // some through a hierarchy-offset change (the offset bound: the pool's margins and decisions too)
    }
    else expect(ffds).toBe(exactFFDs);
  });

  it('a character below minVertices stays on the calling thread (one part, no worker) with the same output', async () => {
    const model = createBuiltinCharacter();
    const reference = new Character(model, BUILTIN_RIG);
    const small = new Character(model, BUILTIN_RIG, { cpuDeform: false });
    const pool = await createNodeDeformPool(small, { workers: 2 }); // default minVertices 50,000 > 2,682
    pools.push(pool);
    expect(pool.threads).toBe(1);
    reference.reach(0, [0.9, 1.3, 0.5]); small.reach(0, [0.9, 1.3, 0.5]);
    for (let f = 0; f < 60; f++) { reference.update(1 / 60); small.update(1 / 60); pool.update(); }
    expect(differing(pool, reference)).toBe(0);
  });

  it('the pool runs the character\'s kernel option (js, then wasm after setOptions, then js again: its kept results into WebAssembly memory and back): the same output as a reference on the same kernel', async () => {
    const model = createBuiltinCharacter();
    const reference = new Character(model, BUILTIN_RIG, { kernel: 'js' });
    const small = new Character(model, BUILTIN_RIG, { cpuDeform: false, kernel: 'js' });
    const pool = await createNodeDeformPool(small, { workers: 2 });
    pools.push(pool);
    reference.reach(0, [0.9, 1.3, 0.5]); small.reach(0, [0.9, 1.3, 0.5]);
    for (let f = 0; f < 110; f++) {
      if (f === 40) { reference.setOptions({ kernel: 'wasm' }); small.setOptions({ kernel: 'wasm' }); }
      if (f === 80) { reference.setOptions({ kernel: 'js' }); small.setOptions({ kernel: 'js' }); }
      reference.update(1 / 60); small.update(1 / 60); pool.update();
      expect(differing(pool, reference), `frame ${f}`).toBe(0);
    }
  });

  it('following what moved (its own trackers, the calling thread\'s per-lattice decisions): bit for bit through idle frames, a moveBy walk, a far move + teleport, a clip and a hand-edited lattice', async () => {
    const model = createBuiltinCharacter();
    const reference = new Character(model, BUILTIN_RIG);
    const split = new Character(model, BUILTIN_RIG, { cpuDeform: false });
    const pool = await createNodeDeformPool(split, { workers: 2, minVertices: 0 });
    pools.push(pool);
    const both = (f: (c: Character) => void): void => { f(reference); f(split); };
    let idle = 0;
    for (let f = 0; f < 200; f++) {
      if (f === 10) both((c) => c.reach(0, [0.9, 1.3, 0.5]));
      if (f > 40 && f < 60) both((c) => c.moveBy(0.01, 0, 0));
      if (f === 70) both((c) => { c.moveBy(50, 0, -20); c.teleport(); });
      if (f === 90) both((c) => c.reach(0, null));
      if (f === 120) both((c) => c.play('wave', { crossFade: 0 }));
      if (f === 150) both((c) => c.stop(0));
      if (f === 180) both((c) => { const cp = c.lattices[2].volume.controlPoints; cp[5] += 0.005; c.refresh(); });
      both((c) => c.update(1 / 60));
      pool.update();
      if (reference.deformJob.dirtyVertices === 0 && reference.deformJob.writtenLattices === 0) idle++;
      expect(differing(pool, reference), `frame ${f}`).toBe(0);
    }
    expect(idle).toBeGreaterThan(0); // some frames had nothing to redo
  });

  // The colliders' final vertex push (issue 10) in the pool: each part pushes its range's
  // reaching-limb vertices with the single thread's functions and decisions (pool-collide.ts).
  // Targets across the chest and behind the back make the arm press into the body, so the push
  // really moves vertices (depthBefore > 0 on many frames); the forearm's 60 rings put the arm's
  // vertices on all three parts. A pool that skips its push (planted once: the collide.run call in
  // DeformPart.run commented out) fails at the first pushed frame.
  for (const wait of ['block', 'spin'] as const) {
    it(`body colliders on (wait: '${wait}'): each part pushes its reaching-limb vertices out, bit for bit the single thread, through reaches into the body, a release and a second arm`, async () => {
      const model = createBuiltinCharacter({ forearmRings: 60 });
      const reference = new Character(model, BUILTIN_RIG, { colliders: 'auto' });
      const split = new Character(model, BUILTIN_RIG, { colliders: 'auto', cpuDeform: false });
      const pool = await createNodeDeformPool(split, { workers: 2, minVertices: 0, wait });
      pools.push(pool);
      expect(pool.threads).toBe(3);
      const left = reference.limbs.findIndex((l) => l.name === 'arm.L'), right = reference.limbs.findIndex((l) => l.name === 'arm.R');
      // the left arm's collision vertices lie on more than one part (so the barriers' merged decisions matter)
      const V = reference.collision!.limbs[left]!.vertices, n = reference.vertexCount;
      const partOf = (v: number) => [0, 1, 2].find((k) => { const [s, e] = splitRange([0, 0], n, 3, k); return v >= s && v < e; });
      expect(new Set(Array.from(V, partOf)).size).toBeGreaterThan(1);
      const hand = new Float64Array(3);
      reference.handPosition(hand, left);
      const offsets = [[-0.5, 0.1, -0.1], [-0.6, 0.2, 0.2], [-0.3, -0.2, -0.3]];
      let pushedFrames = 0, deepest = 0;
      for (let f = 0; f < 330; f++) {
        if (f % 80 === 5 && f < 240) {
          const d = offsets[(f / 80) | 0], t = [hand[0] + d[0], hand[1] + d[1], hand[2] + d[2]];
          reference.reach(left, t); split.reach(left, t);
        }
        if (f === 200) { reference.reach(right, [-hand[0] + 0.5, hand[1], hand[2] + 0.1]); split.reach(right, [-hand[0] + 0.5, hand[1], hand[2] + 0.1]); }
        if (f === 250) { reference.reach(left, null); split.reach(left, null); }
        reference.update(1 / 60);
        split.update(1 / 60);
        pool.update();
        // the single thread's depth before its push: the largest over its reaching limbs
        let before = 0;
        for (let i = 0; i < reference.limbs.length; i++) {
          const l = reference.limbs[i], lc = reference.collision!.limbs[i];
          if (lc && (l.target || l.settling)) before = Math.max(before, lc.depthBefore);
        }
        if (before > 0) pushedFrames++;
        deepest = Math.max(deepest, before);
        expect(differing(pool, reference), `frame ${f}`).toBe(0);
        expect(pool.depthBefore, `frame ${f}`).toBe(before);
        expect(pool.penetration, `frame ${f}`).toBe(reference.penetration);
      }
      expect(pushedFrames).toBeGreaterThanOrEqual(10); // the push really ran (14 frames when written)
      expect(deepest).toBeGreaterThan(0.005 * reference.modelHeight);
    });
  }

  // The parts' resident slices on the 'wasm' kernel (a slice of runs of >= 16 vertices on average, float32):
  // their FFD inputs live in the part's thread's linear memory (FFDJob.wasmInput), a full skinning run writes
  // them there (SkinningJob.skipTo), a list run's are copied there from the shared outputs, and the
  // hierarchy-offset shift, its undo and the tolerance's face margin run there (kernels.c shift_out,
  // shift_back, face_margin). The threads run in this process (the pool's startWorker hands it
  // DeformThreads that the calling thread's run drives), so the parts' counts can be read: each way
  // really ran. Planted once each: a dropped shift_back on that path failed here at frame 5 (workers 2; and
  // every bit-for-bit test of this file); inputs of a list run not copied in, here alone (workers 0, frame 153:
  // the other tests' parts run full runs only); the face margin measured by the JS loop on the shared outputs
  // (not shifted there) at frame 81 (workers 2, tolerance on; and the reach and collider tests).
  it.each([[CHARACTER_DEFAULTS.deformTolerance], [0]])("the parts' resident slices run in linear memory on 'wasm' (inputs skinned there or copied in, shift, margin, shift back): bit for bit the single thread over a reach, a kernel switch and back, on 3 threads and on 1 (deformTolerance %s)", (tol) => {
    const model = createBuiltinCharacter({ forearmRings: 60 });
    for (const workers of [2, 0]) {
      const reference = new Character(model, BUILTIN_RIG, { deformTolerance: tol });
      const split = new Character(model, BUILTIN_RIG, { cpuDeform: false, deformTolerance: tol });
      const { pool, threads } = inProcessPool(split, workers);
      expect(pool.threads).toBe(workers + 1);
      const count = () => {
        let inMem = 0, redirected = 0;
        for (const t of threads) for (const p of t.parts) { inMem += p.inMemoryDeforms; redirected += p.redirectedDeforms; }
        return { inMem, redirected };
      };
      const limb = reference.limbs.findIndex((l) => l.name === 'arm.L');
      const target = new Float64Array(3);
      reference.handPosition(target, limb);
      target[0] += 0.35; target[1] += 0.45; target[2] += 0.3;
      let atJs = { inMem: 0, redirected: 0 };
      for (let f = 0; f < 200; f++) {
        if (f === 5) for (const c of [reference, split]) c.reach(limb, target);
        if (f === 120) for (const c of [reference, split]) c.reach(limb, null);
        if (f === 60) { for (const c of [reference, split]) c.setOptions({ kernel: 'js' }); atJs = count(); }
        if (f === 80) { for (const c of [reference, split]) c.setOptions({ kernel: 'wasm' }); expect(count(), 'no part ran in linear memory on the js kernel').toEqual(atJs); }
        // a hand-edited lattice on a body at rest: it alone is re-deformed (a list run on one part)
        // (refresh() forces the reference's deform step: the pool's next update sees the character's forcedDeforms and
        // redoes every vertex too, else with a tolerance the two keep results of different frames' control points: 1,488
        // vertices differed a frame later when it did not)
        if (f === 190) {
          for (const c of [reference, split]) { c.lattices[2].volume.controlPoints[5] += 0.005; c.refresh(); }
          pool.update();
          expect(differing(pool, reference), `workers ${workers}, the refresh`).toBe(0);
        }
        // reset() forces the deform step too (found in review: with a tolerance 385 vertices differed right after it while
        // only refresh() was counted). The reset clears the reach and puts every lattice at rest: the arm reaches again
        // right after, so that the release at 120 still has one lattice settling alone (the list runs counted below)
        if (f === 101) for (const c of [reference, split]) c.reach(limb, target);
        if (f === 100) {
          for (const c of [reference, split]) c.reset();
          pool.update();
          expect(differing(pool, reference), `workers ${workers}, the reset`).toBe(0);
        }
        reference.update(1 / 60); split.update(1 / 60); pool.update();
        expect(differing(pool, reference), `workers ${workers}, frame ${f}`).toBe(0);
        if (tol > 0) expect(marginsDiffering(pool, reference), `workers ${workers}, frame ${f}: margins`).toBe(0);
      }
      const { inMem, redirected } = count();
      expect(redirected).toBeGreaterThan(0); // full runs skinned the inputs straight into the blocks
      // list runs copied them in: one part of the whole mesh, with a tolerance (frames where one lattice alone is re-deformed;
      // exact, the three are re-deformed together: full runs)
      if (workers === 0 && tol > 0) expect(inMem - redirected).toBeGreaterThan(0);
      expect(inMem).toBeGreaterThan(atJs.inMem);
      // the linear-memory blocks the parts and the deform step hand their FFDs (FFDJob.wasmInput / wasmOutput, set before
      // each run) pass FFDJob.validate()'s checks of them (inside memory, aligned, covering the list, not overlapping)
      type Jobs = { ffd: FFDJob[] };
      const jobs = [...threads.flatMap((t) => t.parts.flatMap((p) => (p as unknown as Jobs).ffd)), ...(reference.deformJob as unknown as Jobs).ffd];
      const resident = jobs.filter((j) => j.wasmOutput !== null);
      expect(resident.length).toBeGreaterThan(0);
      for (const j of resident) expect(() => j.validate()).not.toThrow();
    }
  });

  // NaN FFD inputs (a NaN in a mesh position: its vertex's outputs are NaN, on every path alike). The offset bound's face
  // margin follows one rule on every path (offset-bound.ts faceMargin, kernels.c face_margin, the pool's joinMargin over
  // its ranges' slots): a NaN input makes the margin and radius NaN, so a lattice with one is re-deformed rather than
  // kept through a hierarchy-offset change. Checked for a NaN at the first, a middle and the last of each lattice's
  // sensitive vertices, on 'wasm' and 'js', on 3 threads (in this process: the margins can be read): the margins equal
  // the single thread's every frame (Object.is) and are NaN whenever the lattice was measured, the outputs bit for bit
  // (NaN as NaN). Seen failing before the rule (the chain `if (!(e >= m)) m = e` in all three paths): the NaN last of an
  // arm lattice gave the single thread NaN and the pool Infinity in 86-87 of 90 frames (a later slot without the
  // lattice's vertices, Infinity, replaced it: "no face near", the unsafe side); the NaN first or in the middle gave
  // both a finite margin (the next vertex replaced it).
  it.each([['wasm'], ['js']] as const)('NaN FFD inputs (kernel %s): the face margin is NaN on the pool and on the single thread alike, every frame; the outputs bit for bit', (kernel) => {
    const probe = new Character(createBuiltinCharacter(), BUILTIN_RIG);
    const sens = (probe.deformJob as unknown as { bounds: { sensitive: Uint32Array }[] }).bounds.map((b) => b.sensitive);
    expect(sens.length).toBe(3);
    const limb = probe.limbs.findIndex((l) => l.name === 'arm.L');
    const target = new Float64Array(3);
    probe.handPosition(target, limb);
    target[0] += 0.35; target[1] += 0.45; target[2] += 0.3;
    const same = (a: Float32Array, b: Float32Array): number => { let d = 0; for (let i = 0; i < a.length; i++) if (!Object.is(a[i], b[i])) d++; return d; };
    for (let l = 0; l < sens.length; l++) for (const at of [sens[l][0], sens[l][sens[l].length >> 1], sens[l][sens[l].length - 1]]) {
      const model = createBuiltinCharacter();
      model.mesh.positions[at + 1] = NaN;
      const reference = new Character(model, BUILTIN_RIG, { kernel });
      const split = new Character(model, BUILTIN_RIG, { cpuDeform: false, kernel });
      const { pool } = inProcessPool(split, 2);
      let measured = 0;
      for (let f = 0; f < 60; f++) {
        if (f === 3) for (const c of [reference, split]) c.reach(limb, target);
        if (f === 40) for (const c of [reference, split]) c.reach(limb, null);
        reference.update(1 / 60); split.update(1 / 60); pool.update();
        const what = `lattice ${l}, NaN at vertex ${at / 3}, frame ${f}`;
        expect(same(pool.positions, reference.positions) + same(pool.normals, reference.normals), what).toBe(0);
        expect(marginsDiffering(pool, reference), `${what}: margins`).toBe(0);
        const mg = (reference.deformJob as unknown as { bounds: { margin: Float64Array }[] }).bounds[l].margin;
        if (mg[0] !== -1) { measured++; expect(Number.isNaN(mg[0]) && Number.isNaN(mg[1]), `${what}: margin ${mg[0]}, radius ${mg[1]}`).toBe(true); }
      }
      expect(Number.isNaN(reference.positions[at + 1])).toBe(true); // the NaN reached the output (it was an FFD input)
      expect(measured).toBeGreaterThan(10);
      pool.close();
    }
  });

  it('colliders toggled on a character with a pool: the pool refuses to run (a new pool is needed), in the project\'s words', () => {
    const ch = new Character(createBuiltinCharacter(), BUILTIN_RIG, { cpuDeform: false });
    const pool = new DeformPool(ch, null);
    ch.setOptions({ colliders: 'auto' });
    expect(() => pool.update()).toThrow(/DeformPool\.update: the character rebuilt its colliders/);
    const withColliders = new DeformPool(ch, null);
    withColliders.update();
    ch.setOptions({ colliders: 'none' });
    expect(() => withColliders.update()).toThrow(/rebuilt its colliders/);
  });

  it('bad options and a rebuilt lattice set are refused in the project\'s words', async () => {
    const ch = new Character(createBuiltinCharacter(), BUILTIN_RIG, { cpuDeform: false });
    expect(() => new DeformPool(ch, null, { workers: -1 })).toThrow(/DeformPoolOptions\.workers: expected an integer 0\.\.64, got -1/);
    expect(() => new DeformPool(ch, null, { minVertices: Number.NaN })).toThrow(/DeformPoolOptions\.minVertices/);
    const pool = new DeformPool(ch, null);
    ch.setOptions({ degree: [4, 2, 2] });
    expect(() => pool.update()).toThrow(/rebuilt its lattices/);
  });
});
