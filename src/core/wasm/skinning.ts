/**
 * SkinningJob's WebAssembly path (kernels.c skin_f32, skin_f32_blocks, skin_prep).
 * - pack(): once, at SkinningJob.validate(): the used slots of joints and
 *   weights go into a block of linear memory owned by the job (after room
 *   for the bones' float32 matrices and an identity: u16 joints, f32
 *   weights, `slots` per vertex, then one u8 kind per vertex). A
 *   zero-weight slot points at an extra identity matrix after the bones (so
 *   the kernel needs no branch and never reads a joint index that validate()
 *   did not check); a vertex with no weight at all gets weight 1 on that
 *   identity (it stays where it is, as in the JS kernel). A vertex with one
 *   nonzero weight, exactly 1 (67% of the built-in rig's), is kind 1 with its
 *   joint moved into slot 0: the kernel reads its bone's entry of a per-run
 *   table (skin_prep: the matrix as the blend makes it, its cofactor columns,
 *   det) instead of blending; the same bits (kernels.c design note).
 * - The bind-space inputs (positionsIn, normalsIn) are copied into linear
 *   memory once (resident(): on the first run, again when the arrays or the
 *   count change, after validate() or SkinningJob.inputsChanged()), so a
 *   frame copies only the matrices in and the outputs out. Not for a job in
 *   place (its inputs are last frame's outputs): those are copied each run.
 *   Cost: 24 bytes of linear memory a vertex (with normals) per job.
 * - run(): per frame: the skin matrices the vertices read (float64 ->
 *   float32) into the packed block (its identity and the unread bones' zeros
 *   written once, by pack()), the table (scratch) where there are single
 *   vertices, the kernel, the outputs back: all vertices in chunks of
 *   SKIN_CHUNK (runAll: each chunk's outputs copied out while in cache);
 *   listed vertices (subset mode) by the blocks that hold them (runBlocks:
 *   memcpy of 256-vertex output blocks, skin_f32_blocks), or, for a sparse
 *   list, by JS loops (compact). Allocation-free once the cached views exist
 *   (per chunk, per block: created the first time one is touched).
 */
import { ElasticFFDError } from '../errors.ts';
import { ViewSlots, type WasmKernels } from './runtime.ts';

const align16 = (b: number): number => (b + 15) & ~15;

/** A cached `subarray(0, len)` of a caller's array (rebuilt when the array or the length changes). */
class HeadView {
  private src: Float32Array | null = null;
  private len = -1;
  private view: Float32Array | null = null;
  get(a: Float32Array, len: number): Float32Array {
    if (a.length === len) return a;
    if (a !== this.src || len !== this.len || this.view === null) { this.view = a.subarray(0, len); this.src = a; this.len = len; }
    return this.view;
  }
}

const MEM_VIEWS = 64;
/**
 * Views of linear memory keyed by (byte offset from a base, length), up to MEM_VIEWS of them: for copies whose
 * ranges come from a small set that recurs from frame to frame (runAll's gaps between skipped ranges, from its
 * chunk's output in scratch: a few configurations, one per set of kept lattices), so that going back to an
 * earlier one makes no view. A range not among them once MEM_VIEWS are kept is copied by a loop, making no view
 * (a mesh whose kept lattices are many runs has more gaps than that each frame: dropping the views and making
 * them again allocated ~290 B a frame with 100 skipped ranges of a 1,000-vertex mesh,
 * test/core/wasm/allocation.test.ts). All are dropped when the memory grew (its old buffer's views are
 * detached) or the base moved (the scratch region grew: the kept views would never be asked for again).
 */
