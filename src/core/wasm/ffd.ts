/**
 * FFDJob's WebAssembly path: copies one run's inputs into the shared scratch
 * region of linear memory, calls kernels.c's ffd_f32, copies the outputs back.
 * Float32Array positions (and normals) only; FFDJob uses the JS kernels for
 * anything else. Allocation-free per run once the views exist (see runtime.ts).
 *
 * Scratch layout (bytes, each part 16-byte aligned): params (F_LENGTH
 * floats) | displacement (3 per control point) | positions (3 per processed
 * vertex, +4 floats of padding) | normals (same) | blend (1 per processed
 * vertex). Vertices listed by `indices` are gathered into the compact
 * positions/normals and scattered back (only they are written).
 */
import { P_AXES, P_COF_FROM, P_COF_TO, P_FROM, P_HI, P_LO, P_ORIGIN, P_S, P_SIGN, P_SIZE, P_TO } from '../bezier/kernels.ts';
import { ViewCache, type WasmKernels } from './runtime.ts';

/** Offsets (floats) of kernels.c's FFD parameter block. */
const F_TO = 0, F_FROM = 12, F_ORIGIN = 24, F_AXES = 27, F_INVSIZE = 36, F_S = 39, F_COF_TO = 48, F_COF_FROM = 57, F_SIGN = 66, F_LO = 67, F_HI = 68, F_LENGTH = 72;
const FLAG_TRANSFORM = 1, FLAG_BLEND = 2;

const align16 = (b: number): number => (b + 15) & ~15;

export class WasmFFDRunner {
  private readonly posView = new ViewCache(Float32Array);
  private readonly nrmView = new ViewCache(Float32Array);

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
    const ncp3 = (l + 1) * (m + 1) * (n + 1) * 3;
    const normals = nin !== null && nout !== null;
    const bytesP = F_LENGTH * 4, bytesD = align16(ncp3 * 4), bytesV = align16(processed * 12 + 16);
    const bytesB = blend !== null ? align16(processed * 4) : 0;
    const base = k.scratch(bytesP + bytesD + bytesV * (normals ? 2 : 1) + bytesB);
    const pP = base, pD = pP + bytesP, pPos = pD + bytesD, pNrm = normals ? pPos + bytesV : 0, pBlend = blend !== null ? pPos + bytesV * (normals ? 2 : 1) : 0;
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
    const fp = pPos >> 2, fn = pNrm >> 2;
    if (idx === null) {
      F.set(pin, fp);
      if (normals) F.set(nin as Float32Array, fn);
    } else {
      for (let q = 0; q < processed; q++) {
        const s = idx[q] * 3, d = q * 3;
        F[fp + d] = pin[s]; F[fp + d + 1] = pin[s + 1]; F[fp + d + 2] = pin[s + 2];
      }
      if (normals) {
        const ni = nin as Float32Array;
        for (let q = 0; q < processed; q++) {
          const s = idx[q] * 3, d = q * 3;
          F[fn + d] = ni[s]; F[fn + d + 1] = ni[s + 1]; F[fn + d + 2] = ni[s + 2];
        }
      }
    }
    if (blend !== null) F.set(blend, pBlend >> 2);
    const flags = (transform ? FLAG_TRANSFORM : 0) | (blend !== null ? FLAG_BLEND : 0);
    const inside = k.exports.ffd_f32(l, m, n, flags, pP, pD, pPos, pPos, pNrm, pNrm, pBlend, processed);
    // vertices out (F may be stale if the kernel grew memory; it never does, but re-read to be safe)
    const G = k.f32;
    if (idx === null) {
      pout.set(this.posView.get(k, pPos, processed * 3));
      if (normals) (nout as Float32Array).set(this.nrmView.get(k, pNrm, processed * 3));
    } else {
      for (let q = 0; q < processed; q++) {
        const d = idx[q] * 3, s = fp + q * 3;
        pout[d] = G[s]; pout[d + 1] = G[s + 1]; pout[d + 2] = G[s + 2];
      }
      if (normals) {
        const no = nout as Float32Array;
        for (let q = 0; q < processed; q++) {
          const d = idx[q] * 3, s = fn + q * 3;
          no[d] = G[s]; no[d + 1] = G[s + 1]; no[d + 2] = G[s + 2];
        }
      }
    }
    return inside;
  }
}
