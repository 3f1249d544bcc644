/**
 * A reduced basis for a sequence of per-frame vertex offsets: the morph
 * targets of a baked animation (`bake.ts`).
 *
 * Input: F frames of offsets over R rows (3 rows per deformed vertex), as the
 * columns of A (R x F). Output: r basis vectors B (R x r, the morph targets)
 * and weights W (r x F, the animated morph weights) with A ~ B W, where r is
 * the smallest rank that keeps every vertex of every frame within a
 * tolerance (a maximum error, not a least-squares one: a viewer shows the
 * worst vertex, not the average).
 *
 * Design note (why it is done this way):
 * - A truncated SVD is the best rank-r approximation in the least-squares
 *   sense, but computing it through the F x F Gram matrix costs O(R F^2 + F^3)
 *   and squares the condition number. Instead: (1) a column-pivoted
 *   Gram-Schmidt QR (modified, with one re-orthogonalisation pass) builds an
 *   orthonormal Q (R x k) whose span holds every column to a tight tolerance
 *   (a small fraction of the requested one); cost O(R F k), k << F here;
 *   (2) the small k x F matrix C = Q^T A gets an exact SVD through the k x k
 *   matrix C C^T (cyclic Jacobi: k is a few tens); (3) the singular vectors,
 *   by decreasing singular value, are added one at a time while the largest
 *   vertex error over all frames is measured, and the first rank that meets
 *   the tolerance is kept. That is the SVD of A up to the QR's tight
 *   tolerance, with the error measured on the data rather than estimated.
 * - The error of a vertex is |e| scaled by `rowScale` (e.g. an upper bound
 *   of the norm of the 3x3 matrix that maps the offset to world space), so
 *   the tolerance can be in world units. (`bake.ts` scales the rows of A
 *   itself, so that an error of 1 is the tolerance for positions and normals
 *   alike, and passes ones.)
 * - Each basis vector is scaled so that its weights lie in [-1, 1] (largest
 *   magnitude exactly 1): viewers that show morph weights as sliders (Blender)
 *   get a usable range.
 * - Measured on the built-in character (893 deformed vertices, positions and
 *   normals: 5,358 rows; throwaway probe on the 2 shared cores, December
 *   2026): 121 frames, QR rank 17, 10 vectors kept, 0.2-0.5 s; 241 frames,
 *   QR rank 19, 13 kept, 0.5-0.8 s. O(R F k): a one-time cost of the bake,
 *   not a per-frame one.
 *
 * Pure TypeScript: no Node, no three.js, no glTF.
 */
import { ElasticFFDError } from '../core/errors.ts';

export interface ReducedBasisOptions {
  /** Largest allowed error of any vertex in any frame, in the units of A times rowScale (world units for bakes). */
  tolerance: number;
  /** Largest rank kept (morph target count). */
  maxRank: number;
  /** The QR stops when every residual is below tolerance * qrFraction (the SVD then truncates from there). */
  qrFraction: number;
}

export const REDUCED_BASIS_DEFAULTS: Readonly<ReducedBasisOptions> = Object.freeze({
  tolerance: 1e-4,
  maxRank: 64,
  qrFraction: 0.05,
});

export interface ReducedBasis {
  /** Rank r (number of basis vectors). */
  rank: number;
  /** Row count R. */
  rows: number;
  /** Frame count F. */
  frames: number;
  /** Basis vectors, r of them, R values each (vector i at i * R). */
  basis: Float64Array;
  /** Weights, r per frame (frame f at f * r). */
  weights: Float64Array;
  /** Measured largest vertex error over all frames with this rank (scaled by rowScale), and the frame/vertex where it is. */
  maxError: number;
  worstFrame: number;
  worstVertex: number;
  /** Singular values of the (QR-compressed) offsets, largest first (all k of them, not only the r kept). */
  singularValues: Float64Array;
  /** Rank of the QR stage. */
  qrRank: number;
  /** True when the tolerance was met (false: maxRank was reached first). */
  converged: boolean;
}

/**
 * Computes the reduced basis of `A` (R x F, column f = frame f, stored at
 * f * R), rows grouped by 3 (one vertex); `rowScale` has one factor per vertex
 * (R / 3 values). A is not modified.
 */
