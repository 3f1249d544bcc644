import { describe, expect, it } from 'vitest';
import { LatticeInterpolator, bernsteinCollocationInverse } from '../../../src/core/deformer/interpolate.ts';
import { MAX_SQUASH, squashCoefficient, squashProfile, stretchPoint } from '../../../src/core/deformer/stretch.ts';
import { restGrid } from '../../../src/core/bezier/volume.ts';
import { BUILTIN_RIG, Character, createBuiltinCharacter } from '../../../src/core/index.ts';

function binom(n: number, k: number): number {
  let r = 1;
  for (let i = 1; i <= k; i++) r = (r * (n - k + i)) / i;
  return r;
}
const bern = (i: number, n: number, x: number) => binom(n, i) * x ** i * (1 - x) ** (n - i);

/** Textbook triple sum over the control points at local (s,t,u). */
function bezier(cp: ArrayLike<number>, [l, m, n]: number[], s: number, t: number, u: number): number[] {
  const out = [0, 0, 0];
  for (let i = 0; i <= l; i++) for (let j = 0; j <= m; j++) for (let k = 0; k <= n; k++) {
    const b = bern(i, l, s) * bern(j, m, t) * bern(k, n, u);
    const o = ((i * (m + 1) + j) * (n + 1) + k) * 3;
    for (let a = 0; a < 3; a++) out[a] += b * cp[o + a];
  }
  return out;
}

function rng(seed: number) {
  let s = seed >>> 0;
  return () => ((s = (Math.imul(s, 1664525) + 1013904223) >>> 0) / 2 ** 32);
}

describe('Bernstein interpolation', () => {
  it('the collocation inverse times the collocation matrix is the identity', () => {
    for (let n = 1; n <= 8; n++) {
      const inv = bernsteinCollocationInverse(n);
      for (let r = 0; r < n + 1; r++) for (let c = 0; c < n + 1; c++) {
        let acc = 0;
        for (let k = 0; k < n + 1; k++) acc += inv[r * (n + 1) + k] * bern(c, n, k / n);
        expect(acc).toBeCloseTo(r === c ? 1 : 0, 9);
      }
    }
  });

  it('reproduces a random polynomial map of degree <= the lattice degree exactly', () => {
    const r = rng(7);
    for (const degree of [[1, 1, 1], [2, 1, 3], [3, 2, 2], [4, 4, 1], [5, 3, 2]]) {
      const [l, m, n] = degree;
      // random coefficients of a polynomial in (s,t,u) with degree <= (l,m,n)
      const coef: number[][] = [];
      for (let i = 0; i <= l; i++) for (let j = 0; j <= m; j++) for (let k = 0; k <= n; k++) coef.push([i, j, k, r() - 0.5, r() - 0.5, r() - 0.5]);
      const poly = (s: number, t: number, u: number) => {
        const v = [0, 0, 0];
        for (const [i, j, k, a, b, c] of coef) { const x = s ** i * t ** j * u ** k; v[0] += a * x; v[1] += b * x; v[2] += c * x; }
        return v;
      };
      // a rotated, offset box
      const c = Math.cos(0.4), sn = Math.sin(0.4);
      const frame = { degree, origin: [0.3, -0.2, 1], axes: [c, sn, 0, -sn, c, 0, 0, 0, 1], size: [2, 0.5, 1.5] };
      const toLocal = (p: ArrayLike<number>) => {
        const d = [p[0] - frame.origin[0], p[1] - frame.origin[1], p[2] - frame.origin[2]];
        return [0, 1, 2].map((a) => (d[0] * frame.axes[a * 3] + d[1] * frame.axes[a * 3 + 1] + d[2] * frame.axes[a * 3 + 2]) / frame.size[a]);
      };
      const cp = new Float64Array((l + 1) * (m + 1) * (n + 1) * 3);
      new LatticeInterpolator(degree).fit(cp, frame, (out, p) => { const [s, t, u] = toLocal(p); out.set(poly(s, t, u)); });
      for (let q = 0; q < 20; q++) {
        const s = r(), t = r(), u = r();
        const got = bezier(cp, degree, s, t, u), want = poly(s, t, u);
        for (let a = 0; a < 3; a++) expect(got[a]).toBeCloseTo(want[a], 10);
      }
    }
  });
});

