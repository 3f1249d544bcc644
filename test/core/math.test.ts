import { describe, expect, it } from 'vitest';
import { mat3, mat4, quat, vec3 } from '../../src/core/math/index.ts';
import { rng } from '../helpers/random.ts';

const rand = rng;

describe('math', () => {
  it('TRS matrix inverse times itself is the identity', () => {
    const r = rand(1);
    for (let n = 0; n < 50; n++) {
      const q = quat.normalize(quat.create(), [r() - 0.5, r() - 0.5, r() - 0.5, r() - 0.5]);
      const m = mat4.fromRotationTranslationScale(mat4.create(), q, [r(), r(), r()], [0.5 + r(), 0.5 + r(), 0.5 + r()]);
      const inv = mat4.invert(mat4.create(), m)!;
      const p = mat4.multiply(mat4.create(), m, inv);
      const id = mat4.create();
      for (let i = 0; i < 16; i++) expect(p[i]).toBeCloseTo(id[i], 12);
    }
  });

  it('quaternion rotation agrees with the rotation matrix and multiply composes', () => {
    const r = rand(2);
    const a = quat.normalize(quat.create(), [r() - 0.5, r() - 0.5, r() - 0.5, r() - 0.5]);
    const b = quat.normalize(quat.create(), [r() - 0.5, r() - 0.5, r() - 0.5, r() - 0.5]);
    const v = [0.3, -1.2, 2.5];
    const m = mat4.fromRotationTranslationScale(mat4.create(), a, [0, 0, 0], [1, 1, 1]);
    const viaM = mat4.transformDirection(vec3.create(), m, v);
    const viaQ = quat.rotateVec3(vec3.create(), a, v);
    for (let i = 0; i < 3; i++) expect(viaQ[i]).toBeCloseTo(viaM[i], 12);
    const ab = quat.multiply(quat.create(), a, b);
    const seq = quat.rotateVec3(vec3.create(), a, quat.rotateVec3(vec3.create(), b, v));
    const once = quat.rotateVec3(vec3.create(), ab, v);
    for (let i = 0; i < 3; i++) expect(once[i]).toBeCloseTo(seq[i], 12);
  });

  it('decompose inverts fromRotationTranslationScale', () => {
    const q = quat.normalize(quat.create(), [0.1, 0.7, -0.3, 0.5]);
    const m = mat4.fromRotationTranslationScale(mat4.create(), q, [1, 2, 3], [2, 0.5, 1.5]);
    const t = vec3.create(), rq = quat.create(), s = vec3.create();
    mat4.decompose(t, rq, s, m);
    expect(Array.from(t)).toEqual([1, 2, 3]);
    for (let i = 0; i < 3; i++) expect(s[i]).toBeCloseTo([2, 0.5, 1.5][i], 12);
    expect(Math.abs(quat.dot(rq, q))).toBeCloseTo(1, 12);
  });

  it('fromUnitVectors maps a onto b, including opposite vectors', () => {
    const cases: number[][][] = [[[1, 0, 0], [0, 1, 0]], [[0, 0, 1], [0, 0, -1]], [[1, 0, 0], [-1, 0, 0]]];
    for (const [a, b] of cases) {
      const q = quat.fromUnitVectors(quat.create(), a, b);
      const v = quat.rotateVec3(vec3.create(), q, a);
      for (let i = 0; i < 3; i++) expect(v[i]).toBeCloseTo(b[i], 12);
    }
  });

  it('out may alias an input', () => {
    const a = mat4.fromTranslation(mat4.create(), [1, 0, 0]);
    const b = mat4.fromTranslation(mat4.create(), [0, 2, 0]);
    mat4.multiply(a, a, b);
    expect([a[12], a[13], a[14]]).toEqual([1, 2, 0]);
    const v = vec3.create(1, 2, 3);
    vec3.cross(v, v, [0, 0, 1]);
    expect(Array.from(v)).toEqual([2, -1, 0]);
  });

  it('mat3.invert gives M M^-1 = I, refuses a singular matrix; largestSingularValue matches known spectra', () => {
    const r = rng(2);
    for (let t = 0; t < 20; t++) {
      const m = Float64Array.from({ length: 9 }, () => r() * 2);
      const inv = new Float64Array(9);
      expect(mat3.invert(inv, m)).toBe(inv);
      for (let i = 0; i < 3; i++) for (let j = 0; j < 3; j++) {
        let s = 0;
        for (let k = 0; k < 3; k++) s += m[k * 3 + i] * inv[j * 3 + k]; // (M * inv)[i][j], column-major
        expect(s).toBeCloseTo(i === j ? 1 : 0, 9);
      }
    }
    expect(mat3.invert(new Float64Array(9), [1, 2, 3, 2, 4, 6, 0, 1, 1])).toBeNull();
    // rotation (36.87 deg about z) times diag(2, 3, 0.5): singular values 3, 2, 0.5
    const c = 0.8, s = 0.6;
    const rs = [c * 2, s * 2, 0, -s * 3, c * 3, 0, 0, 0, 0.5];
    expect(mat3.largestSingularValue(rs)).toBeCloseTo(3, 12);
    expect(mat3.largestSingularValue([c, s, 0, -s, c, 0, 0, 0, 1])).toBeCloseTo(1, 12);
    // a general matrix: against power iteration on M^T M
    const m = [1, 2, 0.5, -1, 0.3, 2, 0.7, -0.2, 1.5];
    let x = [1, 1, 1], lambda = 0;
    for (let it = 0; it < 500; it++) {
      const y = [0, 1, 2].map((i) => m[i] * x[0] + m[3 + i] * x[1] + m[6 + i] * x[2]);
      const z = [0, 1, 2].map((j) => m[j * 3] * y[0] + m[j * 3 + 1] * y[1] + m[j * 3 + 2] * y[2]);
      lambda = Math.hypot(z[0], z[1], z[2]);
      x = z.map((q) => q / lambda);
    }
    expect(mat3.largestSingularValue(m)).toBeCloseTo(Math.sqrt(lambda), 10);
  });

  it('mat3 cofactor is det(M) M^-T, determinant matches the 4x4 upper block, out may alias', () => {
    const r = rng(5);
    for (let t = 0; t < 20; t++) {
      const m = Float64Array.from({ length: 9 }, () => r() * 2 - 1);
      const inv = mat3.invert(mat3.create(), m)!;
      const det = mat3.determinant(m);
      const cof = mat3.cofactor(mat3.create(), m);
      // cof(row i, col j) = det * inv(row j, col i)
      for (let i = 0; i < 3; i++) for (let j = 0; j < 3; j++) expect(cof[j * 3 + i]).toBeCloseTo(det * inv[i * 3 + j], 12);
      const m4 = mat4.create();
      for (let c = 0; c < 3; c++) for (let k = 0; k < 3; k++) m4[c * 4 + k] = m[c * 3 + k];
      m4[12] = 5; m4[13] = -2;
      expect(mat3.determinant(mat3.fromMat4(mat3.create(), m4))).toBeCloseTo(det, 14);
      const alias = Float64Array.from(m);
      mat3.cofactor(alias, alias);
      for (let k = 0; k < 9; k++) expect(alias[k]).toBeCloseTo(cof[k], 14);
    }
  });
});
