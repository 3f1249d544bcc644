/**
 * The runtime skeleton: a parent-index array in depth-first order and one
 * forward loop (the layout of ozz-animation's runtime skeleton).
 *
 * Design note
 * - Bones are stored in depth-first pre-order: `parents[i] < i` and every
 *   subtree is a contiguous index range `i .. subtreeEnd[i]-1`. Then the world
 *   transforms come from one loop in index order (a parent is always done
 *   before its children), a partial update of one subtree is one sub-range of
 *   that loop (what CCD needs after rotating one joint), and there is no
 *   recursion, no per-bone object and nothing to allocate per frame.
 * - The pose is structure-of-arrays (`localTranslations` 3 per bone,
 *   `localRotations` 4, `localScales` 3, `offsets` 3) so animation, IK and the
 *   deformer hierarchy write plain numbers, and the whole pose can cross a
 *   worker boundary as it is.
 * - The local matrix is built from the quaternion with the `2 / |q|^2` form,
 *   so a slightly non-unit quaternion written by an animation blend still gives
 *   a pure rotation (and a zero quaternion gives the identity, never NaN).
 * - Cost, measured with a throwaway probe (Node 20, ESM, on the 2 shared
 *   cores under a load average of ~7, so an upper bound): `updateWorld()` over
 *   a 100-bone chain, world and skin matrices both, ~5.5 µs (~18 M bones/s);
 *   the same loop written with `subarray` views and `mat4` calls took ~10x as
 *   long, and unrolling the row loop by hand gained nothing measurable.
 * - One bone's world matrix is its own function (`boneWorld`), the skin
 *   matrices a second loop after the world loop (same arithmetic, same bits),
 *   so that callers that only read world matrices in between (CCD's path
 *   updates, `updateWorldPath`; the Character's IK, `skin` false) skip the
 *   skin matrices and compute them once (`updateSkinMatrices`). Measured with
 *   the three changes together (this, ccd.ts, the Character's one skin pass):
 *   CPU time inside the IK (LimbPlanner run + correct) of the bench
 *   `paper-workload` loop, WASM path, 0.21 -> 0.17 ms per update; the whole
 *   update 0.60 -> 0.585 ms, within the noise (`node --import tsx
 *   scripts/time-ik.mjs <src>` on the two versions, separate processes
 *   alternated, 4-6 each, medians; AMD EPYC, 2 shared cores, load ~13; the
 *   output hashes are equal: same bits).
 *
 * Spaces: a bone's local transform T_i^F is relative to its parent's bone
 * space (the root's parent is `rootMatrix`); world[i] = T_parent^W * T_i^F maps
 * bone space i to world space. skinMatrices[i] = world[i] * inverseBind[i] maps
 * model (bind) space to world space. Lengths are in the model's units.
 */
import { ElasticFFDError, assertFiniteArray } from '../errors.ts';
import type { SkeletonDesc } from '../model.ts';
import { mat4 } from '../math/index.ts';
import type { Vec3 } from '../math/index.ts';

/** Largest accepted deviation of a rest quaternion's length from 1 (smaller ones are renormalised). */
export const UNIT_QUATERNION_TOLERANCE = 1e-3;
/** A bone direction shorter than this (model units) counts as zero length. */
export const MIN_BONE_LENGTH = 1e-9;

/**
 * Writes a * b into out (all flat column-major 4x4 at the given offsets).
 * out must not overlap a or b.
 */
function mulAt(out: Float64Array, oo: number, a: Float64Array, ao: number, b: Float64Array, bo: number): void {
  const a00 = a[ao], a01 = a[ao + 1], a02 = a[ao + 2], a03 = a[ao + 3];
  const a10 = a[ao + 4], a11 = a[ao + 5], a12 = a[ao + 6], a13 = a[ao + 7];
  const a20 = a[ao + 8], a21 = a[ao + 9], a22 = a[ao + 10], a23 = a[ao + 11];
  const a30 = a[ao + 12], a31 = a[ao + 13], a32 = a[ao + 14], a33 = a[ao + 15];
  for (let c = 0; c < 4; c++) {
    const k = bo + c * 4;
    const b0 = b[k], b1 = b[k + 1], b2 = b[k + 2], b3 = b[k + 3];
    const o = oo + c * 4;
    out[o] = a00 * b0 + a10 * b1 + a20 * b2 + a30 * b3;
    out[o + 1] = a01 * b0 + a11 * b1 + a21 * b2 + a31 * b3;
    out[o + 2] = a02 * b0 + a12 * b1 + a22 * b2 + a32 * b3;
    out[o + 3] = a03 * b0 + a13 * b1 + a23 * b2 + a33 * b3;
  }
}

