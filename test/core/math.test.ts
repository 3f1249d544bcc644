import { describe, expect, it } from 'vitest';
import { mat4, quat, vec3 } from '../../src/core/math/index.ts';

function rand(seed: number) {
  let s = seed >>> 0;
  return () => ((s = (s * 1664525 + 1013904223) >>> 0) / 2 ** 32);
}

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
});
