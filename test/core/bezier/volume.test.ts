// The single-point float64 path of src/core/bezier/volume.ts against the
// textbook definition (textbook.ts, written independently) and the classic
// invariants of Bézier volumes.
import { describe, expect, it } from 'vitest';
import {
  MAX_DEGREE, bernsteinBasis, bernsteinBasisAndDerivative, binomial, controlPointCount, createVolume, deformNormal,
  elevateDegree, evaluateLocal, evaluatePoint, isInside, jacobian, powerBasisEntry, restControlPoints, toLocal,
  type BezierVolume, type Degree3,
} from '../../../src/core/bezier/index.ts';
import { ElasticFFDError } from '../../../src/core/errors.ts';
import {
  bern, binom, normalTransform, randomAxes, restGrid, rng, sampleDegrees, textbookJacobianFD, textbookLocal,
  textbookLocalCoords, textbookPoint,
} from './textbook.ts';

const ORIGIN = [0.4, -1.2, 2.1];
const SIZE = [1.5, 0.7, 2.2];

/** A random lattice: rest grid of a rotated box plus a perturbation of up to `amp` box sizes. */
function randomVolume(degree: Degree3, seed: number, amp = 0.3): BezierVolume {
  const r = rng(seed);
  const axes = randomAxes(r);
  const rest = restGrid({ degree, origin: ORIGIN, axes, size: SIZE });
  const cp = rest.map((x) => x + (r() - 0.5) * 2 * amp);
  return createVolume({ degree, origin: ORIGIN, size: SIZE, axes, controlPoints: cp });
}

/** A random point inside the box (local coordinates in [0,1]^3) and its world position. */
function pointAt(v: BezierVolume, s: number, t: number, u: number): Float64Array {
  const p = new Float64Array(3);
  const f = [s * v.size[0], t * v.size[1], u * v.size[2]];
  for (let a = 0; a < 3; a++) p[a] = v.origin[a] + f[0] * v.axes[a] + f[1] * v.axes[3 + a] + f[2] * v.axes[6 + a];
  return p;
}

function maxAbsDiff(a: ArrayLike<number>, b: ArrayLike<number>): number {
  let d = 0;
  for (let i = 0; i < a.length; i++) d = Math.max(d, Math.abs(a[i] - b[i]));
  return d;
}

describe('Bernstein basis', () => {
  it('binomials match n!/(k!(n-k)!) for n up to 8', () => {
    for (let n = 0; n <= MAX_DEGREE; n++) for (let k = 0; k <= n; k++) expect(binomial(n, k)).toBe(binom(n, k));
  });

  it('basis values match C(n,i) x^i (1-x)^(n-i) and sum to 1 (partition of unity), also outside [0,1]', () => {
    const b = new Float64Array(9);
    for (let n = 1; n <= MAX_DEGREE; n++) {
      for (const x of [0, 1, 0.5, 0.123, 0.987, -0.01, 1.02]) {
        bernsteinBasis(b, n, x);
        let sum = 0;
        for (let i = 0; i <= n; i++) {
          expect(Math.abs(b[i] - bern(i, n, x))).toBeLessThan(1e-14);
          sum += b[i];
        }
        expect(Math.abs(sum - 1)).toBeLessThan(1e-14);
      }
    }
  });

  it('derivatives match central differences of the textbook polynomials', () => {
    const b = new Float64Array(9), d = new Float64Array(9);
    const h = 1e-6;
    for (let n = 1; n <= MAX_DEGREE; n++) {
      for (const x of [0, 0.3, 0.77, 1]) {
        bernsteinBasisAndDerivative(b, d, n, x);
        for (let i = 0; i <= n; i++) {
          expect(Math.abs(b[i] - bern(i, n, x))).toBeLessThan(1e-14);
          const fd = (bern(i, n, x + h) - bern(i, n, x - h)) / (2 * h);
          expect(Math.abs(d[i] - fd)).toBeLessThan(1e-6);
        }
      }
    }
  });

  it('the power-basis matrix reproduces each Bernstein polynomial', () => {
    for (let n = 1; n <= MAX_DEGREE; n++) {
      for (const x of [0.2, 0.65]) {
        for (let i = 0; i <= n; i++) {
          let v = 0;
          for (let a = 0; a <= n; a++) v += powerBasisEntry(n, a, i) * Math.pow(x, a);
          expect(Math.abs(v - bern(i, n, x))).toBeLessThan(1e-12);
        }
      }
    }
  });
});

