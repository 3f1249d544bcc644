/**
 * The built-in character's proportions and skeleton.
 *
 * Model space = world space at rest (the bind pose is the rest pose): metres,
 * +Y up, the character faces +Z, its left (`.L`) is +X, it stands on y = 0.
 *
 * Bone frames follow the Blender/glTF convention: a bone's local +Y points
 * from its joint (head) to its main child's joint (or to its tail for a leaf).
 * Local +Z is world +Z (forward) made perpendicular to +Y, except for bones
 * nearly parallel to +Z (the feet), where world +Y (up) is used instead;
 * local +X = Y x Z. With this rule the upper arm, forearm and hand of one arm
 * share one frame (they are collinear at rest), so the elbow's rest local
 * rotation is the identity and its hinge axis is local +X in both the
 * upper arm's and the forearm's frame: a positive rotation about it swings the
 * forearm forward (+Z).
 */
import * as mat4 from '../math/mat4.ts';
import * as quat from '../math/quat.ts';
import type { SkeletonDesc } from '../model.ts';
import { ElasticFFDError } from '../errors.ts';

/** The bone names, in the skeleton's depth-first order (parents[i] < i). */
export const BUILTIN_BONE_NAMES = [
  'hips', 'spine', 'chest', 'neck', 'head',
  'shoulder.L', 'upperarm.L', 'forearm.L', 'hand.L',
  'shoulder.R', 'upperarm.R', 'forearm.R', 'hand.R',
  'thigh.L', 'shin.L', 'foot.L',
  'thigh.R', 'shin.R', 'foot.R',
] as const;
export type BuiltinBoneName = (typeof BUILTIN_BONE_NAMES)[number];

const PARENT: Record<BuiltinBoneName, BuiltinBoneName | null> = {
  hips: null, spine: 'hips', chest: 'spine', neck: 'chest', head: 'neck',
  'shoulder.L': 'chest', 'upperarm.L': 'shoulder.L', 'forearm.L': 'upperarm.L', 'hand.L': 'forearm.L',
  'shoulder.R': 'chest', 'upperarm.R': 'shoulder.R', 'forearm.R': 'upperarm.R', 'hand.R': 'forearm.R',
  'thigh.L': 'hips', 'shin.L': 'thigh.L', 'foot.L': 'shin.L',
  'thigh.R': 'hips', 'shin.R': 'thigh.R', 'foot.R': 'shin.R',
};

/**
 * Fixed proportions, model space, metres. Cartoon: a big head (0.36 m of a
 * 1.60 m figure), long arms (shoulder to fingertip 0.63 m), short legs.
 */
export const PROPORTIONS = {
  /** Joint heights on the body's centre line (x = z = 0). */
  hipsY: 0.70,
  spineY: 0.82,
  chestY: 0.98,
  neckY: 1.16,
  headY: 1.26,
  /** Top of the head: the head bone's tail and the highest point of the mesh. */
  headTopY: 1.60,
  /** Head: an ellipsoid centred on the centre line. */
  headCentreY: 1.42,
  headRadiusX: 0.18,
  headRadiusZ: 0.165,
  /** Shoulder (clavicle) bone: from (±shoulderBaseX, shoulderY, 0) to the arm's root joint. */
  shoulderBaseX: 0.04,
  shoulderY: 1.10,
  /** x of the upper arm's joint (the ball of the shoulder), left side. */
  shoulderJointX: 0.165,
  upperArmLength: 0.25,
  forearmLength: 0.25,
  handLength: 0.13,
  /** Legs: x of the hip joints (left side), heights of hip, knee and ankle joints. */
  legX: 0.08,
  thighY: 0.68,
  kneeY: 0.38,
  ankleY: 0.09,
  /** Foot bone tail (ball of the foot), left side: y, z. */
  toeY: 0.03,
  toeZ: 0.13,
} as const;

export type V3 = [number, number, number];

/** Rest joint (head) and tail of every bone, model space, metres. */
export interface BuiltinJoints {
  head: Record<BuiltinBoneName, V3>;
  tail: Record<BuiltinBoneName, V3>;
  /** Unit direction of each arm (shoulder joint to fingertip), by side. */
  armDirection: { L: V3; R: V3 };
}

/** Joint positions for an arm angle (radians below horizontal; 0 = T-pose). */
export function builtinJoints(armAngle: number): BuiltinJoints {
  const P = PROPORTIONS;
  const c = Math.cos(armAngle), s = Math.sin(armAngle);
  const head = {} as Record<BuiltinBoneName, V3>;
  const tail = {} as Record<BuiltinBoneName, V3>;
  const axis = (name: BuiltinBoneName, h: V3, t: V3) => { head[name] = h; tail[name] = t; };
  axis('hips', [0, P.hipsY, 0], [0, P.spineY, 0]);
  axis('spine', [0, P.spineY, 0], [0, P.chestY, 0]);
  axis('chest', [0, P.chestY, 0], [0, P.neckY, 0]);
  axis('neck', [0, P.neckY, 0], [0, P.headY, 0]);
  axis('head', [0, P.headY, 0], [0, P.headTopY, 0]);
  const armDirection = { L: [c, -s, 0] as V3, R: [-c, -s, 0] as V3 };
  for (const side of ['L', 'R'] as const) {
    const sx = side === 'L' ? 1 : -1;
    const d = armDirection[side];
    const j0: V3 = [sx * P.shoulderJointX, P.shoulderY, 0];
    const at = (dist: number): V3 => [j0[0] + d[0] * dist, j0[1] + d[1] * dist, j0[2] + d[2] * dist];
    const e = P.upperArmLength, w = e + P.forearmLength, tip = w + P.handLength;
    axis(`shoulder.${side}`, [sx * P.shoulderBaseX, P.shoulderY, 0], j0);
    axis(`upperarm.${side}`, j0, at(e));
    axis(`forearm.${side}`, at(e), at(w));
    axis(`hand.${side}`, at(w), at(tip));
    const x = sx * P.legX;
    axis(`thigh.${side}`, [x, P.thighY, 0], [x, P.kneeY, 0]);
    axis(`shin.${side}`, [x, P.kneeY, 0], [x, P.ankleY, 0]);
    axis(`foot.${side}`, [x, P.ankleY, 0], [x, P.toeY, P.toeZ]);
  }
  return { head, tail, armDirection };
}

