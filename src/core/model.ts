import type { AnimationClip } from './anim/clip.ts';
import type { ColliderDesc } from './collide/shapes.ts';

/**
 * A rigged character as plain data: what a loader (glTF, the built-in
 * generator) produces and what the runtime (`Skeleton`, skinning, deformers,
 * `Character`) consumes. Structure of arrays, flat typed arrays, no classes,
 * so it can cross a worker boundary or be written to a file as it is.
 *
 * Spaces and units:
 * - "model space" (also "bind space"): the space of the mesh positions, the
 *   space in which glTF's inverse bind matrices are expressed. Skinning maps
 *   model space to world space: p_world = sum_j w_j * (W_j * IBM_j) * p.
 * - "bone space" of bone j: the frame of its world matrix W_j.
 * - Lengths are in the model's own units (metres for a glTF that follows the
 *   spec; the built-in character is in metres).
 */
export interface SkeletonDesc {
  /** Bone names, unique (loaders make them so). */
  names: string[];
  /** Parent index per bone, -1 for a root. Depth-first: parents[i] < i. */
  parents: Int32Array;
  /** Rest local transform T_i^F relative to the parent: 3 per bone. */
  restTranslations: Float64Array;
  /** Rest local rotation, unit quaternion x,y,z,w: 4 per bone. */
  restRotations: Float64Array;
  /** Rest local scale: 3 per bone. */
  restScales: Float64Array;
  /** Inverse bind matrices, model space to bone space at bind: 16 per bone, column-major. */
  inverseBindMatrices: Float64Array;
  /**
   * Optional explicit bone tail per bone, in that bone's local space (3 per
   * bone; NaN triples where absent). Used for the length and direction of a
   * bone that has no child.
   */
  tails?: Float64Array;
  /** Optional world transform above the roots (16, column-major); identity when absent. */
  rootMatrix?: Float64Array;
}

export interface SkinnedMeshDesc {
  /** Model-space positions: 3 per vertex. */
  positions: Float32Array;
  /** Model-space unit normals: 3 per vertex. */
  normals: Float32Array;
  /** Triangle list: 3 per triangle. */
  indices: Uint32Array;
  /** Up to 8 influences per vertex (glTF JOINTS_0 then JOINTS_1): 8 per vertex, bone indices. */
  joints: Uint16Array;
  /** Matching weights: 8 per vertex; unused slots are 0. Normalised by `normalizeSkinWeights`. */
  weights: Float32Array;
  /** Optional texture coordinates: 2 per vertex. */
  uvs?: Float32Array;
  /** Optional per-vertex RGB colours in 0..1: 3 per vertex. */
  colors?: Float32Array;
  /** Optional triangle ranges, one per source primitive/material: [firstIndex, indexCount, materialIndex]. */
  groups?: { start: number; count: number; material: number }[];
}

export interface CharacterModel {
  name: string;
  skeleton: SkeletonDesc;
  mesh: SkinnedMeshDesc;
  /** The model's own animations (glTF animations, the built-in character's clips); absent or empty when it has none. */
  clips?: AnimationClip[];
  /** Body colliders the file carries (VRMC_springBone), bone space; absent when none (issue 10). */
  colliders?: ColliderDesc[];
}

export const MAX_INFLUENCES = 8;

export function vertexCount(mesh: SkinnedMeshDesc): number {
  return mesh.positions.length / 3;
}
export function boneCount(skeleton: SkeletonDesc): number {
  return skeleton.parents.length;
}
