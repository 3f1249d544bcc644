/**
 * FFDJob's WebAssembly path: copies one run's inputs into the shared scratch
 * region of linear memory, calls kernels.c's ffd_f32, copies the outputs back.
 * Float32Array positions (and normals) only; FFDJob uses the JS kernels for
 * anything else. Allocation-free per run once the views exist (see runtime.ts).
 *
 * Scratch layout (each part 16-byte aligned): params (F_LENGTH floats) |
 * displacement (3 per control point) | positions in | positions out (only
 * when not in place) | normals in | normals out (same) | indices | blend.
 *
 * Listed vertices (`indices`), two ways, chosen per run:
 * - span (the usual case: a lattice's selection is a few runs of the mesh):
 *   the index range lo..hi of the list is copied with TypedArray.set (a
 *   memcpy), the kernel gathers and scatters by index inside linear memory,
 *   and the range is copied back. Not in place, the output range is copied in
 *   first, so vertices in the range but not listed come back unchanged.
 * - gather: when the range is more than 4x the list, JS loops copy the listed
 *   vertices into compact arrays and back (memcpy of the range would cost more).
 */
import { P_AXES, P_COF_FROM, P_COF_TO, P_FROM, P_HI, P_LO, P_ORIGIN, P_S, P_SIGN, P_SIZE, P_TO } from '../bezier/kernels.ts';
import { ViewCache, type WasmKernels } from './runtime.ts';

/** Offsets (floats) of kernels.c's FFD parameter block. */
const F_TO = 0, F_FROM = 12, F_ORIGIN = 24, F_AXES = 27, F_INVSIZE = 36, F_S = 39, F_COF_TO = 48, F_COF_FROM = 57, F_SIGN = 66, F_LO = 67, F_HI = 68, F_LENGTH = 72;
const FLAG_TRANSFORM = 1, FLAG_BLEND = 2;
/** The span way is used while the index range is at most this many times the list (plus a little). */
const SPAN_RATIO = 4;

const align16 = (b: number): number => (b + 15) & ~15;

/** A cached `subarray(start, start + len)` of a caller's array (rebuilt when the array, start or length changes). */
class SubView {
  private src: Float32Array | null = null;
  private start = -1;
  private len = -1;
  private view: Float32Array | null = null;
  get(a: Float32Array, start: number, len: number): Float32Array {
    if (start === 0 && len === a.length) return a;
    if (a !== this.src || start !== this.start || len !== this.len || this.view === null) {
      this.view = a.subarray(start, start + len);
      this.src = a; this.start = start; this.len = len;
    }
    return this.view;
  }
}

export class WasmFFDRunner {
  private readonly posView = new ViewCache(Float32Array);
  private readonly nrmView = new ViewCache(Float32Array);
  private readonly pinSub = new SubView();
  private readonly poutSub = new SubView();
  private readonly ninSub = new SubView();
  private readonly noutSub = new SubView();
  /** Output of run(): 'all', 'span' or 'gather' (tests, bench). */
  lastMode: 'all' | 'span' | 'gather' = 'all';
  /** The last kernel call's arguments (replayKernel). */
  private readonly lastArgs = new Int32Array(14);
  private lastKernels: WasmKernels | null = null;

