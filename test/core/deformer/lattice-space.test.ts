// toWorldRange (lattice-space.ts) against the indexed toWorld: the same bits over a run of consecutive
// vertices, for a similarity W (the normalised-cofactor shortcut) and a general affine W (per-vertex
// normalisation), and against plain math (W p; cof(W) n normalised); selectionRuns cuts an ascending
// selection into its runs.
import { describe, expect, it } from 'vitest';
import { selectionRuns, toWorld, toWorldRange } from '../../../src/core/deformer/lattice-space.ts';
import { mat4 } from '../../../src/core/math/index.ts';
import { rng } from '../../helpers/random.ts';

const normalized = (q: number[]): Float64Array => { const l = Math.hypot(...q); return Float64Array.from(q.map((x) => x / l)); };

describe('toWorldRange', () => {
  it('equals the indexed toWorld bit for bit and W p / normalize(cof(W) n) to float32 rounding, similarity and general W', () => {
    const rnd = rng(7);
    const n = 500, bp = new Float32Array(3 * n), bn = new Float32Array(3 * n);
    for (let i = 0; i < 3 * n; i++) { bp[i] = rnd() - 0.5; bn[i] = rnd() - 0.5; }
    for (let v = 0; v < n; v++) { const l = Math.hypot(bn[3 * v], bn[3 * v + 1], bn[3 * v + 2]); for (let c = 0; c < 3; c++) bn[3 * v + c] /= l; }
    const rot = new Float64Array(16);
    mat4.fromRotationTranslationScale(rot, normalized([0.1, 0.7, -0.2, 0.68]), [1, 2, 3], [2, 2, 2]);
    const shear = Float64Array.from([1.2, 0.3, 0, 0, 0.1, 0.8, 0.2, 0, 0, -0.4, 1.5, 0, 5, -1, 2, 1]);
    for (const W of [rot, shear]) {
      const idx = Uint32Array.from({ length: 300 }, (_, q) => 100 + q);
      const P1 = new Float32Array(3 * n), N1 = new Float32Array(3 * n), P2 = new Float32Array(3 * n), N2 = new Float32Array(3 * n);
      toWorld(W, idx, 0, idx.length, bp, bn, P1, N1);
      toWorldRange(W, 100, 400, bp, bn, P2, N2);
      expect(Array.from(P2)).toEqual(Array.from(P1));
      expect(Array.from(N2)).toEqual(Array.from(N1));
      expect(P2[3 * 99]).toBe(0); expect(P2[3 * 400]).toBe(0); // nothing outside the range
      const inv = mat4.invert(new Float64Array(16), W)!;
      let ep = 0, en = 0;
      for (let v = 100; v < 400; v++) {
        const o = 3 * v, x = bp[o], y = bp[o + 1], z = bp[o + 2];
        for (let c = 0; c < 3; c++) ep = Math.max(ep, Math.abs(P2[o + c] - (W[c] * x + W[4 + c] * y + W[8 + c] * z + W[12 + c])));
        // cof(W) = det(W) W^-T: the normal direction is W^-T n (det > 0 for both)
        const r = [0, 1, 2].map((c) => inv[4 * c] * bn[o] + inv[4 * c + 1] * bn[o + 1] + inv[4 * c + 2] * bn[o + 2]);
        const l = Math.hypot(...r);
        for (let c = 0; c < 3; c++) en = Math.max(en, Math.abs(N2[o + c] - r[c] / l));
      }
      expect(ep).toBeLessThan(1e-5);
      expect(en).toBeLessThan(1e-6);
    }
  });

  it('selectionRuns: the runs of consecutive vertices of an ascending selection', () => {
    expect(Array.from(selectionRuns(Uint32Array.from([3, 4, 5, 9, 11, 12])))).toEqual([3, 6, 9, 10, 11, 13]);
    expect(Array.from(selectionRuns(new Uint32Array(0)))).toEqual([]);
    expect(Array.from(selectionRuns(Uint32Array.from([0])))).toEqual([0, 1]);
  });
});
