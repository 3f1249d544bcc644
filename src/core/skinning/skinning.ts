/**
 * Linear blend skinning (LBS) of positions and normals, up to 8 influences per
 * vertex (glTF JOINTS_0 then JOINTS_1), and the weight normalisation applied on load.
 *
 * Design note
 * - Per vertex the skin matrices of its influences are blended first
 *   (M = sum_j w_j * S_j, 12 multiply-adds per influence, zero weights skipped),
 *   then M is applied once. This is the same cost as blending transformed
 *   positions, and it gives the one matrix the normal needs.
 * - Normals go through the cofactor matrix of M's 3x3 block (columns
 *   c1 x c2, c2 x c0, c0 x c1; it equals det(M) * M^-T), times sign(det), then
 *   are normalised: the normal stays perpendicular to the skinned tangent plane
 *   even under non-uniform scale, needs no matrix inverse, and stays finite
 *   for a singular M (it is then left as the input normal).
 * - Weights are used as they are (no division by their sum per vertex):
 *   `normalizeSkinWeights` makes them sum to 1 once, when the mesh is loaded.
 * - Cost, measured with a throwaway probe (Node 20, ESM, 100k vertices over
 *   100 bones, on the 2 shared cores under a load average of ~7, so an upper
 *   bound): 4 influences ~23 M verts/s positions only, ~19 M with normals;
 *   8 influences ~14 M either way.
 * - The WebAssembly SIMD kernel (kernel 'wasm', the default; src/core/wasm,
 *   docs/wasm.md) does the same per vertex in float32 with the matrix
 *   columns as vectors (a single-influence vertex from a per-run bone
 *   table, the same bits), and keeps the bind-space inputs in WebAssembly
 *   memory (see inputsChanged()): 3.0x this JS kernel at 4 influences with
 *   normals (2.0x in subset mode, a third of the vertices listed) in one
 *   `npm run bench -- --cpu --filter "skinning mesh=random"` run (session
 *   3); session 4: 3.5x on the built-in character (docs/wasm.md).
 *
 * Spaces: inputs are model (bind) space, `skinMatrices` (Skeleton.skinMatrices:
 * world * inverseBind, 16 per bone) map model space to world space, so outputs
 * are world space.
 */
import { ElasticFFDError } from '../errors.ts';
import { MAX_INFLUENCES } from '../model.ts';
import { KERNEL_CHOICES, wasmKernels, type KernelChoice } from '../wasm/runtime.ts';
import { WasmSkinRunner } from '../wasm/skinning.ts';

export interface SkinningOptions {
  /**
   * 'wasm' (default): the WebAssembly SIMD kernel (src/core/wasm, float32
   * arithmetic) where the engine has it, else the JS kernel; 'js': always the
   * JS kernel (float64 arithmetic).
   */
  kernel: KernelChoice;
}

export const SKINNING_DEFAULTS: Readonly<Required<SkinningOptions>> = Object.freeze({ kernel: 'wasm' });

/** A vertex whose weights sum to 1 within this is left as it is by normalizeSkinWeights (float32 rounding of 8 weights is ~5e-7). */
export const WEIGHT_SUM_TOLERANCE = 1e-6;

export interface NormalizeSkinWeightsResult {
  /** Vertices whose weights did not sum to 1 (beyond WEIGHT_SUM_TOLERANCE) and were rescaled: the warning count. */
  renormalized: number;
  /** Vertices whose weights were all 0: each was bound rigidly to the joint of its slot 0 (weight 1 there). */
  zeroWeight: number;
}

/**
 * Validates and normalises skin weights in place, 8 slots per vertex.
 * - Throws (naming `where`, the vertex and the slot) on a joint index outside
 *   0..boneCount-1 (every slot, used or not, as glTF requires), or a negative or
 *   non-finite weight. Validation covers the whole mesh before anything is
 *   changed, so a throw leaves the arrays untouched.
 * - Rescales each vertex whose weights sum to other than 1 so that they do.
 * - A vertex whose weights are all 0 is bound to nothing; it gets weight 1 on
 *   slot 0, so it moves rigidly with the joint of that slot (joint 0, the root,
 *   in a file that leaves it unset). Every skinning path (CPU, three.js, GPU)
 *   then agrees about it.
 */
