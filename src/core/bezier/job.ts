/**
 * FFDJob: deforms a batch of vertices (and optionally their normals) with one
 * Bézier volume. The per-frame operation of a bone lattice (paper section 3):
 *
 *   q   = toVolume · p                      (e.g. inverse bone world matrix, eq. 1)
 *   q'  = q + w (X(q) - q)                  (X: the volume's map; w: blend weight, default 1)
 *   p'  = fromVolume · q'                   (e.g. the bone world matrix)
 *   n'  = normalize((A_from Jw A_to)^-T n)  Jw = I + w (dX/dq - I), A_*: the matrices' 3x3 parts
 *
 * Vertices outside the box are left exactly as they are (copied when the
 * output is another array), and so are their normals. That assumes
 * fromVolume = toVolume^-1 (the usual pair); the job does not check it.
 *
 * Two paths (`precision`):
 * - 'f32' (default): the fast path. Generated kernel per degree triple, Horner
 *   on the power-basis form of the lattice's displacement from rest, computed
 *   in run() into job-owned scratch (once per run). Meant for Float32Array
 *   positions and control points (the packed buffer a shader reads); any
 *   element type works.
 *   With `kernel: 'wasm'` (the default) and Float32Array positions/normals
 *   the f32 path runs the WebAssembly SIMD kernel instead (src/core/wasm:
 *   float32 arithmetic, four vertices per instruction, Bernstein with the
 *   innermost axis of degree <= 3 by Horner; within 1e-6 of the box size of
 *   the JS kernel, tested on every degree).
 * - 'f64': reference grade. Factored Bernstein sums, float64 throughout.
 * The JS kernels compute in float64 (JS arithmetic); see kernels.ts for the design note.
 *
 * Ownership: the job keeps references to the arrays it is given and writes
 * only positionsOut / normalsOut (only the processed vertices: those in
 * `indices`, or all `count`). positionsOut may be positionsIn (in place),
 * normalsOut may be normalsIn; no other overlap is allowed (validate checks).
 * run() allocates nothing once the kernel for its degree/variant exists
 * (first run of a new combination generates and caches it; scratch grows
 * when a larger degree is seen).
 */
import { ElasticFFDError } from '../errors.ts';
import { MAX_DEGREE, POWER_BASIS } from './bernstein.ts';
import {
  GenericScratch, KERNEL_CHUNK, P_AXES, P_COF_FROM, P_COF_TO, P_FROM, P_HI, P_LO, P_ORIGIN, P_S, P_SIGN, P_SIZE, P_TO, PARAMS_LENGTH,
  genericKernel, getGeneratedKernel, kernelKey, type FFDKernel, type IndexArray, type KernelVariant, type PositionArray,
} from './kernels.ts';
import { cofactor as cofactor3 } from '../math/mat3.ts';
import { FFD_INSIDE_TOLERANCE, controlPointCount, restGrid, validateVolume, type BezierVolume } from './volume.ts';
import { WasmFFDRunner, type WasmOutput } from '../wasm/ffd.ts';
import { KERNEL_CHOICES, wasmKernels, type KernelChoice } from '../wasm/runtime.ts';

export interface FFDOptions {
  /** 'f32': fast generated kernel (default); 'f64': reference-grade Bernstein path. */
  precision: 'f64' | 'f32';
  /** Inside tolerance in local coordinates (fraction of the box size), >= 0. */
  tolerance: number;
  /**
   * Kernel of the 'f32' path: 'wasm' (WebAssembly SIMD, src/core/wasm; the
   * default) where the engine has it and the position/normal arrays are
   * Float32Array, else the JS kernels; 'js' always the JS kernels.
   */
  kernel: KernelChoice;
}

export const FFD_DEFAULTS: Readonly<FFDOptions> = Object.freeze({ precision: 'f32', tolerance: FFD_INSIDE_TOLERANCE, kernel: 'wasm' });

const MAT3 = new Float64Array(9);
const COF = new Float64Array(9);

function isPositionArray(a: unknown): a is PositionArray {
  return a instanceof Float32Array || a instanceof Float64Array;
}

