/**
 * What the GPU path reads, and how it is laid out in textures and vertex
 * attributes. The shader (shader.ts), the packer (pack.ts) and the CPU
 * reference (reference.ts) all take their offsets from here.
 *
 * Textures are RGBA32F; texel number `i` of a texture `w` texels wide is at
 * (i % w, i / w), i.e. floats 4i..4i+3 of its Float32Array: the reference
 * reads the arrays at 4i, the shader with texelFetch at that texel.
 *
 * skin texture   4 texels per bone b: columns 0..3 of skeleton.skinMatrices[b]
 *                (model = bind space -> world space, model units), float32.
 * frame texture  FRAME_TEXELS texels per lattice q, at q * FRAME_TEXELS + :
 *                  F_TO    .. +3  columns of toVolume, the inverse of the lattice
 *                                 bone's world matrix (world -> bone space)
 *                  F_FROM  .. +3  columns of fromVolume, the bone's world matrix
 *                                 (bone space -> world space)
 *                  F_ORIGIN       box corner (bone space, model units); w: 1 when the
 *                                 control points differ from rest, 0 at rest (skipped)
 *                  F_AXES  .. +2  box axis a (bone space, unit) in xyz, 1 / size_a in w
 *                  F_COF_TO .. +2 columns of cof(toVolume 3x3) (= det * inverse
 *                                 transpose: maps normals); w of the first:
 *                                 sign(det(to) det(from))
 *                  F_COF_FROM ..+2 columns of cof(fromVolume 3x3)
 *                  F_SHIFT        xyz: the hierarchy offset of the bone's children,
 *                                 bone space (childOffset * dir): a vertex with
 *                                 descendant weight W_d (effdLatticeShift) is
 *                                 evaluated at q - W_d shift (the core's deform())
 * point texture  LatticePack (src/three/lattice-pack.ts), as it is: header texel q =
 *                [first point texel, l, m, n], control points [x, y, z, 1] in bone space.
 */
import type { CharacterModel } from '../../core/model.ts';
import { VERTEX_PASSES } from '../../core/collide/limb.ts';

/** Highest Bézier degree per axis the shader evaluates: the core's one MAX_DEGREE. */
export { MAX_DEGREE } from '../../core/bezier/bernstein.ts';

/** Lattices one vertex can belong to on the GPU path (two vec4 attributes). */
export const GPU_MAX_LATTICES_PER_VERTEX = 4;
/**
 * Most body colliders the GPU path pushes a reaching limb's vertices out of
 * (issue 10): two uniform vec4 arrays of this size; a vertex's ignored
 * colliders are bits of one float attribute (exact up to 24 bits).
 */
export const GPU_MAX_COLLIDERS = 16;
/** Most reaching limbs with colliders (bits of one int uniform, indices in one float attribute). */
export const GPU_MAX_COLLIDE_LIMBS = 24;
/** Projection rounds per vertex: the core's VERTEX_PASSES (src/core/collide/limb.ts), so the GPU push runs the CPU's. */
export const GPU_COLLIDE_PASSES = VERTEX_PASSES;
/** Texels per bone in the skin texture. */
export const SKIN_TEXELS = 4;

export const F_TO = 0;
export const F_FROM = 4;
export const F_ORIGIN = 8;
export const F_AXES = 9;
export const F_COF_TO = 12;
export const F_COF_FROM = 15;
export const F_SHIFT = 18;
/** Texels per lattice in the frame texture. */
export const FRAME_TEXELS = 19;

/**
 * Inside test of the box in local coordinates, as the core's FFDJob
 * (FFD_INSIDE_TOLERANCE = 1e-9) but in float32: -1e-9 <= s, t, u <= 1 (1 + 1e-9
 * rounds to 1 in float32). Both the shader and the reference use these values.
 */
export const GPU_INSIDE_LO = Math.fround(-1e-9);
export const GPU_INSIDE_HI = Math.fround(1 + 1e-9);

/** The parts of a core `BoneLattice` the GPU path reads (a BoneLattice satisfies it). */
export interface GPULatticeView {
  /** Index of the bone the lattice is attached to. */
  readonly bone: number;
  readonly boneName?: string;
  readonly volume: {
    /** Control points, bone space, model units; 3 per point, the core's order ((i*(m+1)+j)*(n+1)+k). */
    readonly controlPoints: Float32Array | Float64Array;
    /** [l, m, n], each 1..MAX_DEGREE. */
    readonly degree: ArrayLike<number>;
    /** Box corner, bone space. */
    readonly origin: ArrayLike<number>;
    /** Three orthonormal axes as rows, bone space. */
    readonly axes: ArrayLike<number>;
    /** Box extent per axis, model units, > 0. */
    readonly size: ArrayLike<number>;
  };
  /** Same layout as volume.controlPoints: the lattice is skipped while equal to it (the identity map). */
  readonly restControlPoints: Float32Array | Float64Array;
  /** The vertices it deforms (ascending) and each one's blend weight w: p' = p + w (F(p) - p). */
  readonly selection: { readonly indices: ArrayLike<number>; readonly blend: ArrayLike<number> };
  /**
   * Optional (a core BoneLattice has them): per selected vertex its skin
   * weight W_d on the bone's descendants, the bone direction (bone space) and
   * the offset its children have this frame along it. The lattice evaluates
   * each vertex at q - W_d childOffset dir (where it was fitted) and adds that
   * translation back. Absent: no shift.
   */
  readonly shiftWeight?: ArrayLike<number>;
  readonly dir?: ArrayLike<number>;
  readonly childOffset?: number;
}