export function normalizeSkinWeights(joints: Uint16Array, weights: Float32Array, boneCount: number, where = 'mesh'): NormalizeSkinWeightsResult {
  const S = MAX_INFLUENCES;
  if (!Number.isInteger(boneCount) || boneCount < 1) throw new ElasticFFDError(`${where}: boneCount`, `expected a positive integer, got ${boneCount}`);
  if (weights.length % S !== 0) throw new ElasticFFDError(`${where}.weights`, `expected ${S} values per vertex, got a length of ${weights.length}`);
  if (joints.length !== weights.length) throw new ElasticFFDError(`${where}.joints`, `expected ${weights.length} values (${S} per vertex, as weights), got ${joints.length}`);
  const n = weights.length / S;
  for (let v = 0; v < n; v++) {
    for (let s = 0; s < S; s++) {
      const j = joints[v * S + s], w = weights[v * S + s];
      if (j >= boneCount) throw new ElasticFFDError(`${where}.joints[${v}][${s}]`, `vertex ${v}, slot ${s}: expected a joint index 0..${boneCount - 1}, got ${j}`);
      if (!(w >= 0) || w === Infinity) throw new ElasticFFDError(`${where}.weights[${v}][${s}]`, `vertex ${v}, slot ${s}: expected a finite weight >= 0, got ${w}`);
    }
  }
  let renormalized = 0, zeroWeight = 0;
  for (let v = 0; v < n; v++) {
    const o = v * S;
    let sum = 0;
    for (let s = 0; s < S; s++) sum += weights[o + s];
    if (sum === 0) { weights[o] = 1; zeroWeight++; continue; }
    if (Math.abs(sum - 1) <= WEIGHT_SUM_TOLERANCE) continue;
    const inv = 1 / sum;
    for (let s = 0; s < S; s++) weights[o + s] *= inv;
    renormalized++;
  }
  return { renormalized, zeroWeight };
}

type View = Float32Array | Float64Array | Uint16Array;
function overlaps(a: View, b: View): boolean {
  return a.buffer === b.buffer && a.byteOffset < b.byteOffset + b.byteLength && b.byteOffset < a.byteOffset + a.byteLength;
}
function same(a: View, b: View): boolean {
  return a.buffer === b.buffer && a.byteOffset === b.byteOffset && a.byteLength === b.byteLength;
}

/**
 * Linear blend skinning job. Fill the fields, call `validate()` once (and
 * again whenever a buffer or `count` changes), then `run()` per frame.
 * Buffers are owned by the caller. `positionsOut` may be `positionsIn` itself
 * (in place), and `normalsOut` may be `normalsIn`; no other overlap is allowed.
 *
 * Subset mode: with `indices` set, run() skins only the listed vertices
 * (`indexCount` of them) and leaves every other output vertex untouched (for
 * a list from SkinDirtyTracker: only the vertices whose bones moved).
 *
 * Kernel 'wasm': validate() packs the used slots of joints and weights into
 * WebAssembly memory (as it already fixes `usedSlots`: call validate() again
 * after changing joints, weights, count or the bone count). The first run()
 * copies `positionsIn`/`normalsIn` (bind-space rest data) into WebAssembly
 * memory and later runs reuse that copy while the same arrays are set (a
 * different array, count or validate() makes a fresh copy): after writing new
 * values into the same input arrays, call `inputsChanged()`. A job in place
 * (positionsOut = positionsIn, or normalsOut = normalsIn) copies its inputs
 * every run. Per run: the matrices in, the results out. Before validate(),
 * or where WebAssembly SIMD is missing, run() uses the JS kernel (`lastPath`).
 */