function overlaps(a: ArrayBufferView, b: ArrayBufferView): boolean {
  if (a.buffer !== b.buffer) return false;
  return a.byteOffset < b.byteOffset + b.byteLength && b.byteOffset < a.byteOffset + a.byteLength;
}

export class FFDJob {
  /** The lattice; its space is "the volume's space". */
  volume: BezierVolume | null = null;
  /** 3 per vertex, input space (volume's space when toVolume is null). */
  positionsIn: Float32Array | Float64Array | null = null;
  /** 3 per vertex, same space as positionsIn; may be the same array (in place). */
  positionsOut: Float32Array | Float64Array | null = null;
  /** Vertex count of the arrays (each holds exactly 3 * count numbers). */
  count = 0;
  /**
   * Optional subset of vertices (each < count, each at most once); only those are read and written.
   * After changing its values in place, call validate() again (the 'wasm' path keeps the list's index
   * ranges from its first run until then).
   */
  indices: Uint32Array | Int32Array | null = null;
  /** Optional, 3 per vertex, same space as positionsIn; deformed with the blended Jacobian. */
  normalsIn: Float32Array | Float64Array | null = null;
  /** Set together with normalsIn; may alias it. Written normalised. */
  normalsOut: Float32Array | Float64Array | null = null;
  /** Optional 4x4 column-major affine: input space -> volume's space. Set together with fromVolume. */
  toVolume: Float64Array | null = null;
  /** Optional 4x4 column-major affine: volume's space -> output space (normally toVolume^-1). */
  fromVolume: Float64Array | null = null;
  /** Optional weight per processed vertex in [0, 1]: blend[q] for indices[q], or for vertex q when no indices. */
  blend: Float32Array | null = null;
  /**
   * Optional, with `indices`: when the WebAssembly path runs (lastPath
   * 'wasm'), the output goes to these blocks of linear memory instead of
   * positionsOut/normalsOut (listed vertex v at byte positions + 12 (v - base),
   * normals likewise; see WasmOutput), with no copy out: the deform step keeps
   * its lattices' results there (DeformJob). The JS paths ignore it and write
   * positionsOut/normalsOut as always.
   */
  wasmOutput: WasmOutput | null = null;
  /**
   * Optional, with `indices` and `wasmOutput`: when the WebAssembly path
   * runs, the inputs are read from these blocks of linear memory (same
   * layout as wasmOutput) instead of being copied in from
   * positionsIn/normalsIn (the deform step copies its lattices' inputs there
   * once and shifts them there: DeformJob). The JS paths ignore it and read
   * positionsIn/normalsIn, which the caller must then hold the same inputs.
   */
  wasmInput: WasmOutput | null = null;
  precision: 'f64' | 'f32';
  /** Inside tolerance, local units (see FFD_INSIDE_TOLERANCE). */
  tolerance: number;
  /** 'wasm' or 'js' (FFDOptions.kernel); read at each run. */
  kernel: KernelChoice;
  /** Output of run(): how many processed vertices were inside the box. */
  insideCount = 0;
  /**
   * Output of run(): the kernel used, 'generated' (power basis, the fast
   * path) or 'generic' (Bernstein loops: precision 'f64', or 'f32' where
   * kernel generation is unavailable or the lattice too large for it), or
   * 'wasm' (WebAssembly SIMD, float32 arithmetic: kernel 'wasm', precision
   * 'f32', Float32Array positions and normals, and an engine with SIMD128).
   */
  lastPath: 'generated' | 'generic' | 'wasm' | null = null;

  // ---- job-owned scratch (never shared; sized for the largest degree seen) ----
  /** Per-run parameters (kernels.ts layout). */
  private readonly params = new Float64Array(PARAMS_LENGTH);
  /** Displacement from rest, Bernstein coefficients, volume's space. */
  private disp = new Float64Array(0);
  /** Power-basis coefficients and a pass buffer. */
  private coef = new Float64Array(0);
  private tmp = new Float64Array(0);
  private readonly generic = new GenericScratch();
  private readonly variant: KernelVariant = { normals: false, indices: false, blend: false, transform: false };
  private jsKernel: FFDKernel | null = null;
  private kernelKeyValue = -1;
  private wasm: WasmFFDRunner | null = null;

