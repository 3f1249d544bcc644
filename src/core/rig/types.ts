/**
 * The rig description: which bones of a character get elastic lattices, which
 * chains reach for targets, and how the lattices are built. Plain JSON data,
 * the same shape as the rig file (docs/rig-format.md); `RIG_DEFAULTS` fills
 * what a file leaves out. Lengths are relative to bone length where noted, so
 * one rig works at any model scale.
 */
import type { Integrator } from '../options/springs.ts';
export type Degree3 = [number, number, number];

/** How a lattice chooses the vertices it deforms (paper section 3). */
export type SelectionDesc =
  | {
      /** (a) by skin weight of the lattice's bone (optionally plus its descendants' weights). */
      mode: 'weights';
      /** a vertex is selected when its (summed) weight is >= threshold (0..1). */
      threshold: number;
      includeDescendants: boolean;
    }
  | {
      /** (b) an explicit vertex list: inline, or a vertex-list file read at run time. */
      mode: 'list';
      vertices?: number[];
      /** path of a vertex-list file ({"bone": "...", "vertices": [...]}), relative to the rig file. */
      file?: string;
    };

export interface LatticeRigDesc {
  /** Name of the bone the lattice is attached to. */
  bone: string;
  /** Bézier degree per lattice axis; axis 0 runs along the bone. 1..8 each. */
  degree: Degree3;
  /** Padding around the fitted vertices, as a fraction of the bone length. */
  padding: number;
  selection: SelectionDesc;
  /** This lattice's own dynamics (issue 10); what it leaves out comes from the rig's `dynamics` and the options. */
  dynamics?: LatticeDynamicsDesc;
}

/** Per-lattice dynamics (all optional). */
export interface LatticeDynamicsDesc {
  /** Spring natural frequency, Hz. */
  frequency?: number;
  /** Spring damping ratio (0 = no damping, 1 = critical). */
  dampingRatio?: number;
  /**
   * Stiffness multipliers along the bone, from the root layer of control
   * points to the tip layer (e.g. [1, 0.6, 0.3]), interpolated linearly over
   * the lattice's layers; each > 0. [1] is uniform (today's behaviour).
   */
  stiffnessProfile?: number[];
}

/** A body collider in the rig file: a sphere (no tail) or a capsule, bone space, model units. */
export interface ColliderRigDesc {
  bone: string;
  offset: [number, number, number];
  tail?: [number, number, number];
  radius: number;
}

export interface LimbRigDesc {
  /** Limb name, e.g. "arm.L". */
  name: string;
  /** IK chain, bone names from root to effector; each is an ancestor of the next. */
  chain: string[];
  /** Bones of the chain that stretch (each gets a lattice unless `lattices` names it already). */
  elastic: string[];
  /** Effector point in the effector bone's local space (model units); default: the middle of the effector bone. */
  effectorOffset?: [number, number, number];
}

/** Dynamics of the elastic lattices (all optional in a rig file; the Character's defaults fill the rest). */
export interface DynamicsRigDesc {
  /** Spring natural frequency, Hz. */
  frequency?: number;
  /** Spring damping ratio (0 = no damping, 1 = critical). */
  dampingRatio?: number;
  integrator?: Integrator;
  /** Largest stretch of an elastic segment, as a ratio of its rest length (>= 1). */
  maxStretch?: number;
  /** Volume preservation: cross-section scales by stretch^exponent, in [-1, 0]; 0 turns it off. */
  volumeExponent?: number;
}

/** A joint limit for CCD, in the joint's rest local frame (radians). */
export type JointLimitDesc =
  | { kind: 'hinge'; axis: [number, number, number]; min: number; max: number }
  | { kind: 'cone'; axis?: [number, number, number]; maxAngle: number; maxTwist?: number };

export interface RigDesc {
  limbs: LimbRigDesc[];
  /** Optional CCD joint limits by bone name. */
  limits?: Record<string, JointLimitDesc>;
  /** Lattices; those on a limb's elastic bones stretch, the others only jiggle. */
  lattices: LatticeRigDesc[];
  dynamics?: DynamicsRigDesc;
  /** Body colliders (issue 10), used with the option `colliders: 'rig'`. */
  colliders?: ColliderRigDesc[];
}

export const LATTICE_RIG_DEFAULTS: Omit<LatticeRigDesc, 'bone'> = {
  degree: [4, 2, 2],
  padding: 0.08,
  selection: { mode: 'weights', threshold: 0.05, includeDescendants: false },
};
