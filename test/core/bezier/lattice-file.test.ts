// The JSON lattice file (docs/lattice-format.md): parsing, defaults, every
// error naming the file and field, and the round trip through latticeToJSON.
import { describe, expect, it } from 'vitest';
import { evaluatePoint, latticeToJSON, parseLattice } from '../../../src/core/bezier/index.ts';
import { ElasticFFDError } from '../../../src/core/errors.ts';
import { randomAxes, restGrid, rng, textbookPoint } from './textbook.ts';

const FILE = 'arm.lattice.json';

function points(flat: number[]): number[][] {
  const out: number[][] = [];
  for (let i = 0; i < flat.length; i += 3) out.push(flat.slice(i, i + 3));
  return out;
}

describe('parseLattice', () => {
  it('reads a full file into a volume that deforms as the textbook says', () => {
    const r = rng(1);
    const axes = randomAxes(r);
    const degree: [number, number, number] = [2, 1, 3];
    const cp = restGrid({ degree, origin: [1, 2, 3], axes, size: [2, 1, 0.5] }).map((x) => x + (r() - 0.5) * 0.2);
    const json = JSON.parse(JSON.stringify({ degree, origin: [1, 2, 3], size: [2, 1, 0.5], axes: points(axes), controlPoints: points(cp), name: 'forearm' }));
    const v = parseLattice(json, FILE);
    expect(v.degree).toEqual(degree);
    expect(Array.from(v.controlPoints)).toEqual(cp);
    expect(v.controlPoints).toBeInstanceOf(Float64Array);
    expect(parseLattice(json, FILE, 'f32').controlPoints).toBeInstanceOf(Float32Array);
    const p = [1 + 0.5 * axes[0] + 0.2 * axes[3], 2 + 0.5 * axes[1] + 0.2 * axes[4], 3 + 0.5 * axes[2] + 0.2 * axes[5]];
    const out = evaluatePoint(new Float64Array(3), v, p);
    const want = textbookPoint({ degree, origin: [1, 2, 3], axes, size: [2, 1, 0.5], controlPoints: cp }, p);
    for (let a = 0; a < 3; a++) expect(Math.abs(out[a] - want[a])).toBeLessThan(1e-12);
  });

  it('defaults: coordinate axes, and the rest lattice when controlPoints is missing', () => {
    const v = parseLattice({ degree: [1, 2, 1], origin: [0, 1, 0], size: [1, 2, 3] }, FILE);
    expect(Array.from(v.axes)).toEqual([1, 0, 0, 0, 1, 0, 0, 0, 1]);
    expect(Array.from(v.controlPoints)).toEqual(restGrid({ degree: [1, 2, 1], origin: [0, 1, 0], axes: [1, 0, 0, 0, 1, 0, 0, 0, 1], size: [1, 2, 3] }));
  });

  it('round-trips through latticeToJSON', () => {
    const r = rng(2);
    const axes = randomAxes(r);
    const v = parseLattice({ degree: [3, 3, 2], origin: [0.5, 0, -1], size: [1, 1, 1], axes: points(axes) }, FILE);
    for (let i = 0; i < v.controlPoints.length; i++) v.controlPoints[i] += r() - 0.5;
    const again = parseLattice(JSON.parse(JSON.stringify(latticeToJSON(v))), FILE);
    expect(again.degree).toEqual(v.degree);
    expect(Array.from(again.origin)).toEqual(Array.from(v.origin));
    expect(Array.from(again.size)).toEqual(Array.from(v.size));
    expect(Array.from(again.controlPoints)).toEqual(Array.from(v.controlPoints));
    for (let i = 0; i < 9; i++) expect(Math.abs(again.axes[i] - v.axes[i])).toBeLessThan(1e-15);
  });

  const ok = { degree: [1, 1, 1], origin: [0, 0, 0], size: [1, 1, 1] };
  const eight = points(restGrid({ degree: [1, 1, 1], origin: [0, 0, 0], axes: [1, 0, 0, 0, 1, 0, 0, 0, 1], size: [1, 1, 1] }));
  const cases: [string, unknown, string, RegExp][] = [
    ['an array', [1, 2], FILE, /expected a JSON object/],
    ['a missing size', { degree: [1, 1, 1], origin: [0, 0, 0] }, `${FILE}: size`, /missing/],
    ['an unknown key', { ...ok, controlpoints: [] }, `${FILE}: controlpoints`, /unknown key/],
    ['degree 0', { ...ok, degree: [1, 0, 1] }, `${FILE}: degree[1]`, /1 to 8, got 0/],
    ['degree 9', { ...ok, degree: [9, 1, 1] }, `${FILE}: degree[0]`, /1 to 8, got 9/],
    ['a string degree', { ...ok, degree: [1, 1, '2'] }, `${FILE}: degree[2]`, /got "2"/],
    ['two degrees', { ...ok, degree: [1, 1] }, `${FILE}: degree`, /\[l, m, n\]/],
    ['zero size', { ...ok, size: [1, 0, 1] }, `${FILE}: size[1]`, /expected a box size >= 1e-9, got 0/],
    ['negative size', { ...ok, size: [1, 1, -2] }, `${FILE}: size[2]`, /expected a box size >= 1e-9, got -2/],
    ['an infinite origin (1e999)', JSON.parse('{"degree":[1,1,1],"origin":[0,1e999,0],"size":[1,1,1]}'), `${FILE}: origin[1]`, /finite number, got Infinity/],
    ['a null size', { ...ok, size: [1, null, 1] }, `${FILE}: size[1]`, /finite number, got null/],
    ['non-orthonormal axes', { ...ok, axes: [[1, 0, 0], [0.1, 1, 0], [0, 0, 1]] }, `${FILE}: axes`, /orthonormal/],
    ['short axes', { ...ok, axes: [[1, 0, 0], [0, 1, 0]] }, `${FILE}: axes`, /three axes/],
    ['too few control points', { ...ok, controlPoints: eight.slice(1) }, `${FILE}: controlPoints`, /expected 8 control points for degree \[1, 1, 1\] .*2\*2\*2.*got 7/],
    ['too many control points', { ...ok, degree: [3, 3, 3], controlPoints: eight }, `${FILE}: controlPoints`, /expected 64 control points for degree \[3, 3, 3\].*got 8/],
    ['a bad control point', { ...ok, controlPoints: eight.map((p, i) => (i === 5 ? [p[0], 'a', p[2]] : p)) }, `${FILE}: controlPoints[5][1]`, /finite number, got "a"/],
    ['a control point pair', { ...ok, controlPoints: eight.map((p, i) => (i === 6 ? [1, 2] : p)) }, `${FILE}: controlPoints[6]`, /array of 3 numbers/],
  ];
  for (const [name, value, where, re] of cases) {
    it(`rejects ${name}`, () => {
      let err: unknown;
      try { parseLattice(value, FILE); } catch (e) { err = e; }
      expect(err).toBeInstanceOf(ElasticFFDError);
      expect((err as ElasticFFDError).where).toBe(where);
      expect((err as Error).message).toMatch(re);
    });
  }
});
