/**
 * A lattice's vertices in its bone's space, for the deform step's reuse of
 * last frame's result (deform.ts; the worker pool does the same arithmetic).
 *
 * A vertex v that lattice l deforms is skinned with the *relative* skin
 * matrices R_b = W_l^-1 W_b IBM_b of its influencing bones b (W: world
 * matrices, IBM: inverse bind): that is its skinned position in the lattice
 * bone's space, the space the lattice lives in. R_b is computed from the local
 * pose alone, along the tree path between l and b (through their lowest
 * common ancestor a):
 *   R_b = (L_u1 ... L_l)^-1 (L_d1 ... L_b) IBM_b
 * (L_i: bone i's local matrix with its hierarchy offset; u1 .. l the path from
 * a's child down to l, d1 .. b from a's child down to b). Bones above a,
 * the root matrix and everything else that moves l and b together cancel
 * exactly: R_b is a function of the path bones' local translation, offset,
 * rotation and scale only, bit for bit. So when the spine leans, the
 * other arm's relative matrices are the same numbers as last frame, and so is
 * the lattice's result in bone space.
 *
 * `changed()` compares those path bones' local values with the ones of the
 * last call (13 numbers a bone); `write()` fills the lattice's block of the
 * palette. Allocation-free after construction.
 */
import { ElasticFFDError } from '../errors.ts';
import { mat4 } from '../math/index.ts';
import { localMatrix, type Skeleton } from '../skeleton/skeleton.ts';

/** Values per path bone in the snapshot: local translation 3, offset 3, rotation 4, scale 3. */
const KEY = 13;

export class LatticeSpace {
  /** The lattice's bone. */
  readonly bone: number;
  /** Bones weighted (> 0) in the lattice's selected vertices, ascending. */
  readonly bones: Int32Array;
  /** Bones whose local pose enters some R_b (the union of the paths), ascending. */
  readonly pathBones: Int32Array;
  // per influencing bone k: up path [upStart[k], upStart[k+1]) in `up` (top-down: a's child first, l last), down path likewise
  private readonly upStart: Int32Array;
  private readonly up: Int32Array;
  private readonly downStart: Int32Array;
  private readonly down: Int32Array;
  private readonly snap: Float64Array;
  private hasSnap = false;
  private readonly name: string;
  private readonly mUp = new Float64Array(16);
  private readonly mDown = new Float64Array(16);
  private readonly mL = new Float64Array(16);

  /** `indices`: the lattice's selected vertices; joints/weights 8 per vertex. */
  constructor(sk: Skeleton, bone: number, indices: Uint32Array, joints: Uint16Array, weights: Float32Array) {
    this.bone = bone;
    this.name = sk.names[bone];
    const used = new Uint8Array(sk.count);
    for (let q = 0; q < indices.length; q++) {
      const v = indices[q];
      for (let s = 0; s < 8; s++) if (weights[v * 8 + s] > 0) used[joints[v * 8 + s]] = 1;
    }
    const bones: number[] = [];
    for (let b = 0; b < sk.count; b++) if (used[b]) bones.push(b);
    this.bones = Int32Array.from(bones);
    const ancestors = (b: number): number[] => { const a: number[] = []; for (let i = b; i >= 0; i = sk.parents[i]) a.push(i); return a; };
    const lUp = ancestors(bone); // l, parent(l), ..., root
    const upS = [0], downS = [0], up: number[] = [], down: number[] = [], path = new Set<number>();
    for (const b of bones) {
      const bUp = ancestors(b);
      const inL = new Set(lUp);
      let k = 0;
      while (k < bUp.length && !inL.has(bUp[k])) k++;
      const a = k < bUp.length ? bUp[k] : -1; // lowest common ancestor (-1: none, the root matrix)
      const dn = bUp.slice(0, k).reverse(); // a's child .. b
      const ai = a < 0 ? lUp.length : lUp.indexOf(a);
      const u = lUp.slice(0, ai).reverse(); // a's child .. l
      up.push(...u); down.push(...dn);
      upS.push(up.length); downS.push(down.length);
      for (const i of u) path.add(i);
      for (const i of dn) path.add(i);
    }
    this.upStart = Int32Array.from(upS); this.up = Int32Array.from(up);
    this.downStart = Int32Array.from(downS); this.down = Int32Array.from(down);
    this.pathBones = Int32Array.from([...path].sort((x, y) => x - y));
    this.snap = new Float64Array(KEY * this.pathBones.length);
  }