export class SkinningJob {
  /** Model space to world space per bone, 16 each (Skeleton.skinMatrices). */
  skinMatrices: Float64Array | null = null;
  /** Model space positions, 3 per vertex (at least 3 * count). */
  positionsIn: Float32Array | null = null;
  /** Model space unit normals, 3 per vertex; optional (null with normalsOut null). */
  normalsIn: Float32Array | null = null;
  /** 8 bone indices per vertex. */
  joints: Uint16Array | null = null;
  /** 8 weights per vertex, summing to 1 (normalizeSkinWeights); zero slots are skipped. */
  weights: Float32Array | null = null;
  /** World space positions, 3 per vertex. */
  positionsOut: Float32Array | null = null;
  /** World space unit normals, 3 per vertex; optional. */
  normalsOut: Float32Array | null = null;
  /** Vertices of the mesh: 0 .. count-1 (all are skinned unless `indices` is set). */
  count = 0;
  /** Subset mode: skin only these vertices, the first `indexCount` (each < count, each at most once: in place a repeat would be skinned twice). */
  indices: Uint32Array | null = null;
  /** How many of `indices` to skin; -1 (default): all of them. */
  indexCount = -1;
  /**
   * Full runs on the 'wasm' kernel: the vertex ranges [skip[2i], skip[2i+1]), i < skipCount
   * (ascending, disjoint, within 0..count), are not skinned, and their outputs after run() are
   * unspecified: for a caller that overwrites them after the run (DeformJob: the vertices of
   * lattices whose kept results it writes to world space the same frame). Ignored in subset mode
   * and by the 'js' kernel (which skins them).
   */
  skip: Uint32Array | null = null;
  /** How many ranges of `skip` apply (0: none). */
  skipCount = 0;
  /**
   * Optional, with `skip` on the 'wasm' kernel: per range i, byte addresses in the WebAssembly
   * kernels' linear memory (skipTo[2i] positions, skipTo[2i+1] normals) where that range is
   * skinned instead of into positionsOut/normalsOut (vertex v of the range at
   * skipTo[2i] + 12 (v - skip[2i]), 3 float32; positionsOut/normalsOut there unspecified as for a
   * skipped range); 0: the range is not skinned. Only where the WebAssembly skinning ran
   * (lastPath 'wasm'): the JS kernels ignore it (and skip) and skin every vertex into the outputs.
   * For DeformJob: the vertices of the lattices whose FFD runs this frame go straight to their
   * FFD's input block (FFDJob.wasmInput), not to the outputs and back. Checked to lie in memory.
   */
  skipTo: Int32Array | null = null;
  /**
   * Optional, full runs on the 'wasm' kernel (DeformJob: a mesh whose static vertices are scattered):
   * in the vertex ranges [mask[2i], mask[2i+1]), i < maskCount (ascending, disjoint; meant to lie in
   * `skip` ranges, which the run over all vertices then leaves out), a vertex v is skinned only where
   * classSkin[vertexClass[v]] !== 0; the others keep the values their outputs hold (as in subset mode:
   * the caller's, DeformJob's last frame's, which it keeps the same numbers). `lastMasked` says whether
   * it ran; where it did not (subset mode, the 'js' kernel, the JS fallback) the ranges are skinned as
   * any other vertex, but in place (positionsIn === positionsOut) on 'wasm', where they are left out as
   * the skip ranges they lie in. Checked on each run that masks (not on the others: the 'js' kernel,
   * in place, subset mode), before any output is written: the ranges (O(maskCount)), vertexClass's
   * length, a classSkin entry for every class (vertexClass is copied into linear memory once: call
   * inputsChanged() after writing into it).
   */
  mask: Uint32Array | null = null;
  /** How many ranges of `mask` apply (0: none). */
  maskCount = 0;
  /** Per vertex (at least up to the last masked one): its class, an index into classSkin (read when copied: see `mask`). */
  vertexClass: Uint16Array | null = null;
  /** Per class, read each run: 1 skin its masked vertices, 0 leave their outputs as they are. */
  classSkin: Uint8Array | null = null;
  /** Output of run(): true when the masked ranges were skinned by class (see `mask`). */
  lastMasked = false;
  /** 'wasm' or 'js' (SkinningOptions.kernel). */
  kernel: KernelChoice;
  /** Output of run(): the kernel that ran. */
  lastPath: 'js' | 'wasm' | null = null;
  private wasm: WasmSkinRunner | null = null;

  constructor(options: Partial<SkinningOptions> = {}) {
    this.kernel = options.kernel ?? SKINNING_DEFAULTS.kernel;
  }

