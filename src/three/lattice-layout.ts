/**
 * Control-point layout of a Bézier lattice, as the core stores it
 * (src/core/bezier, src/core/deformer/interpolate.ts): point (i, j, k) of a
 * lattice of degree [l, m, n] is point number ((i*(m+1) + j)*(n+1) + k), its
 * coordinates at 3 times that in the Float32Array.
 */
import { ElasticFFDError } from '../core/errors.ts';

/** Number of control points of a lattice of degree [l, m, n]. */
export function latticePointCount(degree: ArrayLike<number>): number {
  return (degree[0] + 1) * (degree[1] + 1) * (degree[2] + 1);
}

/** Point number of control point (i, j, k). */
export function latticeIndex(i: number, j: number, k: number, degree: ArrayLike<number>): number {
  return (i * (degree[1] + 1) + j) * (degree[2] + 1) + k;
}

/**
 * The lattice's edges: pairs of point numbers joining neighbours along each
 * axis, 2 per edge; l(m+1)(n+1) + (l+1)m(n+1) + (l+1)(m+1)n edges. `base` is
 * added to every number (to pack several lattices in one geometry).
 */
export function latticeEdges(degree: ArrayLike<number>, base = 0): Uint32Array {
  const l = degree[0], m = degree[1], n = degree[2];
  for (let a = 0; a < 3; a++) {
    if (!Number.isInteger(degree[a]) || degree[a] < 1) {
      throw new ElasticFFDError(`degree[${a}]`, `expected an integer >= 1, got ${degree[a]}`);
    }
  }
  const count = l * (m + 1) * (n + 1) + (l + 1) * m * (n + 1) + (l + 1) * (m + 1) * n;
  const out = new Uint32Array(2 * count);
  let e = 0;
  for (let i = 0; i <= l; i++) {
    for (let j = 0; j <= m; j++) {
      for (let k = 0; k <= n; k++) {
        const p = base + latticeIndex(i, j, k, degree);
        if (i < l) { out[e++] = p; out[e++] = base + latticeIndex(i + 1, j, k, degree); }
        if (j < m) { out[e++] = p; out[e++] = base + latticeIndex(i, j + 1, k, degree); }
        if (k < n) { out[e++] = p; out[e++] = base + latticeIndex(i, j, k + 1, degree); }
      }
    }
  }
  return out;
}