describe('the fit as the lattices run it every frame (issue 14: sparse passes, node terms kept)', () => {
  // The dense three-pass solve every row of every inverse (the code before session 5), as the reference:
  // the fit skips the inverses' exact zeros, which must leave every sum the same bits.
  function denseFit(values: Float64Array, [l, m, n]: number[]): Float64Array {
    const Il = bernsteinCollocationInverse(l), Im = bernsteinCollocationInverse(m), In = bernsteinCollocationInverse(n);
    const L = l + 1, M = m + 1, N = n + 1, v = Float64Array.from(values), tmp = new Float64Array(v.length), out = new Float64Array(v.length);
    for (let i = 0; i < L; i++) for (let j = 0; j < M; j++) for (let kk = 0; kk < N; kk++) for (let a = 0; a < 3; a++) {
      let acc = 0;
      for (let r = 0; r < N; r++) acc += In[kk * N + r] * v[((i * M + j) * N + r) * 3 + a];
      tmp[((i * M + j) * N + kk) * 3 + a] = acc;
    }
    for (let i = 0; i < L; i++) for (let k = 0; k < N; k++) for (let jj = 0; jj < M; jj++) for (let a = 0; a < 3; a++) {
      let acc = 0;
      for (let r = 0; r < M; r++) acc += Im[jj * M + r] * tmp[((i * M + r) * N + k) * 3 + a];
      v[((i * M + jj) * N + k) * 3 + a] = acc;
    }
    for (let j = 0; j < M; j++) for (let k = 0; k < N; k++) for (let ii = 0; ii < L; ii++) for (let a = 0; a < 3; a++) {
      let acc = 0;
      for (let r = 0; r < L; r++) acc += Il[ii * L + r] * v[((r * M + j) * N + k) * 3 + a];
      out[((ii * M + j) * N + k) * 3 + a] = acc;
    }
    return out;
  }

  it('fitSamples is bit for bit the dense solve, every degree 1..8 per axis, with signed zeros among the samples', () => {
    const rand = rng(14);
    for (let l = 1; l <= 8; l++) for (const [m, n] of [[1, 1], [2, 2], [3, 5], [8, 4], [l, 9 - l]]) {
      const deg = [l, m, n], count = (l + 1) * (m + 1) * (n + 1) * 3, samples = new Float64Array(count);
      for (let i = 0; i < count; i++) { const r = rand(); samples[i] = r < 0.1 ? -0 : r < 0.2 ? 0 : (rand() - 0.5) * 10 ** Math.floor(rand() * 6 - 3); }
      const got = new Float64Array(count);
      new LatticeInterpolator(deg).fitSamples(got, samples);
      const want = denseFit(samples, deg);
      let differing = 0;
      for (let i = 0; i < count; i++) if (!Object.is(got[i], want[i])) differing++;
      expect(differing, `degree ${deg}`).toBe(0);
    }
  });

  // The lattice fits each term of the map once (the fit is linear in the samples: lambda (a dir) + r - c (b r)) and
  // combines the three fits per frame (session 7): the same numbers as fitting stretchPoint's samples up to float64
  // rounding, which reassociates the sums (measured: at most 2.8e-15 of the bone length, 12.5 ulps of it).
  it("a bone lattice's stretch targets are the fit of stretchPoint at its rest grid, to float64 rounding of the box (the fits of the map's terms it keeps)", () => {
    const ch = new Character(createBuiltinCharacter({ forearmRings: 8 }), BUILTIN_RIG, { kernel: 'js' });
    for (const lat of ch.lattices.filter((l) => l.elastic)) {
      lat.inertia = 0; // the targets are then the stretch map's fit alone
      for (const [lambda, e] of [[1.37, -0.5], [0.8, -0.5], [2.5, -1], [1.6, 0]]) {
        lat.setStretchTarget(lambda, e);
        const [a0, a1] = lat.squashRange, want = new Float64Array(lat.springs.targets.length);
        new LatticeInterpolator(lat.volume.degree).fit(want, lat.volume, (o, p) => {
          stretchPoint(o, p, lat.dir, lat.length, lat.stretchTarget, lat.squash, a0, a1, lat.smoothSquash);
        });
        // 64 float64 ulps of the stretched box's largest extent (its numbers' magnitude)
        const bound = 64 * 2 ** -52 * Math.max(1, lambda) * Math.max(...lat.volume.size);
        let worst = 0;
        for (let i = 0; i < want.length; i++) worst = Math.max(worst, Math.abs(lat.springs.targets[i] - want[i]));
        expect(worst, `${lat.boneName} stretch ${lambda}`).toBeLessThanOrEqual(bound);
        expect(lat.squash === 0).toBe(e === 0);
      }
    }
    // (the grid the fit maps is the volume's rest grid)
    const lat = ch.lattices[0], grid = restGrid(new Float64Array(lat.restControlPoints.length), lat.volume.degree, lat.volume.origin, lat.volume.axes, lat.volume.size);
    for (let i = 0; i < grid.length; i++) expect(Math.fround(grid[i])).toBe(lat.restControlPoints[i]);
  });
});

describe('stretch map', () => {
  it('moves the tail by exactly (lambda-1) L along the bone and keeps both end sections', () => {
    const dir = [0, 1, 0], L = 0.3;
    const c = squashCoefficient(2, -0.5);
    const tail = stretchPoint(new Float64Array(3), [0, L, 0], dir, L, 2, c);
    expect(tail[1]).toBeCloseTo(2 * L, 15);
    const rim = stretchPoint(new Float64Array(3), [0.05, L, 0.02], dir, L, 2, c);
    expect(rim[0]).toBeCloseTo(0.05, 15);
    expect(rim[2]).toBeCloseTo(0.02, 15);
    const base = stretchPoint(new Float64Array(3), [0.05, 0, 0], dir, L, 2, c);
    expect(Array.from(base)).toEqual([0.05, 0, 0]);
  });

  it('the squash profile keeps the volume factor lambda^(1+2e) (numeric quadrature of the section area)', () => {
    for (const lambda of [0.7, 1.5, 2, 2.5]) {
      for (const e of [-0.5, -0.25]) {
        const c = squashCoefficient(lambda, e);
        expect(c).toBeLessThan(MAX_SQUASH); // not clamped up to the default maxStretch
        // Simpson's rule on lambda * ∫ s(τ)² dτ
        const N = 200;
        let acc = 0;
        for (let i = 0; i <= N; i++) {
          const w = i === 0 || i === N ? 1 : i % 2 ? 4 : 2;
          acc += w * squashProfile(i / N, c) ** 2;
        }
        const volume = (lambda * acc) / (3 * N);
        expect(volume).toBeCloseTo(lambda ** (1 + 2 * e), 6);
      }
    }
  });

  it('exponent 0 turns squash off and extreme stretches are clamped, never NaN', () => {
    expect(squashCoefficient(2, 0)).toBe(0);
    for (const lambda of [10, 100, 1e6]) {
      const c = squashCoefficient(lambda, -0.5);
      expect(Number.isFinite(c)).toBe(true);
      expect(squashProfile(0.5, c)).toBeGreaterThanOrEqual(1 - MAX_SQUASH - 1e-12);
    }
  });
});