  /**
   * Throws ElasticFFDError naming the field (and vertex/slot) at fault: missing
   * or short buffers, bad overlap, non-finite skin matrices, joint indices out
   * of range or negative/non-finite weights. O(count).
   */
  validate(): void {
    const W = 'SkinningJob';
    const { skinMatrices: M, positionsIn: P, positionsOut: PO, normalsIn: N, normalsOut: NO, joints: J, weights: Wt, count } = this;
    if (!Number.isInteger(count) || count < 0) throw new ElasticFFDError(`${W}.count`, `expected an integer >= 0, got ${count}`);
    if (!M || M.length === 0 || M.length % 16 !== 0) throw new ElasticFFDError(`${W}.skinMatrices`, `expected 16 values per bone, got ${M ? `a length of ${M.length}` : 'null'}`);
    for (let i = 0; i < M.length; i++) {
      if (!Number.isFinite(M[i])) throw new ElasticFFDError(`${W}.skinMatrices[${i >> 4}][${i & 15}]`, `bone ${i >> 4}: expected a finite number, got ${M[i]}`);
    }
    const len = (field: string, a: View | null, per: number): void => {
      if (!a) throw new ElasticFFDError(`${W}.${field}`, `expected an array of ${per} values per vertex, got null`);
      if (a.length < per * count) throw new ElasticFFDError(`${W}.${field}`, `expected at least ${per * count} values (${per} per vertex for ${count} vertices), got ${a.length}`);
    };
    len('positionsIn', P, 3); len('positionsOut', PO, 3);
    len('joints', J, MAX_INFLUENCES); len('weights', Wt, MAX_INFLUENCES);
    if ((N === null) !== (NO === null)) throw new ElasticFFDError(`${W}.${N ? 'normalsOut' : 'normalsIn'}`, 'normalsIn and normalsOut go together: give both or neither');
    if (N && NO) { len('normalsIn', N, 3); len('normalsOut', NO, 3); }
    const p = P!, po = PO!;
    if (overlaps(po, p) && !same(po, p)) throw new ElasticFFDError(`${W}.positionsOut`, 'overlaps positionsIn without being the same array');
    if (N && NO) {
      if (overlaps(NO, N) && !same(NO, N)) throw new ElasticFFDError(`${W}.normalsOut`, 'overlaps normalsIn without being the same array');
      if (overlaps(NO, p) || overlaps(NO, po)) throw new ElasticFFDError(`${W}.normalsOut`, 'overlaps a positions array');
      if (overlaps(po, N)) throw new ElasticFFDError(`${W}.positionsOut`, 'overlaps normalsIn');
    }
    const bones = M.length / 16, j = J!, w = Wt!;
    let used = 0;
    for (let v = 0; v < count; v++) {
      for (let s = 0; s < MAX_INFLUENCES; s++) {
        const k = v * MAX_INFLUENCES + s;
        if (!(w[k] >= 0) || w[k] === Infinity) throw new ElasticFFDError(`${W}.weights[${v}][${s}]`, `vertex ${v}, slot ${s}: expected a finite weight >= 0, got ${w[k]}`);
        if (w[k] > 0 && j[k] >= bones) throw new ElasticFFDError(`${W}.joints[${v}][${s}]`, `vertex ${v}, slot ${s}: expected a joint index 0..${bones - 1}, got ${j[k]}`);
        if (w[k] > 0 && s >= used) used = s + 1;
      }
    }
    this.usedSlots = used;
    this.checkIndices();
    if (!KERNEL_CHOICES.includes(this.kernel)) throw new ElasticFFDError(`${W}.kernel`, `expected 'wasm' or 'js', got ${JSON.stringify(this.kernel)}`);
    const wk = this.kernel === 'wasm' && bones < 65535 ? wasmKernels() : null;
    if (wk !== null) {
      if (this.wasm === null) this.wasm = new WasmSkinRunner();
      this.wasm.pack(wk, this, j, w, count, used, bones);
    }
  }

  /**
   * Tell the job that the values in `positionsIn`/`normalsIn` changed (same
   * arrays, written in place): the 'wasm' kernel's copy of them is made again
   * at the next run(). Not needed after assigning other arrays, changing
   * `count` or calling validate(); nor for the 'js' kernel (harmless).
   */
  inputsChanged(): void {
    this.wasm?.inputsChanged();
  }

