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
 * per control point and three passes of sums over each row's nonzero entries
 * (the first and last rows of every inverse are unit rows), done only when the
 * stretch changes: every frame on a reaching arm. A caller that evaluates F at
 * the nodes itself passes the samples (`fitSamples`). Measured (AMD EPYC, 2 shared
 * cores, load ~7, /tmp probe: BoneLattice.setStretchTarget on the paper
 * workload's 5x3x3 forearm, refitting each call, with its inertial shift and
 * target check; blocks of 2000 calls alternating with 8fd9b6d, both import
 * orders): 2.48 / 2.39 us against 7.31 / 7.17 (0.34x, 0.33x), same bits.
 * Since session 7 the bone lattice fits no samples per frame: the fit is
 * linear in the samples, so it fits each term of the stretch map once
 * (bone-lattice.ts, `fitAxial`) and combines the three fits per frame (the
 * same numbers to float64 rounding: at most 2.8e-15 of the bone length).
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
 * The nonzero entries of a collocation inverse, row by row in column order:
 * row r's are e = start[r] .. start[r+1]-1, at column col[e], value w[e]. The
 * first and last rows are (1, 0, ..., 0) and (0, ..., 0, 1) (a Bézier curve
 * passes through its end points), and degree 2's middle row is dense: over a
 * 5x3x3 lattice the three passes sum 909 products instead of 1,485.
 */
interface SparseRows { start: Int32Array; col: Int32Array; w: Float64Array }

function sparseRows(n: number): SparseRows {
  const inv = bernsteinCollocationInverse(n), N = n + 1;
  const start = new Int32Array(N + 1), col: number[] = [], w: number[] = [];
  for (let r = 0; r < N; r++) {
    for (let c = 0; c < N; c++) if (inv[r * N + c] !== 0) { col.push(c); w.push(inv[r * N + c]); }
    start[r + 1] = col.length;
  }
  return { start, col: Int32Array.from(col), w: Float64Array.from(w) };
}

/**
 * One pass of the tensor solve along an axis: for the line of points starting
 * at number b with stride S (numbers), dst[b + r S + a] = sum over the row's
 * nonzero entries of w · src[b + col S + a] (a = 0..2), accumulated from 0 in
 * column order. Skipping the exact zeros leaves every sum bitwise what the
 * dense sum gives (each skipped term is a signed zero added to a sum that
 * started at +0), for finite samples.
 */
function solveLine(src: Float64Array, dst: Float32Array | Float64Array, b: number, S: number, rows: SparseRows): void {
  const st = rows.start, cols = rows.col, ws = rows.w, N = st.length - 1;
  for (let r = 0; r < N; r++) {
    let a0 = 0, a1 = 0, a2 = 0;
    for (let e = st[r], end = st[r + 1]; e < end; e++) {
      const w = ws[e], q = b + cols[e] * S;
      a0 += w * src[q]; a1 += w * src[q + 1]; a2 += w * src[q + 2];
    }
    const o = b + r * S;
    dst[o] = a0; dst[o + 1] = a1; dst[o + 2] = a2;
  }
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
  private readonly rowsL: SparseRows;
  private readonly rowsM: SparseRows;
  private readonly rowsN: SparseRows;
  readonly l: number;
  readonly m: number;
  readonly n: number;

  constructor(degree: readonly number[] | Int32Array) {
    this.l = degree[0]; this.m = degree[1]; this.n = degree[2];
    const count = (this.l + 1) * (this.m + 1) * (this.n + 1) * 3;
    this.values = new Float64Array(count);
    this.tmp = new Float64Array(count);
    this.rowsL = sparseRows(this.l); this.rowsM = sparseRows(this.m); this.rowsN = sparseRows(this.n);
  }

  /**
   * Writes into `out` the control points (index ((i*(m+1)+j)*(n+1)+k)*3+a) of the
   * volume over `frame` that interpolates `map` at the parameter nodes
   * (i/l, j/m, k/n). `map(out, p)` receives and returns points in the frame's
   * space and must not keep references to its arguments.
   */
  fit(out: Float32Array | Float64Array, frame: LatticeFrame, map: (out: Float64Array, p: Float64Array) => void): void {
    const { l, m, n, values, p, q } = this;
    // the parameter nodes are the rest grid of the frame; map each in place
    restGrid(values, frame.degree, frame.origin, frame.axes, frame.size);
    const count = (l + 1) * (m + 1) * (n + 1);
    for (let o = 0; o < count * 3; o += 3) {
      p[0] = values[o]; p[1] = values[o + 1]; p[2] = values[o + 2];
      map(q, p);
      values[o] = q[0]; values[o + 1] = q[1]; values[o + 2] = q[2];
    }
    this.fitSamples(out, values);
  }

  /**
   * The solve of `fit` alone, for a caller that evaluates F at the nodes
   * itself (the per-frame stretch targets, bone-lattice.ts: the nodes are
   * computed once there): `samples` holds F at the node (i/l, j/m, k/n) of
   * the frame's rest grid (`restGrid`, same layout as `out`); it is not
   * modified. The same bits as `fit` with a map giving those samples.
   */
  fitSamples(out: Float32Array | Float64Array, samples: Float64Array): void {
    const { l, m, n, values, tmp } = this;
    if (samples.length < values.length) throw new ElasticFFDError('samples', `expected ${values.length} numbers, got ${samples.length}`);
    // Apply A_n^-1 along k, A_m^-1 along j, A_l^-1 along i (each pass a small matrix product over lines of points).
    const M = m + 1, N = n + 1, L = l + 1;
    // pass 1 (k, stride 3): samples -> tmp
    for (let i = 0; i < L; i++) for (let j = 0; j < M; j++) solveLine(samples, tmp, (i * M + j) * N * 3, 3, this.rowsN);
    // pass 2 (j, stride N*3): tmp -> values
    for (let i = 0; i < L; i++) for (let k = 0; k < N; k++) solveLine(tmp, values, (i * M * N + k) * 3, N * 3, this.rowsM);
    // pass 3 (i, stride M*N*3): values -> out
    for (let j = 0; j < M; j++) for (let k = 0; k < N; k++) solveLine(values, out, (j * N + k) * 3, M * N * 3, this.rowsL);
  }
}
