/**
 * The built-in character's default rig and suggested IK joint limits.
 *
 * Three lattices, as the issue asks: one on each forearm (the elastic bones
 * of the two arm limbs: the paper stretches the forearm, and one elastic
 * segment per arm keeps the stretch direction unambiguous, from elbow to
 * wrist), and one on the neck that only jiggles. The neck lattice selects
 * the neck's vertices plus its descendants' (the head and the eyes), so the
 * whole head wobbles on its neck as one smooth volume instead of the neck
 * bending under a rigid head.
 *
 * Lattice degree, padding and selection threshold are LATTICE_RIG_DEFAULTS'
 * (read when this module loads). The deformer blends each selected vertex by
 * its skin weight, so a low threshold only adds the joint bands to the work;
 * the mesh is weighted so that the forearm vertices at weight >= 0.5 are
 * exactly the forearm's rings.
 *
 * The IK chains start at the spine so the body leans a little toward a
 * target ("reaches as far as its body allows") before the forearm stretches.
 */
import { LATTICE_RIG_DEFAULTS, type JointLimitDesc, type LatticeRigDesc, type RigDesc } from '../rig/types.ts';
import { PROPORTIONS } from './skeleton.ts';

/** A joint limit in the joint's rest local frame, radians (the rig's `JointLimitDesc`). */
export type BuiltinJointLimit = JointLimitDesc;

function deepFreeze<T>(o: T): T {
  if (o && typeof o === 'object') {
    for (const v of Object.values(o)) deepFreeze(v);
    Object.freeze(o);
  }
  return o;
}

const deg = (d: number) => (d * Math.PI) / 180;

/**
 * Suggested IK joint limits for the arm chains, by bone name, in each joint's
 * rest local frame (radians). The elbow hinge axis is the forearm's local +X,
 * which at rest is also the upper arm's local +X (the two share a frame): a
 * positive angle swings the forearm toward the character's front (+Z), the
 * way an elbow bends; 0 is the straight rest arm.
 */
export const BUILTIN_LIMITS: Record<string, JointLimitDesc> = deepFreeze({
  spine: { kind: 'cone', maxAngle: deg(10) },
  chest: { kind: 'cone', maxAngle: deg(10) },
  'shoulder.L': { kind: 'cone', maxAngle: deg(20) },
  'shoulder.R': { kind: 'cone', maxAngle: deg(20) },
  'upperarm.L': { kind: 'cone', maxAngle: deg(110) },
  'upperarm.R': { kind: 'cone', maxAngle: deg(110) },
  'forearm.L': { kind: 'hinge', axis: [1, 0, 0], min: 0, max: deg(150) },
  'forearm.R': { kind: 'hinge', axis: [1, 0, 0], min: 0, max: deg(150) },
  'hand.L': { kind: 'cone', maxAngle: deg(60) },
  'hand.R': { kind: 'cone', maxAngle: deg(60) },
} satisfies Record<string, JointLimitDesc>);

function lattice(bone: string, includeDescendants: boolean): LatticeRigDesc {
  const sel = LATTICE_RIG_DEFAULTS.selection;
  const threshold = sel.mode === 'weights' ? sel.threshold : 0.5;
  return {
    bone,
    degree: [...LATTICE_RIG_DEFAULTS.degree],
    padding: LATTICE_RIG_DEFAULTS.padding,
    selection: { mode: 'weights', threshold, includeDescendants },
  };
}

/** A fresh, mutable copy of the default rig of the built-in character. */
export function createBuiltinRig(): RigDesc {
  const limb = (side: 'L' | 'R') => ({
    name: `arm.${side}`,
    chain: ['spine', 'chest', `shoulder.${side}`, `upperarm.${side}`, `forearm.${side}`, `hand.${side}`],
    elastic: [`forearm.${side}`],
    // the middle of the hand, hand bone space (its +Y runs wrist to fingertip), metres
    effectorOffset: [0, PROPORTIONS.handLength / 2, 0] as [number, number, number],
  });
  const limits: Record<string, JointLimitDesc> = {};
  for (const [name, l] of Object.entries(BUILTIN_LIMITS)) {
    limits[name] = l.axis ? { ...l, axis: [l.axis[0], l.axis[1], l.axis[2]] } : { ...l };
  }
  return {
    limbs: [limb('L'), limb('R')],
    limits,
    lattices: [lattice('forearm.L', false), lattice('forearm.R', false), lattice('neck', true)],
  };
}

/** The default rig of the built-in character (deeply frozen; `createBuiltinRig()` gives a mutable copy). */
export const BUILTIN_RIG: RigDesc = deepFreeze(createBuiltinRig());