  /** Forgets the snapshot: the next changed() is true. */
  invalidate(): void { this.hasSnap = false; }

  /**
   * True when a path bone's local translation, offset, rotation or scale
   * differs (exactly) from the last call's, or on the first call; remembers
   * the current values. O(path bones).
   */
  changed(sk: Skeleton): boolean {
    const pb = this.pathBones, s = this.snap, lt = sk.localTranslations, lr = sk.localRotations, ls = sk.localScales, off = sk.offsets;
    let changed = !this.hasSnap;
    for (let k = 0; k < pb.length; k++) {
      const i = pb[k], o = KEY * k, o3 = 3 * i, o4 = 4 * i;
      const a0 = lt[o3], a1 = lt[o3 + 1], a2 = lt[o3 + 2], b0 = off[o3], b1 = off[o3 + 1], b2 = off[o3 + 2];
      const r0 = lr[o4], r1 = lr[o4 + 1], r2 = lr[o4 + 2], r3 = lr[o4 + 3], c0 = ls[o3], c1 = ls[o3 + 1], c2 = ls[o3 + 2];
      if (s[o] !== a0 || s[o + 1] !== a1 || s[o + 2] !== a2 || s[o + 3] !== b0 || s[o + 4] !== b1 || s[o + 5] !== b2
        || s[o + 6] !== r0 || s[o + 7] !== r1 || s[o + 8] !== r2 || s[o + 9] !== r3 || s[o + 10] !== c0 || s[o + 11] !== c1 || s[o + 12] !== c2) {
        changed = true;
        s[o] = a0; s[o + 1] = a1; s[o + 2] = a2; s[o + 3] = b0; s[o + 4] = b1; s[o + 5] = b2;
        s[o + 6] = r0; s[o + 7] = r1; s[o + 8] = r2; s[o + 9] = r3; s[o + 10] = c0; s[o + 11] = c1; s[o + 12] = c2;
      }
    }
    this.hasSnap = true;
    return changed;
  }

  /** Copies the skin matrices S_b of the influencing bones to palette[base + 16 b ..] (a lattice at rest: its vertices are plain skinning). */
  copy(palette: Float64Array, base: number, S: Float64Array): void {
    for (let k = 0; k < this.bones.length; k++) {
      const o = 16 * this.bones[k];
      for (let i = 0; i < 16; i++) palette[base + o + i] = S[o + i];
    }
  }

  /**
   * Writes R_b (16 numbers, column-major) of every influencing bone b at
   * palette[base + 16 b ..]; entries of other bones are left as they are.
   * Allocation-free.
   */
  write(palette: Float64Array, base: number, sk: Skeleton): void {
    const ibm = sk.inverseBindMatrices, U = this.mUp, D = this.mDown, L = this.mL;
    for (let k = 0; k < this.bones.length; k++) {
      const b = this.bones[k];
      mat4.identity(U);
      for (let p = this.upStart[k]; p < this.upStart[k + 1]; p++) { localMatrix(L, 0, sk, this.up[p]); mat4.multiply(U, U, L); }
      mat4.identity(D);
      for (let p = this.downStart[k]; p < this.downStart[k + 1]; p++) { localMatrix(L, 0, sk, this.down[p]); mat4.multiply(D, D, L); }
      if (this.upStart[k + 1] > this.upStart[k] && mat4.invert(U, U) === null) throw new ElasticFFDError(`bone '${this.name}'`, 'local matrix is singular (a zero scale on the path to a bone its vertices are weighted to)');
      mat4.multiply(D, U, D);
      for (let i = 0; i < 16; i++) L[i] = ibm[16 * b + i];
      mat4.multiply(D, D, L);
      const o = base + 16 * b;
      for (let i = 0; i < 16; i++) palette[o + i] = D[i];
    }
  }
}

