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
 * Chunks (design note): a run is cut into chunks of WASM_FFD_CHUNK processed
 * vertices; each chunk is copied in, deformed and copied out before the
 * next, so the copy out reads what the kernel just wrote (in cache) and the
 * scratch region stays small (~100 KB a chunk for positions: L2-sized) instead of
 * the whole mesh going to memory and back. Measured (interleaved in one
 * process, CPU time, AMD EPYC, 100k processed vertices, chunk against one
 * piece): the deformers' configuration (a third of 300k vertices listed,
 * normals, in place) +15% (3,3,3: 12.5 -> 14.4 M verts/s) and +10-20%
 * (4,2,2: 12.8 -> 14.0-15.4); contiguous positions -1% at 100k and 1M
 * (39.3 -> 38.7, 37.6 -> 37.2: the whole arrays' memcpy was already cheap
 * there). Not in place and contiguous, the output is no longer copied in
 * (the kernel writes every vertex), and with several chunks the kernel
 * deforms each chunk in place in linear memory (one region instead of
 * two). The chunks' subarray views are cached
 * per chunk (ViewSlots), rebuilt only when an array or a chunk's range
 * changes: allocation-free while a job's arrays and list stay the same.
 *
 * Listed vertices (`indices`), two ways, chosen per run:
 * - span (the usual case: a lattice's selection is a few runs of the mesh):
 *   each chunk's index range lo..hi of the list is copied with
 *   TypedArray.set (a memcpy), the kernel gathers and scatters by index
 *   inside linear memory, and the range is copied back. Not in place, the
 *   output range is copied in first, so vertices in the range but not
 *   listed come back unchanged. An unsorted list, whose chunks' ranges
 *   overlap by more than a quarter of the whole range, runs as one chunk.
 * - gather: when the range is more than 4x the list, JS loops copy the listed
 *   vertices into compact arrays and back (memcpy of the range would cost more).
 * The list's index ranges (per chunk, and the whole) are found by one scan of
 * the list, kept for later runs of the same list, length and chunk size until
 * FFDJob.validate() (a list's values are fixed until then).
 */
import { P_AXES, P_COF_FROM, P_COF_TO, P_FROM, P_HI, P_LO, P_ORIGIN, P_S, P_SIGN, P_SIZE, P_TO } from '../bezier/kernels.ts';
import { ViewSlots, type WasmKernels } from './runtime.ts';

/** Offsets (floats) of kernels.c's FFD parameter block. */
const F_TO = 0, F_FROM = 12, F_ORIGIN = 24, F_AXES = 27, F_INVSIZE = 36, F_S = 39, F_COF_TO = 48, F_COF_FROM = 57, F_SIGN = 66, F_LO = 67, F_HI = 68, F_LENGTH = 72;
const FLAG_TRANSFORM = 1, FLAG_BLEND = 2;
/** The span way is used while the index range is at most this many times the list (plus a little). */
const SPAN_RATIO = 4;

const align16 = (b: number): number => (b + 15) & ~15;

/**
 * Vertices per chunk: each chunk's vertices are copied in, deformed and
 * copied out while they are in cache (see the design note above).
 */
export const WASM_FFD_CHUNK = 8192;

/**
 * Where a run's output goes when it stays in linear memory (FFDJob.wasmOutput;
 * the deform step's kept lattice results): listed vertex v at byte
 * `positions + 12 (v - base)` and `normals + 12 (v - base)` (3 float32 each),
 * blocks the caller owns (WasmKernels.alloc), covering the list's index range
 * [base, max]. Vertices of the range that are not listed are not written.
 * The same layout describes a run's inputs in linear memory (FFDJob.wasmInput:
 * read there instead of copied in from pin/nin).
 */
export interface WasmOutput {
  positions: number;
  normals: number;
  base: number;
}

export class WasmFFDRunner {
  private readonly pinV = new ViewSlots();
  private readonly poutV = new ViewSlots();
  private readonly ninV = new ViewSlots();
  private readonly noutV = new ViewSlots();
  private readonly posMem = new ViewSlots();
  private readonly nrmMem = new ViewSlots();
  /** Per chunk: first and last vertex of its range (span mode). */
  private chunkLo = new Int32Array(0);
  private chunkHi = new Int32Array(0);
  /**
   * What chunkLo/chunkHi and the scan's results below were computed for: the list (by identity), its length and
   * the chunk size (null: nothing yet). A list's values are fixed until FFDJob.validate() (which calls forget()),
   * so the O(listed) scan for the index ranges runs once per list, not per run (a paper-workload forearm: 1,488
   * indices scanned each FFD).
   */
  private scanIdx: Uint32Array | Int32Array | null = null;
  private scanN = -1;
  private scanCH = -1;
  private scanLo = 0;
  private scanHi = 0;
  private scanSum = 0;
  private scanWidest = 0;
  /** Output of run(): 'all', 'span' or 'gather' (tests, bench). */
  lastMode: 'all' | 'span' | 'gather' = 'all';
  /** Output of run(): how many kernel calls (chunks) it made (tests). */
  lastChunks = 0;
  /** Vertices per chunk (WASM_FFD_CHUNK; tests and bench may change it). */
  chunk = WASM_FFD_CHUNK;
  /** The last kernel call's arguments (replayKernel). */
  private readonly lastArgs = new Int32Array(14);
  private lastKernels: WasmKernels | null = null;

  /**
   * Calls the kernel again on what the last run left in linear memory (its
   * last chunk), with no copies in or out (bench: the copies' share of a
   * run, with chunk set to at least the vertex count). Positions in place
   * are then deformed twice; only for timing.
   */
  replayKernel(): number {
    const a = this.lastArgs, k = this.lastKernels;
    if (k === null) return 0;
    return k.exports.ffd_f32(a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7], a[8], a[9], a[10], a[11], a[12], a[13]);
  }

  /** Forget the index ranges kept from an earlier run (the list's values may have changed: FFDJob.validate()). */
  forget(): void { this.scanIdx = null; }

  /**
   * One run. P: FFDJob's float64 parameter block (bezier/kernels.ts layout);
   * D: displacement from rest, Bernstein coefficients (3 per control point).
   * Returns the inside count.
   */
  run(
    k: WasmKernels, l: number, m: number, n: number, P: Float64Array, D: Float64Array,
    pin: Float32Array, pout: Float32Array, count: number, idx: Uint32Array | Int32Array | null,
    blend: Float32Array | null, nin: Float32Array | null, nout: Float32Array | null, transform: boolean,
    out: WasmOutput | null = null, inp: WasmOutput | null = null,
  ): number {
    const processed = idx !== null ? idx.length : count;
    if (processed === 0) return 0;
    const normals = nin !== null && nout !== null;
    const CH = Math.max(4, this.chunk | 0);
    const chunks = Math.ceil(processed / CH);
    // which vertices are copied: all, index ranges (whole list or per chunk), or the listed ones (compact)
    let lo = 0, hi = count - 1, rows = Math.min(processed, CH), chunked = chunks > 1;
    let mode: 'all' | 'span' | 'gather' = 'all';
    if (idx !== null) {
      if (this.chunkLo.length < chunks) { this.chunkLo = new Int32Array(chunks); this.chunkHi = new Int32Array(chunks); }
      const cLo = this.chunkLo, cHi = this.chunkHi;
      let sum = 0, widest = 0;
      if (idx === this.scanIdx && processed === this.scanN && CH === this.scanCH) {
        lo = this.scanLo; hi = this.scanHi; sum = this.scanSum; widest = this.scanWidest;
      } else {
        lo = 0x7fffffff; hi = 0;
        for (let c = 0; c < chunks; c++) {
          let a = 0x7fffffff, b = 0;
          for (let q = c * CH, e = Math.min(processed, q + CH); q < e; q++) { const v = idx[q]; if (v < a) a = v; if (v > b) b = v; }
          cLo[c] = a; cHi[c] = b;
          if (a < lo) lo = a;
          if (b > hi) hi = b;
          sum += b - a + 1;
          if (b - a + 1 > widest) widest = b - a + 1;
        }
        this.scanIdx = idx; this.scanN = processed; this.scanCH = CH;
        this.scanLo = lo; this.scanHi = hi; this.scanSum = sum; this.scanWidest = widest;
      }
      const span = hi - lo + 1;
      // output in linear memory (`out`): always the span way (the kernel scatters into the caller's block by index)
      mode = out !== null || span <= SPAN_RATIO * processed + 64 ? 'span' : 'gather';
      // chunks whose ranges overlap much (an unsorted list) would copy the same vertices again: one chunk then
      chunked = mode === 'span' && chunks > 1 && sum <= span + (span >> 2);
      rows = mode === 'gather' ? processed : chunked ? widest : span;
    }
    this.lastMode = mode;
    const calls = mode === 'gather' || (idx !== null && !chunked) ? 1 : chunks;
    // Not in place: a separate output region in linear memory, except contiguous runs of several chunks, which the
    // kernel deforms in place there (it reads each vertex before writing it): half the chunk's footprint in cache,
    // measured +1-4% at 100k (tricubic positions). Listed (span): the range's unlisted vertices need the output's own
    // values; one chunk: replayKernel (bench) must not deform its own output again.
    const inPlaceMem = mode === 'all' && calls > 1;
    // `out`: the kernel writes the caller's block (nothing of pout/nout is copied in or out)
    const resident = out !== null && idx !== null;
    // `inp` (with `out`): the inputs are read from the caller's blocks (nothing of pin/nin is copied in)
    const inMem = resident && inp !== null;
    const separateP = !resident && mode !== 'gather' && pout !== pin && !inPlaceMem;
    const separateN = !resident && normals && mode !== 'gather' && nout !== nin && !inPlaceMem;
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
    if (mode === 'span') k.u32.set(idx as Uint32Array | Int32Array, pIdx >> 2);
    if (blend !== null) F.set(blend, pBlend >> 2);
    const flags = (transform ? FLAG_TRANSFORM : 0) | (blend !== null ? FLAG_BLEND : 0);
    const la = this.lastArgs;
    this.lastKernels = k;
    this.lastChunks = calls;
    const fp = pPin >> 2, fn = pNin >> 2;
    if (mode === 'gather') {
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
      la[0] = l; la[1] = m; la[2] = n; la[3] = flags; la[4] = pP; la[5] = pD; la[6] = pPin; la[7] = pPout;
      la[8] = pNin; la[9] = pNout; la[10] = pBlend; la[11] = processed; la[12] = 0; la[13] = 0;
      const inside = k.exports.ffd_f32(l, m, n, flags, pP, pD, pPin, pPout, pNin, pNout, pBlend, processed, 0, 0);
      const G = k.f32;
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
      return inside;
    }
    let inside = 0;
    for (let c = 0; c < calls; c++) {
      // this chunk: listed q0..q1-1 (or vertices q0..q1-1), copied range a..b
      const q0 = idx === null ? c * CH : chunked ? c * CH : 0;
      const q1 = idx === null ? Math.min(processed, q0 + CH) : chunked ? Math.min(processed, q0 + CH) : processed;
      // (listed, one chunk: the whole range lo..hi; chunkLo/chunkHi keep the per-chunk ranges for the next run)
      const a = idx === null ? q0 : chunked ? this.chunkLo[c] : lo, len3 = 3 * ((idx === null ? q1 - 1 : chunked ? this.chunkHi[c] : hi) - a + 1);
      if (!inMem) F.set(this.pinV.sub(c, pin, a * 3, len3), fp);
      // not in place, listed: the range's unlisted vertices come back as they were (all: the kernel writes every vertex)
      if (separateP && idx !== null) F.set(this.poutV.sub(c, pout, a * 3, len3), pPout >> 2);
      if (normals && !inMem) F.set(this.ninV.sub(c, nin as Float32Array, a * 3, len3), fn);
      if (separateN && idx !== null) F.set(this.noutV.sub(c, nout as Float32Array, a * 3, len3), pNout >> 2);
      const pI = idx !== null ? pIdx + q0 * 4 : 0, pB = blend !== null ? pBlend + q0 * 4 : 0;
      // resident: vertex v of this chunk (base a) at out + 12 (v - out.base)
      const po = resident ? (out as WasmOutput).positions + 12 * (a - (out as WasmOutput).base) : pPout;
      const no = resident && normals ? (out as WasmOutput).normals + 12 * (a - (out as WasmOutput).base) : pNout;
      const pi = inMem ? (inp as WasmOutput).positions + 12 * (a - (inp as WasmOutput).base) : pPin;
      const ni = inMem && normals ? (inp as WasmOutput).normals + 12 * (a - (inp as WasmOutput).base) : pNin;
      la[0] = l; la[1] = m; la[2] = n; la[3] = flags; la[4] = pP; la[5] = pD; la[6] = pi; la[7] = po;
      la[8] = ni; la[9] = no; la[10] = pB; la[11] = q1 - q0; la[12] = pI; la[13] = idx !== null ? a : 0;
      inside += k.exports.ffd_f32(l, m, n, flags, pP, pD, pi, po, ni, no, pB, q1 - q0, pI, la[13]);
      if (resident) continue;
      pout.set(this.posMem.mem(c, k, pPout, len3), a * 3);
      if (normals) (nout as Float32Array).set(this.nrmMem.mem(c, k, pNout, len3), a * 3);
    }
    return inside;
  }
}