  /** The ranges of `skip` that apply (checked: ascending, disjoint, within 0..count). O(skipCount). */
  private checkSkip(): number {
    const r = this.skip, n = this.skipCount;
    if (n === 0) return 0;
    if (!(r instanceof Uint32Array) || !Number.isInteger(n) || n < 0 || 2 * n > r.length) throw new ElasticFFDError('SkinningJob.skipCount', `expected 0 or an integer up to skip.length / 2 with skip a Uint32Array, got ${n}`);
    let end = 0;
    for (let i = 0; i < n; i++) {
      const a = r[2 * i], b = r[2 * i + 1];
      if (!(a >= end && b >= a && b <= this.count)) throw new ElasticFFDError(`SkinningJob.skip[${2 * i}]`, `expected ascending disjoint ranges within 0..${this.count}, got [${a}, ${b}) after ${end}`);
      end = b;
    }
    return n;
  }

  /** skipTo for the first n ranges (checked: integers, 4-byte aligned, each range's block within the memory's `bytes`). O(n). */
  private checkSkipTo(n: number, bytes: number, normals: boolean): Int32Array {
    const t = this.skipTo as Int32Array, r = this.skip as Uint32Array;
    if (!(t instanceof Int32Array) || t.length < 2 * n) throw new ElasticFFDError('SkinningJob.skipTo', `expected null or an Int32Array of at least 2 skipCount (${2 * n}) addresses`);
    for (let i = 0; i < n; i++) {
      const len = 12 * (r[2 * i + 1] - r[2 * i]);
      for (let c = 0; c < (normals ? 2 : 1); c++) {
        const p = t[2 * i + c];
        if (p !== 0 && !(p > 0 && (p & 3) === 0 && p + len <= bytes)) throw new ElasticFFDError(`SkinningJob.skipTo[${2 * i + c}]`, `expected 0 or a 4-byte aligned address whose ${len} bytes lie in linear memory (${bytes} bytes), got ${p}`);
      }
      if (normals && (t[2 * i] === 0) !== (t[2 * i + 1] === 0)) throw new ElasticFFDError(`SkinningJob.skipTo[${2 * i}]`, 'expected both addresses of a range (positions, normals) or neither');
    }
    return t;
  }

  private checkIndices(): number {
    const idx = this.indices;
    if (idx === null) return this.count;
    if (!(idx instanceof Uint32Array)) throw new ElasticFFDError('SkinningJob.indices', 'expected a Uint32Array or null');
    const n = this.indexCount < 0 ? idx.length : this.indexCount;
    if (!Number.isInteger(n) || n > idx.length) throw new ElasticFFDError('SkinningJob.indexCount', `expected -1 or an integer from 0 to indices.length (${idx.length}), got ${this.indexCount}`);
    return n;
  }

  /**
   * Slots 0..usedSlots-1 are the only ones with a weight in any vertex (set by
   * validate(); 8 until then). run() reads no further: a mesh with 2
   * influences per vertex skins ~1.5x faster than scanning all 8 slots
   * (measured on the built-in character). Call validate() again after
   * changing joints or weights.
   */
  usedSlots = MAX_INFLUENCES;