/**
 * The deform tolerance's test (deform.ts; the worker pool makes the same
 * call, so their decisions agree): true when every control point i is within
 * `tol` of its snapshot in world space, |A (cp_i - snap_i)| <= tol, where A
 * is the 3x3 block of the lattice bone's world matrix at W[o..o+16) (bone
 * space to world, column-major) and `snap` holds the control points as of
 * the lattice's last FFD (bone space, 3 a point). False at the first point
 * beyond (a NaN is beyond). `tol` in tol[0], world units (a typed array:
 * V8 boxes a float argument, 16 B, where it does not inline the call).
 * Allocation-free.
 */
export function withinTolerance(W: Float64Array, o: number, cp: Float32Array | Float64Array, snap: Float32Array | Float64Array, tol: Float64Array): boolean {
  const m0 = W[o], m1 = W[o + 1], m2 = W[o + 2], m4 = W[o + 4], m5 = W[o + 5], m6 = W[o + 6], m8 = W[o + 8], m9 = W[o + 9], m10 = W[o + 10];
  const t2 = tol[0] * tol[0];
  for (let i = 0; i < cp.length; i += 3) {
    const x = cp[i] - snap[i], y = cp[i + 1] - snap[i + 1], z = cp[i + 2] - snap[i + 2];
    const wx = m0 * x + m4 * y + m8 * z, wy = m1 * x + m5 * y + m9 * z, wz = m2 * x + m6 * y + m10 * z;
    if (!(wx * wx + wy * wy + wz * wz <= t2)) return false;
  }
  return true;
}

/**
 * The per-vertex arithmetic both the deform step and the worker pool use for
 * one lattice's vertices (so that their outputs agree bit for bit):
 * `shiftOut` takes the hierarchy offset out of the bone-space skinned
 * positions of the vertices bound partly to the bone's descendants
 * (BoneLattice.deform's reason; here in bone space: W_d childOffset dir),
 * keeping their float32 values before and after in `keep` (6 per shifted
 * vertex); `shiftBack` adds the lattice's displacement to the kept position
 * (one rounding); `toWorld` writes W q and normalize(cof(W) n) sign(det W)
 * (float32 arithmetic, see there).
 */
export function shiftOut(P: Float32Array, at: Uint32Array, weight: Float32Array, keep: Float64Array, shift: Float64Array): void {
  // the shift (dx, dy, dz) in an array: V8 boxes float arguments (16 B each) where it does not inline the call
  const dx = shift[0], dy = shift[1], dz = shift[2];
  for (let i = 0; i < at.length; i++) {
    const v = at[i], k = weight[i], o = i * 6;
    keep[o] = P[v]; keep[o + 1] = P[v + 1]; keep[o + 2] = P[v + 2];
    P[v] = keep[o] - k * dx; P[v + 1] = keep[o + 1] - k * dy; P[v + 2] = keep[o + 2] - k * dz;
    keep[o + 3] = P[v]; keep[o + 4] = P[v + 1]; keep[o + 5] = P[v + 2]; // as stored (float32)
  }
}

export function shiftBack(P: Float32Array, at: Uint32Array, keep: Float64Array): void {
  for (let i = 0; i < at.length; i++) {
    const v = at[i], o = i * 6;
    P[v] = keep[o] + (P[v] - keep[o + 3]);
    P[v + 1] = keep[o + 1] + (P[v + 1] - keep[o + 4]);
    P[v + 2] = keep[o + 2] + (P[v + 2] - keep[o + 5]);
  }
}

/**
 * The normal matrix of toWorld / toWorldRange into c[0..9) (columns a, b, c:
 * cof(W)'s rows as the loops use them); returns true when W's 3x3 block is a
 * similarity (orthogonal columns of one length, to 1e-12): then c is already
 * cof(W) sign(det W) / |cof(W) column| and the loops apply it without
 * normalising each vertex (the kept normals are unit); else c is cof(W) and
 * c[9] = sign(det W). One place for both loops: their outputs agree bit for bit.
 */
