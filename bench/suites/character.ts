/**
 * The character pipeline, one core:
 * - 'skinning': linear blend skinning alone (SkinningJob, positions + normals),
 *   vertices per second, on the built-in character and on a 100k-vertex mesh
 *   with 4 influences per vertex over the built-in skeleton, all of them and
 *   (subset=third, SkinningJob.indices: the dirty-skinning mode) a third of
 *   them in runs of 500;
 * - 'pose-update': one full pose update of the built-in character at rest
 *   targets (IK not active: skeleton, springs asleep, skinning, 3 lattices);
 * - 'reach-update': one full update while reaching a moving target beyond
 *   plain reach (targets, CCD IK with stretch planning, springs, hierarchy
 *   offsets, skeleton, skinning, 3 lattices), the paper's workload. The paper
 *   reports 250 frames/s in 2009 including rendering; the target here is
 *   >= 5,000 updates/s.
 * - 'walk-reach-update': the same reach while the built-in character plays
 *   its `walk` clip: sampling, the IK layered on the animated pose, every
 *   bone moving (so every vertex is skinned every frame, and the jiggle
 *   lattices feel the walk). Issue 9 asks for <= 1.2x 'reach-update' in the
 *   same run.
 * - 'reach-update' with params.colliders 'auto' (issue 10): the same reach
 *   with the body colliders on (fitted, planning, control-point and vertex
 *   projection), to compare with colliders 'none' measured in the same run
 *   (the issue asks for <= 1.3x).
 * Time cases report microseconds per update. `path`: the kernels of
 * skinning and the lattices, 'wasm' (WebAssembly SIMD) or 'js' (the
 * Character's / SkinningJob's `kernel` option).
 */
import { BUILTIN_RIG, createBuiltinCharacter, Character, SkinningJob, Skeleton, quat } from 'elastic-ffd/core';
import { seededRandom, type BenchCase, type BenchSuite } from '../suite.ts';

/** A validated SkinningJob over `count` vertices of `mesh` into fresh outputs (all of them, or `indices`). */
export function skinningJob(
  kernel: 'wasm' | 'js', skinMatrices: Float64Array,
  mesh: { positions: Float32Array; normals: Float32Array; joints: Uint16Array; weights: Float32Array }, count: number, indices: Uint32Array | null = null,
): SkinningJob {
  const job = new SkinningJob({ kernel });
  job.skinMatrices = skinMatrices;
  job.positionsIn = mesh.positions; job.normalsIn = mesh.normals; job.joints = mesh.joints; job.weights = mesh.weights;
  job.positionsOut = new Float32Array(count * 3); job.normalsOut = new Float32Array(count * 3); job.count = count;
  if (indices) job.indices = indices;
  job.validate();
  return job;
}

function skinningCase(label: string, vertices: number | null, kernel: 'wasm' | 'js', subset = false): BenchCase {
  let job: SkinningJob | null = null;
  const model = createBuiltinCharacter();
  const n = vertices ?? model.mesh.positions.length / 3;
  // subset mode: a third of the vertices, in runs of 500 (as a limb's vertices in a mesh)
  const list: number[] = [];
  if (subset) for (let v = 0; v < n; v++) if (Math.floor(v / 500) % 3 === 0) list.push(v);
  return {
    name: 'skinning',
    params: { mesh: label, vertices: n, influences: vertices ? 4 : 2, normals: true, ...(subset ? { subset: 'third' } : {}), path: kernel },
    unit: 'verts/s',
    work: subset ? list.length : n,
    setup() {
      const sk = new Skeleton(model.skeleton);
      const r = seededRandom(7);
      // a posed skeleton: every bone turned a little
      for (let b = 0; b < sk.count; b++) {
        const q = quat.normalize(new Float64Array(4), [r() * 0.2, r() * 0.2, r() * 0.2, 1]);
        sk.localRotations.set(q, b * 4);
      }
      sk.updateWorld();
      let positions = model.mesh.positions, normals = model.mesh.normals, joints = model.mesh.joints, weights = model.mesh.weights;
      if (vertices) {
        positions = new Float32Array(n * 3); normals = new Float32Array(n * 3);
        joints = new Uint16Array(n * 8); weights = new Float32Array(n * 8);
        for (let v = 0; v < n; v++) {
          for (let a = 0; a < 3; a++) positions[v * 3 + a] = r() - 0.5;
          normals[v * 3 + 1] = 1;
          let sum = 0;
          for (let s = 0; s < 4; s++) { joints[v * 8 + s] = Math.floor(r() * sk.count); const w = r() + 0.01; weights[v * 8 + s] = w; sum += w; }
          for (let s = 0; s < 4; s++) weights[v * 8 + s] /= sum;
        }
      }
      job = skinningJob(kernel, sk.skinMatrices, { positions, normals, joints, weights }, n, subset ? Uint32Array.from(list) : null);
      job.run();
      this.params.path = job.lastPath!;
    },
    run() { job!.run(); },
    teardown() { job = null; },
  };
}

function updateCase(name: 'pose-update' | 'reach-update' | 'walk-reach-update', kernel: 'wasm' | 'js', colliders: 'none' | 'auto' = 'none'): BenchCase {
  let ch: Character | null = null;
  let t = 0;
  const target = new Float64Array(3);
  let root: Float64Array, radius = 0;
  return {
    name,
    params: { character: 'builtin', lattices: 3, path: kernel, colliders },
    unit: 'us',
    measure: 'time',
    setup() {
      ch = new Character(createBuiltinCharacter(), BUILTIN_RIG, { kernel, colliders });
      if (name === 'walk-reach-update') {
        if (!ch.clips.some((c) => c.name === 'walk')) throw new Error(`the built-in character has no 'walk' clip (clips: ${ch.clips.map((c) => c.name).join(', ') || 'none'})`);
        ch.play('walk', { crossFade: 0 });
        this.params.clip = 'walk';
      }
      root = ch.chainRoot(new Float64Array(3), 0);
      radius = 0.5 * (ch.restReach(0) + ch.maxReach(0));
      this.params.vertices = ch.vertexCount;
      this.params.deformed = ch.deformedVertexCount;
    },
    run() {
      const c = ch!;
      t += 1 / 60;
      if (name !== 'pose-update') {
        target[0] = root[0] + radius * (0.8 + 0.1 * Math.cos(t)); target[1] = root[1] + 0.1 * Math.sin(2 * t); target[2] = root[2] + radius * 0.5;
        c.reach(0, target);
      }
      c.update(1 / 60);
    },
    teardown() { ch = null; },
  };
}

export const suite: BenchSuite = {
  name: 'character',
  description: 'skinning alone, and the full per-frame update of the built-in character',
  cases: (ctx) => (['js', 'wasm'] as const).flatMap((k) => [
    skinningCase('builtin', null, k),
    ...(ctx.quick ? [] : [skinningCase('random', 100_000, k), skinningCase('random', 100_000, k, true)]),
    updateCase('pose-update', k),
    updateCase('reach-update', k),
    updateCase('walk-reach-update', k),
    updateCase('reach-update', k, 'auto'),
  ]),
};