class MemViews {
  private buffer: ArrayBuffer | null = null;
  private base = -1;
  private readonly off = new Int32Array(MEM_VIEWS);
  private readonly len = new Int32Array(MEM_VIEWS);
  private readonly views: (Float32Array | null)[] = new Array<Float32Array | null>(MEM_VIEWS).fill(null);
  private n = 0;
  /** dst[at .. at + len) = the `len` float32 at byte address base + off. */
  copyTo(k: WasmKernels, base: number, off: number, len: number, dst: Float32Array, at: number): void {
    const b = k.exports.memory.buffer;
    if (b !== this.buffer || base !== this.base) { this.buffer = b; this.base = base; this.n = 0; }
    for (let i = 0; i < this.n; i++) if (this.off[i] === off && this.len[i] === len) { dst.set(this.views[i] as Float32Array, at); return; }
    if (this.n < MEM_VIEWS) {
      const v = new Float32Array(b, base + off, len), i = this.n++;
      this.off[i] = off; this.len[i] = len; this.views[i] = v;
      dst.set(v, at);
      return;
    }
    const F = k.f32, s = (base + off) >> 2;
    for (let i = 0; i < len; i++) dst[at + i] = F[s + i];
  }
}
/** Subset mode: vertex blocks of 2^BLOCK_SHIFT vertices (3 KB of positions; measured 256 ~ 128 > 512 > 1024 a block: 31.7, 32.0, 29-31, 27 M verts/s). */
const BLOCK_SHIFT = 8, BLOCK = 1 << BLOCK_SHIFT;
/** Vertices per chunk of a run over all vertices (written to scratch and copied out while in cache). */
export const SKIN_CHUNK = 8192;
/** Blocks are copied while their vertices are at most this many times the listed ones (else the JS gather). */
const BLOCK_RATIO = 4;

export class WasmSkinRunner {
  /** The packed joints/weights block (0: none), its kernels instance and what it was packed for. */
  private readonly cell = { ptr: 0 };
  private owner: WasmKernels | null = null;
  /** The float32 matrices (packedBones, then the identity), in the packed block: only the usedBones' are written per run. */
  private mPtr = 0;
  /** The bones some packed vertex has a weight on, ascending (the only matrices the kernels read). */
  private usedBones = new Int32Array(0);
  private jPtr = 0;
  private wPtr = 0;
  /** kind per vertex (u8): 1 single influence of weight 1 (its joint in slot 0) */
  private kPtr = 0;
  private singles = 0;
  /** The resident bind-space inputs (positions, then normals at resStride bytes) and what they are a copy of. */
  private readonly res = { ptr: 0 };
  private resBytes = 0;
  private resStride = 0;
  private resPin: Float32Array | null = null;
  private resNin: Float32Array | null = null;
  private resCount = -1;
  packedCount = -1;
  packedSlots = 0;
  packedBones = 0;
  private readonly pinHead = new HeadView();
  private readonly ninHead = new HeadView();
  // subset mode, blocks: per block a stamp (touched this run), its slot; the touched blocks in order
  private mark = new Uint32Array(0);
  private slotOf = new Int32Array(0);
  private blocks = new Int32Array(0);
  private stamp = 0;
  private readonly pinB = new ViewSlots();
  private readonly ninB = new ViewSlots();
  private readonly poutB = new ViewSlots();
  private readonly noutB = new ViewSlots();
  private readonly posMemB = new ViewSlots();
  // all vertices, per chunk: the caller's inputs (in place), the scratch outputs (full chunk: 0, the short last one: 1)
  private readonly pinC = new ViewSlots();
  private readonly ninC = new ViewSlots();
  private readonly posMemC = new ViewSlots();
  private readonly nrmMemC = new ViewSlots();
  private readonly nrmMemB = new ViewSlots();
  // all vertices with skipped ranges: the gaps' outputs (scratch) and the caller's arrays' views of them
  private readonly posGap = new MemViews();
  private readonly nrmGap = new MemViews();
  /** Vertices per chunk of a run over all vertices (SKIN_CHUNK; tests and A/B scripts may change it). */
  chunk = SKIN_CHUNK;
  /** Output of run(): 'all', 'blocks' or 'gather' (tests, bench). */
  lastMode: 'all' | 'blocks' | 'gather' = 'all';