  constructor(options: Partial<FFDOptions> = {}) {
    this.precision = options.precision ?? FFD_DEFAULTS.precision;
    this.tolerance = options.tolerance ?? FFD_DEFAULTS.tolerance;
    this.kernel = options.kernel ?? FFD_DEFAULTS.kernel;
  }

  /** O(1) checks run() makes too: presence, types and lengths. */
  private checkShapes(): void {
    const v = this.volume;
    if (v === null || typeof v !== 'object') throw new ElasticFFDError('FFDJob.volume', 'expected a BezierVolume, got null');
    const d = v.degree;
    if (!Array.isArray(d) || d.length !== 3) throw new ElasticFFDError('FFDJob.volume.degree', 'expected [l, m, n]');
    for (let a = 0; a < 3; a++) {
      if (!Number.isInteger(d[a]) || d[a] < 1 || d[a] > MAX_DEGREE) throw new ElasticFFDError(`FFDJob.volume.degree[${a}]`, `expected an integer from 1 to ${MAX_DEGREE}, got ${d[a]}`);
    }
    const ncp = controlPointCount(d) * 3;
    if (!isPositionArray(v.controlPoints) || v.controlPoints.length !== ncp) {
      throw new ElasticFFDError('FFDJob.volume.controlPoints', `expected a Float32Array or Float64Array of ${ncp} numbers for degree [${d.join(', ')}], got ${v.controlPoints?.length}`);
    }
    if (!(v.origin?.length === 3)) throw new ElasticFFDError('FFDJob.volume.origin', 'expected 3 numbers');
    if (!(v.axes?.length === 9)) throw new ElasticFFDError('FFDJob.volume.axes', 'expected 9 numbers');
    if (!(v.size?.length === 3)) throw new ElasticFFDError('FFDJob.volume.size', 'expected 3 numbers');
    const count = this.count;
    if (!Number.isInteger(count) || count < 0) throw new ElasticFFDError('FFDJob.count', `expected a vertex count (integer >= 0), got ${count}`);
    if (!isPositionArray(this.positionsIn)) throw new ElasticFFDError('FFDJob.positionsIn', 'expected a Float32Array or Float64Array');
    if (!isPositionArray(this.positionsOut)) throw new ElasticFFDError('FFDJob.positionsOut', 'expected a Float32Array or Float64Array');
    if (this.positionsIn.length !== count * 3) throw new ElasticFFDError('FFDJob.positionsIn', `expected 3 * count = ${count * 3} numbers, got ${this.positionsIn.length}`);
    if (this.positionsOut.length !== count * 3) throw new ElasticFFDError('FFDJob.positionsOut', `expected 3 * count = ${count * 3} numbers, got ${this.positionsOut.length}`);
    const idx = this.indices;
    if (idx !== null && !(idx instanceof Uint32Array || idx instanceof Int32Array)) throw new ElasticFFDError('FFDJob.indices', 'expected a Uint32Array, an Int32Array or null');
    const processed = idx !== null ? idx.length : count;
    if (this.blend !== null) {
      if (!(this.blend instanceof Float32Array)) throw new ElasticFFDError('FFDJob.blend', 'expected a Float32Array or null');
      if (this.blend.length !== processed) {
        throw new ElasticFFDError('FFDJob.blend', `expected one weight per processed vertex (${processed}, ${idx !== null ? 'indices.length' : 'count'}), got ${this.blend.length}`);
      }
    }
    if ((this.normalsIn === null) !== (this.normalsOut === null)) throw new ElasticFFDError(this.normalsIn === null ? 'FFDJob.normalsIn' : 'FFDJob.normalsOut', 'normalsIn and normalsOut go together: set both or neither');
    if (this.normalsIn !== null) {
      if (!isPositionArray(this.normalsIn) || this.normalsIn.length !== count * 3) throw new ElasticFFDError('FFDJob.normalsIn', `expected a Float32Array or Float64Array of 3 * count = ${count * 3} numbers`);
      if (!isPositionArray(this.normalsOut) || this.normalsOut.length !== count * 3) throw new ElasticFFDError('FFDJob.normalsOut', `expected a Float32Array or Float64Array of 3 * count = ${count * 3} numbers`);
    }
    if ((this.toVolume === null) !== (this.fromVolume === null)) throw new ElasticFFDError(this.toVolume === null ? 'FFDJob.toVolume' : 'FFDJob.fromVolume', 'toVolume and fromVolume go together: set both or neither');
    if (this.toVolume !== null && !(this.toVolume.length === 16)) throw new ElasticFFDError('FFDJob.toVolume', 'expected a 4x4 column-major matrix (16 numbers)');
    if (this.fromVolume !== null && !(this.fromVolume.length === 16)) throw new ElasticFFDError('FFDJob.fromVolume', 'expected a 4x4 column-major matrix (16 numbers)');
    if (this.precision !== 'f32' && this.precision !== 'f64') throw new ElasticFFDError('FFDJob.precision', `expected 'f32' or 'f64', got ${JSON.stringify(this.precision)}`);
    if (!(this.tolerance >= 0 && this.tolerance < Infinity)) throw new ElasticFFDError('FFDJob.tolerance', `expected a finite number >= 0, got ${this.tolerance}`);
    if (!KERNEL_CHOICES.includes(this.kernel)) throw new ElasticFFDError('FFDJob.kernel', `expected 'wasm' or 'js', got ${JSON.stringify(this.kernel)}`);
  }

