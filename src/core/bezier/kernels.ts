/**
 * Batch FFD kernels used by FFDJob: one generated kernel per degree triple and
 * variant (the fast "f32" path) and one generic loop kernel (the "f64"
 * reference-grade path, also the fallback where `new Function` is forbidden,
 * e.g. under a Content-Security-Policy without 'unsafe-eval').
 *
 * Design note (measured on the team's 2-core Xeon, Node 20; numbers in
 * docs/bezier.md and `npm run bench`). Tricubic (4x4x4), one core: this
 * fast kernel ~15.5 M verts/s (per CPU second; the scalar floating-point
 * throughput of the core: 189 multiply-adds are ~380 flops with no FMA in
 * JS), the generic kernel ~4.6 M; with normals ~6.5 M.
 * - Both kernels evaluate the *displacement* of the lattice from rest,
 *   D = P - R, not P itself: by linear precision, X(q) = q + Σ B D. At rest
 *   D = 0 and points come back bit-for-bit; and the sums stay small, which is
 *   what makes the power basis usable at degree 8.
 * - The fast kernel works on the power (monomial) form of D, computed once
 *   per run by FFDJob, and evaluates nested Horner polynomials: for tricubic
 *   189 multiply-adds per vertex instead of ~250 for factored Bernstein sums
 *   plus the basis. Its source is generated once per (degree, variant) with
 *   `new Function`: loops fully unrolled and every coefficient hoisted into a
 *   local, because in Node 20 a typed-array read inside a loop costs bounds
 *   and detach checks that dominate such a kernel (generic loops: ~4-6 M
 *   verts/s tricubic). Horner beat explicit powers (u, u², u³) by 15%. Arithmetic is float64 (JS
 *   has no float32 arithmetic); "f32" names the path for Float32Array data.
 *   Horner on monomials amplifies rounding by up to ~2e3 per axis at degree 8
 *   (Σ|M[a][i]|); applied to the displacement in float64 that is still far
 *   below float32 resolution.
 * - The generic kernel is factored Bernstein (sum over k, then j, then i) with
 *   the triangular basis recurrence: stable at every degree, reference-grade.
 * - Both kernels compute local coordinates with the same expression as
 *   `toLocal` (multiplying by 1/size: 6% faster than dividing, measured), so
 *   inside/outside decisions agree between paths.
 */
import { MAX_DEGREE, bernsteinBasisFrom } from './bernstein.ts';

export type PositionArray = Float32Array | Float64Array;
export type IndexArray = Uint32Array | Int32Array;

/**
 * Per-run parameters shared by all kernels (Float64Array(PARAMS_LENGTH), written by FFDJob):
 * [0..11] toVolume as col0 xyz, col1 xyz, col2 xyz, translation xyz (identity when absent);
 * [12..14] origin; [15..23] axes (rows); [24..26] size; [27..38] fromVolume like toVolume;
 * [39..47] S = d(s,t,u)/dq, row-major, S[a][c] = axes[a][c] / size[a];
 * [48..56] cofactor of toVolume's 3x3 (column-major); [57..65] cofactor of fromVolume's 3x3;
 * [66] sign(det(to) * det(from)); [67] lower inside bound (-tol); [68] upper bound (1 + tol).
 */
export const P_TO = 0, P_ORIGIN = 12, P_AXES = 15, P_SIZE = 24, P_FROM = 27, P_S = 39, P_COF_TO = 48, P_COF_FROM = 57, P_SIGN = 66, P_LO = 67, P_HI = 68;
export const PARAMS_LENGTH = 69;

export interface KernelVariant {
  /** deform normals too (nin/nout) */
  normals: boolean;
  /** iterate over idx[q] instead of q */
  indices: boolean;
  /** per-vertex weight blend[q] */
  blend: boolean;
  /** toVolume / fromVolume are applied */
  transform: boolean;
}

