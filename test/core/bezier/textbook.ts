/**
 * The textbook definition of a trivariate Bézier volume, written here
 * independently of src/core/bezier: explicit binomials from factorials,
 * Bernstein polynomials from powers, one unfactored triple sum with a product
 * per term, local coordinates by dot products and a division. Float64.
 * Slow on purpose: it is the truth the fast kernels are measured against.
 */

import { rng } from '../../helpers/random.ts';

export { rng };

export function factorial(n: number): number {
  let f = 1;
  for (let i = 2; i <= n; i++) f *= i;
  return f;
}

export function binom(n: number, k: number): number {
  return factorial(n) / (factorial(k) * factorial(n - k));
}

export function bern(i: number, n: number, x: number): number {
  return binom(n, i) * Math.pow(x, i) * Math.pow(1 - x, n - i);
}

export interface TextbookLattice {
  degree: [number, number, number];
  origin: ArrayLike<number>;
  axes: ArrayLike<number>; // 9, rows
  size: ArrayLike<number>;
  controlPoints: ArrayLike<number>;
}

/** X(s,t,u) = Σi Σj Σk B(i,l,s) B(j,m,t) B(k,n,u) P[i][j][k], flat index ((i*(m+1)+j)*(n+1)+k)*3+a. */
export function textbookLocal(L: TextbookLattice, s: number, t: number, u: number): [number, number, number] {
  const [l, m, n] = L.degree;
  const out: [number, number, number] = [0, 0, 0];
  for (let i = 0; i <= l; i++) {
    for (let j = 0; j <= m; j++) {
      for (let k = 0; k <= n; k++) {
        const w = bern(i, l, s) * bern(j, m, t) * bern(k, n, u);
        const idx = ((i * (m + 1) + j) * (n + 1) + k) * 3;
        for (let a = 0; a < 3; a++) out[a] += w * L.controlPoints[idx + a];
      }
    }
  }
  return out;
}

/** (s,t,u)_a = ((p - origin) · axis_a) / size_a */
export function textbookLocalCoords(L: TextbookLattice, p: ArrayLike<number>): [number, number, number] {
  const r = [p[0] - L.origin[0], p[1] - L.origin[1], p[2] - L.origin[2]];
  const out: [number, number, number] = [0, 0, 0];
  for (let a = 0; a < 3; a++) out[a] = (r[0] * L.axes[a * 3] + r[1] * L.axes[a * 3 + 1] + r[2] * L.axes[a * 3 + 2]) / L.size[a];
  return out;
}

export const TEXTBOOK_TOLERANCE = 1e-9;

export function textbookInside(L: TextbookLattice, p: ArrayLike<number>, tol = TEXTBOOK_TOLERANCE): boolean {
  const c = textbookLocalCoords(L, p);
  return c.every((x) => x >= -tol && x <= 1 + tol);
}

/** The FFD of a point: X(local(p)) inside the box, p itself outside. */
export function textbookPoint(L: TextbookLattice, p: ArrayLike<number>): [number, number, number] {
  if (!textbookInside(L, p)) return [p[0], p[1], p[2]];
  const [s, t, u] = textbookLocalCoords(L, p);
  return textbookLocal(L, s, t, u);
}

/** Jacobian dX/dp by central differences of textbookLocal (ignores the box test), row-major J[r][c]. */
export function textbookJacobianFD(L: TextbookLattice, p: ArrayLike<number>, h = 1e-6): number[][] {
  const J = [[0, 0, 0], [0, 0, 0], [0, 0, 0]];
  for (let c = 0; c < 3; c++) {
    const pp = [p[0], p[1], p[2]], pm = [p[0], p[1], p[2]];
    pp[c] += h; pm[c] -= h;
    const a = textbookLocal(L, ...textbookLocalCoords(L, pp));
    const b = textbookLocal(L, ...textbookLocalCoords(L, pm));
    for (let r = 0; r < 3; r++) J[r][c] = (a[r] - b[r]) / (2 * h);
  }
  return J;
}

/** Inverse of a row-major 3x3 by the adjugate. */
export function inverse3(M: number[][]): number[][] {
  const [[a, b, c], [d, e, f], [g, h, i]] = M;
  const A = e * i - f * h, B = -(d * i - f * g), C = d * h - e * g;
  const det = a * A + b * B + c * C;
  return [
    [A / det, -(b * i - c * h) / det, (b * f - c * e) / det],
    [B / det, (a * i - c * g) / det, -(a * f - c * d) / det],
    [C / det, -(a * h - b * g) / det, (a * e - b * d) / det],
  ];
}

/** normalize(M^-T n) for a row-major 3x3 M. */
export function normalTransform(M: number[][], n: ArrayLike<number>): [number, number, number] {
  const inv = inverse3(M);
  // (M^-T n)_r = Σ_c inv[c][r] n_c
  const v = [0, 1, 2].map((r) => inv[0][r] * n[0] + inv[1][r] * n[1] + inv[2][r] * n[2]);
  const len = Math.hypot(v[0], v[1], v[2]);
  return [v[0] / len, v[1] / len, v[2] / len];
}

export function matMul3(A: number[][], B: number[][]): number[][] {
  return [0, 1, 2].map((r) => [0, 1, 2].map((c) => A[r][0] * B[0][c] + A[r][1] * B[1][c] + A[r][2] * B[2][c]));
}


/** A rotation matrix (rows = axes, orthonormal, right-handed) from a seeded random unit quaternion. */
export function randomAxes(r: () => number): number[] {
  let x = r() - 0.5, y = r() - 0.5, z = r() - 0.5, w = r() - 0.5;
  const l = Math.hypot(x, y, z, w);
  x /= l; y /= l; z /= l; w /= l;
  // rotation matrix R (row-major) of the quaternion; rows are orthonormal
  return [
    1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w),
    2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w),
    2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y),
  ];
}

/**
 * Degree triples to test: every degree 1..8 on every axis (with seeded
 * partners), the diagonal, and a few random ones. ~40 of the 512.
 */
export function sampleDegrees(seed = 7): [number, number, number][] {
  const r = rng(seed);
  const d = () => 1 + Math.floor(r() * 8);
  const out: [number, number, number][] = [];
  for (let axis = 0; axis < 3; axis++) {
    for (let deg = 1; deg <= 8; deg++) {
      const t: [number, number, number] = [d(), d(), d()];
      t[axis] = deg;
      out.push(t);
    }
  }
  for (let deg = 1; deg <= 8; deg++) out.push([deg, deg, deg]);
  for (let q = 0; q < 8; q++) out.push([d(), d(), d()]);
  return out;
}

/** Rest grid over a box (the definition): origin + Σ_a (idx_a / deg_a) size_a axis_a. */
export function restGrid(L: Omit<TextbookLattice, 'controlPoints'>): number[] {
  const [l, m, n] = L.degree;
  const out: number[] = [];
  for (let i = 0; i <= l; i++) for (let j = 0; j <= m; j++) for (let k = 0; k <= n; k++) {
    const f = [i / l, j / m, k / n];
    for (let a = 0; a < 3; a++) {
      let v = L.origin[a];
      for (let b = 0; b < 3; b++) v += f[b] * L.size[b] * L.axes[b * 3 + a];
      out.push(v);
    }
  }
  return out;
}