/** What the GPU path reads from a core `Character` (which satisfies it as it is). */
export interface GPUCharacterView {
  readonly model: CharacterModel;
  readonly skeleton: {
    /** Model (bind) space -> world space per bone, 16 each, column-major (world * inverse bind). */
    readonly skinMatrices: Float64Array;
    /** Bone space -> world space per bone, 16 each, column-major. */
    readonly world: Float64Array;
  };
  /** Applied in this order (a vertex in two lattices gets the second one's map of the first one's output). */
  readonly lattices: readonly GPULatticeView[];
  /**
   * The normalised skin influences the view already skins with (a core
   * `Character` has them), 8 per vertex; when absent the pack copies
   * model.mesh's and normalises them the same way.
   */
  readonly skinJoints?: Uint16Array;
  readonly skinWeights?: Float32Array;
  /** Vertices whose weights were renormalised (with skinJoints/skinWeights). */
  readonly renormalizedWeights?: number;
  /**
   * The body colliders and each limb's colliding vertices (a core
   * `Character`'s `collision`, issue 10): the shader pushes a reaching limb's
   * vertices out of them, as Character.update does on the CPU. Absent or
   * null: no push.
   */
  readonly collision?: GPUCollisionView | null;
  /** The limbs, for which are pushed this frame (reaching: `target`, or `settling` back). */
  readonly limbs?: readonly { readonly target: unknown; readonly settling: boolean }[];
}

/** What the GPU path reads of the core's CollisionState. */
export interface GPUCollisionView {
  readonly colliders: {
    readonly count: number;
    /** World ends, 6 per collider (a then b), and world radii (after Colliders.update). */
    readonly world: Float64Array;
    readonly radius: Float64Array;
  };
  /** Per limb (limbs order): its colliding vertices and their vertices x colliders skip mask (1: ignore), or null. */
  readonly limbs: readonly ({ readonly vertices: Int32Array; readonly vertexSkip: Uint8Array } | null)[];
  /** World units. */
  readonly margin: number;
}

/**
 * Everything one vertex's deformation reads, as the plain arrays that are
 * uploaded (texture data and attribute arrays): the input of the reference
 * function and of the shader alike. `GPUDeformPack` implements it.
 */
export interface GPUDeformInputs {
  /** Bind (model) space positions, 3 per vertex: the `position` attribute. */
  readonly bindPositions: Float32Array;
  /** Bind space unit normals, 3 per vertex: the `normal` attribute. */
  readonly bindNormals: Float32Array;
  /** 8 joint indices per vertex: effdJoints0 = slots 0..3, effdJoints1 = slots 4..7. */
  readonly joints: Uint16Array;
  /** 8 weights per vertex, normalised as the core does (normalizeSkinWeights). */
  readonly weights: Float32Array;
  /** Influences the shader reads: 4 when no vertex uses slots 4..7, else 8. */
  readonly influences: 4 | 8;
  /** GPU_MAX_LATTICES_PER_VERTEX per vertex: lattice index in ascending order, -1 after the last. */
  readonly latticeIds: Float32Array;
  /** Blend weight per latticeIds entry (0 where the id is -1). */
  readonly latticeBlend: Float32Array;
  /** Descendant weight W_d per latticeIds entry (GPULatticeView.shiftWeight; 0 where absent). */
  readonly latticeShift: Float32Array;
  /** Skin texture data (see the file comment). */
  readonly skin: Float32Array;
  /** Frame texture data. */
  readonly frames: Float32Array;
  /** Point texture data (LatticePack.data). */
  readonly points: Float32Array;
  /**
   * The colliders' push (absent: none). 2 per vertex: 1 + the index of the
   * limb it belongs to (0: none), the colliders it ignores (bit c).
   */
  readonly collide?: Float32Array;
  /** GPU_MAX_COLLIDERS x vec4: world end a and world radius; then world end b (w 0). */
  readonly colliderA?: Float32Array;
  readonly colliderB?: Float32Array;
  readonly colliderCount?: number;
  /** World units (float32). */
  readonly collideMargin?: number;
  /** Bit k: limb k is pushed this frame. */
  readonly limbsOn?: number;
}