  /** Packs slots 0..slots-1 of `count` vertices. `holder` frees the blocks when collected. */
  pack(k: WasmKernels, holder: object, joints: Uint16Array, weights: Float32Array, count: number, slots: number, bones: number): void {
    const S = Math.max(1, slots);
    const bytesM = (bones + 1) * 64, bytesJ = align16(count * S * 2 + 16), bytesW = align16(count * S * 4 + 16), bytesK = align16(count + 16);
    if (this.cell.ptr !== 0 && this.owner === k) k.free(this.cell.ptr);
    if (this.res.ptr !== 0 && this.owner === k) k.free(this.res.ptr);
    this.res.ptr = 0; this.resPin = null; this.resNin = null;
    if (this.owner !== k) { k.freeWith(holder, this.cell); k.freeWith(holder, this.res); }
    this.cell.ptr = k.alloc(bytesM + bytesJ + bytesW + bytesK);
    if (this.cls.ptr !== 0 && this.owner === k) k.free(this.cls.ptr);
    if (this.owner !== k) k.freeWith(holder, this.cls);
    this.cls.ptr = 0; this.clsSrc = null; // (copied again at the next masked run)
    this.owner = k;
    this.mPtr = this.cell.ptr; this.jPtr = this.mPtr + bytesM; this.wPtr = this.jPtr + bytesJ; this.kPtr = this.wPtr + bytesW;
    const U = k.u16, F = k.f32, K = k.u8;
    // the matrices: zeros (bones no vertex reads), the identity after the bones (zero-weight slots point at it)
    const fm = this.mPtr >> 2;
    F.fill(0, fm, fm + bones * 16);
    for (let i = 0; i < 16; i++) F[fm + bones * 16 + i] = (i % 5 === 0) ? 1 : 0;
    const usedBone = new Uint8Array(bones);
    const jo = this.jPtr >> 1, wo = this.wPtr >> 2, ko = this.kPtr;
    let singles = 0;
    for (let v = 0; v < count; v++) {
      let used = 0, one = -1;
      for (let s = 0; s < S; s++) {
        const w = s < slots ? weights[v * 8 + s] : 0;
        const d = v * S + s;
        if (w > 0) { U[jo + d] = joints[v * 8 + s]; F[wo + d] = w; used++; if (w === 1) one = s; usedBone[joints[v * 8 + s]] = 1; } else { U[jo + d] = bones; F[wo + d] = 0; }
      }
      if (used === 0) { F[wo + v * S] = 1; one = 0; used = 1; } // slot 0 already points at the identity
      // single influence of weight 1: its joint into slot 0 (the blend's result is the same bits; kernels.c skin_prep)
      if (used === 1 && one >= 0) {
        const j = U[jo + v * S + one];
        U[jo + v * S + one] = bones; F[wo + v * S + one] = 0;
        U[jo + v * S] = j; F[wo + v * S] = 1;
        K[ko + v] = 1; singles++;
      } else K[ko + v] = 0;
    }
    this.packedCount = count; this.packedSlots = S; this.packedBones = bones; this.singles = singles;
    const ub: number[] = [];
    for (let b = 0; b < bones; b++) if (usedBone[b] !== 0) ub.push(b);
    this.usedBones = Int32Array.from(ub);
  }

  /** Forget the resident copy of the bind-space inputs (the next run copies them again). */
  inputsChanged(): void { this.resPin = null; this.resNin = null; this.clsSrc = null; }

  /**
   * The resident copy of pin (and nin) in linear memory, made on first use
   * and kept while the same arrays (and count) come back: bind-space rest
   * data, constant for a job (SkinningJob.inputsChanged() after writing into
   * them). 0 where the job runs in place (its inputs are last frame's outputs).
   */
  private resident(k: WasmKernels, pin: Float32Array, pout: Float32Array, nin: Float32Array | null, nout: Float32Array | null, count: number): number {
    if (pin === pout || (nin !== null && nin === nout)) return 0;
    if (this.res.ptr !== 0 && this.resPin === pin && this.resNin === nin && this.resCount === count) return this.res.ptr;
    const bytesV = align16(count * 12 + 16);
    const need = bytesV * (nin !== null ? 2 : 1);
    if (this.res.ptr === 0 || this.resBytes < need) {
      if (this.res.ptr !== 0) k.free(this.res.ptr);
      this.res.ptr = k.alloc(need); this.resBytes = need;
    }
    const F = k.f32;
    F.set(this.pinHead.get(pin, 3 * count), this.res.ptr >> 2);
    if (nin !== null) F.set(this.ninHead.get(nin, 3 * count), (this.res.ptr + bytesV) >> 2);
    this.resPin = pin; this.resNin = nin; this.resCount = count; this.resStride = bytesV;
    return this.res.ptr;
  }

