/**
 * What the three.js adapter reads from a core `Character` (src/core/character),
 * written as structural interfaces so that the adapter and its helpers can be
 * tested on synthetic data and do not depend on the Character class itself.
 * A `Character` satisfies `CharacterView` as it is.
 *
 * Ownership: every array here belongs to the core; the adapter reads them
 * (and shares `positions` / `normals` as three.js attribute arrays) but never
 * writes them.
 */
import type { CharacterModel } from '../core/model.ts';

export interface SkeletonView {
  /** World matrix per bone, 16 per bone, column-major (world space, model units). */
  readonly world: Float64Array;
  /** Parent index per bone, -1 for a root; parents[i] < i. */
  readonly parents: ArrayLike<number>;
  readonly names?: readonly string[];
}

export interface BezierVolumeView {
  /**
   * Control points, 3 floats each, in the space of the lattice's bone (bone
   * space, model units). Point (i, j, k) is at `latticeIndex(i, j, k, degree)`.
   */
  readonly controlPoints: Float32Array | Float64Array;
  /** Degree per axis [l, m, n]: (l+1)(m+1)(n+1) control points. */
  readonly degree: ArrayLike<number>;
}

export interface LatticeView {
  /** Index of the bone the lattice is attached to. */
  readonly bone: number;
  readonly boneName?: string;
  readonly volume: BezierVolumeView;
  /** Rest control points, same layout and space as `volume.controlPoints`. */
  readonly restControlPoints: Float32Array | Float64Array;
  readonly vertexCount?: number;
  /** The vertices the lattice deforms (model.mesh order); absent: it may move any vertex. */
  readonly selection?: { readonly indices: ArrayLike<number> };
}

export interface CharacterView {
  readonly model: CharacterModel;
  /** World-space positions, 3 per vertex, in the order of model.mesh; written by the core's update(). */
  readonly positions: Float32Array;
  /** World-space unit normals, 3 per vertex. */
  readonly normals: Float32Array;
  readonly skeleton: SkeletonView;
  readonly lattices: readonly LatticeView[];
  /**
   * What a renderer needs to upload only what moved (`CharacterMesh`, `changes: 'inputs'`);
   * a `Character` has them all. `outputVersion`: incremented whenever the core rewrites
   * `positions` / `normals`. `options`: replaced (a new object) whenever the options
   * change. `skinJoints` / `skinWeights`: the influences the core skins with (8 per
   * vertex; absent: model.mesh's).
   */
  readonly outputVersion?: number;
  readonly options?: object;
  readonly skinJoints?: Uint16Array;
  readonly skinWeights?: Float32Array;
}