  /**
   * Full check of every field (O(indices + control points)): shapes, the
   * volume (finite, sizes > 0, orthonormal axes), index range, blend weights
   * in [0, 1], finite affine matrices, no forbidden aliasing. Throws
   * ElasticFFDError naming the field (and index) at fault. Call it after
   * setting the job up or changing its arrays; run() only repeats the O(1) checks.
   */
  validate(): void {
    this.wasm?.forget(); // (the index ranges of the list: recomputed at the next run)
    this.checkShapes();
    validateVolume(this.volume as BezierVolume, 'FFDJob.volume');
    const count = this.count;
    const idx = this.indices;
    if (idx !== null) {
      const seen = new Uint8Array(count); // validate() may allocate; run() does not
      for (let q = 0; q < idx.length; q++) {
        const i = idx[q];
        if (!(i >= 0 && i < count)) throw new ElasticFFDError(`FFDJob.indices[${q}]`, `expected a vertex index from 0 to ${count - 1}, got ${i}`);
        if (seen[i]) throw new ElasticFFDError(`FFDJob.indices[${q}]`, `vertex ${i} is listed twice (in place it would be deformed twice)`);
        seen[i] = 1;
      }
    }
    const blend = this.blend;
    if (blend !== null) {
      for (let q = 0; q < blend.length; q++) {
        if (!(blend[q] >= 0 && blend[q] <= 1)) throw new ElasticFFDError(`FFDJob.blend[${q}]`, `expected a weight in [0, 1], got ${blend[q]}`);
      }
    }
    for (const [name, m] of [['toVolume', this.toVolume], ['fromVolume', this.fromVolume]] as const) {
      if (m === null) continue;
      for (let i = 0; i < 16; i++) {
        if (!Number.isFinite(m[i])) throw new ElasticFFDError(`FFDJob.${name}[${i}]`, `expected a finite number, got ${m[i]}`);
      }
      if (Math.abs(m[3]) > 1e-12 || Math.abs(m[7]) > 1e-12 || Math.abs(m[11]) > 1e-12 || Math.abs(m[15] - 1) > 1e-12) {
        throw new ElasticFFDError(`FFDJob.${name}`, 'expected an affine matrix (bottom row 0, 0, 0, 1; entries 3, 7, 11, 15)');
      }
    }
    this.checkWasmBlocks();
    const pin = this.positionsIn as PositionArray, pout = this.positionsOut as PositionArray;
    if (pin !== pout && overlaps(pin, pout)) throw new ElasticFFDError('FFDJob.positionsOut', 'overlaps positionsIn without being the same array: use the same array (in place) or separate memory');
    const nin = this.normalsIn, nout = this.normalsOut;
    if (nin !== null && nout !== null) {
      if (nin !== nout && overlaps(nin, nout)) throw new ElasticFFDError('FFDJob.normalsOut', 'overlaps normalsIn without being the same array');
      if (overlaps(nout, pin) || overlaps(nout, pout)) throw new ElasticFFDError('FFDJob.normalsOut', 'overlaps the positions');
      if (overlaps(pout, nin)) throw new ElasticFFDError('FFDJob.positionsOut', 'overlaps normalsIn');
    }
  }