describe('createVolume', () => {
  it('counts (l+1)(m+1)(n+1) control points and lays the rest lattice on the regular grid', () => {
    const axes = randomAxes(rng(3));
    const v = createVolume({ degree: [2, 3, 1], origin: ORIGIN, size: SIZE, axes });
    expect(controlPointCount([2, 3, 1])).toBe(3 * 4 * 2);
    expect(v.controlPoints).toBeInstanceOf(Float64Array);
    expect(v.controlPoints.length).toBe(24 * 3);
    expect(maxAbsDiff(v.controlPoints, restGrid({ degree: [2, 3, 1], origin: ORIGIN, axes, size: SIZE }))).toBeLessThan(1e-14);
    const f32 = createVolume({ degree: [2, 3, 1], origin: ORIGIN, size: SIZE, axes, precision: 'f32' });
    expect(f32.controlPoints).toBeInstanceOf(Float32Array);
    const out = new Float64Array(24 * 3);
    expect(restControlPoints(out, v)).toBe(out);
    expect(maxAbsDiff(out, v.controlPoints)).toBe(0);
    expect(() => restControlPoints(new Float64Array(5), v)).toThrow(/expected 72 numbers/);
  });

  it('copies its inputs', () => {
    const cp = restGrid({ degree: [1, 1, 1], origin: [0, 0, 0], axes: [1, 0, 0, 0, 1, 0, 0, 0, 1], size: [1, 1, 1] });
    const origin = [0, 0, 0];
    const v = createVolume({ degree: [1, 1, 1], origin, size: [1, 1, 1], controlPoints: cp });
    cp[0] = 99; origin[0] = 99;
    expect(v.controlPoints[0]).toBe(0);
    expect(v.origin[0]).toBe(0);
  });

  const base = { degree: [3, 3, 3] as Degree3, origin: [0, 0, 0], size: [1, 1, 1] };
  const cases: [string, object, RegExp][] = [
    ['degree 0', { ...base, degree: [3, 0, 3] }, /degree\[1\].*1 to 8.*got 0/],
    ['degree 9', { ...base, degree: [9, 3, 3] }, /degree\[0\].*1 to 8.*got 9/],
    ['fractional degree', { ...base, degree: [3, 3, 2.5] }, /degree\[2\]/],
    ['two degrees', { ...base, degree: [3, 3] }, /degree.*\[l, m, n\]/],
    ['zero size', { ...base, size: [1, 0, 1] }, /size\[1\].*> 0, got 0/],
    ['negative size', { ...base, size: [-1, 1, 1] }, /size\[0\].*> 0, got -1/],
    ['NaN size', { ...base, size: [1, 1, NaN] }, /size\[2\].*finite/],
    ['infinite origin', { ...base, origin: [0, Infinity, 0] }, /origin\[1\].*finite/],
    ['non-unit axis', { ...base, axes: [1, 0, 0, 0, 2, 0, 0, 0, 1] }, /axes.*orthonormal.*axis 1 has length 2/],
    ['non-orthogonal axes', { ...base, axes: [1, 0, 0, 0.6, 0.8, 0, 0, 0, 1] }, /axes.*orthonormal.*axes 0 and 1/],
    ['8 axis numbers', { ...base, axes: [1, 0, 0, 0, 1, 0, 0, 0] }, /axes.*9 numbers/],
    ['too few control points', { ...base, controlPoints: new Array(63 * 3).fill(0) }, /expected 64 control points \(192 numbers\) for degree \[3, 3, 3\].*got 189/],
    ['non-finite control point', { ...base, controlPoints: Object.assign(new Array(64 * 3).fill(0), { 37: NaN }) }, /controlPoints\[12\]\[1\].*finite/],
    ['bad precision', { ...base, precision: 'f16' }, /precision/],
  ];
  for (const [name, opts, re] of cases) {
    it(`rejects ${name}`, () => {
      let err: unknown;
      try { createVolume(opts as never, 'lat'); } catch (e) { err = e; }
      expect(err).toBeInstanceOf(ElasticFFDError);
      expect((err as ElasticFFDError).where.startsWith('lat')).toBe(true);
      expect((err as Error).message).toMatch(re);
    });
  }

  it('accepts axes orthonormal to 1e-6 and makes them exactly orthonormal', () => {
    const c = Math.SQRT1_2;
    const v = createVolume({ ...base, axes: [0.7071068, 0.7071068, 0, -0.7071068, 0.7071068, 0, 0, 0, 1] });
    expect(Math.abs(v.axes[0] - c)).toBeLessThan(1e-15);
    let worst = 0;
    for (let a = 0; a < 3; a++) for (let b = 0; b < 3; b++) {
      const d = v.axes[a * 3] * v.axes[b * 3] + v.axes[a * 3 + 1] * v.axes[b * 3 + 1] + v.axes[a * 3 + 2] * v.axes[b * 3 + 2];
      worst = Math.max(worst, Math.abs(d - (a === b ? 1 : 0)));
    }
    expect(worst).toBeLessThan(1e-15);
  });
});