  /**
   * The matrices the packed vertices read (usedBones, float64 -> float32) into the packed block at mPtr (the
   * others stay zero, the identity after them was written by pack()); the single-influence table at pT where
   * worth it (returns pT or 0). Before (session 6) every bone's matrix and the identity went into the scratch
   * region each run: the deform step's palette is 4 blocks of 19 bones of which its vertices read 28.
   */
  private matrices(k: WasmKernels, mats: Float64Array, pT: number, processed: number): number {
    const F = k.f32, bones = this.packedBones, ub = this.usedBones;
    const fm = this.mPtr >> 2;
    for (let q = 0; q < ub.length; q++) {
      const o = 16 * ub[q];
      for (let i = 0; i < 16; i++) F[fm + o + i] = mats[o + i];
    }
    // the table costs about one blended vertex per matrix
    if (this.singles === 0 || processed < bones + 1) return 0;
    k.exports.skin_prep(this.mPtr, bones + 1, pT);
    return pT;
  }

  /**
   * Skins `count` vertices, or the first `n` of `idx` (each < count; checked).
   * Arrays as SkinningJob's; `mats` 16 per bone (packedBones of them).
   */
  run(
    k: WasmKernels, mats: Float64Array, pin: Float32Array, pout: Float32Array, nin: Float32Array | null, nout: Float32Array | null,
    count: number, idx: Uint32Array | null, n: number, skip: Uint32Array | null = null, skipCount = 0,
    skipTo: Int32Array | null = null, mask: Uint32Array | null = null, maskCount = 0, cls: Uint16Array | null = null,
    skinCls: Uint8Array | null = null,
  ): void {
    this.lastMasked = false;
    const processed = idx !== null ? n : count;
    if (processed === 0) return;
    const bones = this.packedBones;
    const normals = nin !== null && nout !== null;
    const res = this.resident(k, pin, pout, normals ? nin : null, normals ? nout : null, count);
    if (idx !== null && this.runBlocks(k, mats, pin, pout, nin, nout, count, idx, processed, normals, res)) return;
    if (idx === null) {
      // the mask checked (and the classes copied) before any output is written: a bad one throws with the outputs as they were
      const masked = maskCount > 0 && res !== 0 && cls !== null && skinCls !== null && this.prepareMask(k, count, mask as Uint32Array, maskCount, cls, skinCls);
      this.runAll(k, mats, pin, pout, nin, nout, count, normals, res, skip, skipCount, skipTo);
      // (after runAll: its skin_prep table is still in the scratch region, which runMasked extends)
      if (masked) this.runMasked(k, pout, nout, normals, res, mask as Uint32Array, maskCount);
      return;
    }
    // a sparse list: joints/weights by vertex number, inputs resident (by vertex number) or gathered here (compact), outputs compact
    this.lastMode = 'gather';
    const list = idx as Uint32Array;
    const bytesT = (bones + 1) * 128, bytesV = align16(processed * 12 + 16), bytesI = align16(processed * 4);
    const base = k.scratch(bytesT + bytesV * (res !== 0 ? 1 : 2) * (normals ? 2 : 1) + bytesI);
    const pM = this.mPtr, pT = base, pPout = pT + bytesT;
    const pNout = normals ? pPout + bytesV : 0;
    let at = pPout + bytesV * (normals ? 2 : 1);
    const pPin = res !== 0 ? res : at;
    if (res === 0) at += bytesV;
    const pNin = !normals ? 0 : res !== 0 ? res + this.resStride : at;
    if (res === 0 && normals) at += bytesV;
    const pIdx = at;
    const table = this.matrices(k, mats, pT, processed);
    const F = k.f32, U32 = k.u32;
    const fp = pPin >> 2, fn = pNin >> 2, ui = pIdx >> 2;
    const ni = nin as Float32Array;
    for (let q = 0; q < processed; q++) {
      const v = list[q];
      if (!(v < count)) throw new ElasticFFDError(`SkinningJob.indices[${q}]`, `expected a vertex index 0..${count - 1}, got ${v}`);
      U32[ui + q] = v;
      if (res === 0) {
        const s = v * 3, d = q * 3;
        F[fp + d] = pin[s]; F[fp + d + 1] = pin[s + 1]; F[fp + d + 2] = pin[s + 2];
        if (normals) { F[fn + d] = ni[s]; F[fn + d + 1] = ni[s + 1]; F[fn + d + 2] = ni[s + 2]; }
      }
    }
    k.exports.skin_f32(this.packedSlots, pM, this.jPtr, this.wPtr, pPin, pPout, pNin, pNout, pIdx, processed, table, this.kPtr, res !== 0 ? 1 : 0);
    const G = k.f32;
    const go = pPout >> 2, gn = pNout >> 2;
    const no = nout as Float32Array;
    for (let q = 0; q < processed; q++) {
      const d = list[q] * 3, s = q * 3;
      pout[d] = G[go + s]; pout[d + 1] = G[go + s + 1]; pout[d + 2] = G[go + s + 2];
      if (normals) { no[d] = G[gn + s]; no[d + 1] = G[gn + s + 1]; no[d + 2] = G[gn + s + 2]; }
    }
  }