export function reducedBasis(A: Float64Array, rows: number, frames: number, rowScale: Float64Array, options: Partial<ReducedBasisOptions> = {}): ReducedBasis {
  const o = { ...REDUCED_BASIS_DEFAULTS, ...options };
  if (!(o.tolerance > 0) || !Number.isFinite(o.tolerance)) throw new ElasticFFDError('reducedBasis.tolerance', `expected a finite number > 0, got ${o.tolerance}`);
  if (!Number.isInteger(o.maxRank) || o.maxRank < 0) throw new ElasticFFDError('reducedBasis.maxRank', `expected an integer >= 0, got ${o.maxRank}`);
  if (!(o.qrFraction > 0 && o.qrFraction <= 1)) throw new ElasticFFDError('reducedBasis.qrFraction', `expected a number in (0, 1], got ${o.qrFraction}`);
  if (!Number.isInteger(rows) || rows < 0 || rows % 3 !== 0) throw new ElasticFFDError('reducedBasis.rows', `expected a multiple of 3 (3 rows per vertex), got ${rows}`);
  if (!Number.isInteger(frames) || frames < 0) throw new ElasticFFDError('reducedBasis.frames', `expected an integer >= 0, got ${frames}`);
  if (A.length !== rows * frames) throw new ElasticFFDError('reducedBasis.A', `expected ${rows * frames} values (${rows} rows x ${frames} frames), got ${A.length}`);
  if (rowScale.length !== rows / 3) throw new ElasticFFDError('reducedBasis.rowScale', `expected ${rows / 3} values (one per vertex), got ${rowScale.length}`);
  const R = rows, F = frames, V = R / 3;

  // ---- (1) column-pivoted modified Gram-Schmidt on a residual copy
  const res = Float64Array.from(A);
  const colNorm2 = new Float64Array(F);
  for (let f = 0; f < F; f++) colNorm2[f] = dot(res, f * R, res, f * R, R);
  const qrTol = o.tolerance * o.qrFraction;
  const kMax = Math.min(F, V * 3, Math.max(o.maxRank * 2, o.maxRank + 8));
  const Q: Float64Array[] = [];
  const q = new Float64Array(R);
  while (Q.length < kMax) {
    if (maxVertexError(res, R, F, rowScale).error <= qrTol) break;
    let best = -1, bestN = 0;
    for (let f = 0; f < F; f++) if (colNorm2[f] > bestN) { bestN = colNorm2[f]; best = f; }
    if (best < 0 || bestN === 0) break;
    for (let r = 0; r < R; r++) q[r] = res[best * R + r];
    // re-orthogonalise against Q (the residual has lost orthogonality to rounding)
    for (const qi of Q) { const c = dot(qi, 0, q, 0, R); for (let r = 0; r < R; r++) q[r] -= c * qi[r]; }
    const n = Math.sqrt(dot(q, 0, q, 0, R));
    if (!(n > 0)) break;
    const qn = new Float64Array(R);
    for (let r = 0; r < R; r++) qn[r] = q[r] / n;
    Q.push(qn);
    for (let f = 0; f < F; f++) {
      const c = dot(qn, 0, res, f * R, R);
      const base = f * R;
      for (let r = 0; r < R; r++) res[base + r] -= c * qn[r];
      colNorm2[f] = dot(res, base, res, base, R);
    }
  }
  const k = Q.length;

  // ---- (2) SVD of C = Q^T A (k x F) through C C^T (k x k)
  const C = new Float64Array(k * F); // C[i * F + f]
  for (let i = 0; i < k; i++) for (let f = 0; f < F; f++) C[i * F + f] = dot(Q[i], 0, A, f * R, R);
  const G = new Float64Array(k * k);
  for (let i = 0; i < k; i++) {
    for (let j = i; j < k; j++) {
      let s = 0;
      for (let f = 0; f < F; f++) s += C[i * F + f] * C[j * F + f];
      G[i * k + j] = s; G[j * k + i] = s;
    }
  }
  const { values, vectors } = symmetricEigen(G, k); // vectors: column c at [r * k + c]
  const order = Array.from({ length: k }, (_, i) => i).sort((a, b) => values[b] - values[a]);
  const singularValues = Float64Array.from(order, (i) => Math.sqrt(Math.max(0, values[i])));

  // ---- (3) add singular vectors until the measured error meets the tolerance
  const err = Float64Array.from(A);
  const basisList: Float64Array[] = [];
  const weightList: Float64Array[] = [];
  let e = maxVertexError(err, R, F, rowScale);
  const rMax = Math.min(k, o.maxRank);
  for (let c = 0; c < rMax && e.error > o.tolerance; c++) {
    const col = order[c];
    if (singularValues[c] === 0) break;
    const b = new Float64Array(R);
    for (let i = 0; i < k; i++) {
      const u = vectors[i * k + col];
      if (u === 0) continue;
      const qi = Q[i];
      for (let r = 0; r < R; r++) b[r] += u * qi[r];
    }
    const w = new Float64Array(F);
    for (let f = 0; f < F; f++) {
      let s = 0;
      for (let i = 0; i < k; i++) s += vectors[i * k + col] * C[i * F + f];
      w[f] = s;
    }
    // scale: weights in [-1, 1]
    let wMax = 0;
    for (let f = 0; f < F; f++) wMax = Math.max(wMax, Math.abs(w[f]));
    if (wMax > 0) { for (let f = 0; f < F; f++) w[f] /= wMax; for (let r = 0; r < R; r++) b[r] *= wMax; }
    for (let f = 0; f < F; f++) {
      const wf = w[f];
      if (wf === 0) continue;
      const base = f * R;
      for (let r = 0; r < R; r++) err[base + r] -= wf * b[r];
    }
    basisList.push(b); weightList.push(w);
    e = maxVertexError(err, R, F, rowScale);
  }
  const r = basisList.length;
  const basis = new Float64Array(r * R);
  basisList.forEach((b, i) => basis.set(b, i * R));
  const weights = new Float64Array(F * r);
  for (let i = 0; i < r; i++) for (let f = 0; f < F; f++) weights[f * r + i] = weightList[i][f];
  return {
    rank: r, rows: R, frames: F, basis, weights,
    maxError: e.error, worstFrame: e.frame, worstVertex: e.vertex,
    singularValues, qrRank: k, converged: e.error <= o.tolerance,
  };
}