function normalMatrix(W: Float64Array, c: Float64Array): boolean {
  const m0 = W[0], m1 = W[1], m2 = W[2], m4 = W[4], m5 = W[5], m6 = W[6], m8 = W[8], m9 = W[9], m10 = W[10];
  let a0 = m5 * m10 - m6 * m9, a1 = m6 * m8 - m4 * m10, a2 = m4 * m9 - m5 * m8;
  let b0 = m9 * m2 - m10 * m1, b1 = m10 * m0 - m8 * m2, b2 = m8 * m1 - m9 * m0;
  let c0 = m1 * m6 - m2 * m5, c1 = m2 * m4 - m0 * m6, c2 = m0 * m5 - m1 * m4;
  const sign = m0 * a0 + m1 * a1 + m2 * a2 < 0 ? -1 : 1;
  const l0 = m0 * m0 + m1 * m1 + m2 * m2, l1 = m4 * m4 + m5 * m5 + m6 * m6, l2 = m8 * m8 + m9 * m9 + m10 * m10;
  const e = 1e-12 * l0;
  const similar = l0 > 0 && Math.abs(l1 - l0) <= e && Math.abs(l2 - l0) <= e
    && Math.abs(m0 * m4 + m1 * m5 + m2 * m6) <= e && Math.abs(m0 * m8 + m1 * m9 + m2 * m10) <= e && Math.abs(m4 * m8 + m5 * m9 + m6 * m10) <= e;
  if (similar) {
    const k = sign / Math.sqrt(a0 * a0 + a1 * a1 + a2 * a2);
    a0 *= k; a1 *= k; a2 *= k; b0 *= k; b1 *= k; b2 *= k; c0 *= k; c1 *= k; c2 *= k;
  }
  c[0] = a0; c[1] = a1; c[2] = a2; c[3] = b0; c[4] = b1; c[5] = b2; c[6] = c0; c[7] = c1; c[8] = c2; c[9] = sign;
  return similar;
}

/** toWorld's normal matrix (module scratch: the loops are single-threaded, as the rest of this file). */
const NM = new Float64Array(10);

/** Length of worldParams' output (doubles). */
export const WORLD_PARAMS = 22;

/**
 * toWorldRange's numbers for the WebAssembly kernel (kernels.c world_f32):
 * out[0..12) = W's 3x3 columns and translation (m0 m1 m2 m4 m5 m6 m8 m9 m10
 * m12 m13 m14, bone space -> world, column-major W), out[12..22) =
 * normalMatrix(W) (a0 a1 a2 b0 b1 b2 c0 c1 c2 sign), float64. Returns
 * normalMatrix's `similar`. The same function the JS loops use: they and the
 * kernel apply the same numbers, rounded to float32. Allocation-free.
 */
export function worldParams(W: Float64Array, out: Float64Array): boolean {
  out[0] = W[0]; out[1] = W[1]; out[2] = W[2]; out[3] = W[4]; out[4] = W[5]; out[5] = W[6];
  out[6] = W[8]; out[7] = W[9]; out[8] = W[10]; out[9] = W[12]; out[10] = W[13]; out[11] = W[14];
  const similar = normalMatrix(W, NM);
  for (let i = 0; i < 10; i++) out[12 + i] = NM[i];
  return similar;
}

/**
 * World output of vertices from bone space: for q in [q0, q1), vertex
 * v = idx[q]: P = W p, N = normalize(cof(W) n) sign(det W), with p, n read
 * from `srcP`/`srcN` at 3 v. When W's 3x3 block is a similarity (orthogonal
 * columns of one length, to 1e-12), cof(W) sign(det W) / |cof(W) column| is
 * applied instead of normalising each vertex (the kept normals are unit).
 * Float32 arithmetic: W's and the normal matrix's numbers (float64) are
 * rounded to float32 once, then every product, sum, sqrt and quotient is
 * rounded to float32 (Math.fround; the last one by the Float32Array
 * store), each row summed ((m_x x + m_y y) + m_z z) + t. Math.fround of the
 * float64 result of +, *, / or sqrt of float32 numbers is the correctly
 * rounded float32 result, so this is the arithmetic of an f32x4 SIMD kernel
 * without fused multiply-add: kernels.c world_f32 (src/core/wasm/world.ts)
 * gives the same bits, four vertices a step (session 6; before, float64
 * arithmetic here and f64x2 there, two vertices a step, one rounding at the
 * store). What it costs in accuracy, measured against that float64 version:
 * docs/wasm.md, "Bone space to world". Allocation-free.
 */