  /**
   * All vertices, in chunks of `chunk` vertices (SKIN_CHUNK): each chunk's
   * outputs are written to the scratch region and copied out while they are
   * still in cache (the inputs read from the resident copy, or copied in per
   * chunk for a job in place). Measured against one pass over the whole mesh
   * (docs/wasm.md, "Skinning"): see the design note there. The `skip` ranges
   * (SkinningJob.skip) are left out of each chunk's kernel calls and its
   * copies out: each gap between them is copied (through views kept per
   * range, MemViews), the skipped vertices' outputs stay as they were (the
   * caller overwrites them; a chunk wholly in skip ranges copies nothing).
   * Copying the chunk whole instead (one cached view) copied the paper
   * workload's 5,802 vertices a frame for 2,761 skinned (session 6). Where
   * `skipTo` gives a range addresses, its vertices are skinned there (the
   * same kernel call as for the outputs, writing that block instead of the
   * scratch).
   */
  private runAll(
    k: WasmKernels, mats: Float64Array, pin: Float32Array, pout: Float32Array, nin: Float32Array | null, nout: Float32Array | null,
    count: number, normals: boolean, res: number, skip: Uint32Array | null, skipCount: number, skipTo: Int32Array | null,
  ): void {
    this.lastMode = 'all';
    const bones = this.packedBones, C = Math.min(this.chunk, count);
    const bytesT = (bones + 1) * 128, bytesV = align16(C * 12 + 16);
    const base = k.scratch(bytesT + bytesV * (res !== 0 ? 1 : 2) * (normals ? 2 : 1));
    const pM = this.mPtr, pT = base, pPout = pT + bytesT;
    const pNout = normals ? pPout + bytesV : 0;
    const at = pPout + bytesV * (normals ? 2 : 1);
    const table = this.matrices(k, mats, pT, count);
    this.allTable = table; this.allFree = pPout; this.allFreeN = normals ? pNout : 0;
    const S = this.packedSlots, ex = k.exports;
    let r = 0; // the first skip range that ends after this chunk's start
    for (let c = 0, start = 0; start < count; c++, start += C) {
      const len = Math.min(C, count - start), key = len === C ? 0 : 1;
      let pPin: number, pNin = 0;
      if (res !== 0) {
        pPin = res + 12 * start;
        if (normals) pNin = res + this.resStride + 12 * start;
      } else {
        pPin = at; pNin = normals ? at + bytesV : 0;
        const F = k.f32;
        F.set(this.pinC.sub(c, pin, 3 * start, 3 * len), pPin >> 2);
        if (normals) F.set(this.ninC.sub(c, nin as Float32Array, 3 * start, 3 * len), pNin >> 2);
      }
      if (skipCount === 0) {
        ex.skin_f32(S, pM, this.jPtr + 2 * S * start, this.wPtr + 4 * S * start, pPin, pPout, pNin, pNout, 0, len, table, this.kPtr + start, 0);
        pout.set(this.posMemC.mem(key, k, pPout, 3 * len), 3 * start);
        if (normals) (nout as Float32Array).set(this.nrmMemC.mem(key, k, pNout, 3 * len), 3 * start);
      } else {
        // the gaps between the skipped ranges that meet [start, end), each skinned and copied out (the skipped
        // vertices' outputs are left as they were); the ranges' parts here with addresses (skipTo) there
        const end = start + len, sk = skip as Uint32Array;
        while (r < skipCount && sk[2 * r + 1] <= start) r++;
        let a = start;
        for (let q = r; a < end; q++) {
          const s0 = q < skipCount ? Math.min(sk[2 * q], end) : end;
          if (s0 > a) {
            const o = 12 * (a - start);
            ex.skin_f32(S, pM, this.jPtr + 2 * S * a, this.wPtr + 4 * S * a, pPin + o, pPout + o, normals ? pNin + o : 0, normals ? pNout + o : 0, 0, s0 - a, table, this.kPtr + a, 0);
            this.posGap.copyTo(k, pPout, o, 3 * (s0 - a), pout, 3 * a);
            if (normals) this.nrmGap.copyTo(k, pNout, o, 3 * (s0 - a), nout as Float32Array, 3 * a);
          }
          if (q >= skipCount) break;
          const lo = Math.max(sk[2 * q], start), hi = Math.min(sk[2 * q + 1], end);
          if (skipTo !== null && skipTo[2 * q] !== 0 && hi > lo) {
            const o = 12 * (lo - start), d = 12 * (lo - sk[2 * q]);
            ex.skin_f32(S, pM, this.jPtr + 2 * S * lo, this.wPtr + 4 * S * lo, pPin + o, skipTo[2 * q] + d, normals ? pNin + o : 0, normals ? skipTo[2 * q + 1] + d : 0, 0, hi - lo, table, this.kPtr + lo, 0);
          }
          a = Math.max(a, sk[2 * q + 1]);
        }
      }
    }
  }

