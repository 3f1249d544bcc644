/**
 * SkinningJob's WebAssembly path (kernels.c skin_f32).
 * - pack(): once, at SkinningJob.validate(): the used slots of joints and
 *   weights go into a block of linear memory owned by the job (u16 joints,
 *   f32 weights, `slots` per vertex). A zero-weight slot points at an extra
 *   identity matrix after the bones (so the kernel needs no branch and never
 *   reads a joint index that validate() did not check); a vertex with no
 *   weight at all gets weight 1 on that identity (it stays where it is, as
 *   in the JS kernel).
 * - run(): per frame: skin matrices (float64 -> float32, plus the identity),
 *   positions and normals (of the listed vertices, compact) into the shared
 *   scratch region, the kernel, the outputs back. Allocation-free once the
 *   cached views exist.
 */
import { ElasticFFDError } from '../errors.ts';
import { ViewCache, type WasmKernels } from './runtime.ts';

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

export class WasmSkinRunner {
  /** The packed joints/weights block (0: none), its kernels instance and what it was packed for. */
  private readonly cell = { ptr: 0 };
  private owner: WasmKernels | null = null;
  private jPtr = 0;
  private wPtr = 0;
  packedCount = -1;
  packedSlots = 0;
  packedBones = 0;
  private readonly posOut = new ViewCache(Float32Array);
  private readonly nrmOut = new ViewCache(Float32Array);
  private readonly pinHead = new HeadView();
  private readonly ninHead = new HeadView();

  /** Packs slots 0..slots-1 of `count` vertices. `holder` frees the block when collected. */
  pack(k: WasmKernels, holder: object, joints: Uint16Array, weights: Float32Array, count: number, slots: number, bones: number): void {
    const S = Math.max(1, slots);
    const bytesJ = align16(count * S * 2 + 16), bytesW = align16(count * S * 4 + 16);
    if (this.cell.ptr !== 0 && this.owner === k) k.free(this.cell.ptr);
    if (this.owner !== k) k.freeWith(holder, this.cell);
    this.cell.ptr = k.alloc(bytesJ + bytesW);
    this.owner = k;
    this.jPtr = this.cell.ptr; this.wPtr = this.cell.ptr + bytesJ;
    const U = k.u16, F = k.f32;
    const jo = this.jPtr >> 1, wo = this.wPtr >> 2;
    for (let v = 0; v < count; v++) {
      let any = false;
      for (let s = 0; s < S; s++) {
        const w = s < slots ? weights[v * 8 + s] : 0;
        const d = v * S + s;
        if (w > 0) { U[jo + d] = joints[v * 8 + s]; F[wo + d] = w; any = true; } else { U[jo + d] = bones; F[wo + d] = 0; }
      }
      if (!any) F[wo + v * S] = 1; // slot 0 already points at the identity
    }
    this.packedCount = count; this.packedSlots = S; this.packedBones = bones;
  }

  /**
   * Skins `count` vertices, or the first `n` of `idx` (each < count; checked).
   * Arrays as SkinningJob's; `mats` 16 per bone (packedBones of them).
   */
  run(
    k: WasmKernels, mats: Float64Array, pin: Float32Array, pout: Float32Array, nin: Float32Array | null, nout: Float32Array | null,
    count: number, idx: Uint32Array | null, n: number,
  ): void {
    const processed = idx !== null ? n : count;
    if (processed === 0) return;
    const bones = this.packedBones;
    const normals = nin !== null && nout !== null;
    const bytesM = (bones + 1) * 64, bytesV = align16(processed * 12 + 16), bytesI = idx !== null ? align16(processed * 4) : 0;
    const base = k.scratch(bytesM + bytesV * (normals ? 4 : 2) + bytesI);
    const pM = base, pPin = pM + bytesM, pPout = pPin + bytesV;
    const pNin = normals ? pPout + bytesV : 0, pNout = normals ? pNin + bytesV : 0;
    const pIdx = idx !== null ? pPout + bytesV * (normals ? 3 : 1) : 0;
    const F = k.f32, U32 = k.u32;
    // skin matrices, then the identity
    const fm = pM >> 2;
    for (let i = 0; i < bones * 16; i++) F[fm + i] = mats[i];
    const fi = fm + bones * 16;
    for (let i = 0; i < 16; i++) F[fi + i] = (i % 5 === 0) ? 1 : 0;
    const fp = pPin >> 2, fn = pNin >> 2;
    if (idx === null) {
      F.set(this.pinHead.get(pin, 3 * count), fp);
      if (normals) F.set(this.ninHead.get(nin as Float32Array, 3 * count), fn);
    } else {
      const ui = pIdx >> 2;
      const ni = nin as Float32Array;
      for (let q = 0; q < processed; q++) {
        const v = idx[q];
        if (!(v < count)) throw new ElasticFFDError(`SkinningJob.indices[${q}]`, `expected a vertex index 0..${count - 1}, got ${v}`);
        U32[ui + q] = v;
        const s = v * 3, d = q * 3;
        F[fp + d] = pin[s]; F[fp + d + 1] = pin[s + 1]; F[fp + d + 2] = pin[s + 2];
        if (normals) { F[fn + d] = ni[s]; F[fn + d + 1] = ni[s + 1]; F[fn + d + 2] = ni[s + 2]; }
      }
    }
    k.exports.skin_f32(this.packedSlots, pM, this.jPtr, this.wPtr, pPin, pPout, pNin, pNout, pIdx, processed);
    if (idx === null) {
      pout.set(this.posOut.get(k, pPout, 3 * count));
      if (normals) (nout as Float32Array).set(this.nrmOut.get(k, pNout, 3 * count));
    } else {
      const G = k.f32;
      const go = pPout >> 2, gn = pNout >> 2;
      const no = nout as Float32Array;
      for (let q = 0; q < processed; q++) {
        const d = idx[q] * 3, s = q * 3;
        pout[d] = G[go + s]; pout[d + 1] = G[go + s + 1]; pout[d + 2] = G[go + s + 2];
        if (normals) { no[d] = G[gn + s]; no[d + 1] = G[gn + s + 1]; no[d + 2] = G[gn + s + 2]; }
      }
    }
  }

  /** Whether pack() ran for this instance and these sizes. */
  packedFor(k: WasmKernels, count: number, bones: number): boolean {
    return this.cell.ptr !== 0 && this.owner === k && count <= this.packedCount && bones === this.packedBones;
  }
}