/**
 * The local matrix T(lt + off) R(q) S of bone i of `sk` (its local pose) into out[o..o+16) (column-major, affine), the
 * quaternion with the `2 / |q|^2` form, for the lattices' relative matrices
 * (deformer/lattice-space.ts). boneWorld below and the CCD's carryUp (ik/ccd.ts) write the same
 * arithmetic inline: through this function (a scratch matrix written and read back) the IK
 * measured 1.115x and the paper-workload update 1.01-1.06x (`node --import tsx scripts/ik-ab.mjs`,
 * scripts/world-ab.ts paper, both orders; session 5). Allocation-free.
 */
export function localMatrix(out: Float64Array, o: number, sk: Skeleton, i: number): void {
  const lt = sk.localTranslations, lr = sk.localRotations, ls = sk.localScales, off = sk.offsets;
  const o3 = 3 * i, o4 = 4 * i;
  const x = lr[o4], y = lr[o4 + 1], z = lr[o4 + 2], w = lr[o4 + 3];
  const nq = x * x + y * y + z * z + w * w;
  const s = nq > 0 ? 2 / nq : 0;
  const xs = x * s, ys = y * s, zs = z * s;
  const xx = x * xs, xy = x * ys, xz = x * zs, yy = y * ys, yz = y * zs, zz = z * zs;
  const wx = w * xs, wy = w * ys, wz = w * zs;
  const sx = ls[o3], sy = ls[o3 + 1], sz = ls[o3 + 2];
  out[o] = (1 - (yy + zz)) * sx; out[o + 1] = (xy + wz) * sx; out[o + 2] = (xz - wy) * sx; out[o + 3] = 0;
  out[o + 4] = (xy - wz) * sy; out[o + 5] = (1 - (xx + zz)) * sy; out[o + 6] = (yz + wx) * sy; out[o + 7] = 0;
  out[o + 8] = (xz + wy) * sz; out[o + 9] = (yz - wx) * sz; out[o + 10] = (1 - (xx + yy)) * sz; out[o + 11] = 0;
  out[o + 12] = lt[o3] + off[o3]; out[o + 13] = lt[o3 + 1] + off[o3 + 1]; out[o + 14] = lt[o3 + 2] + off[o3 + 2]; out[o + 15] = 1;
}

/**
 * world[i] = world[parent] (or root) * T(lt + off) * R(q) * S for one bone
 * (flat column-major, affine: the bottom row is 0 0 0 1). The quaternion
 * enters with the `2 / |q|^2` form (see the design note).
 */
function boneWorld(i: number, lt: Float64Array, lr: Float64Array, ls: Float64Array, off: Float64Array, parents: Int32Array, world: Float64Array, root: Float64Array): void {
  const o3 = 3 * i, o4 = 4 * i, o = 16 * i;
  const x = lr[o4], y = lr[o4 + 1], z = lr[o4 + 2], w = lr[o4 + 3];
  const nq = x * x + y * y + z * z + w * w;
  const s = nq > 0 ? 2 / nq : 0;
  const xs = x * s, ys = y * s, zs = z * s;
  const xx = x * xs, xy = x * ys, xz = x * zs, yy = y * ys, yz = y * zs, zz = z * zs;
  const wx = w * xs, wy = w * ys, wz = w * zs;
  const sx = ls[o3], sy = ls[o3 + 1], sz = ls[o3 + 2];
  // local matrix columns (affine: the bottom row is 0 0 0 1)
  const l0 = (1 - (yy + zz)) * sx, l1 = (xy + wz) * sx, l2 = (xz - wy) * sx;
  const l4 = (xy - wz) * sy, l5 = (1 - (xx + zz)) * sy, l6 = (yz + wx) * sy;
  const l8 = (xz + wy) * sz, l9 = (yz - wx) * sz, l10 = (1 - (xx + yy)) * sz;
  const l12 = lt[o3] + off[o3], l13 = lt[o3 + 1] + off[o3 + 1], l14 = lt[o3 + 2] + off[o3 + 2];
  const p = parents[i];
  const P = p < 0 ? root : world;
  const po = p < 0 ? 0 : 16 * p;
  for (let r = 0; r < 4; r++) {
    const p0 = P[po + r], p1 = P[po + 4 + r], p2 = P[po + 8 + r], p3 = P[po + 12 + r];
    world[o + r] = p0 * l0 + p1 * l1 + p2 * l2;
    world[o + 4 + r] = p0 * l4 + p1 * l5 + p2 * l6;
    world[o + 8 + r] = p0 * l8 + p1 * l9 + p2 * l10;
    world[o + 12 + r] = p0 * l12 + p1 * l13 + p2 * l14 + p3;
  }
}