  /** runAll's skin_prep table (0: none) and its chunk outputs' scratch address (runMasked reuses both). */
  private allTable = 0;
  private allFree = 0;
  private allFreeN = 0;
  /** SkinningJob.vertexClass in linear memory (u16 a vertex), then room for classSkin (a byte a class); what it is a copy of. */
  private readonly cls = { ptr: 0 };
  private clsSrc: Uint16Array | null = null;
  private clsLen = 0;
  private clsMax = 0;
  private clsSkinAt = 0;
  private clsRoom = 0;
  private readonly poutM = new ViewSlots();
  private readonly noutM = new ViewSlots();
  private readonly posM = new ViewSlots();
  private readonly nrmM = new ViewSlots();
  /** Output of run(): whether the masked ranges were skinned by class (SkinningJob.lastMasked). */
  lastMasked = false;

  /**
   * runMasked's checks, before runAll writes anything: the ranges, vertexClass's length, a classSkin entry for
   * each class; vertexClass copied into linear memory where it is new (see runMasked), classSkin each run.
   * Returns true (it throws otherwise).
   */
  private prepareMask(k: WasmKernels, count: number, mask: Uint32Array, maskCount: number, cls: Uint16Array, skinCls: Uint8Array): boolean {
    let hi = 0;
    for (let i = 0; i < maskCount; i++) {
      const a = mask[2 * i], b = mask[2 * i + 1];
      if (!(b >= a && b <= count && a >= hi)) throw new ElasticFFDError(`SkinningJob.mask[${2 * i}]`, `expected ascending disjoint ranges within 0..${count}, got [${a}, ${b}) after ${hi}`);
      hi = b;
    }
    if (cls.length < hi) throw new ElasticFFDError('SkinningJob.vertexClass', `expected a class for each masked vertex (${hi}), got ${cls.length}`);
    const K = skinCls.length;
    if (this.cls.ptr === 0 || this.clsSrc !== cls || this.clsLen !== cls.length || this.clsRoom < K) {
      if (this.cls.ptr !== 0) k.free(this.cls.ptr);
      let mx = 0;
      for (let v = 0; v < cls.length; v++) if (cls[v] > mx) mx = cls[v];
      const room = Math.max(K, mx + 1), bytesC = align16(2 * cls.length + 16);
      this.cls.ptr = k.alloc(bytesC + align16(room));
      k.u16.set(cls, this.cls.ptr >> 1);
      this.clsSrc = cls; this.clsLen = cls.length; this.clsMax = mx; this.clsSkinAt = this.cls.ptr + bytesC; this.clsRoom = room;
    }
    if (K <= this.clsMax) throw new ElasticFFDError('SkinningJob.classSkin', `expected an entry for each class (up to ${this.clsMax}), got ${K}`);
    k.u8.set(skinCls, this.clsSkinAt);
    return true;
  }

