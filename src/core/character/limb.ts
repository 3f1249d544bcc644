/**
 * Reaching limbs: the rig's limb descriptions turned into CCD chains with
 * their runtime state (goal, IK target, fade weight, stretch, the last IK
 * solution). Built once per Character.
 */
import { ElasticFFDError } from '../errors.ts';
import { createChain, effectorPosition, type CCDChain, type JointLimit } from '../ik/index.ts';
import { vec3 } from '../math/index.ts';
import type { RigDesc } from '../rig/types.ts';
import type { Skeleton } from '../skeleton/index.ts';
import type { BoneLattice } from '../deformer/bone-lattice.ts';

/** Runtime state of one reaching limb. */
export interface Limb {
  readonly name: string;
  /** IK chain bone indices, root .. effector. */
  readonly chain: CCDChain;
  /** Elastic lattices of this limb (indices into Character.lattices). */
  readonly elastic: number[];
  /** The goal the user set (world space), or null. While reaching it is `goal`. */
  target: Float64Array | null;
  /** The buffer `target` points at while the limb reaches (made once: a reach allocates nothing). */
  readonly goal: Float64Array;
  /** Where the IK aims this frame (moves toward target). */
  readonly ikTarget: Float64Array;
  /**
   * Current stretch ratio of its elastic segments (1 = rest): the ratio of the
   * segment farthest from 1, so the squash after a release reads below 1.
   */
  stretch: number;
  /** Stretch the lattices are asked for this frame: 1 + weight (solvedStretch - 1). */
  stretchTarget: number;
  /** Stretch of the last full-weight IK solve. */
  solvedStretch: number;
  /** Residual distance of the last IK solve (world units). */
  residual: number;
  /** IK weight this frame, 0..1 (eased): the chain is slerp(animated, IK, weight). */
  weight: number;
  /** Linear fade phase 0..1 behind `weight` (up over reachFadeIn, down over reachFadeOut). */
  fade: number;
  /** Chain rotations of the last IK solve, 4 per chain joint (kept to fade out after a release). */
  readonly ikRotations: Float64Array;
  /** Chain rotations of the pose the planner was given this frame, 4 per chain joint. */
  readonly startRotations: Float64Array;
  /** ikRotations holds a solve. */
  hasSolution: boolean;
  reached: boolean;
  settling: boolean;
  /** Rest reach: chain root to effector, straight, world units at rest. */
  restReachLength: number;
  /** Sum of the rest lengths of the elastic segments, world units. */
  elasticLength: number;
  /**
   * Index in the chain of the limb's own root: the first joint no other limb
   * shares (the shoulder of an arm whose chain starts at the spine). Reach is
   * measured from there; the shared joints only lean.
   */
  ownRoot: number;
  /** Per chain joint: 1 if another limb's chain has it too. */
  shared: Uint8Array;
  /** Effector point at rest, in the effector bone's space (chain.effectorOffset is this, stretched). */
  baseEffector: Float64Array;
  /** Lattice index when the effector bone itself stretches (a one-bone limb), else -1. */
  effectorLattice: number;
}

/** The rig's limbs as chains on `sk` (limits from the rig; joints several limbs share lean only a little). */
export function createLimbs(sk: Skeleton, rig: RigDesc): Limb[] {
  const v = new Float64Array(3);
  const shared = new Map<number, number>();
  for (const limb of rig.limbs) for (const n of limb.chain) { const b = sk.boneIndex(n); shared.set(b, (shared.get(b) ?? 0) + 1); }
  return rig.limbs.map((desc, li) => {
    const where = `rig: limbs[${li}]`;
    const limits: (JointLimit | null)[] = desc.chain.map((n) => (rig.limits?.[n] as JointLimit | undefined) ?? null);
    const weights = desc.chain.map((n) => ((shared.get(sk.boneIndex(n)) ?? 0) > 1 ? 0.25 : 1));
    // Joints shared by several limbs (spine, chest) lean only a little unless the rig limits them.
    desc.chain.forEach((n, i) => {
      if (!limits[i] && (shared.get(sk.boneIndex(n)) ?? 0) > 1) limits[i] = { kind: 'cone', maxAngle: 0.3 } as JointLimit;
    });
    const chain = createChain(sk, desc.chain, { limits, weights }, where);
    const eff = chain.joints[chain.joints.length - 1];
    if (desc.effectorOffset) chain.effectorOffset.set(desc.effectorOffset);
    else { sk.localTail(v, eff); vec3.scale(chain.effectorOffset, v, 0.5); }
    for (const n of desc.elastic) if (!desc.chain.includes(n)) throw new ElasticFFDError(`${where}.elastic`, `bone '${n}' is not in the chain`);
    const sharedMask = Uint8Array.from(desc.chain.map((n) => ((shared.get(sk.boneIndex(n)) ?? 0) > 1 ? 1 : 0)));
    let ownRoot = sharedMask.indexOf(0);
    if (ownRoot < 0 || ownRoot >= desc.chain.length - 1) ownRoot = 0;
    const n = chain.joints.length;
    return {
      name: desc.name, chain, elastic: [], target: null, goal: new Float64Array(3), ikTarget: new Float64Array(3), stretch: 1, stretchTarget: 1, solvedStretch: 1,
      residual: 0, weight: 0, fade: 0, ikRotations: new Float64Array(4 * n), startRotations: new Float64Array(4 * n), hasSolution: false,
      reached: false, settling: false, restReachLength: 0, elasticLength: 0, ownRoot, shared: sharedMask,
      baseEffector: Float64Array.from(chain.effectorOffset), effectorLattice: -1,
    };
  });
}

/** Wires each limb to its elastic lattices (after a lattice build). */
export function attachLattices(limbs: Limb[], sk: Skeleton, rig: RigDesc, latticeOfBone: Int32Array): void {
  limbs.forEach((limb, li) => {
    limb.elastic.length = 0;
    for (const n of rig.limbs[li].elastic) limb.elastic.push(latticeOfBone[sk.boneIndex(n)]);
    const eff = limb.chain.joints[limb.chain.joints.length - 1];
    limb.effectorLattice = limb.elastic.includes(latticeOfBone[eff]) ? latticeOfBone[eff] : -1;
  });
}

/** Rest reach and elastic length of each limb, world units; `sk.world` must hold the rest pose. */
export function measureLimbs(limbs: Limb[], sk: Skeleton, lattices: readonly BoneLattice[]): void {
  const v = new Float64Array(3), w = new Float64Array(3);
  for (const limb of limbs) {
    const j = limb.chain.joints;
    let reach = 0;
    for (let i = limb.ownRoot + 1; i < j.length; i++) reach += vec3.distance(sk.jointPosition(v, j[i - 1]), sk.jointPosition(w, j[i]));
    sk.jointPosition(v, j[j.length - 1]);
    effectorPosition(w, sk, limb.chain);
    reach += vec3.distance(v, w);
    limb.restReachLength = reach;
    let el = 0;
    for (const li of limb.elastic) el += worldLength(sk, lattices[li]);
    limb.elasticLength = el;
  }
}

/** The lattice bone's rest tail length in world units (its bone's world matrix now). */
export function worldLength(sk: Skeleton, lat: BoneLattice): number {
  const m = sk.world, o = lat.bone * 16, t = lat.tail;
  const x = m[o] * t[0] + m[o + 4] * t[1] + m[o + 8] * t[2];
  const y = m[o + 1] * t[0] + m[o + 5] * t[1] + m[o + 9] * t[2];
  const z = m[o + 2] * t[0] + m[o + 6] * t[1] + m[o + 10] * t[2];
  return Math.hypot(x, y, z);
}