/**
 * A depth-first order of a parent-index array (any order, -1 for roots):
 * returns `order` with `order[k]` = the old index of the bone that goes to
 * position k. Siblings keep their relative order; roots keep theirs. Throws
 * (naming the bone) on a parent index out of range or a cycle. For loaders
 * whose files list bones in another order: remap parents, the per-bone arrays
 * and the vertex joint indices through it before building a `Skeleton`.
 */
export function depthFirstOrder(parents: ArrayLike<number>, where = 'skeleton.parents'): Int32Array {
  const n = parents.length;
  const childCount = new Int32Array(n);
  for (let i = 0; i < n; i++) {
    const p = parents[i];
    if (!Number.isInteger(p) || p < -1 || p >= n || p === i) {
      throw new ElasticFFDError(`${where}[${i}]`, `expected -1 or the index of another bone (0..${n - 1}), got ${p}`);
    }
    if (p >= 0) childCount[p]++;
  }
  // children lists, sibling order kept (counting sort)
  const start = new Int32Array(n + 1);
  for (let i = 0; i < n; i++) start[i + 1] = start[i] + childCount[i];
  const fill = start.slice(0, n);
  const children = new Int32Array(n);
  for (let i = 0; i < n; i++) { const p = parents[i]; if (p >= 0) children[fill[p]++] = i; }
  const order = new Int32Array(n);
  const stack = new Int32Array(n);
  let k = 0;
  for (let r = 0; r < n; r++) {
    if (parents[r] !== -1) continue;
    let top = 0;
    stack[top++] = r;
    while (top > 0) {
      const b = stack[--top];
      order[k++] = b;
      for (let c = start[b + 1] - 1; c >= start[b]; c--) stack[top++] = children[c];
    }
  }
  if (k !== n) {
    // some bones were never reached from a root: they sit on a cycle or below one
    const seen = new Uint8Array(n);
    for (let i = 0; i < k; i++) seen[order[i]] = 1;
    let i = 0;
    while (seen[i]) i++;
    throw new ElasticFFDError(`${where}[${i}]`, `bone ${i} is not below any root: its parent chain is a cycle`);
  }
  return order;
}