  /**
   * SkinningJob.mask (design note in deform.ts, "Scattered static vertices"): each masked range chunk by
   * chunk (`chunk` vertices): the outputs' chunk copied into runAll's scratch outputs (last frame's values),
   * kernels.c skin_f32_masked skins there the vertices whose class is skinned (inputs by vertex number from
   * the resident copy; it lists them itself, branch-free, 256 at a time), and the chunk is copied back. The
   * classes (vertexClass) are copied into linear memory once (again when the array or its length changes;
   * SkinningJob.inputsChanged() after writing into it), classSkin each run. Called right after runAll (its
   * skin_prep table and scratch), after prepareMask before it.
   */
  private runMasked(
    k: WasmKernels, pout: Float32Array, nout: Float32Array | null, normals: boolean, res: number, mask: Uint32Array, maskCount: number,
  ): void {
    const C = this.chunk, S = this.packedSlots, table = this.allTable, pP = this.allFree, pN = this.allFreeN, ex = k.exports;
    const pn = normals ? res + this.resStride : 0, F = k.f32;
    let slot = 0;
    for (let i = 0; i < maskCount; i++) {
      for (let s = mask[2 * i]; s < mask[2 * i + 1]; s += C, slot++) {
        const e = Math.min(s + C, mask[2 * i + 1]), len = 3 * (e - s);
        F.set(this.poutM.sub(slot, pout, 3 * s, len), pP >> 2);
        if (normals) F.set(this.noutM.sub(slot, nout as Float32Array, 3 * s, len), pN >> 2);
        ex.skin_f32_masked(S, this.mPtr, this.jPtr, this.wPtr, res, pP, pn, normals ? pN : 0, s, e - s, this.cls.ptr, this.clsSkinAt, table, this.kPtr);
        pout.set(this.posM.mem(e - s === C ? 0 : 1 + slot, k, pP, len), 3 * s);
        if (normals) (nout as Float32Array).set(this.nrmM.mem(e - s === C ? 0 : 1 + slot, k, pN, len), 3 * s);
      }
    }
    this.lastMasked = true;
  }