/**
 * Rest world rotation of a bone as an orthonormal frame (columns X, Y, Z),
 * by the convention of the file note. `dir` need not be unit.
 */
export function boneFrame(dir: V3): { x: V3; y: V3; z: V3 } {
  const l = Math.hypot(dir[0], dir[1], dir[2]);
  const y: V3 = [dir[0] / l, dir[1] / l, dir[2] / l];
  const ref: V3 = Math.abs(y[2]) > 0.8 ? [0, 1, 0] : [0, 0, 1];
  const k = ref[0] * y[0] + ref[1] * y[1] + ref[2] * y[2];
  let z: V3 = [ref[0] - k * y[0], ref[1] - k * y[1], ref[2] - k * y[2]];
  const lz = Math.hypot(z[0], z[1], z[2]);
  z = [z[0] / lz, z[1] / lz, z[2] / lz];
  const x: V3 = [y[1] * z[2] - y[2] * z[1], y[2] * z[0] - y[0] * z[2], y[0] * z[1] - y[1] * z[0]];
  return { x, y, z };
}

/**
 * Builds the `SkeletonDesc`: local rest TRS relative to the parent, and
 * inverse bind matrices that are the inverse of the world matrices composed
 * from exactly those local TRS (so a runtime that composes them gets an
 * identity skinning transform at rest). Every bone has an explicit tail
 * (0, length, 0) in its own space, also the bones with children (there it is
 * the main child's joint, so the two ways of reading a bone agree).
 */
export function buildSkeleton(joints: BuiltinJoints): SkeletonDesc {
  const n = BUILTIN_BONE_NAMES.length;
  const names = BUILTIN_BONE_NAMES.slice() as string[];
  const parents = new Int32Array(n);
  const restTranslations = new Float64Array(3 * n);
  const restRotations = new Float64Array(4 * n);
  const restScales = new Float64Array(3 * n).fill(1);
  const inverseBindMatrices = new Float64Array(16 * n);
  const tails = new Float64Array(3 * n);

  // Designed world rotations as quaternions.
  const worldQ: Float64Array[] = [];
  const m = mat4.create();
  const t = new Float64Array(3), s = new Float64Array(3);
  for (let i = 0; i < n; i++) {
    const name = BUILTIN_BONE_NAMES[i];
    const h = joints.head[name], tl = joints.tail[name];
    const f = boneFrame([tl[0] - h[0], tl[1] - h[1], tl[2] - h[2]]);
    mat4.identity(m);
    m[0] = f.x[0]; m[1] = f.x[1]; m[2] = f.x[2];
    m[4] = f.y[0]; m[5] = f.y[1]; m[6] = f.y[2];
    m[8] = f.z[0]; m[9] = f.z[1]; m[10] = f.z[2];
    const q = quat.create();
    mat4.decompose(t, q, s, m);
    worldQ.push(q);
    tails[3 * i + 1] = Math.hypot(tl[0] - h[0], tl[1] - h[1], tl[2] - h[2]);
  }

  const qInv = quat.create(), ql = quat.create(), d = new Float64Array(3);
  const world: Float64Array[] = [];
  const local = mat4.create();
  for (let i = 0; i < n; i++) {
    const name = BUILTIN_BONE_NAMES[i];
    const parentName = PARENT[name];
    const p = parentName === null ? -1 : BUILTIN_BONE_NAMES.indexOf(parentName);
    parents[i] = p;
    const h = joints.head[name];
    if (p < 0) {
      d[0] = h[0]; d[1] = h[1]; d[2] = h[2];
      quat.copy(ql, worldQ[i]);
    } else {
      const ph = joints.head[BUILTIN_BONE_NAMES[p]];
      quat.conjugate(qInv, worldQ[p]);
      d[0] = h[0] - ph[0]; d[1] = h[1] - ph[1]; d[2] = h[2] - ph[2];
      quat.rotateVec3(d, qInv, d);
      quat.multiply(ql, qInv, worldQ[i]);
    }
    quat.normalize(ql, ql);
    if (ql[3] < 0) { ql[0] = -ql[0]; ql[1] = -ql[1]; ql[2] = -ql[2]; ql[3] = -ql[3]; }
    restTranslations.set(d, 3 * i);
    restRotations.set(ql, 4 * i);
    // Compose the world matrix from the stored local TRS, as a runtime would.
    mat4.fromRotationTranslationScale(local, ql, d, restScales.subarray(3 * i, 3 * i + 3));
    const w = mat4.create();
    if (p < 0) mat4.copy(w, local); else mat4.multiply(w, world[p], local);
    world.push(w);
    const ibm = inverseBindMatrices.subarray(16 * i, 16 * i + 16);
    if (!mat4.invert(ibm, w)) throw new ElasticFFDError(`builtin: skeleton.inverseBindMatrices[${i}]`, `rest world matrix of ${name} is singular (internal error)`);
  }
  return { names, parents, restTranslations, restRotations, restScales, inverseBindMatrices, tails };
}