/**
 * A batch kernel. `C`: coefficients (generated: power-basis displacement;
 * generic: Bernstein displacement), layout ((a*(m+1)+b)*(n+1)+c)*3+axis.
 * Processes q = q0..q1-1 (vertex idx[q] or q). Returns how many were inside.
 * FFDJob calls it on chunks of KERNEL_CHUNK: V8 optimises a function called
 * many times far better than one long loop entered once (on-stack
 * replacement of the generated kernel ran 3-6x slower, measured).
 * pout may be pin, nout may be nin.
 */
export type FFDKernel = (
  C: Float64Array, P: Float64Array,
  pin: PositionArray, pout: PositionArray, q0: number, q1: number,
  idx: IndexArray | null, blend: Float32Array | null,
  nin: PositionArray | null, nout: PositionArray | null,
) => number;

/** Vertices per kernel call (see FFDKernel). */
export const KERNEL_CHUNK = 512;

/**
 * Largest generated kernels used: at most this many arithmetic operators in
 * the source and this many control points. Beyond that V8 (Node 20) compiles
 * the function slowly or not at all (bytecode / register limits) and it runs
 * up to 50x slower than the generic kernel. Measured (degrees, operators,
 * M verts/s): 6,6,6 positions 2124 ops 2.4; 7,7,5 2370 ops 2.1; 5,5,5 with
 * normals 2787 ops 1.8 (generic: 0.3); 8,4,4 normals 2895 ops 1.7;
 * 7,7,6 positions (448 points) 2754 ops 0.8 (generic ~0.8); 8,8,5 positions
 * 2982 ops 0.08 (not optimised). Larger lattices use the generic kernel.
 */
export const GENERATED_OPS_LIMIT = 2800;
export const GENERATED_POINTS_LIMIT = 400;

let canGenerate: boolean | null = null;
/** Whether this runtime lets us build kernels with `new Function` (false under a strict CSP). */
export function kernelGenerationAvailable(): boolean {
  if (canGenerate === null) {
    try {
      canGenerate = new Function('return 1')() === 1;
    } catch {
      canGenerate = false;
    }
  }
  return canGenerate;
}

function horner(coefs: string[], x: string): string {
  let e = coefs[coefs.length - 1];
  for (let k = coefs.length - 2; k >= 0; k--) e = `(${e})*${x} + ${coefs[k]}`;
  return e;
}

/** Statements computing value `${name}` and derivative `${name}_d` of Σ coefs[k] x^k by simultaneous Horner. */
function hornerWithDerivative(lines: string[], name: string, coefs: string[], x: string): void {
  const n = coefs.length - 1;
  let b = coefs[n];
  let d = '';
  for (let k = n - 1; k >= 0; k--) {
    const dn = `${name}_d${k}`, bn = `${name}_b${k}`;
    lines.push(`const ${dn} = ${d ? `${d}*${x} + ${b}` : b};`);
    lines.push(`const ${bn} = ${b}*${x} + ${coefs[k]};`);
    d = dn; b = bn;
  }
  lines.push(`const ${name} = ${b}, ${name}_d = ${d};`);
}

const AX = ['x', 'y', 'z'];