export class Skeleton {
  readonly count: number;
  readonly names: readonly string[];
  /** Parent index per bone, -1 for a root; depth-first: parents[i] < i. */
  readonly parents: Int32Array;
  /** Bones i..subtreeEnd[i]-1 are i and its descendants (contiguous in depth-first order). */
  readonly subtreeEnd: Int32Array;
  /**
   * The child whose joint gives the bone its tail when the desc has no explicit
   * tail: the child with the longest rest translation (the joint farthest from
   * this one; the first such child on a tie), so zero-length helper children
   * sitting on the joint are passed over. -1 for a leaf.
   */
  readonly mainChild: Int32Array;
  /** Rest pose (parent space), copied from the desc; rotations renormalised. */
  readonly restTranslations: Float64Array;
  readonly restRotations: Float64Array;
  readonly restScales: Float64Array;
  /** Explicit tails from the desc (bone space, 3 per bone), NaN triples where absent. */
  readonly tails: Float64Array;
  /** Current pose, parent space, writable by animation / IK: 3 per bone. */
  readonly localTranslations: Float64Array;
  /** Current pose, unit quaternions x,y,z,w: 4 per bone. */
  readonly localRotations: Float64Array;
  /** Current pose scale: 3 per bone. */
  readonly localScales: Float64Array;
  /**
   * Extra translation of each bone's joint, in its parent's bone space, added to its local translation: how the
   * hierarchy of deformations (paper 3.1) moves the children of a stretched bone. Zero by default. This is the
   * offsets buffer updateWorld and CCD read: its owner may point it at another buffer of 3 per bone (a Character
   * points it at its planned offsets while the IK plans and at the measured ones otherwise).
   */
  offsets: Float64Array;
  /** World transform above the roots (16, column-major); identity unless the desc gives one. */
  readonly rootMatrix: Float64Array;
  /** Model (bind) space to bone space at bind: 16 per bone. */
  readonly inverseBindMatrices: Float64Array;
  /** T_i^W, bone space to world space: 16 per bone (output of updateWorld). */
  readonly world: Float64Array;
  /** world_i * inverseBind_i, model space to world space: 16 per bone (output of updateWorld). */
  readonly skinMatrices: Float64Array;
  /** World transforms of the rest pose with zero offsets (computed once, 16 per bone). */
  readonly restWorld: Float64Array;
  /** The `where` given to the constructor: prefix of this skeleton's error locations. */
  readonly where: string;
  private readonly index = new Map<string, number>();