export function toWorld(W: Float64Array, idx: Uint32Array, q0: number, q1: number, srcP: Float32Array, srcN: Float32Array, P: Float32Array, N: Float32Array): void {
  // two loops: one with both needs more live values than registers (measured 2.3x slower)
  const fr = Math.fround;
  const m0 = fr(W[0]), m1 = fr(W[1]), m2 = fr(W[2]), m4 = fr(W[4]), m5 = fr(W[5]), m6 = fr(W[6]);
  const m8 = fr(W[8]), m9 = fr(W[9]), m10 = fr(W[10]), m12 = fr(W[12]), m13 = fr(W[13]), m14 = fr(W[14]);
  for (let q = q0; q < q1; q++) {
    const o = 3 * idx[q];
    const x = srcP[o], y = srcP[o + 1], z = srcP[o + 2];
    P[o] = Math.fround(Math.fround(Math.fround(m0 * x) + Math.fround(m4 * y)) + Math.fround(m8 * z)) + m12;
    P[o + 1] = Math.fround(Math.fround(Math.fround(m1 * x) + Math.fround(m5 * y)) + Math.fround(m9 * z)) + m13;
    P[o + 2] = Math.fround(Math.fround(Math.fround(m2 * x) + Math.fround(m6 * y)) + Math.fround(m10 * z)) + m14;
  }
  const c = NM, similar = normalMatrix(W, c);
  const a0 = fr(c[0]), a1 = fr(c[1]), a2 = fr(c[2]), b0 = fr(c[3]), b1 = fr(c[4]), b2 = fr(c[5]), c0 = fr(c[6]), c1 = fr(c[7]), c2 = fr(c[8]), sign = c[9];
  if (similar) {
    for (let q = q0; q < q1; q++) {
      const o = 3 * idx[q];
      const nx = srcN[o], ny = srcN[o + 1], nz = srcN[o + 2];
      N[o] = Math.fround(Math.fround(a0 * nx) + Math.fround(b0 * ny)) + Math.fround(c0 * nz);
      N[o + 1] = Math.fround(Math.fround(a1 * nx) + Math.fround(b1 * ny)) + Math.fround(c1 * nz);
      N[o + 2] = Math.fround(Math.fround(a2 * nx) + Math.fround(b2 * ny)) + Math.fround(c2 * nz);
    }
    return;
  }
  for (let q = q0; q < q1; q++) {
    const o = 3 * idx[q];
    const nx = srcN[o], ny = srcN[o + 1], nz = srcN[o + 2];
    const rx = Math.fround(Math.fround(Math.fround(a0 * nx) + Math.fround(b0 * ny)) + Math.fround(c0 * nz));
    const ry = Math.fround(Math.fround(Math.fround(a1 * nx) + Math.fround(b1 * ny)) + Math.fround(c1 * nz));
    const rz = Math.fround(Math.fround(Math.fround(a2 * nx) + Math.fround(b2 * ny)) + Math.fround(c2 * nz));
    const l = Math.fround(Math.sqrt(Math.fround(Math.fround(Math.fround(rx * rx) + Math.fround(ry * ry)) + Math.fround(rz * rz))));
    const k = l > 0 ? Math.fround(sign / l) : 1;
    N[o] = rx * k; N[o + 1] = ry * k; N[o + 2] = rz * k;
  }
}

/** toWorldRange's parameters (module scratch, as NM). */
const WP = new Float64Array(WORLD_PARAMS);

/**
 * toWorld over the contiguous vertices [v0, v1) (no index array: a lattice's
 * selection is a few runs of consecutive vertices on the built-in and
 * synthetic meshes; `selectionRuns` finds them). The same arithmetic per
 * vertex, so the same bits. Measured (paper-workload forearm, 1,488 vertices,
 * a rotation W, /tmp probe, session 5 when it computed in float64): 10.0 ns a
 * vertex against 13.7 indexed. The WebAssembly kernel (kernels.c world_f32,
 * src/core/wasm/world.ts) does the same float32 arithmetic on worldParams'
 * numbers: the same bits again. Allocation-free.
 */