/** Source of the generated kernel body for degree (l,m,n) and a variant. Exposed for tests and curiosity. */
export function generateKernelSource(l: number, m: number, n: number, v: KernelVariant, tag = ''): string {
  const N = (l + 1) * (m + 1) * (n + 1) * 3;
  // every coefficient is a local (GENERATED_POINTS_LIMIT keeps that within reason)
  const c = (a: number, b: number, k: number, ax: number) => `c${((a * (m + 1) + b) * (n + 1) + k) * 3 + ax}`;
  const L: string[] = [];
  L.push(`// elastic-ffd generated FFD kernel, power basis, degree ${l},${m},${n} ${JSON.stringify(v)} ${tag}`);
  L.push('"use strict";');
  for (let i = 0; i < N; i += 8) {
    const parts: string[] = [];
    for (let k = i; k < Math.min(N, i + 8); k++) parts.push(`c${k} = C[${k}]`);
    L.push(`const ${parts.join(', ')};`);
  }
  const p = (i: number) => `P[${i}]`;
  L.push(`const ox = ${p(P_ORIGIN)}, oy = ${p(P_ORIGIN + 1)}, oz = ${p(P_ORIGIN + 2)};`);
  L.push(`const a0 = ${p(P_AXES)}, a1 = ${p(P_AXES + 1)}, a2 = ${p(P_AXES + 2)}, a3 = ${p(P_AXES + 3)}, a4 = ${p(P_AXES + 4)}, a5 = ${p(P_AXES + 5)}, a6 = ${p(P_AXES + 6)}, a7 = ${p(P_AXES + 7)}, a8 = ${p(P_AXES + 8)};`);
  L.push(`const sz0 = ${p(P_SIZE)}, sz1 = ${p(P_SIZE + 1)}, sz2 = ${p(P_SIZE + 2)};`);
  L.push(`const i0 = 1 / sz0, i1 = 1 / sz1, i2 = 1 / sz2;`);
  L.push(`const lo = ${p(P_LO)}, hi = ${p(P_HI)};`);
  if (v.transform) {
    L.push(`const T0 = ${p(P_TO)}, T1 = ${p(P_TO + 1)}, T2 = ${p(P_TO + 2)}, T3 = ${p(P_TO + 3)}, T4 = ${p(P_TO + 4)}, T5 = ${p(P_TO + 5)}, T6 = ${p(P_TO + 6)}, T7 = ${p(P_TO + 7)}, T8 = ${p(P_TO + 8)}, T9 = ${p(P_TO + 9)}, T10 = ${p(P_TO + 10)}, T11 = ${p(P_TO + 11)};`);
    L.push(`const F0 = ${p(P_FROM)}, F1 = ${p(P_FROM + 1)}, F2 = ${p(P_FROM + 2)}, F3 = ${p(P_FROM + 3)}, F4 = ${p(P_FROM + 4)}, F5 = ${p(P_FROM + 5)}, F6 = ${p(P_FROM + 6)}, F7 = ${p(P_FROM + 7)}, F8 = ${p(P_FROM + 8)}, F9 = ${p(P_FROM + 9)}, F10 = ${p(P_FROM + 10)}, F11 = ${p(P_FROM + 11)};`);
  }
  if (v.normals) {
    L.push(`const S0 = ${p(P_S)}, S1 = ${p(P_S + 1)}, S2 = ${p(P_S + 2)}, S3 = ${p(P_S + 3)}, S4 = ${p(P_S + 4)}, S5 = ${p(P_S + 5)}, S6 = ${p(P_S + 6)}, S7 = ${p(P_S + 7)}, S8 = ${p(P_S + 8)};`);
    L.push(`const sgnTF = ${p(P_SIGN)};`);
    if (v.transform) {
      L.push(`const A0 = ${p(P_COF_TO)}, A1 = ${p(P_COF_TO + 1)}, A2 = ${p(P_COF_TO + 2)}, A3 = ${p(P_COF_TO + 3)}, A4 = ${p(P_COF_TO + 4)}, A5 = ${p(P_COF_TO + 5)}, A6 = ${p(P_COF_TO + 6)}, A7 = ${p(P_COF_TO + 7)}, A8 = ${p(P_COF_TO + 8)};`);
      L.push(`const B0 = ${p(P_COF_FROM)}, B1 = ${p(P_COF_FROM + 1)}, B2 = ${p(P_COF_FROM + 2)}, B3 = ${p(P_COF_FROM + 3)}, B4 = ${p(P_COF_FROM + 4)}, B5 = ${p(P_COF_FROM + 5)}, B6 = ${p(P_COF_FROM + 6)}, B7 = ${p(P_COF_FROM + 7)}, B8 = ${p(P_COF_FROM + 8)};`);
    }
  }
  L.push('const copyP = pout !== pin;');
  if (v.normals) L.push('const copyN = nout !== nin;');
  L.push('let inside = 0;');
  L.push('for (let q = q0; q < q1; q++) {');
  L.push(v.indices ? 'const o = idx[q] * 3;' : 'const o = q * 3;');
  L.push('const x = pin[o], y = pin[o + 1], z = pin[o + 2];');
  if (v.transform) {
    L.push('const qx = T0*x + T3*y + T6*z + T9, qy = T1*x + T4*y + T7*z + T10, qz = T2*x + T5*y + T8*z + T11;');
  } else {
    L.push('const qx = x, qy = y, qz = z;');
  }
  L.push('const rx = qx - ox, ry = qy - oy, rz = qz - oz;');
  L.push('const s = (rx*a0 + ry*a1 + rz*a2) * i0, t = (rx*a3 + ry*a4 + rz*a5) * i1, u = (rx*a6 + ry*a7 + rz*a8) * i2;');
  L.push('if (!(s >= lo && s <= hi && t >= lo && t <= hi && u >= lo && u <= hi)) {');
  L.push('if (copyP) { pout[o] = x; pout[o + 1] = y; pout[o + 2] = z; }');
  if (v.normals) L.push('if (copyN) { nout[o] = nin[o]; nout[o + 1] = nin[o + 1]; nout[o + 2] = nin[o + 2]; }');
  L.push('continue;');
  L.push('}');
  L.push('inside++;');
  if (!v.normals) {
    for (let a = 0; a <= l; a++) {
      for (let b = 0; b <= m; b++) {
        for (let ax = 0; ax < 3; ax++) {
          const cs: string[] = [];
          for (let k = 0; k <= n; k++) cs.push(c(a, b, k, ax));
          L.push(`const h${a}_${b}${AX[ax]} = ${horner(cs, 'u')};`);
        }
      }
      for (let ax = 0; ax < 3; ax++) {
        const hs: string[] = [];
        for (let b = 0; b <= m; b++) hs.push(`h${a}_${b}${AX[ax]}`);
        L.push(`const g${a}${AX[ax]} = ${horner(hs, 't')};`);
      }
    }
    for (let ax = 0; ax < 3; ax++) {
      const gs: string[] = [];
      for (let a = 0; a <= l; a++) gs.push(`g${a}${AX[ax]}`);
      L.push(`const d${AX[ax]} = ${horner(gs, 's')};`);
    }
  } else {
    for (let a = 0; a <= l; a++) {
      for (let b = 0; b <= m; b++) {
        for (let ax = 0; ax < 3; ax++) {
          const cs: string[] = [];
          for (let k = 0; k <= n; k++) cs.push(c(a, b, k, ax));
          hornerWithDerivative(L, `h${a}_${b}${AX[ax]}`, cs, 'u'); // h, h_d = d/du
        }
      }
      for (let ax = 0; ax < 3; ax++) {
        const hs: string[] = [], hus: string[] = [];
        for (let b = 0; b <= m; b++) { hs.push(`h${a}_${b}${AX[ax]}`); hus.push(`h${a}_${b}${AX[ax]}_d`); }
        hornerWithDerivative(L, `g${a}${AX[ax]}`, hs, 't'); // g, g_d = d/dt
        L.push(`const g${a}${AX[ax]}_u = ${horner(hus, 't')};`);
      }
    }
    for (let ax = 0; ax < 3; ax++) {
      const gs: string[] = [], gts: string[] = [], gus: string[] = [];
      for (let a = 0; a <= l; a++) { gs.push(`g${a}${AX[ax]}`); gts.push(`g${a}${AX[ax]}_d`); gus.push(`g${a}${AX[ax]}_u`); }
      hornerWithDerivative(L, `d${AX[ax]}`, gs, 's'); // d, d_d = d/ds
      L.push(`const d${AX[ax]}_t = ${horner(gts, 's')};`);
      L.push(`const d${AX[ax]}_u = ${horner(gus, 's')};`);
    }
  }
  L.push(v.blend ? 'const w = blend[q];' : 'const w = 1;');
  L.push(v.blend ? 'const X = qx + w*dx, Y = qy + w*dy, Z = qz + w*dz;' : 'const X = qx + dx, Y = qy + dy, Z = qz + dz;');
  if (v.transform) {
    L.push('pout[o] = F0*X + F3*Y + F6*Z + F9; pout[o + 1] = F1*X + F4*Y + F7*Z + F10; pout[o + 2] = F2*X + F5*Y + F8*Z + F11;');
  } else {
    L.push('pout[o] = X; pout[o + 1] = Y; pout[o + 2] = Z;');
  }
  if (v.normals) {
    // Jw = I + w * [dΔ/ds dΔ/dt dΔ/du] * S  (volume space), entries Jrc
    for (let r = 0; r < 3; r++) {
      for (let cc = 0; cc < 3; cc++) {
        const R = AX[r];
        L.push(`const J${r}${cc} = ${r === cc ? '1 + ' : ''}w*(d${R}_d*S${cc} + d${R}_t*S${3 + cc} + d${R}_u*S${6 + cc});`);
      }
    }
    L.push('const K00 = J11*J22 - J12*J21, K01 = J12*J20 - J10*J22, K02 = J10*J21 - J11*J20;');
    L.push('const K10 = J02*J21 - J01*J22, K11 = J00*J22 - J02*J20, K12 = J01*J20 - J00*J21;');
    L.push('const K20 = J01*J12 - J02*J11, K21 = J02*J10 - J00*J12, K22 = J00*J11 - J01*J10;');
    L.push('const det = J00*K00 + J01*K01 + J02*K02;');
    L.push('const nx0 = nin[o], ny0 = nin[o + 1], nz0 = nin[o + 2];');
    if (v.transform) {
      L.push('const n1x = A0*nx0 + A3*ny0 + A6*nz0, n1y = A1*nx0 + A4*ny0 + A7*nz0, n1z = A2*nx0 + A5*ny0 + A8*nz0;');
    } else {
      L.push('const n1x = nx0, n1y = ny0, n1z = nz0;');
    }
    L.push('const n2x = K00*n1x + K01*n1y + K02*n1z, n2y = K10*n1x + K11*n1y + K12*n1z, n2z = K20*n1x + K21*n1y + K22*n1z;');
    if (v.transform) {
      L.push('const n3x = B0*n2x + B3*n2y + B6*n2z, n3y = B1*n2x + B4*n2y + B7*n2z, n3z = B2*n2x + B5*n2y + B8*n2z;');
    } else {
      L.push('const n3x = n2x, n3y = n2y, n3z = n2z;');
    }
    L.push('const len = Math.sqrt(n3x*n3x + n3y*n3y + n3z*n3z);');
    L.push('if (len > 0 && len < Infinity) { const k = (det < 0 ? -sgnTF : sgnTF) / len; nout[o] = n3x*k; nout[o + 1] = n3y*k; nout[o + 2] = n3z*k; }');
    L.push('else if (copyN) { nout[o] = nx0; nout[o + 1] = ny0; nout[o + 2] = nz0; }');
  }
  L.push('}');
  L.push('return inside;');
  return L.join('\n');
}

