// Test helpers for the built-in character: rest world matrices composed from
// the local TRS with src/core/math (independent of the skeleton runtime), and
// mesh topology utilities.
import * as mat4 from '../../../src/core/math/mat4.ts';
import type { CharacterModel, SkeletonDesc } from '../../../src/core/model.ts';

export type V = [number, number, number];

/** World rest matrices W_i = W_parent * T * R * S, column-major Float64Array(16) each. */
export function restWorld(sk: SkeletonDesc): Float64Array[] {
  const out: Float64Array[] = [];
  for (let i = 0; i < sk.parents.length; i++) {
    const local = mat4.fromRotationTranslationScale(
      mat4.create(),
      sk.restRotations.subarray(4 * i, 4 * i + 4),
      sk.restTranslations.subarray(3 * i, 3 * i + 3),
      sk.restScales.subarray(3 * i, 3 * i + 3),
    );
    const p = sk.parents[i];
    out.push(p < 0 ? new Float64Array(local) : (mat4.multiply(mat4.create(), out[p], local) as Float64Array));
  }
  return out;
}

export function point(m: ArrayLike<number>, p: V): V {
  return [
    m[0] * p[0] + m[4] * p[1] + m[8] * p[2] + m[12],
    m[1] * p[0] + m[5] * p[1] + m[9] * p[2] + m[13],
    m[2] * p[0] + m[6] * p[1] + m[10] * p[2] + m[14],
  ];
}

export const sub = (a: V, b: V): V => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
export const dot = (a: V, b: V) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
export const len = (a: V) => Math.hypot(a[0], a[1], a[2]);
export const cross = (a: V, b: V): V => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];

export function vertex(a: ArrayLike<number>, i: number): V {
  return [a[3 * i], a[3 * i + 1], a[3 * i + 2]];
}

/** Joint (origin) and tail of bone i in model space, from the rest world matrix and `tails`. */
export function boneSegment(model: CharacterModel, world: Float64Array[], name: string): { head: V; tail: V } {
  const i = model.skeleton.names.indexOf(name);
  if (i < 0) throw new Error(`no bone ${name}`);
  const t = model.skeleton.tails!;
  return { head: point(world[i], [0, 0, 0]), tail: point(world[i], [t[3 * i], t[3 * i + 1], t[3 * i + 2]]) };
}

/** Summed skin weight of the given bones at vertex v. */
export function weightOf(model: CharacterModel, v: number, bones: number[]): number {
  const { joints, weights } = model.mesh;
  let s = 0;
  for (let k = 0; k < 8; k++) if (weights[8 * v + k] !== 0 && bones.includes(joints[8 * v + k])) s += weights[8 * v + k];
  return s;
}

/** Connected components of the triangle mesh (vertices joined by triangle edges), as sorted vertex lists. */
export function components(indices: Uint32Array, vertexCount: number): number[][] {
  const parent = new Int32Array(vertexCount).map((_, i) => i);
  const find = (x: number): number => {
    while (parent[x] !== x) { parent[x] = parent[parent[x]]; x = parent[x]; }
    return x;
  };
  const unite = (a: number, b: number) => { parent[find(a)] = find(b); };
  for (let t = 0; t < indices.length; t += 3) { unite(indices[t], indices[t + 1]); unite(indices[t], indices[t + 2]); }
  const groups = new Map<number, number[]>();
  for (let v = 0; v < vertexCount; v++) {
    const r = find(v);
    if (!groups.has(r)) groups.set(r, []);
    groups.get(r)!.push(v);
  }
  return [...groups.values()];
}

/** Signed volume enclosed by the given triangles (divergence theorem: sum of p0 . (p1 x p2) / 6). */
export function signedVolume(positions: ArrayLike<number>, tris: number[][]): number {
  let v = 0;
  for (const [a, b, c] of tris) v += dot(vertex(positions, a), cross(vertex(positions, b), vertex(positions, c))) / 6;
  return v;
}