  /**
   * validate()'s checks of wasmOutput / wasmInput (O(indices)): each a
   * {positions, normals, base} of integer byte addresses and a vertex base;
   * set only with `indices` (and wasmInput only with wasmOutput), as run()
   * reads them; base at most the least listed vertex; the positions block
   * (and the normals block, with normals) 4-byte aligned for float32 and,
   * where the kernels exist, inside linear memory above the module's own
   * data (__heap_base) and long enough for the list's index range, 12 bytes
   * a vertex from base to the largest listed one; no two blocks overlapping,
   * except an input block that is exactly its output block (in place: the
   * kernel reads each vertex before writing it). Not checked: that a block
   * is one the caller allocated (WasmKernels.alloc) and stays clear of the
   * kernels' scratch region, which alloc gives by construction.
   */
  private checkWasmBlocks(): void {
    const out = this.wasmOutput, inp = this.wasmInput, idx = this.indices;
    if (out === null && inp === null) return;
    if (inp !== null && out === null) throw new ElasticFFDError('FFDJob.wasmInput', 'set together with wasmOutput (run() reads the inputs from linear memory only when it writes the outputs there): set wasmOutput or leave wasmInput null');
    if (idx === null) throw new ElasticFFDError('FFDJob.wasmOutput', "needs indices (the blocks cover the list's index range): set indices or leave wasmOutput null");
    const normals = this.normalsIn !== null;
    let lo = Infinity, hi = -1;
    for (let q = 0; q < idx.length; q++) { const v = idx[q]; if (v < lo) lo = v; if (v > hi) hi = v; }
    const wk = wasmKernels();
    const memEnd = wk !== null ? wk.exports.memory.buffer.byteLength : Infinity;
    const heap = wk !== null ? wk.exports.__heap_base.value : 0;
    // [start, end) byte ranges of the blocks, for the overlap checks: out positions, out normals, in positions, in normals
    const ranges: [string, number, number][] = [];
    for (const [name, b] of [['wasmOutput', out], ['wasmInput', inp]] as const) {
      if (b === null) continue;
      if (b === undefined || typeof b !== 'object') throw new ElasticFFDError(`FFDJob.${name}`, 'expected {positions, normals, base} (byte addresses in linear memory and a vertex index) or null');
      if (!Number.isInteger(b.base) || b.base < 0) throw new ElasticFFDError(`FFDJob.${name}.base`, `expected a vertex index (integer >= 0), got ${b.base}`);
      if (idx.length > 0 && b.base > lo) throw new ElasticFFDError(`FFDJob.${name}.base`, `expected at most the least listed vertex (${lo}): listed vertex v is at positions + 12 (v - base), got ${b.base}`);
      const bytes = idx.length > 0 ? 12 * (hi - b.base + 1) : 0;
      for (const f of normals ? (['positions', 'normals'] as const) : (['positions'] as const)) {
        const a = b[f], at = `FFDJob.${name}.${f}`;
        if (!Number.isInteger(a) || a < 0) throw new ElasticFFDError(at, `expected a byte address in linear memory (integer >= 0), got ${a}`);
        if (a % 4 !== 0) throw new ElasticFFDError(at, `expected a 4-byte aligned address (float32), got ${a}`);
        if (a < heap) throw new ElasticFFDError(at, `expected an address at or above the kernels' own data (__heap_base ${heap}; a block from WasmKernels.alloc), got ${a}`);
        if (a + bytes > memEnd) throw new ElasticFFDError(at, `the block [${a}, ${a + bytes}) (12 bytes a vertex, vertices ${b.base} to ${hi}) ends past linear memory (${memEnd} bytes)`);
        ranges.push([`${name}.${f}`, a, a + bytes]);
      }
    }
    for (let i = 0; i < ranges.length; i++) {
      for (let j = 0; j < i; j++) {
        const [ni, ai, ei] = ranges[i], [nj, aj, ej] = ranges[j];
        if (!(ai < ej && aj < ei)) continue;
        // in place: an input block that is its output block (same address, same base)
        const inPlace = ni.startsWith('wasmInput') && nj === `wasmOutput.${ni.slice(10)}` && ai === aj && (inp as WasmOutput).base === (out as WasmOutput).base;
        if (!inPlace) throw new ElasticFFDError(`FFDJob.${ni}`, `the block [${ai}, ${ei}) overlaps ${nj} [${aj}, ${ej})${ni.startsWith('wasmInput') && nj.startsWith('wasmOutput') && ni.slice(10) === nj.slice(11) ? ' without being the same block with the same base (in place)' : ''}`);
      }
    }
  }

