/**
 * Whole-character workloads of issue 14, milliseconds per update, one core (the `workers` cases: N + 1 threads):
 * - 'paper-workload': the built-in character with `forearmRings: 60` and
 *   `headRings: 5` (each forearm lattice 1,488 vertices, the neck lattice
 *   1,585; the record's `lattice*` params give the counts), reaching a moving target beyond plain
 *   reach (`phase: 'reach-update'`), and skinning all its vertices once
 *   (`phase: 'skinning'`, same mesh, same path) for the ratio the issue asks
 *   (reach-update <= 1.5x skinning). Goal: <= 0.2 ms per update.
 * - 'million': a synthetic skinned character of 1,000,000 vertices over the
 *   built-in skeleton and rig: 100,000 copies of the vertices of each of the
 *   three lattices' selections and 700,000 of the rest, each a copy of a
 *   built-in vertex (same joints and weights) moved by up to 1 mm, so each
 *   lattice deforms ~100k vertices. Reaching (`phase: 'reach-update'`, after 120 frames of the
 *   reach, as for the paper case; `phase: 'reach-onset'`: its first frames). Goal: <= 20 ms per update.
 *   With `workers: N`: the same reach with skinning and lattices on the deform pool, N worker
 *   threads besides the calling one (which runs its own share: N + 1 threads in all; Node's
 *   worker_threads, `elastic-ffd/parallel`), per update (Character.update + DeformPool.update), timed
 *   by the wall clock even under --cpu (CPU time would add the threads up). Goal: <= 12 ms with 2 workers (on 2
 *   cores, 2 threads, `workers: 1`, are what meets it: README "Performance").
 *   The record's `threads` param: the pool's threads, the calling one included (DeformPool.threads).
 * - --quick has no million cases; it runs the pool on the paper workload instead (`workers: 1`,
 *   'wasm'), so that a quick run still starts a worker thread and its script (the built CLI's
 *   bundled dist/cli/node-worker.js: test/cli/bench.test.ts). A pool on a character this small
 *   measures the pool's own overhead, not a speed-up (the app and the Node adapter keep
 *   characters under `minVertices`, 50,000, on the calling thread).
 * `path`: the Character's `kernel` option ('wasm' or 'js').
 */
import { BUILTIN_RIG, createBuiltinCharacter, Character, type CharacterModel, type DeformPool, type SkinningJob } from 'elastic-ffd/core';
import { createNodeDeformPool } from 'elastic-ffd/parallel';
import { skinningJob } from './character.ts';
import { seededRandom, type BenchCase, type BenchSuite } from '../suite.ts';

type Kernel = 'wasm' | 'js';

export function paperModel(): CharacterModel {
  return createBuiltinCharacter({ forearmRings: 60, headRings: 5 });
}

/** The synthetic 1M-vertex model (see the file comment). */
export function millionModel(): CharacterModel {
  return scatteredModel(100_000, 700_000, 'million');
}

/**
 * The million model's construction at any size: each of the built-in character's three lattices'
 * vertex sets copied `perLattice` times, then `rest` copies of its other vertices, each copy a
 * random pick of its set (jittered by up to 1 mm), so that the vertex order follows no part.
 * Tests use it small (test/core/deformer/scattered.test.ts, the allocation test).
 */
export function scatteredModel(perLattice: number, rest: number, name = 'scattered'): CharacterModel {
  const base = createBuiltinCharacter();
  const probe = new Character(base, BUILTIN_RIG);
  const sets = probe.lattices.map((l) => Array.from(l.selection.indices));
  const inAny = new Uint8Array(probe.vertexCount);
  for (const s of sets) for (const v of s) inAny[v] = 1;
  const others: number[] = [];
  for (let v = 0; v < probe.vertexCount; v++) if (!inAny[v]) others.push(v);
  const plan: Array<[number[], number]> = [...sets.map((s) => [s, perLattice] as [number[], number]), [others, rest]];
  const N = plan.reduce((a, [, n]) => a + n, 0);
  const m = base.mesh;
  const positions = new Float32Array(N * 3), normals = new Float32Array(N * 3);
  const joints = new Uint16Array(N * 8), weights = new Float32Array(N * 8);
  const r = seededRandom(11);
  let o = 0;
  for (const [src, n] of plan) {
    for (let q = 0; q < n; q++, o++) {
      const v = src[Math.floor(r() * src.length)];
      for (let a = 0; a < 3; a++) { positions[o * 3 + a] = m.positions[v * 3 + a] + 0.002 * (r() - 0.5); normals[o * 3 + a] = m.normals[v * 3 + a]; }
      joints.set(m.joints.subarray(v * 8, v * 8 + 8), o * 8);
      weights.set(m.weights.subarray(v * 8, v * 8 + 8), o * 8);
    }
  }
  return { name, skeleton: base.skeleton, mesh: { positions, normals, joints, weights, indices: new Uint32Array(0) } };
}