describe('evaluatePoint', () => {
  it('agrees with the textbook triple sum to 1e-12 for every degree on every axis', () => {
    const p = new Float64Array(3), out = new Float64Array(3);
    let worst = 0, cases = 0;
    for (const [q, degree] of sampleDegrees().entries()) {
      const v = randomVolume(degree, 100 + q);
      const r = rng(q);
      for (let k = 0; k < 12; k++) {
        p.set(pointAt(v, r(), r(), r()));
        evaluatePoint(out, v, p);
        worst = Math.max(worst, maxAbsDiff(out, textbookPoint(v, p)));
        cases++;
      }
    }
    expect(cases).toBeGreaterThan(400);
    expect(worst).toBeLessThan(1e-12);
  });

  it('is the identity at rest, for every degree on every axis (1e-12)', () => {
    const out = new Float64Array(3);
    for (const [q, degree] of sampleDegrees().entries()) {
      const v = createVolume({ degree, origin: ORIGIN, size: SIZE, axes: randomAxes(rng(q)) });
      const r = rng(q + 1);
      for (let k = 0; k < 8; k++) {
        const p = pointAt(v, r(), r(), r());
        evaluatePoint(out, v, p);
        expect(maxAbsDiff(out, p)).toBeLessThan(1e-12);
      }
    }
  });

  it('interpolates the corner control points', () => {
    for (const degree of [[1, 1, 1], [3, 2, 5], [8, 1, 4]] as Degree3[]) {
      const v = randomVolume(degree, 9);
      const [l, m, n] = degree;
      const out = new Float64Array(3);
      for (const [i, j, k] of [[0, 0, 0], [l, 0, 0], [0, m, 0], [0, 0, n], [l, m, 0], [l, 0, n], [0, m, n], [l, m, n]]) {
        evaluatePoint(out, v, pointAt(v, i / l, j / m, k / n));
        const idx = ((i * (m + 1) + j) * (n + 1) + k) * 3;
        expect(maxAbsDiff(out, v.controlPoints.subarray(idx, idx + 3))).toBeLessThan(1e-12);
      }
    }
  });

  it('maps everything to c when all control points are c (partition of unity)', () => {
    const degree: Degree3 = [4, 2, 7];
    const c = [3.5, -2, 0.25];
    const cp = Array.from({ length: controlPointCount(degree) * 3 }, (_, i) => c[i % 3]);
    const v = createVolume({ degree, origin: ORIGIN, size: SIZE, axes: randomAxes(rng(4)), controlPoints: cp });
    const r = rng(5), out = new Float64Array(3);
    for (let k = 0; k < 20; k++) {
      evaluatePoint(out, v, pointAt(v, r(), r(), r()));
      expect(maxAbsDiff(out, c)).toBeLessThan(1e-13);
    }
  });

  it('is affine invariant: transforming the control points transforms the result', () => {
    const r = rng(11);
    const A = [[1.2, 0.3, -0.4], [0.1, 0.9, 0.5], [-0.2, 0.4, 1.1]], b = [0.5, -1, 2];
    const apply = (p: ArrayLike<number>) => [0, 1, 2].map((i) => A[i][0] * p[0] + A[i][1] * p[1] + A[i][2] * p[2] + b[i]);
    for (const degree of [[2, 3, 4], [6, 1, 2], [5, 5, 5]] as Degree3[]) {
      const v = randomVolume(degree, 12);
      const moved = new Float64Array(v.controlPoints.length);
      for (let q = 0; q < moved.length; q += 3) moved.set(apply(v.controlPoints.subarray(q, q + 3)), q);
      const w = createVolume({ degree, origin: v.origin, size: v.size, axes: v.axes, controlPoints: moved });
      const x = new Float64Array(3), y = new Float64Array(3);
      for (let k = 0; k < 10; k++) {
        const s = r(), t = r(), u = r();
        evaluateLocal(x, v, s, t, u);
        evaluateLocal(y, w, s, t, u);
        expect(maxAbsDiff(y, apply(x))).toBeLessThan(1e-12);
      }
    }
  });

  it('leaves points outside the box unchanged and deforms points exactly on a face', () => {
    const degree: Degree3 = [2, 2, 2];
    const v = randomVolume(degree, 21);
    const out = new Float64Array(3);
    for (const [s, t, u] of [[-1e-6, 0.5, 0.5], [0.5, 1 + 1e-6, 0.5], [0.2, 0.3, -0.5], [2, 2, 2]]) {
      const p = pointAt(v, s, t, u);
      evaluatePoint(out, v, p);
      expect(Array.from(out)).toEqual(Array.from(p));
      expect(isInside(v, p)).toBe(false);
    }
    for (const [s, t, u] of [[0, 0.5, 0.5], [1, 0.25, 0.75], [0.5, 0, 1], [1, 1, 1]]) {
      const p = pointAt(v, s, t, u);
      expect(isInside(v, p)).toBe(true);
      evaluatePoint(out, v, p);
      const want = textbookLocal(v, s, t, u);
      expect(maxAbsDiff(out, want)).toBeLessThan(1e-12);
      expect(maxAbsDiff(out, p)).toBeGreaterThan(1e-3); // the face moved
    }
  });

  it('toLocal gives ((p - origin) · axis) / size', () => {
    const v = randomVolume([1, 1, 1], 2);
    const p = [0.3, 0.1, 2.9];
    const out = toLocal(new Float64Array(3), v, p);
    expect(maxAbsDiff(out, textbookLocalCoords(v, p))).toBeLessThan(1e-15);
  });
});