  /** Fills params and disp (and coef for the fast path) from the current fields. */
  private prepare(volume: BezierVolume, fast: boolean): void {
    const P = this.params;
    const o = volume.origin, ax = volume.axes, sz = volume.size;
    const to = this.toVolume, from = this.fromVolume;
    for (let c = 0; c < 4; c++) {
      for (let r = 0; r < 3; r++) {
        P[P_TO + c * 3 + r] = to !== null ? to[c * 4 + r] : (c === r ? 1 : 0);
        P[P_FROM + c * 3 + r] = from !== null ? from[c * 4 + r] : (c === r ? 1 : 0);
      }
    }
    for (let a = 0; a < 3; a++) { P[P_ORIGIN + a] = o[a]; P[P_SIZE + a] = sz[a]; }
    for (let i = 0; i < 9; i++) P[P_AXES + i] = ax[i];
    for (let a = 0; a < 3; a++) for (let c = 0; c < 3; c++) P[P_S + a * 3 + c] = ax[a * 3 + c] / sz[a];
    let sign = 1;
    for (let mi = 0; mi < 2; mi++) {
      const base = mi === 0 ? P_TO : P_FROM;
      for (let i = 0; i < 9; i++) MAT3[i] = P[base + i];
      cofactor3(COF, MAT3);
      for (let i = 0; i < 9; i++) P[(mi === 0 ? P_COF_TO : P_COF_FROM) + i] = COF[i];
      // det = column 0 · cofactor column 0 (inline: a double returned by a call would be boxed)
      if (MAT3[0] * COF[0] + MAT3[1] * COF[1] + MAT3[2] * COF[2] < 0) sign = -sign;
    }
    P[P_SIGN] = sign;
    P[P_LO] = -this.tolerance;
    P[P_HI] = 1 + this.tolerance;

    // displacement D = P - R (R: the rest grid, restGrid of volume.ts)
    const l = volume.degree[0], m = volume.degree[1], n = volume.degree[2];
    const N = controlPointCount(volume.degree) * 3;
    if (this.disp.length < N) {
      this.disp = new Float64Array(N);
      this.coef = new Float64Array(N);
      this.tmp = new Float64Array(N);
    }
    const D = this.disp, cp = volume.controlPoints;
    restGrid(D, volume.degree, o, ax, sz);
    for (let p = 0; p < N; p++) D[p] = cp[p] - D[p];
    if (!fast) return;
    // power basis, one axis at a time: coef[a][b][c] = Σ M_l[a][i] M_m[b][j] M_n[c][k] D[i][j][k]
    const T = this.tmp, C = this.coef;
    powerPass(T, D, l, m, n, 2);
    powerPass(C, T, l, m, n, 1);
    powerPass(T, C, l, m, n, 0);
    // result is in T: swap so that coef holds it
    this.tmp = C;
    this.coef = T;
  }