const CACHE = new Map<number, FFDKernel | null>();

function typeCode(a: ArrayLike<number> | null): number {
  if (a === null) return 0;
  if (a instanceof Float32Array) return 1;
  if (a instanceof Float64Array) return 2;
  if (a instanceof Uint32Array) return 3;
  return 4; // Int32Array
}

/**
 * A number naming (degree, variant, element types of the arrays): a kernel is
 * generated per key, so that V8's type feedback in each stays monomorphic.
 * Computing it allocates nothing (the job compares it with the last one).
 */
export function kernelKey(
  l: number, m: number, n: number, v: KernelVariant,
  pin: PositionArray, pout: PositionArray, idx: IndexArray | null, nin: PositionArray | null, nout: PositionArray | null,
): number {
  let k = (l * 9 + m) * 9 + n;
  k = k * 16 + (+v.normals) + 2 * (+v.indices) + 4 * (+v.blend) + 8 * (+v.transform);
  k = ((((k * 5 + typeCode(pin)) * 5 + typeCode(pout)) * 5 + typeCode(idx)) * 5 + typeCode(nin)) * 5 + typeCode(nout);
  return k;
}

/**
 * The generated kernel for `key` (see kernelKey; the other arguments must be
 * those it was computed from). Built on first use and cached for the
 * process; null when kernel generation is unavailable or the kernel would
 * be too large to be optimised (GENERATED_OPS_LIMIT, GENERATED_POINTS_LIMIT): the caller then
 * uses genericKernel.
 */
