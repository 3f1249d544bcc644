/**
 * The deform step's write of a lattice's kept result to world space in
 * WebAssembly (kernels.c world_f32): lattice-space.ts toWorldRange, the same
 * bits (float32 arithmetic in the same order, every operation rounded to
 * float32; f32x4, four vertices a step; see the kernel's note), on kept
 * results that are
 * resident in linear memory (DeformJob keeps them there on the 'wasm' kernel:
 * the FFD writes them there, FFDJob.wasmOutput), so nothing is copied in.
 *
 * Layout: the kept result of vertex v is at byte srcP + 12 (v - base)
 * (positions, the lattice bone's space, 3 float32) and srcN + 12 (v - base)
 * (unit normals, same space). Each run [v0, v1) of the lattice's selection
 * is cut into pieces of WORLD_CHUNK vertices; each piece is written by the
 * kernel to the shared scratch region and copied to P, N (world space, 3
 * float32 a vertex, the Character's outputs) at 3 v0 .. with TypedArray.set
 * while it is in cache. Views are cached per piece (ViewSlots): no
 * allocation while the runs and the memory stay the same (one runner per
 * lattice: pieces of another length would rebuild the views).
 */
import { ViewSlots, type WasmKernels } from './runtime.ts';

/** Vertices per kernel call (the scratch holds 24 bytes a vertex: 196 KB). */
export const WORLD_CHUNK = 8192;
/** Numbers of the parameter block (lattice-space.ts worldParams; float32 in linear memory). */
const PARAMS = 22;

export class WasmWorldRunner {
  private readonly outP = new ViewSlots();
  private readonly outN = new ViewSlots();

  /**
   * World output of the runs (pairs [v0, v1) in runs[0..runCount)): P = W p,
   * N = the normal matrix times n (renormalised unless `similar`). M: the 22
   * numbers of worldParams(W) (float64; written to the kernel as float32, the
   * rounding the JS reference makes with Math.fround). Allocation-free.
   */
  run(k: WasmKernels, M: Float64Array, similar: boolean, runs: Uint32Array, runCount: number,
    srcP: number, srcN: number, base: number, P: Float32Array, N: Float32Array): void {
    let most = 0;
    for (let r = 0; r < runCount; r += 2) most = Math.max(most, Math.min(WORLD_CHUNK, runs[r + 1] - runs[r]));
    if (most === 0) return;
    const bytesM = 96, bytesV = (most * 12 + 15) & ~15; // PARAMS float32, rounded up to 16 bytes
    const pM = k.scratch(bytesM + 2 * bytesV), pP = pM + bytesM, pN = pP + bytesV;
    const F = k.f32;
    for (let i = 0; i < PARAMS; i++) F[(pM >> 2) + i] = M[i];
    const sim = similar ? 1 : 0, fx = k.exports.world_f32;
    let slot = 0;
    for (let r = 0; r < runCount; r += 2) {
      for (let v = runs[r], e = runs[r + 1]; v < e; v += WORLD_CHUNK, slot++) {
        const n = Math.min(WORLD_CHUNK, e - v), off = 12 * (v - base);
        fx(pM, sim, srcP + off, srcN + off, pP, pN, n);
        P.set(this.outP.mem(slot, k, pP, 3 * n), 3 * v);
        N.set(this.outN.mem(slot, k, pN, 3 * n), 3 * v);
      }
    }
  }
}