  /**
   * Validates the desc (depth-first order, unique names, finite values, unit
   * rest rotations, invertible inverse binds) and copies it: the skeleton never
   * refers to the desc's arrays afterwards. `where` prefixes error locations
   * (for example the file name). The pose starts at rest and `world` is up to date.
   */
  constructor(desc: SkeletonDesc, where = 'skeleton') {
    this.where = where;
    if (!desc || !Array.isArray(desc.names)) throw new ElasticFFDError(`${where}.names`, 'expected an array of bone names');
    const n = desc.names.length;
    if (n === 0) throw new ElasticFFDError(`${where}.names`, 'expected at least one bone');
    const need = (field: string, a: unknown, per: number): void => {
      const len = (a as ArrayLike<number> | undefined)?.length;
      if (len !== n * per) throw new ElasticFFDError(`${where}.${field}`, `expected ${per} values per bone (${n * per} for ${n} bones), got ${len ?? 'none'}`);
    };
    need('parents', desc.parents, 1);
    need('restTranslations', desc.restTranslations, 3);
    need('restRotations', desc.restRotations, 4);
    need('restScales', desc.restScales, 3);
    need('inverseBindMatrices', desc.inverseBindMatrices, 16);
    if (desc.tails !== undefined) need('tails', desc.tails, 3);
    if (desc.rootMatrix !== undefined && desc.rootMatrix.length !== 16) {
      throw new ElasticFFDError(`${where}.rootMatrix`, `expected 16 values, got ${desc.rootMatrix.length}`);
    }

    // names: unique non-empty strings
    for (let i = 0; i < n; i++) {
      const name = desc.names[i];
      if (typeof name !== 'string' || name.length === 0) throw new ElasticFFDError(`${where}.names[${i}]`, `expected a non-empty bone name, got ${JSON.stringify(name)}`);
      const prev = this.index.get(name);
      if (prev !== undefined) throw new ElasticFFDError(`${where}.names[${i}]`, `bone name "${name}" is already used by bone ${prev}; names must be unique`);
      this.index.set(name, i);
    }
    this.names = Object.freeze(desc.names.slice());
    const label = (i: number): string => `bone ${i} "${desc.names[i]}"`;

    // parents: depth-first pre-order (each parent before its children, each subtree contiguous)
    const parents = new Int32Array(n);
    for (let i = 0; i < n; i++) {
      const p = desc.parents[i];
      if (!Number.isInteger(p) || p < -1 || p >= n) {
        throw new ElasticFFDError(`${where}.parents[${i}]`, `${label(i)}: expected -1 or a bone index 0..${n - 1}, got ${p}`);
      }
      if (p >= i) {
        // tell a cycle from a mere ordering problem
        let b = i, steps = 0;
        while (b >= 0 && steps <= n) { b = desc.parents[b]; steps++; if (b === i) break; }
        const what = b === i ? 'its parent chain is a cycle' : `its parent ${label(p)} comes after it`;
        throw new ElasticFFDError(`${where}.parents[${i}]`, `${label(i)}: ${what}; bones must be in depth-first order with parents[i] < i (depthFirstOrder() gives one)`);
      }
      if (p >= 0 && i > 0) {
        // p must be i-1 or an ancestor of i-1, or p's subtree would not be contiguous
        let a = i - 1;
        while (a !== p && a >= 0) a = parents[a];
        if (a !== p) {
          throw new ElasticFFDError(`${where}.parents[${i}]`, `${label(i)}: its parent ${label(p)} was closed by bone ${i - 1} "${desc.names[i - 1]}"; bones must be in depth-first order so that each subtree is contiguous (depthFirstOrder() gives one)`);
        }
      }
      parents[i] = p;
    }
    this.parents = parents;
    this.count = n;

    assertFiniteArray(`${where}.restTranslations`, desc.restTranslations, 3);
    assertFiniteArray(`${where}.restRotations`, desc.restRotations, 4);
    assertFiniteArray(`${where}.restScales`, desc.restScales, 3);
    assertFiniteArray(`${where}.inverseBindMatrices`, desc.inverseBindMatrices, 16);
    if (desc.rootMatrix) assertFiniteArray(`${where}.rootMatrix`, desc.rootMatrix);

    this.restTranslations = Float64Array.from(desc.restTranslations);
    this.restScales = Float64Array.from(desc.restScales);
    this.restRotations = new Float64Array(4 * n);
    for (let i = 0; i < n; i++) {
      const o = 4 * i, r = desc.restRotations;
      const len = Math.hypot(r[o], r[o + 1], r[o + 2], r[o + 3]);
      if (!(Math.abs(len - 1) <= UNIT_QUATERNION_TOLERANCE)) {
        throw new ElasticFFDError(`${where}.restRotations[${i}]`, `${label(i)}: expected a unit quaternion (x, y, z, w), got length ${len}`);
      }
      for (let c = 0; c < 4; c++) this.restRotations[o + c] = r[o + c] / len;
    }

    this.inverseBindMatrices = Float64Array.from(desc.inverseBindMatrices);
    const scratch = new Float64Array(16);
    for (let i = 0; i < n; i++) {
      if (mat4.invert(scratch, this.inverseBindMatrices.subarray(16 * i, 16 * i + 16)) === null) {
        throw new ElasticFFDError(`${where}.inverseBindMatrices[${i}]`, `${label(i)}: expected an invertible matrix, got a singular one`);
      }
    }

    this.tails = new Float64Array(3 * n).fill(NaN);
    if (desc.tails) {
      for (let i = 0; i < n; i++) {
        const x = desc.tails[3 * i], y = desc.tails[3 * i + 1], z = desc.tails[3 * i + 2];
        const finite = Number.isFinite(x) && Number.isFinite(y) && Number.isFinite(z);
        const absent = Number.isNaN(x) && Number.isNaN(y) && Number.isNaN(z);
        if (!finite && !absent) throw new ElasticFFDError(`${where}.tails[${i}]`, `${label(i)}: expected three finite numbers, or three NaN for "no tail", got ${x}, ${y}, ${z}`);
        if (finite) { this.tails[3 * i] = x; this.tails[3 * i + 1] = y; this.tails[3 * i + 2] = z; }
      }
    }

    this.rootMatrix = desc.rootMatrix ? Float64Array.from(desc.rootMatrix) : mat4.create();
    if (mat4.invert(scratch, this.rootMatrix) === null) throw new ElasticFFDError(`${where}.rootMatrix`, 'expected an invertible matrix, got a singular one');

    // subtree ranges and main children
    this.subtreeEnd = new Int32Array(n);
    for (let i = 0; i < n; i++) this.subtreeEnd[i] = i + 1;
    for (let i = n - 1; i > 0; i--) {
      const p = parents[i];
      if (p >= 0 && this.subtreeEnd[i] > this.subtreeEnd[p]) this.subtreeEnd[p] = this.subtreeEnd[i];
    }
    this.mainChild = new Int32Array(n).fill(-1);
    const best = new Float64Array(n).fill(-1);
    for (let i = 0; i < n; i++) {
      const p = parents[i];
      if (p < 0) continue;
      const t = this.restTranslations;
      const len = Math.hypot(t[3 * i], t[3 * i + 1], t[3 * i + 2]);
      if (len > best[p]) { best[p] = len; this.mainChild[p] = i; }
    }

    this.localTranslations = new Float64Array(3 * n);
    this.localRotations = new Float64Array(4 * n);
    this.localScales = new Float64Array(3 * n);
    this.offsets = new Float64Array(3 * n);
    this.world = new Float64Array(16 * n);
    this.skinMatrices = new Float64Array(16 * n);
    this.resetPose();
    this.updateWorld();
    this.restWorld = Float64Array.from(this.world);
  }