export function getGeneratedKernel(key: number, l: number, m: number, n: number, v: KernelVariant): FFDKernel | null {
  const k = CACHE.get(key);
  if (k !== undefined) return k;
  if (!kernelGenerationAvailable()) return null;
  const source = generateKernelSource(l, m, n, v, `key ${key}`);
  const ops = source.match(/[*+-]/g)?.length ?? 0;
  const made = ops <= GENERATED_OPS_LIMIT && (l + 1) * (m + 1) * (n + 1) <= GENERATED_POINTS_LIMIT
    ? new Function('C', 'P', 'pin', 'pout', 'q0', 'q1', 'idx', 'blend', 'nin', 'nout', source) as FFDKernel
    : null;
  CACHE.set(key, made);
  return made;
}

/** Scratch of the generic kernel (basis values and derivatives per axis); one per job. */
export class GenericScratch {
  readonly bs = new Float64Array(MAX_DEGREE + 1);
  readonly bt = new Float64Array(MAX_DEGREE + 1);
  readonly bu = new Float64Array(MAX_DEGREE + 1);
  readonly ds = new Float64Array(MAX_DEGREE + 1);
  readonly dt = new Float64Array(MAX_DEGREE + 1);
  readonly du = new Float64Array(MAX_DEGREE + 1);
  /** s, t, u of the current vertex (passed to the basis through memory, see bernsteinBasisFrom). */
  readonly stu = new Float64Array(3);
}

