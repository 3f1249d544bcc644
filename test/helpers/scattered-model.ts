// A model made as the bench's `million` one is (bench/suites/workload.ts millionModel), at any size: the
// built-in character's three lattices' vertices copied `perLattice` times each, then `rest` copies of its other
// vertices, each a random pick (jittered by up to 1 mm), so the vertex order follows no part. Shared by
// test/core/deformer/scattered.test.ts and the allocation test's scattered case.
import { BUILTIN_RIG, createBuiltinCharacter } from '../../src/core/builtin/index.ts';
import { Character } from '../../src/core/character/index.ts';
import type { CharacterModel } from '../../src/core/model.ts';

/** The million model's construction (bench/suites/workload.ts millionModel) at `perLattice` and `rest` vertices. */
export function scatteredModel(perLattice: number, rest: number): CharacterModel {
  const base = createBuiltinCharacter();
  const probe = new Character(base, BUILTIN_RIG);
  const sets = probe.lattices.map((l) => Array.from(l.selection.indices));
  const inAny = new Uint8Array(probe.vertexCount);
  for (const s of sets) for (const v of s) inAny[v] = 1;
  const others: number[] = [];
  for (let v = 0; v < probe.vertexCount; v++) if (!inAny[v]) others.push(v);
  const plan: Array<[number[], number]> = [...sets.map((s) => [s, perLattice] as [number[], number]), [others, rest]];
  const N = plan.reduce((a, [, n]) => a + n, 0), m = base.mesh;
  const positions = new Float32Array(3 * N), normals = new Float32Array(3 * N), joints = new Uint16Array(8 * N), weights = new Float32Array(8 * N);
  let seed = 7, o = 0;
  const r = (): number => { seed = (Math.imul(seed, 1664525) + 1013904223) >>> 0; return seed / 2 ** 32; };
  for (const [src, n] of plan) {
    for (let q = 0; q < n; q++, o++) {
      const v = src[Math.floor(r() * src.length)];
      for (let a = 0; a < 3; a++) { positions[3 * o + a] = m.positions[3 * v + a] + 0.002 * (r() - 0.5); normals[3 * o + a] = m.normals[3 * v + a]; }
      joints.set(m.joints.subarray(8 * v, 8 * v + 8), 8 * o);
      weights.set(m.weights.subarray(8 * v, 8 * v + 8), 8 * o);
    }
  }
  return { ...base, name: 'scattered', skeleton: base.skeleton, mesh: { positions, normals, joints, weights, indices: new Uint32Array(0) } };
}