  /**
   * Deforms the processed vertices (and normals) into the output arrays.
   * Returns insideCount. Throws ElasticFFDError before writing anything when
   * a field has the wrong shape (O(1) checks; see validate for the full ones).
   */
  run(): number {
    this.checkShapes();
    const volume = this.volume as BezierVolume;
    const pin = this.positionsIn as PositionArray, pout = this.positionsOut as PositionArray;
    const idx: IndexArray | null = this.indices;
    const nin = this.normalsIn, nout = this.normalsOut;
    const v = this.variant;
    v.normals = nin !== null;
    v.indices = idx !== null;
    v.blend = this.blend !== null;
    v.transform = this.toVolume !== null;
    const l = volume.degree[0], m = volume.degree[1], n = volume.degree[2];
    const processed = idx !== null ? idx.length : this.count;
    if (this.precision === 'f32' && this.kernel === 'wasm' && pin instanceof Float32Array && pout instanceof Float32Array
      && (nin === null || (nin instanceof Float32Array && nout instanceof Float32Array))) {
      const wk = wasmKernels();
      if (wk !== null) {
        this.prepare(volume, false);
        if (this.wasm === null) this.wasm = new WasmFFDRunner();
        const inside = this.wasm.run(wk, l, m, n, this.params, this.disp, pin, pout, this.count, idx, this.blend,
          nin as Float32Array | null, nout as Float32Array | null, v.transform, idx !== null ? this.wasmOutput : null,
          idx !== null && this.wasmOutput !== null ? this.wasmInput : null);
        this.insideCount = inside;
        this.lastPath = 'wasm';
        return inside;
      }
    }
    let kernel: FFDKernel | null = null;
    if (this.precision === 'f32') {
      const key = kernelKey(l, m, n, v, pin, pout, idx, nin, nout);
      if (key !== this.kernelKeyValue) {
        this.jsKernel = getGeneratedKernel(key, l, m, n, v);
        this.kernelKeyValue = key;
      }
      kernel = this.jsKernel;
    }
    this.prepare(volume, kernel !== null);
    let inside = 0;
    if (kernel !== null) {
      const C = this.coef, P = this.params, blend = this.blend;
      for (let q0 = 0; q0 < processed; q0 += KERNEL_CHUNK) {
        inside += kernel(C, P, pin, pout, q0, Math.min(processed, q0 + KERNEL_CHUNK), idx, blend, nin, nout);
      }
    } else {
      inside = genericKernel(l, m, n, v, this.generic, this.disp, this.params, pin, pout, processed, idx, this.blend, nin, nout);
    }
    this.insideCount = inside;
    this.lastPath = kernel !== null ? 'generated' : 'generic';
    return inside;
  }

}

/**
 * One axis of the change to the power basis: dst[.., a, ..] = Σ_{q<=a}
 * M_d[a][q] src[.., q, ..] along `axis` (0: i, 1: j, 2: k) of the
 * (l+1)(m+1)(n+1) grid of 3-vectors (index ((i*(m+1)+j)*(n+1)+k)*3), d the
 * degree on that axis. FFDJob applies it once per axis.
 */
function powerPass(dst: Float64Array, src: Float64Array, l: number, m: number, n: number, axis: 0 | 1 | 2): void {
  const W = MAX_DEGREE + 1, PB = POWER_BASIS;
  const d = axis === 0 ? l : axis === 1 ? m : n;
  const stride = axis === 0 ? (m + 1) * (n + 1) * 3 : axis === 1 ? (n + 1) * 3 : 3;
  const row = d * W;
  // every line along `axis`: the cells whose index on that axis is 0
  const I = axis === 0 ? 0 : l, J = axis === 1 ? 0 : m, K = axis === 2 ? 0 : n;
  for (let i = 0; i <= I; i++) for (let j = 0; j <= J; j++) for (let k = 0; k <= K; k++) {
    const base = ((i * (m + 1) + j) * (n + 1) + k) * 3;
    for (let a = 0; a <= d; a++) {
      let x = 0, y = 0, z = 0;
      for (let q = 0; q <= a; q++) {
        const e = PB[(row + a) * W + q], o = base + q * stride;
        x += e * src[o]; y += e * src[o + 1]; z += e * src[o + 2];
      }
      const r = base + a * stride;
      dst[r] = x; dst[r + 1] = y; dst[r + 2] = z;
    }
  }
}
