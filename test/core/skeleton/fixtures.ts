// Small hand-made skeletons for the skeleton, skinning and IK tests. The
// inverse bind matrices are computed here by recursion over the parent links
// with the math module (an implementation independent of Skeleton.updateWorld).
import { mat4, quat } from '../../../src/core/math/index.ts';
import type { SkeletonDesc } from '../../../src/core/model.ts';

export interface BoneSpec {
  name: string;
  parent: number;
  t: [number, number, number];
  r?: [number, number, number, number];
  s?: [number, number, number];
  tail?: [number, number, number];
}

export function rand(seed: number): () => number {
  let s = seed >>> 0;
  return () => ((s = (s * 1664525 + 1013904223) >>> 0) / 2 ** 32);
}

export function axisAngle(axis: [number, number, number], rad: number): [number, number, number, number] {
  const l = Math.hypot(...axis);
  const q = quat.setAxisAngle([0, 0, 0, 1], [axis[0] / l, axis[1] / l, axis[2] / l], rad);
  return [q[0], q[1], q[2], q[3]];
}

/** World matrix of bone i by recursion (root first), from TRS values. */
export function worldByRecursion(specs: BoneSpec[], i: number, root?: Float64Array): Float64Array {
  const b = specs[i];
  const local = mat4.fromRotationTranslationScale(mat4.create(), b.r ?? [0, 0, 0, 1], b.t, b.s ?? [1, 1, 1]);
  const above = b.parent < 0 ? (root ?? mat4.create()) : worldByRecursion(specs, b.parent, root);
  return mat4.multiply(mat4.create(), above, local) as Float64Array;
}

export function makeDesc(specs: BoneSpec[], rootMatrix?: Float64Array): SkeletonDesc {
  const n = specs.length;
  const desc: SkeletonDesc = {
    names: specs.map((b) => b.name),
    parents: Int32Array.from(specs.map((b) => b.parent)),
    restTranslations: new Float64Array(3 * n),
    restRotations: new Float64Array(4 * n),
    restScales: new Float64Array(3 * n),
    inverseBindMatrices: new Float64Array(16 * n),
  };
  if (rootMatrix) desc.rootMatrix = rootMatrix;
  if (specs.some((b) => b.tail)) desc.tails = new Float64Array(3 * n).fill(NaN);
  specs.forEach((b, i) => {
    desc.restTranslations.set(b.t, 3 * i);
    desc.restRotations.set(b.r ?? [0, 0, 0, 1], 4 * i);
    desc.restScales.set(b.s ?? [1, 1, 1], 3 * i);
    if (b.tail) desc.tails!.set(b.tail, 3 * i);
    desc.inverseBindMatrices.set(mat4.invert(mat4.create(), worldByRecursion(specs, i, rootMatrix))!, 16 * i);
  });
  return desc;
}

/** A 3-bone arm along +x: shoulder at the origin, upper arm 1.0, forearm 0.8, hand 0.2 (explicit tail). */
export const ARM: BoneSpec[] = [
  { name: 'upper', parent: -1, t: [0, 0, 0] },
  { name: 'fore', parent: 0, t: [1, 0, 0] },
  { name: 'hand', parent: 1, t: [0.8, 0, 0], tail: [0.2, 0, 0] },
];

/**
 * A branching tree: hips with a spine (and head) and two legs; the left leg's
 * shin has a foot with two toes. Depth-first order.
 */
export const TREE: BoneSpec[] = [
  { name: 'hips', parent: -1, t: [0, 1, 0] },              // 0
  { name: 'spine', parent: 0, t: [0, 0.3, 0] },            // 1
  { name: 'head', parent: 1, t: [0, 0.5, 0], tail: [0, 0.25, 0] }, // 2
  { name: 'thigh.L', parent: 0, t: [0.1, -0.05, 0], r: axisAngle([0, 0, 1], -Math.PI / 2) }, // 3
  { name: 'shin.L', parent: 3, t: [0.45, 0, 0] },          // 4
  { name: 'foot.L', parent: 4, t: [0.45, 0, 0] },          // 5
  { name: 'toe1.L', parent: 5, t: [0.1, 0.05, 0] },        // 6
  { name: 'toe2.L', parent: 5, t: [0.15, -0.02, 0] },      // 7
  { name: 'thigh.R', parent: 0, t: [-0.1, -0.05, 0], r: axisAngle([0, 0, 1], -Math.PI / 2) }, // 8
  { name: 'shin.R', parent: 8, t: [0.45, 0, 0], tail: [0.45, 0, 0] }, // 9
];