/**
 * The generic reference-grade kernel: factored Bernstein sums over the
 * displacement D (Bernstein coefficients, volume's space). Same contract as
 * FFDKernel plus the degree and a scratch array.
 */
export function genericKernel(
  l: number, m: number, n: number, v: KernelVariant, scratch: GenericScratch,
  D: Float64Array, P: Float64Array,
  pin: PositionArray, pout: PositionArray, count: number,
  idx: IndexArray | null, blend: Float32Array | null,
  nin: PositionArray | null, nout: PositionArray | null,
): number {
  const bs = scratch.bs, bt = scratch.bt, bu = scratch.bu, ds = scratch.ds, dt = scratch.dt, du = scratch.du, stu = scratch.stu;
  const ox = P[P_ORIGIN], oy = P[P_ORIGIN + 1], oz = P[P_ORIGIN + 2];
  const a0 = P[P_AXES], a1 = P[P_AXES + 1], a2 = P[P_AXES + 2], a3 = P[P_AXES + 3], a4 = P[P_AXES + 4], a5 = P[P_AXES + 5], a6 = P[P_AXES + 6], a7 = P[P_AXES + 7], a8 = P[P_AXES + 8];
  const i0 = 1 / P[P_SIZE], i1 = 1 / P[P_SIZE + 1], i2 = 1 / P[P_SIZE + 2];
  const lo = P[P_LO], hi = P[P_HI];
  const copyP = pout !== pin;
  const copyN = nout !== nin;
  const normals = v.normals && nin !== null && nout !== null;
  const Nin = nin as PositionArray, Nout = nout as PositionArray;
  let inside = 0;
  for (let q = 0; q < count; q++) {
    const o = (v.indices && idx !== null ? idx[q] : q) * 3;
    const x = pin[o], y = pin[o + 1], z = pin[o + 2];
    let qx = x, qy = y, qz = z;
    if (v.transform) {
      qx = P[0] * x + P[3] * y + P[6] * z + P[9];
      qy = P[1] * x + P[4] * y + P[7] * z + P[10];
      qz = P[2] * x + P[5] * y + P[8] * z + P[11];
    }
    const rx = qx - ox, ry = qy - oy, rz = qz - oz;
    const s = (rx * a0 + ry * a1 + rz * a2) * i0, t = (rx * a3 + ry * a4 + rz * a5) * i1, u = (rx * a6 + ry * a7 + rz * a8) * i2;
    if (!(s >= lo && s <= hi && t >= lo && t <= hi && u >= lo && u <= hi)) {
      if (copyP) { pout[o] = x; pout[o + 1] = y; pout[o + 2] = z; }
      if (normals && copyN) { Nout[o] = Nin[o]; Nout[o + 1] = Nin[o + 1]; Nout[o + 2] = Nin[o + 2]; }
      continue;
    }
    inside++;
    const w = v.blend && blend !== null ? blend[q] : 1;
    let dx = 0, dy = 0, dz = 0;
    let sx = 0, sy = 0, sz = 0, tx = 0, ty = 0, tz = 0, ux = 0, uy = 0, uz = 0;
    // Deliberate mirror of bernstein.ts tripleSum (and, with the derivatives,
    // of volume.ts evaluateWithPartials), inlined so that the per-vertex loop
    // makes no call and keeps its sums in registers; test/core/bezier/job.test.ts
    // holds this path, and volume.test.ts tripleSum, to the independent
    // textbook sum (test/core/bezier/textbook.ts) at 1e-12.
    if (!normals) {
      stu[0] = s; stu[1] = t; stu[2] = u;
      bernsteinBasisFrom(bs, null, l, stu, 0); bernsteinBasisFrom(bt, null, m, stu, 1); bernsteinBasisFrom(bu, null, n, stu, 2);
      let p = 0;
      for (let i = 0; i <= l; i++) {
        let ex = 0, ey = 0, ez = 0;
        for (let j = 0; j <= m; j++) {
          let cx = 0, cy = 0, cz = 0;
          for (let k = 0; k <= n; k++) {
            const b = bu[k];
            cx += b * D[p]; cy += b * D[p + 1]; cz += b * D[p + 2];
            p += 3;
          }
          const b = bt[j];
          ex += b * cx; ey += b * cy; ez += b * cz;
        }
        const b = bs[i];
        dx += b * ex; dy += b * ey; dz += b * ez;
      }
    } else {
      stu[0] = s; stu[1] = t; stu[2] = u;
      bernsteinBasisFrom(bs, ds, l, stu, 0); bernsteinBasisFrom(bt, dt, m, stu, 1); bernsteinBasisFrom(bu, du, n, stu, 2);
      let p = 0;
      for (let i = 0; i <= l; i++) {
        let ex = 0, ey = 0, ez = 0, etx = 0, ety = 0, etz = 0, eux = 0, euy = 0, euz = 0;
        for (let j = 0; j <= m; j++) {
          let cx = 0, cy = 0, cz = 0, cux = 0, cuy = 0, cuz = 0;
          for (let k = 0; k <= n; k++) {
            const b = bu[k], d = du[k];
            const px = D[p], py = D[p + 1], pz = D[p + 2];
            cx += b * px; cy += b * py; cz += b * pz;
            cux += d * px; cuy += d * py; cuz += d * pz;
            p += 3;
          }
          const b = bt[j], d = dt[j];
          ex += b * cx; ey += b * cy; ez += b * cz;
          etx += d * cx; ety += d * cy; etz += d * cz;
          eux += b * cux; euy += b * cuy; euz += b * cuz;
        }
        const b = bs[i], d = ds[i];
        dx += b * ex; dy += b * ey; dz += b * ez;
        sx += d * ex; sy += d * ey; sz += d * ez;
        tx += b * etx; ty += b * ety; tz += b * etz;
        ux += b * eux; uy += b * euy; uz += b * euz;
      }
    }
    const X = qx + w * dx, Y = qy + w * dy, Z = qz + w * dz;
    if (v.transform) {
      pout[o] = P[P_FROM] * X + P[P_FROM + 3] * Y + P[P_FROM + 6] * Z + P[P_FROM + 9];
      pout[o + 1] = P[P_FROM + 1] * X + P[P_FROM + 4] * Y + P[P_FROM + 7] * Z + P[P_FROM + 10];
      pout[o + 2] = P[P_FROM + 2] * X + P[P_FROM + 5] * Y + P[P_FROM + 8] * Z + P[P_FROM + 11];
    } else {
      pout[o] = X; pout[o + 1] = Y; pout[o + 2] = Z;
    }
    if (normals) {
      // Jw = I + w [dΔ/ds dΔ/dt dΔ/du] S, volume space
      const S = P_S;
      const J00 = 1 + w * (sx * P[S] + tx * P[S + 3] + ux * P[S + 6]);
      const J01 = w * (sx * P[S + 1] + tx * P[S + 4] + ux * P[S + 7]);
      const J02 = w * (sx * P[S + 2] + tx * P[S + 5] + ux * P[S + 8]);
      const J10 = w * (sy * P[S] + ty * P[S + 3] + uy * P[S + 6]);
      const J11 = 1 + w * (sy * P[S + 1] + ty * P[S + 4] + uy * P[S + 7]);
      const J12 = w * (sy * P[S + 2] + ty * P[S + 5] + uy * P[S + 8]);
      const J20 = w * (sz * P[S] + tz * P[S + 3] + uz * P[S + 6]);
      const J21 = w * (sz * P[S + 1] + tz * P[S + 4] + uz * P[S + 7]);
      const J22 = 1 + w * (sz * P[S + 2] + tz * P[S + 5] + uz * P[S + 8]);
      const K00 = J11 * J22 - J12 * J21, K01 = J12 * J20 - J10 * J22, K02 = J10 * J21 - J11 * J20;
      const K10 = J02 * J21 - J01 * J22, K11 = J00 * J22 - J02 * J20, K12 = J01 * J20 - J00 * J21;
      const K20 = J01 * J12 - J02 * J11, K21 = J02 * J10 - J00 * J12, K22 = J00 * J11 - J01 * J10;
      const det = J00 * K00 + J01 * K01 + J02 * K02;
      const nx0 = Nin[o], ny0 = Nin[o + 1], nz0 = Nin[o + 2];
      let n1x = nx0, n1y = ny0, n1z = nz0;
      if (v.transform) {
        const A = P_COF_TO;
        n1x = P[A] * nx0 + P[A + 3] * ny0 + P[A + 6] * nz0;
        n1y = P[A + 1] * nx0 + P[A + 4] * ny0 + P[A + 7] * nz0;
        n1z = P[A + 2] * nx0 + P[A + 5] * ny0 + P[A + 8] * nz0;
      }
      let nx = K00 * n1x + K01 * n1y + K02 * n1z, ny = K10 * n1x + K11 * n1y + K12 * n1z, nz = K20 * n1x + K21 * n1y + K22 * n1z;
      if (v.transform) {
        const Bf = P_COF_FROM;
        const mx = P[Bf] * nx + P[Bf + 3] * ny + P[Bf + 6] * nz;
        const my = P[Bf + 1] * nx + P[Bf + 4] * ny + P[Bf + 7] * nz;
        const mz = P[Bf + 2] * nx + P[Bf + 5] * ny + P[Bf + 8] * nz;
        nx = mx; ny = my; nz = mz;
      }
      const len = Math.sqrt(nx * nx + ny * ny + nz * nz);
      if (len > 0 && len < Infinity) {
        const kk = (det < 0 ? -P[P_SIGN] : P[P_SIGN]) / len;
        Nout[o] = nx * kk; Nout[o + 1] = ny * kk; Nout[o + 2] = nz * kk;
      } else if (copyN) {
        Nout[o] = nx0; Nout[o + 1] = ny0; Nout[o + 2] = nz0;
      }
    }
  }
  return inside;
}