describe('degree elevation', () => {
  it('leaves the shape unchanged along each axis, up to degree 8', () => {
    const r = rng(31);
    let v = randomVolume([1, 2, 3], 32);
    const out = new Float64Array(3), ref = new Float64Array(3);
    const pts = Array.from({ length: 10 }, () => [r(), r(), r()]);
    const before = pts.map(([s, t, u]) => Array.from(evaluateLocal(ref, v, s, t, u)));
    for (const axis of [0, 1, 2, 0, 2, 1, 2, 2, 2, 0] as const) {
      v = elevateDegree(v, axis);
      pts.forEach(([s, t, u], q) => {
        evaluateLocal(out, v, s, t, u);
        expect(maxAbsDiff(out, before[q])).toBeLessThan(1e-12);
      });
    }
    expect(v.degree).toEqual([4, 4, 8]);
    expect(() => elevateDegree(v, 2)).toThrow(ElasticFFDError);
  });

  it('maps the rest lattice to the rest lattice of the higher degree', () => {
    const v = createVolume({ degree: [2, 2, 2], origin: ORIGIN, size: SIZE, axes: randomAxes(rng(1)) });
    const e = elevateDegree(v, 1);
    const rest = restGrid({ degree: [2, 3, 2], origin: ORIGIN, size: SIZE, axes: v.axes });
    expect(maxAbsDiff(e.controlPoints, rest)).toBeLessThan(1e-14);
  });
});

