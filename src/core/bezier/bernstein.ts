/**
 * Bernstein polynomials B(i,n,x) = C(n,i) x^i (1-x)^(n-i) of degree 1..8 and
 * the change of basis to monomials (power basis).
 *
 * Design note: the basis values are computed with the triangular (de
 * Casteljau) recurrence B(i,n) = (1-x) B(i,n-1) + x B(i-1,n-1): no powers, no
 * binomials, stable for every x in [0,1], n(n+1)/2 multiply-adds. Derivatives
 * use B'(i,n,x) = n (B(i-1,n-1,x) - B(i,n-1,x)), taken from the degree n-1 row
 * of the same recurrence, so value and derivative cost one pass.
 *
 * All functions write into caller-owned arrays and allocate nothing.
 */
import { ElasticFFDError } from '../errors.ts';

/** Highest Bézier degree per axis the library supports. */
export const MAX_DEGREE = 8;

const BINOM = new Float64Array((MAX_DEGREE + 1) * (MAX_DEGREE + 1));
for (let n = 0; n <= MAX_DEGREE; n++) {
  BINOM[n * (MAX_DEGREE + 1)] = 1;
  for (let k = 1; k <= n; k++) {
    BINOM[n * (MAX_DEGREE + 1) + k] = BINOM[(n - 1) * (MAX_DEGREE + 1) + k - 1] + (k <= n - 1 ? BINOM[(n - 1) * (MAX_DEGREE + 1) + k] : 0);
  }
}

/** C(n, k) for 0 <= k <= n <= MAX_DEGREE (0 outside that range). */
export function binomial(n: number, k: number): number {
  if (!(n >= 0 && n <= MAX_DEGREE && k >= 0 && k <= n)) return 0;
  return BINOM[n * (MAX_DEGREE + 1) + k];
}

/** Throws unless `d` is an integer degree in 1..MAX_DEGREE. */
export function assertDegree(where: string, d: unknown): asserts d is number {
  if (typeof d !== 'number' || !Number.isInteger(d) || d < 1 || d > MAX_DEGREE) {
    throw new ElasticFFDError(where, `expected an integer degree from 1 to ${MAX_DEGREE}, got ${JSON.stringify(d)}`);
  }
}

/**
 * out[0..n] = B(i,n,x), i = 0..n. `out` needs n+1 entries; x may lie outside
 * [0,1] (the polynomials are evaluated as they are). Returns out.
 */
export function bernsteinBasis(out: Float64Array, n: number, x: number): Float64Array {
  X[0] = x;
  bernsteinBasisFrom(out, null, n, X, 0);
  return out;
}

/**
 * out[i] = B(i,n,x) and dout[i] = d/dx B(i,n,x), i = 0..n (n >= 1). `out` and
 * `dout` need n+1 entries each and must be different arrays.
 */
export function bernsteinBasisAndDerivative(out: Float64Array, dout: Float64Array, n: number, x: number): void {
  X[0] = x;
  bernsteinBasisFrom(out, dout, n, X, 0);
}

/** Scratch for the two wrappers above (module state; they are not re-entrant, nor need to be). */
const X = new Float64Array(1);

/**
 * The one implementation of the basis (the two functions above wrap it): x
 * is read from src[k] and `dout` may be null (values only). Taking no floating-point argument
 * matters in V8: a double passed to a function that is not inlined is boxed
 * (a heap allocation per call); a double read from a typed array is not.
 */
export function bernsteinBasisFrom(out: Float64Array, dout: Float64Array | null, n: number, src: Float64Array, k: number): void {
  const x = src[k], y = 1 - x;
  const top = dout === null ? n : n - 1;
  out[0] = 1;
  for (let j = 1; j <= top; j++) {
    let saved = 0;
    for (let i = 0; i < j; i++) {
      const b = out[i];
      out[i] = saved + y * b;
      saved = x * b;
    }
    out[j] = saved;
  }
  if (dout === null) return;
  // The last step of the recurrence below repeats the loop above on purpose:
  // folding it into the loop (a branch at j = n) made the value+derivative
  // path 16% (n = 3) to 30% (n = 8) slower (A/B in one process, 7 runs each,
  // median, Node 20 on the shared 2-core EPYC).
  dout[0] = -n * out[0];
  for (let i = 1; i < n; i++) dout[i] = n * (out[i - 1] - out[i]);
  dout[n] = n * out[n - 1];
  let saved = 0;
  for (let i = 0; i < n; i++) {
    const b = out[i];
    out[i] = saved + y * b;
    saved = x * b;
  }
  out[n] = saved;
}

/**
 * The reference Bernstein triple sum: out = sum_ijk B(i,l,s) B(j,m,t) B(k,n,u)
 * c[ijk] for the basis rows bs, bt, bu (from bernsteinBasisFrom) and 3-vector
 * coefficients c, index ((i*(m+1) + j)*(n+1) + k)*3, k fastest. BezierVolume's
 * evaluate uses it; the per-vertex kernels (kernels.ts) and the GPU shader
 * inline the same loop nest as deliberate mirrors and are tested against it.
 */
export function tripleSum(out: Float64Array, c: ArrayLike<number>, l: number, m: number, n: number, bs: Float64Array, bt: Float64Array, bu: Float64Array): Float64Array {
  let x = 0, y = 0, z = 0;
  let p = 0;
  for (let i = 0; i <= l; i++) {
    let ex = 0, ey = 0, ez = 0;
    for (let j = 0; j <= m; j++) {
      let cx = 0, cy = 0, cz = 0;
      for (let k = 0; k <= n; k++) {
        const b = bu[k];
        cx += b * c[p]; cy += b * c[p + 1]; cz += b * c[p + 2];
        p += 3;
      }
      const b = bt[j];
      ex += b * cx; ey += b * cy; ez += b * cz;
    }
    const b = bs[i];
    x += b * ex; y += b * ey; z += b * ez;
  }
  out[0] = x; out[1] = y; out[2] = z;
  return out;
}

/** POWER[(n*9 + a)*9 + i] = powerBasisEntry(n, a, i), for table lookups in hot loops. */
export const POWER_BASIS = new Float64Array((MAX_DEGREE + 1) ** 3);

/**
 * Entry [a][i] of the Bernstein-to-monomial matrix of degree n: the
 * coefficient of x^a in B(i,n,x), C(n,a) C(a,i) (-1)^(a-i) for i <= a, else 0.
 * So sum_i B(i,n,x) P_i = sum_a x^a (sum_i M[a][i] P_i).
 */
export function powerBasisEntry(n: number, a: number, i: number): number {
  if (i > a) return 0;
  const v = binomial(n, a) * binomial(a, i);
  return (a - i) & 1 ? -v : v;
}

for (let n = 1; n <= MAX_DEGREE; n++) {
  for (let a = 0; a <= n; a++) for (let i = 0; i <= n; i++) POWER_BASIS[(n * (MAX_DEGREE + 1) + a) * (MAX_DEGREE + 1) + i] = powerBasisEntry(n, a, i);
}