  /**
   * Skins vertices 0..count-1 (or the listed ones). Allocates nothing. Trusts
   * `validate()` for the joint indices and weights; checks that the buffers
   * are there and each listed index is < count. A vertex whose weights are
   * all zero (un-normalised data) is copied unchanged.
   */
  run(): void {
    const M = this.skinMatrices, P = this.positionsIn, PO = this.positionsOut, J = this.joints, Wt = this.weights;
    const N = this.normalsIn, NO = this.normalsOut, count = this.count;
    if (!M || !P || !PO || !J || !Wt) throw new ElasticFFDError('SkinningJob', 'skinMatrices, positionsIn, positionsOut, joints and weights must be set (call validate() first)');
    if (P.length < 3 * count || PO.length < 3 * count || J.length < 8 * count || Wt.length < 8 * count) throw new ElasticFFDError('SkinningJob.count', `buffers are shorter than count ${count} needs (call validate())`);
    const doNormals = N !== null && NO !== null;
    if (doNormals && (N.length < 3 * count || NO.length < 3 * count)) throw new ElasticFFDError('SkinningJob.count', `normal buffers are shorter than count ${count} needs (call validate())`);
    const n = this.checkIndices();
    const idx = this.indices;
    if (this.kernel === 'wasm' && this.wasm !== null) {
      const wk = wasmKernels();
      if (wk !== null && this.wasm.packedFor(wk, count, M.length / 16)) {
        const sk = idx === null ? this.checkSkip() : 0;
        const to = sk > 0 && this.skipTo !== null ? this.checkSkipTo(sk, wk.memoryBytes, doNormals) : null;
        const mk = idx === null && this.mask !== null ? this.maskCount : 0;
        this.wasm.run(wk, M, P, PO, doNormals ? N : null, doNormals ? NO : null, count, idx, n, this.skip, sk, to, this.mask, mk, this.vertexClass, this.classSkin);
        this.lastMasked = this.wasm.lastMasked;
        this.lastPath = 'wasm';
        return;
      }
    }
    this.lastPath = 'js';
    this.lastMasked = false;
    const slots = this.usedSlots;
    const processed = idx === null ? count : n;
    for (let q = 0; q < processed; q++) {
      const v = idx === null ? q : idx[q];
      if (!(v < count)) throw new ElasticFFDError(`SkinningJob.indices[${q}]`, `expected a vertex index 0..${count - 1}, got ${v}`);
      const o8 = 8 * v, o3 = 3 * v;
      let m0 = 0, m1 = 0, m2 = 0, m4 = 0, m5 = 0, m6 = 0, m8 = 0, m9 = 0, m10 = 0, m12 = 0, m13 = 0, m14 = 0;
      let any = false;
      for (let s = 0; s < slots; s++) {
        const w = Wt[o8 + s];
        if (w === 0) continue;
        any = true;
        const b = 16 * J[o8 + s];
        m0 += w * M[b]; m1 += w * M[b + 1]; m2 += w * M[b + 2];
        m4 += w * M[b + 4]; m5 += w * M[b + 5]; m6 += w * M[b + 6];
        m8 += w * M[b + 8]; m9 += w * M[b + 9]; m10 += w * M[b + 10];
        m12 += w * M[b + 12]; m13 += w * M[b + 13]; m14 += w * M[b + 14];
      }
      const x = P[o3], y = P[o3 + 1], z = P[o3 + 2];
      if (!any) {
        PO[o3] = x; PO[o3 + 1] = y; PO[o3 + 2] = z;
        if (doNormals) { NO[o3] = N[o3]; NO[o3 + 1] = N[o3 + 1]; NO[o3 + 2] = N[o3 + 2]; }
        continue;
      }
      PO[o3] = m0 * x + m4 * y + m8 * z + m12;
      PO[o3 + 1] = m1 * x + m5 * y + m9 * z + m13;
      PO[o3 + 2] = m2 * x + m6 * y + m10 * z + m14;
      if (doNormals) {
        const nx = N[o3], ny = N[o3 + 1], nz = N[o3 + 2];
        // cofactor columns: c1 x c2, c2 x c0, c0 x c1 (c0 = m0..m2, c1 = m4..m6, c2 = m8..m10)
        const a0 = m5 * m10 - m6 * m9, a1 = m6 * m8 - m4 * m10, a2 = m4 * m9 - m5 * m8;
        const b0 = m9 * m2 - m10 * m1, b1 = m10 * m0 - m8 * m2, b2 = m8 * m1 - m9 * m0;
        const c0 = m1 * m6 - m2 * m5, c1 = m2 * m4 - m0 * m6, c2 = m0 * m5 - m1 * m4;
        const det = m0 * a0 + m1 * a1 + m2 * a2;
        let rx = a0 * nx + b0 * ny + c0 * nz;
        let ry = a1 * nx + b1 * ny + c1 * nz;
        let rz = a2 * nx + b2 * ny + c2 * nz;
        const l = Math.sqrt(rx * rx + ry * ry + rz * rz);
        if (l > 0 && det !== 0) {
          const k = (det < 0 ? -1 : 1) / l;
          rx *= k; ry *= k; rz *= k;
        } else { rx = nx; ry = ny; rz = nz; }
        NO[o3] = rx; NO[o3 + 1] = ry; NO[o3 + 2] = rz;
      }
    }
  }
}