describe('jacobian and normals', () => {
  it('the Jacobian matches central differences of the textbook map, every degree on every axis', () => {
    const J = new Float64Array(9);
    let worst = 0;
    for (const [q, degree] of sampleDegrees(17).entries()) {
      const v = randomVolume(degree, 200 + q);
      const r = rng(q);
      for (let k = 0; k < 3; k++) {
        const p = pointAt(v, 0.05 + 0.9 * r(), 0.05 + 0.9 * r(), 0.05 + 0.9 * r());
        jacobian(J, v, p);
        const fd = textbookJacobianFD(v, p);
        for (let rr = 0; rr < 3; rr++) for (let c = 0; c < 3; c++) worst = Math.max(worst, Math.abs(J[c * 3 + rr] - fd[rr][c]));
      }
    }
    expect(worst).toBeLessThan(2e-6);
  });

  it('is the identity outside the box', () => {
    const v = randomVolume([3, 3, 3], 5);
    const J = jacobian(new Float64Array(9), v, pointAt(v, 1.5, 0.5, 0.5));
    expect(Array.from(J)).toEqual([1, 0, 0, 0, 1, 0, 0, 0, 1]);
  });

  it('deforms normals by J^-T: exact for an affine lattice, orthogonal to deformed tangents in general', () => {
    // affine lattice: control points = A * rest + b, so the map is p -> A p + b inside the box
    const A = [[1.5, 0.2, 0], [0.3, 0.6, -0.2], [0.1, 0, 2]];
    const degree: Degree3 = [3, 2, 4];
    const axes = randomAxes(rng(8));
    const rest = restGrid({ degree, origin: ORIGIN, size: SIZE, axes });
    const cp = rest.map((_, i) => {
      const q = i - (i % 3), a = i % 3;
      return A[a][0] * rest[q] + A[a][1] * rest[q + 1] + A[a][2] * rest[q + 2] + 0.3;
    });
    const v = createVolume({ degree, origin: ORIGIN, size: SIZE, axes, controlPoints: cp });
    const out = new Float64Array(3), r = rng(9);
    for (let k = 0; k < 10; k++) {
      const n = [r() - 0.5, r() - 0.5, r() - 0.5];
      deformNormal(out, v, pointAt(v, r(), r(), r()), n);
      expect(maxAbsDiff(out, normalTransform(A, n))).toBeLessThan(1e-12);
    }
    // general lattice: n' . (J t) = 0 for every tangent t with n . t = 0
    const w = randomVolume([4, 3, 5], 10, 0.15);
    const J = new Float64Array(9);
    for (let k = 0; k < 10; k++) {
      const p = pointAt(w, r(), r(), r());
      const n = [r() - 0.5, r() - 0.5, r() - 0.5];
      const t = [n[1], -n[0], 0]; // n . t = 0
      deformNormal(out, w, p, n);
      jacobian(J, w, p);
      const Jt = [0, 1, 2].map((rr) => J[rr] * t[0] + J[3 + rr] * t[1] + J[6 + rr] * t[2]);
      expect(Math.abs(out[0] * Jt[0] + out[1] * Jt[1] + out[2] * Jt[2])).toBeLessThan(1e-12);
      expect(Math.abs(Math.hypot(out[0], out[1], out[2]) - 1)).toBeLessThan(1e-14);
      // and it matches the finite-difference J^-T n
      const fd = textbookJacobianFD(w, p);
      expect(maxAbsDiff(out, normalTransform(fd, n))).toBeLessThan(1e-6);
    }
  });
});
