/**
 * Exact lattices for known maps: Bernstein interpolation on a tensor grid.
 *
 * Design note. The elastic targets of a lattice are "the lattice that makes the
 * volume equal to map F" (a stretch along the bone with a squash of the cross
 * section). Rather than deriving control points by hand for every map, we
 * sample F at the (l+1)(m+1)(n+1) equispaced parameter nodes of the box and
 * solve the tensor-product Bernstein collocation system, one small matrix per
 * axis (inverted once per degree and cached). A polynomial map of degree <= the
 * lattice degree on every axis is then reproduced exactly (to rounding), which
 * is what the stretch map is for lattices of degree >= 2 along the bone; any
 * other map is interpolated at the nodes. Cost per lattice: one F evaluation
 * per control point and three passes of (d+1)-term sums: a few microseconds for
 * a 4x3x3 lattice, done only when the stretch changes.
 */
import { ElasticFFDError } from '../errors.ts';
import { MAX_DEGREE } from '../bezier/bernstein.ts';
import { restGrid } from '../bezier/volume.ts';

const inverseCache: (Float64Array | undefined)[] = [];

function binomial(n: number, k: number): number {
  let r = 1;
  for (let i = 1; i <= k; i++) r = (r * (n - k + i)) / i;
  return r;
}

/** Inverse of the Bernstein collocation matrix A[r][i] = B(i, n, r/n), row-major (n+1)^2. Cached. */
export function bernsteinCollocationInverse(n: number): Float64Array {
  if (!Number.isInteger(n) || n < 1 || n > MAX_DEGREE) throw new ElasticFFDError('degree', `expected an integer 1..${MAX_DEGREE}, got ${n}`);
  const cached = inverseCache[n];
  if (cached) return cached;
  const N = n + 1;
  // Gauss-Jordan with partial pivoting on [A | I]
  const a = new Float64Array(N * 2 * N);
  for (let r = 0; r < N; r++) {
    const x = r / n;
    for (let i = 0; i < N; i++) a[r * 2 * N + i] = binomial(n, i) * x ** i * (1 - x) ** (n - i);
    a[r * 2 * N + N + r] = 1;
  }
  for (let c = 0; c < N; c++) {
    let p = c;
    for (let r = c + 1; r < N; r++) if (Math.abs(a[r * 2 * N + c]) > Math.abs(a[p * 2 * N + c])) p = r;
    if (p !== c) for (let k = 0; k < 2 * N; k++) { const t = a[c * 2 * N + k]; a[c * 2 * N + k] = a[p * 2 * N + k]; a[p * 2 * N + k] = t; }
    const d = a[c * 2 * N + c];
    for (let k = 0; k < 2 * N; k++) a[c * 2 * N + k] /= d;
    for (let r = 0; r < N; r++) {
      if (r === c) continue;
      const f = a[r * 2 * N + c];
      if (f !== 0) for (let k = 0; k < 2 * N; k++) a[r * 2 * N + k] -= f * a[c * 2 * N + k];
    }
  }
  const inv = new Float64Array(N * N);
  for (let r = 0; r < N; r++) for (let k = 0; k < N; k++) inv[r * N + k] = a[r * 2 * N + N + k];
  inverseCache[n] = inv;
  return inv;
}

/** A box with a Bernstein degree per axis: the part of a BezierVolume the fitter needs. */
export interface LatticeFrame {
  degree: readonly number[] | Int32Array;
  origin: ArrayLike<number>;
  /** 9: three orthonormal axes as rows. */
  axes: ArrayLike<number>;
  size: ArrayLike<number>;
}

/**
 * Fitter of control points to a map F, owning its scratch (allocated once per
 * lattice size, reused every call).
 */
export class LatticeInterpolator {
  private readonly values: Float64Array;
  private readonly tmp: Float64Array;
  private readonly p = new Float64Array(3);
  private readonly q = new Float64Array(3);
  readonly l: number;
  readonly m: number;
  readonly n: number;

  constructor(degree: readonly number[] | Int32Array) {
    this.l = degree[0]; this.m = degree[1]; this.n = degree[2];
    const count = (this.l + 1) * (this.m + 1) * (this.n + 1) * 3;
    this.values = new Float64Array(count);
    this.tmp = new Float64Array(count);
    bernsteinCollocationInverse(this.l); bernsteinCollocationInverse(this.m); bernsteinCollocationInverse(this.n);
  }

  /**
   * Writes into `out` the control points (index ((i*(m+1)+j)*(n+1)+k)*3+a) of the
   * volume over `frame` that interpolates `map` at the parameter nodes
   * (i/l, j/m, k/n). `map(out, p)` receives and returns points in the frame's
   * space and must not keep references to its arguments.
   */
  fit(out: Float32Array | Float64Array, frame: LatticeFrame, map: (out: Float64Array, p: Float64Array) => void): void {
    const { l, m, n, values, tmp, p, q } = this;
    // the parameter nodes are the rest grid of the frame; map each in place
    restGrid(values, frame.degree, frame.origin, frame.axes, frame.size);
    const count = (l + 1) * (m + 1) * (n + 1);
    for (let o = 0; o < count * 3; o += 3) {
      p[0] = values[o]; p[1] = values[o + 1]; p[2] = values[o + 2];
      map(q, p);
      values[o] = q[0]; values[o + 1] = q[1]; values[o + 2] = q[2];
    }
    // Apply A_l^-1 along i, A_m^-1 along j, A_n^-1 along k (each pass a small matrix product).
    const Il = bernsteinCollocationInverse(l), Im = bernsteinCollocationInverse(m), In = bernsteinCollocationInverse(n);
    const M = m + 1, N = n + 1, L = l + 1;
    // pass 1 (k): values -> tmp
    for (let i = 0; i < L; i++) for (let j = 0; j < M; j++) {
      const base = (i * M + j) * N;
      for (let kk = 0; kk < N; kk++) for (let a = 0; a < 3; a++) {
        let acc = 0;
        for (let r = 0; r < N; r++) acc += In[kk * N + r] * values[(base + r) * 3 + a];
        tmp[(base + kk) * 3 + a] = acc;
      }
    }
    // pass 2 (j): tmp -> values
    for (let i = 0; i < L; i++) for (let k = 0; k < N; k++) for (let jj = 0; jj < M; jj++) for (let a = 0; a < 3; a++) {
      let acc = 0;
      for (let r = 0; r < M; r++) acc += Im[jj * M + r] * tmp[((i * M + r) * N + k) * 3 + a];
      values[((i * M + jj) * N + k) * 3 + a] = acc;
    }
    // pass 3 (i): values -> out
    for (let j = 0; j < M; j++) for (let k = 0; k < N; k++) for (let ii = 0; ii < L; ii++) for (let a = 0; a < 3; a++) {
      let acc = 0;
      for (let r = 0; r < L; r++) acc += Il[ii * L + r] * values[((r * M + j) * N + k) * 3 + a];
      out[((ii * M + j) * N + k) * 3 + a] = acc;
    }
  }
}