  /**
   * One forward loop over bones [first, end) (default all): world[i] =
   * world[parent] (or rootMatrix) * T(localTranslation + offset) * R * S, and
   * (unless `skin` is false) skinMatrices[i] = world[i] * inverseBind[i]. The
   * parents of bones in the range that lie before `first` must be up to date.
   * With `skin` false the range's skin matrices are left as they were (stale)
   * until `updateSkinMatrices` covers them: for a caller that moves bones
   * several times in a frame and reads only world matrices in between (the
   * IK). Allocates nothing.
   */
  updateWorld(first = 0, end = this.count, skin = true): void {
    if (!(Number.isInteger(first) && Number.isInteger(end) && first >= 0 && first <= end && end <= this.count)) {
      throw new ElasticFFDError(`${this.where}.updateWorld`, `expected 0 <= first <= end <= ${this.count} (integers), got first ${first}, end ${end}`);
    }
    const off = this.offsets;
    if (off.length !== 3 * this.count) throw new ElasticFFDError(`${this.where}.offsets`, `expected ${3 * this.count} values (3 per bone), got ${off.length}`);
    const lt = this.localTranslations, lr = this.localRotations, ls = this.localScales;
    const parents = this.parents, world = this.world, root = this.rootMatrix;
    for (let i = first; i < end; i++) boneWorld(i, lt, lr, ls, off, parents, world, root);
    if (skin) for (let i = first; i < end; i++) mulAt(this.skinMatrices, 16 * i, world, 16 * i, this.inverseBindMatrices, 16 * i);
  }

  /**
   * World matrices only, of the bones path[from], .., path[to-1] in that order
   * (default the whole list): each bone's parent must come earlier in the
   * list or be up to date already (a chain's path from its root joint to its
   * effector, parent before child). Skin matrices are left as they were (see
   * updateWorld's `skin`). One call for a path instead of one call per bone
   * (CCD updates the path below each joint it turns). Allocates nothing.
   */
  updateWorldPath(path: Int32Array, from = 0, to = path.length): void {
    if (!(Number.isInteger(from) && Number.isInteger(to) && from >= 0 && from <= to && to <= path.length)) {
      throw new ElasticFFDError(`${this.where}.updateWorldPath`, `expected 0 <= from <= to <= ${path.length} (integers), got from ${from}, to ${to}`);
    }
    const off = this.offsets, n = this.count;
    if (off.length !== 3 * n) throw new ElasticFFDError(`${this.where}.offsets`, `expected ${3 * n} values (3 per bone), got ${off.length}`);
    const lt = this.localTranslations, lr = this.localRotations, ls = this.localScales;
    const parents = this.parents, world = this.world, root = this.rootMatrix;
    for (let k = from; k < to; k++) {
      const i = path[k];
      if (!(i >= 0 && i < n)) throw new ElasticFFDError(`${this.where}.updateWorldPath: path[${k}]`, `expected a bone index 0..${n - 1}, got ${i}`);
      boneWorld(i, lt, lr, ls, off, parents, world, root);
    }
  }

