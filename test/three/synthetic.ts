// Synthetic core data for the adapter's unit tests: a tiny CharacterModel and
// a CharacterView over it, built by hand (no core runtime involved).
import type { CharacterModel } from '../../src/core/model.ts';
import type { CharacterView, LatticeView } from '../../src/three/types.ts';

export function gridModel(vertices: number): CharacterModel {
  const positions = new Float32Array(3 * vertices);
  const normals = new Float32Array(3 * vertices);
  for (let v = 0; v < vertices; v++) {
    positions.set([v * 0.01, Math.sin(v), Math.cos(v)], 3 * v);
    normals.set([0, 1, 0], 3 * v);
  }
  const tris = Math.max(0, vertices - 2);
  const indices = new Uint32Array(3 * tris);
  for (let t = 0; t < tris; t++) indices.set([t, t + 1, t + 2], 3 * t);
  return {
    name: 'grid',
    skeleton: {
      names: ['root', 'child'],
      parents: new Int32Array([-1, 0]),
      restTranslations: new Float64Array(6),
      restRotations: new Float64Array([0, 0, 0, 1, 0, 0, 0, 1]),
      restScales: new Float64Array([1, 1, 1, 1, 1, 1]),
      inverseBindMatrices: new Float64Array(32),
    },
    mesh: {
      positions,
      normals,
      indices,
      joints: new Uint16Array(8 * vertices),
      weights: new Float32Array(8 * vertices),
    },
  };
}

/** Rest grid of a lattice of degree d over the box [0,sx]x[0,sy]x[0,sz], in the core's order. */
export function restGrid(d: [number, number, number], size: [number, number, number]): Float32Array {
  const out = new Float32Array(3 * (d[0] + 1) * (d[1] + 1) * (d[2] + 1));
  let p = 0;
  for (let i = 0; i <= d[0]; i++)
    for (let j = 0; j <= d[1]; j++)
      for (let k = 0; k <= d[2]; k++) {
        out[p++] = (i / d[0]) * size[0];
        out[p++] = (j / d[1]) * size[1];
        out[p++] = (k / d[2]) * size[2];
      }
  return out;
}

export function lattice(bone: number, d: [number, number, number], size: [number, number, number]): LatticeView {
  const rest = restGrid(d, size);
  return { bone, volume: { controlPoints: rest.slice(), degree: d }, restControlPoints: rest };
}

export interface MutableView extends CharacterView {
  positions: Float32Array;
  normals: Float32Array;
  lattices: LatticeView[];
}

export function view(vertices: number, world?: Float64Array): MutableView {
  const model = gridModel(vertices);
  const w = world ?? new Float64Array(32);
  if (!world) for (let b = 0; b < 2; b++) for (let c = 0; c < 4; c++) w[16 * b + 5 * c] = 1;
  return {
    model,
    positions: model.mesh.positions.slice(),
    normals: model.mesh.normals.slice(),
    skeleton: { world: w, parents: model.skeleton.parents, names: model.skeleton.names },
    lattices: [],
  };
}