  /**
   * Calls the kernel again on what the last run left in linear memory, with
   * no copies in or out (bench: the copies' share of a run). Positions in
   * place are then deformed twice; only for timing.
   */
  replayKernel(): number {
    const a = this.lastArgs, k = this.lastKernels;
    if (k === null) return 0;
    return k.exports.ffd_f32(a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7], a[8], a[9], a[10], a[11], a[12], a[13]);
  }

  /**
   * One run. P: FFDJob's float64 parameter block (bezier/kernels.ts layout);
   * D: displacement from rest, Bernstein coefficients (3 per control point).
   * Returns the inside count.
   */
  run(
    k: WasmKernels, l: number, m: number, n: number, P: Float64Array, D: Float64Array,
    pin: Float32Array, pout: Float32Array, count: number, idx: Uint32Array | Int32Array | null,
    blend: Float32Array | null, nin: Float32Array | null, nout: Float32Array | null, transform: boolean,
  ): number {
    const processed = idx !== null ? idx.length : count;
    if (processed === 0) return 0;
    const normals = nin !== null && nout !== null;
    // which vertices are copied: all, the index range lo..hi, or the listed ones (compact)
    let lo = 0, hi = count - 1;
    if (idx !== null) {
      lo = 0x7fffffff; hi = 0;
      for (let q = 0; q < processed; q++) { const v = idx[q]; if (v < lo) lo = v; if (v > hi) hi = v; }
    }
    const span = hi - lo + 1;
    const mode = idx === null ? 'all' : span <= SPAN_RATIO * processed + 64 ? 'span' : 'gather';
    this.lastMode = mode;
    const rows = mode === 'gather' ? processed : span;
    const separateP = mode !== 'gather' && pout !== pin, separateN = normals && mode !== 'gather' && nout !== nin;
    const ncp3 = (l + 1) * (m + 1) * (n + 1) * 3;
    const bytesP = F_LENGTH * 4, bytesD = align16(ncp3 * 4), bytesV = align16(rows * 12 + 16);
    const bytesI = mode === 'span' ? align16(processed * 4) : 0, bytesB = blend !== null ? align16(processed * 4) : 0;
    const nV = 1 + (separateP ? 1 : 0) + (normals ? 1 : 0) + (separateN ? 1 : 0);
    const base = k.scratch(bytesP + bytesD + bytesV * nV + bytesI + bytesB);
    const pP = base, pD = pP + bytesP;
    let at = pD + bytesD;
    const pPin = at; at += bytesV;
    const pPout = separateP ? at : pPin; if (separateP) at += bytesV;
    const pNin = normals ? at : 0; if (normals) at += bytesV;
    const pNout = separateN ? at : pNin; if (separateN) at += bytesV;
    const pIdx = mode === 'span' ? at : 0; at += bytesI;
    const pBlend = blend !== null ? at : 0;
    const F = k.f32;
    // parameters, float64 -> float32
    let o = pP >> 2;
    for (let i = 0; i < 12; i++) { F[o + F_TO + i] = P[P_TO + i]; F[o + F_FROM + i] = P[P_FROM + i]; }
    for (let i = 0; i < 3; i++) { F[o + F_ORIGIN + i] = P[P_ORIGIN + i]; F[o + F_INVSIZE + i] = 1 / P[P_SIZE + i]; }
    for (let i = 0; i < 9; i++) {
      F[o + F_AXES + i] = P[P_AXES + i]; F[o + F_S + i] = P[P_S + i];
      F[o + F_COF_TO + i] = P[P_COF_TO + i]; F[o + F_COF_FROM + i] = P[P_COF_FROM + i];
    }
    F[o + F_SIGN] = P[P_SIGN]; F[o + F_LO] = P[P_LO]; F[o + F_HI] = P[P_HI];
    o = pD >> 2;
    for (let i = 0; i < ncp3; i++) F[o + i] = D[i];
    // vertices in
    const fp = pPin >> 2, fn = pNin >> 2;
    if (mode !== 'gather') {
      F.set(this.pinSub.get(pin, lo * 3, span * 3), fp);
      if (separateP) F.set(this.poutSub.get(pout, lo * 3, span * 3), pPout >> 2);
      if (normals) F.set(this.ninSub.get(nin as Float32Array, lo * 3, span * 3), fn);
      if (separateN) F.set(this.noutSub.get(nout as Float32Array, lo * 3, span * 3), pNout >> 2);
      if (mode === 'span') k.u32.set(idx as Uint32Array | Int32Array, pIdx >> 2);
    } else {
      const ix = idx as Uint32Array | Int32Array;
      for (let q = 0; q < processed; q++) {
        const s = ix[q] * 3, d = fp + q * 3;
        F[d] = pin[s]; F[d + 1] = pin[s + 1]; F[d + 2] = pin[s + 2];
      }
      if (normals) {
        const ni = nin as Float32Array;
        for (let q = 0; q < processed; q++) {
          const s = ix[q] * 3, d = fn + q * 3;
          F[d] = ni[s]; F[d + 1] = ni[s + 1]; F[d + 2] = ni[s + 2];
        }
      }
    }
    if (blend !== null) F.set(blend, pBlend >> 2);
    const flags = (transform ? FLAG_TRANSFORM : 0) | (blend !== null ? FLAG_BLEND : 0);
    const la = this.lastArgs;
    la[0] = l; la[1] = m; la[2] = n; la[3] = flags; la[4] = pP; la[5] = pD; la[6] = pPin; la[7] = pPout;
    la[8] = pNin; la[9] = pNout; la[10] = pBlend; la[11] = processed; la[12] = pIdx; la[13] = mode === 'span' ? lo : 0;
    this.lastKernels = k;
    const inside = k.exports.ffd_f32(l, m, n, flags, pP, pD, pPin, pPout, pNin, pNout, pBlend, processed, pIdx, la[13]);
    // vertices out
    if (mode !== 'gather') {
      pout.set(this.posView.get(k, pPout, span * 3), lo * 3);
      if (normals) (nout as Float32Array).set(this.nrmView.get(k, pNout, span * 3), lo * 3);
    } else {
      const G = k.f32, ix = idx as Uint32Array | Int32Array;
      for (let q = 0; q < processed; q++) {
        const d = ix[q] * 3, s = fp + q * 3;
        pout[d] = G[s]; pout[d + 1] = G[s + 1]; pout[d + 2] = G[s + 2];
      }
      if (normals) {
        const no = nout as Float32Array;
        for (let q = 0; q < processed; q++) {
          const d = ix[q] * 3, s = fn + q * 3;
          no[d] = G[s]; no[d + 1] = G[s + 1]; no[d + 2] = G[s + 2];
        }
      }
    }
    return inside;
  }
}