  /** skinMatrices[i] = world[i] * inverseBind[i] for bones [first, end) (default all), from the world matrices as they are. Allocates nothing. */
  updateSkinMatrices(first = 0, end = this.count): void {
    if (!(Number.isInteger(first) && Number.isInteger(end) && first >= 0 && first <= end && end <= this.count)) {
      throw new ElasticFFDError(`${this.where}.updateSkinMatrices`, `expected 0 <= first <= end <= ${this.count} (integers), got first ${first}, end ${end}`);
    }
    const world = this.world, skin = this.skinMatrices, ibm = this.inverseBindMatrices;
    for (let i = first; i < end; i++) mulAt(skin, 16 * i, world, 16 * i, ibm, 16 * i);
  }

  /** Local pose := rest, offsets := 0. Does not update `world` (call updateWorld). */
  resetPose(): void {
    this.localTranslations.set(this.restTranslations);
    this.localRotations.set(this.restRotations);
    this.localScales.set(this.restScales);
    this.offsets.fill(0);
  }

  /** Index of the bone with this name, -1 if absent. */
  boneIndex(name: string): number {
    return this.index.get(name) ?? -1;
  }

  /** Index of the bone with this name; throws ElasticFFDError naming `where` and the bone when absent. */
  requireBone(name: string, where: string): number {
    const i = this.index.get(name);
    if (i === undefined) throw new ElasticFFDError(where, `no bone named "${name}" in ${this.where} (${this.count} bones)`);
    return i;
  }

  private checkBone(bone: number, fn: string): void {
    if (!(Number.isInteger(bone) && bone >= 0 && bone < this.count)) {
      throw new ElasticFFDError(`${this.where}.${fn}`, `expected a bone index 0..${this.count - 1}, got ${bone}`);
    }
  }

  /** True when `localTail` has something to return (an explicit tail or a child), whatever its length. */
  hasTail(bone: number): boolean {
    this.checkBone(bone, 'hasTail');
    return !Number.isNaN(this.tails[3 * bone]) || this.mainChild[bone] >= 0;
  }

  /**
   * The bone's direction vector in its own local space (bone space, rest pose,
   * model units before the bone's own scale), from its joint to its tail: the
   * explicit tail from the desc when it gives one, else the rest joint of its
   * main child (`mainChild`: the child farthest from the joint). Offsets and the
   * current pose do not change it. Throws (naming the bone) when the bone has
   * neither tail nor child, or when the vector has zero length.
   */
  localTail(out: Vec3, bone: number): Vec3 {
    this.checkBone(bone, 'localTail');
    const b3 = 3 * bone;
    let src: Float64Array, so: number;
    if (!Number.isNaN(this.tails[b3])) { src = this.tails; so = b3; }
    else if (this.mainChild[bone] >= 0) { src = this.restTranslations; so = 3 * this.mainChild[bone]; }
    else throw new ElasticFFDError(`${this.where} bone ${bone} "${this.names[bone]}"`, 'the bone has no child and no explicit tail, so it has no direction or length (give a tail in SkeletonDesc.tails)');
    const x = src[so], y = src[so + 1], z = src[so + 2];
    if (!(Math.hypot(x, y, z) > MIN_BONE_LENGTH)) {
      throw new ElasticFFDError(`${this.where} bone ${bone} "${this.names[bone]}"`, 'the bone has zero length (its tail is on its joint), so it has no direction');
    }
    out[0] = x; out[1] = y; out[2] = z;
    return out;
  }

  /** |localTail| scaled by the bone's world transform at rest (restWorld): world units, the units of skinned output. */
  boneLength(bone: number): number {
    const t = this.localTail(tailScratch, bone);
    const m = this.restWorld, o = 16 * bone;
    const x = t[0], y = t[1], z = t[2];
    return Math.hypot(m[o] * x + m[o + 4] * y + m[o + 8] * z, m[o + 1] * x + m[o + 5] * y + m[o + 9] * z, m[o + 2] * x + m[o + 6] * y + m[o + 10] * z);
  }

  /** World position of the bone's joint (translation of world[bone]; as of the last updateWorld). */
  jointPosition(out: Vec3, bone: number): Vec3 {
    this.checkBone(bone, 'jointPosition');
    const o = 16 * bone;
    out[0] = this.world[o + 12]; out[1] = this.world[o + 13]; out[2] = this.world[o + 14];
    return out;
  }
}

const tailScratch = new Float64Array(3);