  /**
   * Subset mode by blocks (design note in docs/wasm.md): the blocks of
   * BLOCK vertices that hold listed vertices are copied in (outputs; the
   * inputs too unless resident: unlisted vertices of a block come back as
   * they were) with TypedArray.set through per-block views cached once per
   * block, skin_f32_blocks skins the listed ones in place there, and the
   * blocks are copied back. Measured against the JS gather loops it replaces
   * (a third of 100k vertices in runs of 500, 4 influences, normals, CPU
   * time, interleaved, AMD EPYC; bench `skinning mesh=random subset=third`):
   * 22-24 -> 30-31 M verts/s (session 3, inputs copied too; the JS kernel
   * 14.5; all vertices by WASM 47-50: the JS gather loops cost more than the
   * kernel). Returns false (nothing done) where the touched blocks hold more
   * than BLOCK_RATIO times the listed vertices: the JS gather then.
   */
  private runBlocks(
    k: WasmKernels, mats: Float64Array, pin: Float32Array, pout: Float32Array, nin: Float32Array | null, nout: Float32Array | null,
    count: number, idx: Uint32Array, processed: number, normals: boolean, res: number,
  ): boolean {
    const nb = (count + BLOCK - 1) >> BLOCK_SHIFT;
    if (this.mark.length < nb) { this.mark = new Uint32Array(nb); this.slotOf = new Int32Array(nb); this.blocks = new Int32Array(nb); this.stamp = 0; }
    if (this.stamp === 0xffffffff) { this.mark.fill(0); this.stamp = 0; }
    const stamp = ++this.stamp, mark = this.mark, slotOf = this.slotOf, blocks = this.blocks;
    let ns = 0;
    for (let q = 0; q < processed; q++) {
      const v = idx[q];
      if (!(v < count)) throw new ElasticFFDError(`SkinningJob.indices[${q}]`, `expected a vertex index 0..${count - 1}, got ${v}`);
      const b = v >> BLOCK_SHIFT;
      if (mark[b] !== stamp) { mark[b] = stamp; slotOf[b] = ns; blocks[ns++] = b; }
    }
    if (ns * BLOCK > BLOCK_RATIO * processed + 2 * BLOCK) return false;
    this.lastMode = 'blocks';
    const bones = this.packedBones;
    // the block regions sized for every block of the mesh and the index list last: the blocks' addresses
    // do not move with the list's length or the blocks touched, so the cached views of them stay valid
    // (sized by this run's blocks, a list of another length moved them: a view made again, 20 B a frame)
    const bytesTb = (bones + 1) * 128, bytesT = align16(nb * 4), bytesI = align16(processed * 4), bytesV = nb * BLOCK * 12;
    const base = k.scratch(bytesTb + bytesT + bytesV * (res !== 0 ? 1 : 2) * (normals ? 2 : 1) + bytesI);
    const pM = this.mPtr, pTb = base, pT = pTb + bytesTb, pPout = pT + bytesT;
    const pNout = normals ? pPout + bytesV : 0;
    const pPin = res !== 0 ? res : pPout + bytesV * (normals ? 2 : 1);
    const pNin = !normals ? 0 : res !== 0 ? res + this.resStride : pPin + bytesV;
    const pIdx = pPout + bytesV * (res !== 0 ? 1 : 2) * (normals ? 2 : 1);
    const table = this.matrices(k, mats, pTb, processed);
    const F = k.f32, U32 = k.u32;
    const ut = pT >> 2, ui = pIdx >> 2;
    for (let q = 0; q < processed; q++) U32[ui + q] = idx[q];
    for (let s = 0; s < ns; s++) {
      const b = blocks[s], start = b * BLOCK * 3, len = Math.min(BLOCK, count - b * BLOCK) * 3, at = s * BLOCK * 3;
      U32[ut + b] = s;
      F.set(this.poutB.sub(b, pout, start, len), (pPout >> 2) + at);
      if (normals) F.set(this.noutB.sub(b, nout as Float32Array, start, len), (pNout >> 2) + at);
      if (res === 0) {
        F.set(this.pinB.sub(b, pin, start, len), (pPin >> 2) + at);
        if (normals) F.set(this.ninB.sub(b, nin as Float32Array, start, len), (pNin >> 2) + at);
      }
    }
    k.exports.skin_f32_blocks(this.packedSlots, pM, this.jPtr, this.wPtr, pPin, pPout, pNin, pNout, pIdx, processed, pT, BLOCK_SHIFT, table, this.kPtr, res !== 0 ? 1 : 0);
    for (let s = 0; s < ns; s++) {
      const b = blocks[s], start = b * BLOCK * 3, len = Math.min(BLOCK, count - b * BLOCK) * 3, at = s * BLOCK * 12;
      const key = 2 * s + (len === BLOCK * 3 ? 0 : 1); // the mesh's last (short) block has its own view
      pout.set(this.posMemB.mem(key, k, pPout + at, len), start);
      if (normals) (nout as Float32Array).set(this.nrmMemB.mem(key, k, pNout + at, len), start);
    }
    return true;
  }

  /** Whether pack() ran for this instance and these sizes. */
  packedFor(k: WasmKernels, count: number, bones: number): boolean {
    return this.cell.ptr !== 0 && this.owner === k && count <= this.packedCount && bones === this.packedBones;
  }
}