/**
 * The workload's moving target at time t (seconds) into `out`: beyond plain reach ahead of the chain's
 * root (radius: the midpoint of the rest and the stretched reach), circling slowly. The bench cases,
 * scripts/workload-probe.ts and the A/B scripts of scripts/ reach for it. Returns out.
 */
export function workloadTarget(out: Float64Array, root: ArrayLike<number>, radius: number, t: number): Float64Array {
  out[0] = root[0] + radius * (0.8 + 0.1 * Math.cos(t)); out[1] = root[1] + 0.1 * Math.sin(2 * t); out[2] = root[2] + radius * 0.5;
  return out;
}

/**
 * Reaching a moving target, per update. `settle` frames of the reach run in setup(), before the
 * harness's warm-up: the paper case's warm-up (300 ms) is already ~1,400 frames of it, but a
 * million-vertex frame takes ~30 ms, so without them its runs would all fall in the reach's first
 * second, while the lattices' springs are still settling and every lattice is re-deformed (measured:
 * 2.4-2.7 FFDs a frame in frames 0-100, 1.0 from frame 100 on). 'reach-update' settles 120 frames
 * (2 s); 'reach-onset' (million only) measures those first frames.
 */
function reachCase(name: 'paper-workload' | 'million', kernel: Kernel, make: () => CharacterModel, settle = 120, workers = 0): BenchCase {
  let ch: Character | null = null, pool: DeformPool | null = null;
  let t = 0;
  const target = new Float64Array(3);
  let root: Float64Array, radius = 0;
  const step = (c: Character): void => {
    t += 1 / 60;
    workloadTarget(target, root, radius, t);
    c.reach(0, target);
    c.update(1 / 60);
    if (pool !== null) pool.update();
  };
  return {
    name,
    params: { phase: settle > 0 ? 'reach-update' : 'reach-onset', path: kernel, ...(workers > 0 ? { workers } : {}) },
    unit: 'ms',
    measure: 'time',
    ...(workers > 0 ? { clock: 'wall' as const } : {}),
    async setup() {
      ch = new Character(make(), BUILTIN_RIG, { kernel, cpuDeform: workers === 0 });
      if (workers > 0) { pool = await createNodeDeformPool(ch, { workers, minVertices: 0 }); this.params.threads = pool.threads; }
      root = ch.chainRoot(new Float64Array(3), 0);
      radius = 0.5 * (ch.restReach(0) + ch.maxReach(0));
      this.params.vertices = ch.vertexCount;
      ch.lattices.forEach((l, i) => { this.params[`lattice${i}`] = l.vertexCount; });
      t = 0;
      for (let i = 0; i < settle; i++) step(ch);
    },
    run() { step(ch!); },
    teardown() { pool?.close(); pool = null; ch = null; },
  };
}

function skinAllCase(name: 'paper-workload', kernel: Kernel, make: () => CharacterModel): BenchCase {
  let job: SkinningJob | null = null;
  return {
    name,
    params: { phase: 'skinning', path: kernel },
    unit: 'ms',
    measure: 'time',
    setup() {
      const model = make();
      const ch = new Character(model, BUILTIN_RIG, { kernel });
      const n = ch.vertexCount;
      job = skinningJob(kernel, ch.skeleton.skinMatrices, { positions: model.mesh.positions, normals: model.mesh.normals, joints: ch.skinJoints, weights: ch.skinWeights }, n);
      this.params.vertices = n;
    },
    run() { job!.run(); },
    teardown() { job = null; },
  };
}

export const suite: BenchSuite = {
  name: 'workload',
  description: "issue 14's whole-character workloads: paper-sized character reaching, and a 1M-vertex one",
  cases: (ctx) => (['js', 'wasm'] as const).flatMap((k) => [
    reachCase('paper-workload', k, paperModel),
    skinAllCase('paper-workload', k, paperModel),
    ...(ctx.quick ? [] : [reachCase('million', k, millionModel), reachCase('million', k, millionModel, 0)]),
    ...(ctx.quick || k === 'js' ? [] : [1, 2].flatMap((w) => [reachCase('million', k, millionModel, 120, w), reachCase('million', k, millionModel, 0, w)])),
    ...(ctx.quick && k === 'wasm' ? [reachCase('paper-workload', k, paperModel, 120, 1)] : []),
  ]),
};