export function toWorldRange(W: Float64Array, v0: number, v1: number, srcP: Float32Array, srcN: Float32Array, P: Float32Array, N: Float32Array): void {
  toWorldRangeParams(WP, worldParams(W, WP), v0, v1, srcP, srcN, P, N);
}

/**
 * toWorldRange from worldParams' numbers M (22; `similar` its result): P =
 * W p, N = C n (renormalised with sign(det W) unless similar), in toWorld's
 * float32 arithmetic (M rounded to float32 first, as world.ts hands it to the
 * kernel). The JS reference of the WebAssembly kernel (its tests give it
 * crafted M too). Allocation-free.
 */
export function toWorldRangeParams(M: Float64Array, similar: boolean, v0: number, v1: number, srcP: Float32Array, srcN: Float32Array, P: Float32Array, N: Float32Array): void {
  const fr = Math.fround;
  const m0 = fr(M[0]), m1 = fr(M[1]), m2 = fr(M[2]), m4 = fr(M[3]), m5 = fr(M[4]), m6 = fr(M[5]);
  const m8 = fr(M[6]), m9 = fr(M[7]), m10 = fr(M[8]), m12 = fr(M[9]), m13 = fr(M[10]), m14 = fr(M[11]);
  const e = 3 * v1;
  for (let o = 3 * v0; o < e; o += 3) {
    const x = srcP[o], y = srcP[o + 1], z = srcP[o + 2];
    P[o] = Math.fround(Math.fround(Math.fround(m0 * x) + Math.fround(m4 * y)) + Math.fround(m8 * z)) + m12;
    P[o + 1] = Math.fround(Math.fround(Math.fround(m1 * x) + Math.fround(m5 * y)) + Math.fround(m9 * z)) + m13;
    P[o + 2] = Math.fround(Math.fround(Math.fround(m2 * x) + Math.fround(m6 * y)) + Math.fround(m10 * z)) + m14;
  }
  const a0 = fr(M[12]), a1 = fr(M[13]), a2 = fr(M[14]), b0 = fr(M[15]), b1 = fr(M[16]), b2 = fr(M[17]);
  const c0 = fr(M[18]), c1 = fr(M[19]), c2 = fr(M[20]), sign = M[21];
  if (similar) {
    for (let o = 3 * v0; o < e; o += 3) {
      const nx = srcN[o], ny = srcN[o + 1], nz = srcN[o + 2];
      N[o] = Math.fround(Math.fround(a0 * nx) + Math.fround(b0 * ny)) + Math.fround(c0 * nz);
      N[o + 1] = Math.fround(Math.fround(a1 * nx) + Math.fround(b1 * ny)) + Math.fround(c1 * nz);
      N[o + 2] = Math.fround(Math.fround(a2 * nx) + Math.fround(b2 * ny)) + Math.fround(c2 * nz);
    }
    return;
  }
  for (let o = 3 * v0; o < e; o += 3) {
    const nx = srcN[o], ny = srcN[o + 1], nz = srcN[o + 2];
    const rx = Math.fround(Math.fround(Math.fround(a0 * nx) + Math.fround(b0 * ny)) + Math.fround(c0 * nz));
    const ry = Math.fround(Math.fround(Math.fround(a1 * nx) + Math.fround(b1 * ny)) + Math.fround(c1 * nz));
    const rz = Math.fround(Math.fround(Math.fround(a2 * nx) + Math.fround(b2 * ny)) + Math.fround(c2 * nz));
    const l = Math.fround(Math.sqrt(Math.fround(Math.fround(Math.fround(rx * rx) + Math.fround(ry * ry)) + Math.fround(rz * rz))));
    const k = l > 0 ? Math.fround(sign / l) : 1;
    N[o] = rx * k; N[o + 1] = ry * k; N[o + 2] = rz * k;
  }
}

/** The runs of consecutive vertices of an ascending selection, as pairs [v0, v1) (2 numbers a run). */
export function selectionRuns(idx: Uint32Array): Uint32Array {
  const runs: number[] = [];
  for (let q = 0; q < idx.length; q++) {
    if (q > 0 && idx[q] === idx[q - 1] + 1) runs[runs.length - 1] = idx[q] + 1;
    else runs.push(idx[q], idx[q] + 1);
  }
  return Uint32Array.from(runs);
}