function dot(a: Float64Array, ao: number, b: Float64Array, bo: number, n: number): number {
  let s = 0;
  for (let i = 0; i < n; i++) s += a[ao + i] * b[bo + i];
  return s;
}

/** Largest |3-row block| * rowScale over all columns of M (R x F), with where it is. */
export function maxVertexError(M: Float64Array, R: number, F: number, rowScale: Float64Array): { error: number; frame: number; vertex: number } {
  let best = 0, bf = -1, bv = -1;
  const V = R / 3;
  for (let f = 0; f < F; f++) {
    const base = f * R;
    for (let v = 0; v < V; v++) {
      const i = base + 3 * v;
      const x = M[i], y = M[i + 1], z = M[i + 2];
      const d = Math.sqrt(x * x + y * y + z * z) * rowScale[v];
      if (d > best) { best = d; bf = f; bv = v; }
    }
  }
  return { error: best, frame: bf, vertex: bv };
}

/**
 * Eigen-decomposition of a symmetric n x n matrix (row-major) by cyclic
 * Jacobi rotations. Returns the eigenvalues and the eigenvectors as the
 * columns of `vectors` (row-major n x n). Converges quadratically; n is small here.
 */
export function symmetricEigen(S: Float64Array, n: number): { values: Float64Array; vectors: Float64Array } {
  const a = Float64Array.from(S);
  const v = new Float64Array(n * n);
  for (let i = 0; i < n; i++) v[i * n + i] = 1;
  let scale = 0;
  for (let i = 0; i < n * n; i++) scale = Math.max(scale, Math.abs(a[i]));
  for (let sweep = 0; sweep < 100 && scale > 0; sweep++) {
    let off = 0;
    for (let p = 0; p < n; p++) for (let q = p + 1; q < n; q++) off += a[p * n + q] * a[p * n + q];
    if (Math.sqrt(off) <= 1e-15 * scale * n) break;
    for (let p = 0; p < n; p++) {
      for (let q = p + 1; q < n; q++) {
        const apq = a[p * n + q];
        if (Math.abs(apq) <= 1e-300) continue;
        const app = a[p * n + p], aqq = a[q * n + q];
        const theta = (aqq - app) / (2 * apq);
        const t = Math.sign(theta || 1) / (Math.abs(theta) + Math.sqrt(theta * theta + 1));
        const c = 1 / Math.sqrt(t * t + 1), s = t * c;
        for (let k = 0; k < n; k++) {
          const akp = a[k * n + p], akq = a[k * n + q];
          a[k * n + p] = c * akp - s * akq;
          a[k * n + q] = s * akp + c * akq;
        }
        for (let k = 0; k < n; k++) {
          const apk = a[p * n + k], aqk = a[q * n + k];
          a[p * n + k] = c * apk - s * aqk;
          a[q * n + k] = s * apk + c * aqk;
        }
        for (let k = 0; k < n; k++) {
          const vkp = v[k * n + p], vkq = v[k * n + q];
          v[k * n + p] = c * vkp - s * vkq;
          v[k * n + q] = s * vkp + c * vkq;
        }
      }
    }
  }
  const values = new Float64Array(n);
  for (let i = 0; i < n; i++) values[i] = a[i * n + i];
  return { values, vectors: v };
}
