// FFDJob (both kernels) against the textbook definition (textbook.ts) and
// against explicit matrix algebra for the transforms, blends and normals.
import { describe, expect, it } from 'vitest';
import { FFDJob, controlPointCount, createVolume, type BezierVolume, type Degree3 } from '../../../src/core/bezier/index.ts';
import { ElasticFFDError } from '../../../src/core/errors.ts';
import { mat4 } from '../../../src/core/math/index.ts';
import { wasmKernels } from '../../../src/core/wasm/runtime.ts';
import {
  matMul3, normalTransform, randomAxes, restGrid, rng, sampleDegrees, textbookInside, textbookJacobianFD, textbookLocal,
  textbookPoint,
} from './textbook.ts';

const ORIGIN = [-0.3, 0.8, 1.1];
const SIZE = [1.2, 0.9, 2.0];
const BOX = Math.max(...SIZE);

function randomVolume(degree: Degree3, seed: number, precision: 'f64' | 'f32' = 'f64', amp = 0.25): BezierVolume {
  const r = rng(seed);
  const axes = randomAxes(r);
  const rest = restGrid({ degree, origin: ORIGIN, axes, size: SIZE });
  return createVolume({ degree, origin: ORIGIN, size: SIZE, axes, controlPoints: rest.map((x) => x + (r() - 0.5) * 2 * amp), precision });
}

/** n points, ~70% inside the box (local coordinates in [-0.2, 1.2]^3 per axis), in the volume's space. */
function randomPoints(v: BezierVolume, n: number, seed: number, type: 'f32' | 'f64' = 'f64'): Float64Array | Float32Array {
  const r = rng(seed);
  const out = type === 'f32' ? new Float32Array(n * 3) : new Float64Array(n * 3);
  for (let q = 0; q < n; q++) {
    const f = [0, 1, 2].map((a) => (-0.1 + 1.2 * r()) * v.size[a]);
    for (let a = 0; a < 3; a++) out[q * 3 + a] = v.origin[a] + f[0] * v.axes[a] + f[1] * v.axes[3 + a] + f[2] * v.axes[6 + a];
  }
  return out;
}

function vertex(a: ArrayLike<number>, q: number): number[] {
  return [a[q * 3], a[q * 3 + 1], a[q * 3 + 2]];
}

function dist(a: ArrayLike<number>, b: ArrayLike<number>): number {
  return Math.max(Math.abs(a[0] - b[0]), Math.abs(a[1] - b[1]), Math.abs(a[2] - b[2]));
}

function job(v: BezierVolume, pin: Float32Array | Float64Array, precision: 'f32' | 'f64', pout = pin.slice()): FFDJob {
  const j = new FFDJob({ precision });
  j.volume = v; j.positionsIn = pin; j.positionsOut = pout; j.count = pin.length / 3;
  return j;
}

describe('FFDJob positions', () => {
  it("'f64' agrees with the textbook triple sum to 1e-12, every degree on every axis", () => {
    let worst = 0, inside = 0, total = 0;
    for (const [q, degree] of sampleDegrees(3).entries()) {
      const v = randomVolume(degree, 300 + q);
      const pin = randomPoints(v, 15, q);
      const j = job(v, pin, 'f64');
      j.validate();
      const count = j.run();
      expect(j.lastPath).toBe('generic');
      let want = 0;
      for (let k = 0; k < 15; k++) {
        const p = vertex(pin, k);
        if (textbookInside(v, p)) want++;
        worst = Math.max(worst, dist(vertex(j.positionsOut!, k), textbookPoint(v, p)));
      }
      expect(count).toBe(want);
      expect(j.insideCount).toBe(want);
      inside += want; total += 15;
    }
    expect(inside).toBeGreaterThan(total / 4);
    expect(inside).toBeLessThan(total);
    expect(worst).toBeLessThan(1e-12);
  });

  it("'f32' JS kernels (Float32Array data) agree with the float64 textbook within 1e-5 of the box size, every degree on every axis", () => {
    let worst = 0;
    const paths = new Set<string>();
    for (const [q, degree] of sampleDegrees(5).entries()) {
      const v = randomVolume(degree, 400 + q, 'f32');
      const pin = randomPoints(v, 15, q, 'f32');
      const j = job(v, pin, 'f32');
      j.kernel = 'js'; // the WebAssembly kernel: test/core/wasm/ffd.test.ts
      j.run();
      paths.add(j.lastPath!);
      for (let k = 0; k < 15; k++) worst = Math.max(worst, dist(vertex(j.positionsOut!, k), textbookPoint(v, vertex(pin, k))));
    }
    expect(paths).toEqual(new Set(['generated', 'generic'])); // large lattices fall back to the generic kernel
    expect(worst / BOX).toBeLessThan(1e-5);
  });

  it("'f32' uses the generated kernel for 4x4x4 and stays far below the 1e-5 bound there (float64 arithmetic)", () => {
    const v = randomVolume([3, 3, 3], 1, 'f32');
    const pin = randomPoints(v, 200, 2, 'f64');
    const j = job(v, pin, 'f32');
    j.run();
    expect(j.lastPath).toBe('generated');
    let worst = 0;
    for (let k = 0; k < 200; k++) worst = Math.max(worst, dist(vertex(j.positionsOut!, k), textbookPoint(v, vertex(pin, k))));
    expect(worst).toBeLessThan(1e-12);
  });

  it('is the identity at rest: exactly with float64 control points, to float32 rounding with Float32Array ones', () => {
    for (const degree of [[1, 1, 1], [3, 3, 3], [2, 5, 8]] as Degree3[]) {
      const v64 = createVolume({ degree, origin: ORIGIN, size: SIZE, axes: randomAxes(rng(1)) });
      const v32 = createVolume({ degree, origin: ORIGIN, size: SIZE, axes: v64.axes, precision: 'f32' });
      for (const precision of ['f32', 'f64'] as const) {
        const pin = randomPoints(v64, 50, 3);
        const j = job(v64, pin, precision);
        j.run();
        for (let k = 0; k < pin.length; k++) expect(Math.abs(j.positionsOut![k] - pin[k])).toBeLessThan(1e-12);
        const j32 = job(v32, pin, precision);
        j32.run();
        for (let k = 0; k < pin.length; k++) expect(Math.abs(j32.positionsOut![k] - pin[k]) / BOX).toBeLessThan(1e-6);
      }
    }
  });

  it('leaves outside points bit-for-bit unchanged and deforms points exactly on the faces', () => {
    const v = randomVolume([2, 3, 2], 8);
    const at = (s: number, t: number, u: number) => [0, 1, 2].map((a) => v.origin[a] + s * v.size[0] * v.axes[a] + t * v.size[1] * v.axes[3 + a] + u * v.size[2] * v.axes[6 + a]);
    const locals = [[0, 0.5, 0.5], [1, 0.3, 0.2], [0.4, 0, 0.9], [0.4, 1, 0.9], [0.6, 0.6, 0], [0.6, 0.6, 1], [-1e-6, 0.5, 0.5], [0.5, 0.5, 1 + 1e-6], [3, -2, 0.5]];
    const pin = new Float64Array(locals.flatMap(([s, t, u]) => at(s, t, u)));
    for (const precision of ['f32', 'f64'] as const) {
      const j = job(v, pin, precision);
      expect(j.run()).toBe(6);
      for (let k = 0; k < 6; k++) {
        expect(dist(vertex(j.positionsOut!, k), textbookLocal(v, ...(locals[k] as [number, number, number])))).toBeLessThan(1e-12);
        expect(dist(vertex(j.positionsOut!, k), vertex(pin, k))).toBeGreaterThan(1e-3);
      }
      for (let k = 6; k < 9; k++) expect(vertex(j.positionsOut!, k)).toEqual(vertex(pin, k));
    }
  });

  it('processes only the listed indices, in place or into another array', () => {
    const v = randomVolume([3, 2, 4], 9, 'f32');
    const pin = randomPoints(v, 40, 4, 'f32') as Float32Array;
    const indices = new Uint32Array([3, 0, 17, 39, 22, 5]);
    for (const precision of ['f32', 'f64'] as const) {
      for (const IndexType of [Uint32Array, Int32Array]) {
        const out = new Float32Array(pin.length).fill(-777);
        const j = job(v, pin, precision, out);
        j.indices = new IndexType(indices);
        j.validate();
        const inside = j.run();
        let want = 0;
        for (let k = 0; k < 40; k++) {
          if (indices.includes(k)) {
            if (textbookInside(v, vertex(pin, k))) want++;
            expect(dist(vertex(out, k), textbookPoint(v, vertex(pin, k))) / BOX).toBeLessThan(1e-5);
          } else {
            expect(vertex(out, k)).toEqual([-777, -777, -777]);
          }
        }
        expect(inside).toBe(want);
        // in place gives the same numbers
        const copy = pin.slice();
        const k2 = job(v, copy, precision, copy);
        k2.indices = new IndexType(indices);
        k2.run();
        for (const k of indices) expect(vertex(copy, k)).toEqual(vertex(out, k));
      }
    }
  });

  it('blends: out = p + w (F(p) - p), weights aligned with indices or with vertices', () => {
    const v = randomVolume([3, 3, 3], 10);
    const pin = randomPoints(v, 30, 5);
    const r = rng(6);
    for (const precision of ['f32', 'f64'] as const) {
      // aligned with vertices
      const w = new Float32Array(30).map(() => r());
      const j = job(v, pin, precision);
      j.blend = w;
      j.validate();
      j.run();
      for (let k = 0; k < 30; k++) {
        const p = vertex(pin, k), f = textbookPoint(v, p);
        const want = p.map((x, a) => x + w[k] * (f[a] - x));
        expect(dist(vertex(j.positionsOut!, k), want)).toBeLessThan(1e-12);
      }
      // aligned with indices
      const idx = new Uint32Array([29, 4, 11]);
      const wi = new Float32Array([0.25, 1, 0]);
      const ji = job(v, pin, precision);
      ji.indices = idx; ji.blend = wi;
      ji.validate();
      ji.run();
      idx.forEach((k, q) => {
        const p = vertex(pin, k), f = textbookPoint(v, p);
        expect(dist(vertex(ji.positionsOut!, k), p.map((x, a) => x + wi[q] * (f[a] - x)))).toBeLessThan(1e-12);
      });
    }
  });

  it('applies toVolume / fromVolume: out = M F(M^-1 p) for a bone matrix M', () => {
    const v = randomVolume([2, 4, 3], 11);
    const q = Math.hypot(0.3, -0.2, 0.5, 0.787);
    const M = <Float64Array>mat4.fromRotationTranslationScale(mat4.create(), [0.3 / q, -0.2 / q, 0.5 / q, 0.787 / q], [1, -2, 0.5], [1.3, 1.3, 1.3]);
    const Minv = mat4.invert(mat4.create(), M) as Float64Array;
    const local = randomPoints(v, 25, 7);
    const world = new Float64Array(local.length);
    for (let k = 0; k < 25; k++) world.set(mat4.transformPoint(new Float64Array(3), M, vertex(local, k)), k * 3);
    for (const precision of ['f32', 'f64'] as const) {
      const j = job(v, world, precision);
      j.toVolume = Minv; j.fromVolume = M;
      j.validate();
      j.run();
      for (let k = 0; k < 25; k++) {
        const want = mat4.transformPoint(new Float64Array(3), M, textbookPoint(v, vertex(local, k)));
        // outside points are copied exactly; inside ones go through both matrices
        expect(dist(vertex(j.positionsOut!, k), want)).toBeLessThan(1e-12);
      }
    }
  });

  it('handles a change of lattice degree between runs of one job', () => {
    const j = new FFDJob({ precision: 'f32' });
    for (const degree of [[1, 1, 1], [5, 5, 5], [2, 3, 1]] as Degree3[]) {
      const v = randomVolume(degree, 12);
      const pin = randomPoints(v, 10, 8);
      j.volume = v; j.positionsIn = pin; j.positionsOut = new Float64Array(pin.length); j.count = 10;
      j.run();
      for (let k = 0; k < 10; k++) expect(dist(vertex(j.positionsOut, k), textbookPoint(v, vertex(pin, k)))).toBeLessThan(1e-12);
    }
  });
});

describe('FFDJob normals', () => {
  /** Row-major 3x3 of a column-major 4x4. */
  const lin = (m: ArrayLike<number>) => [0, 1, 2].map((r) => [0, 1, 2].map((c) => m[c * 4 + r]));

  it('n\' = normalize(J^-T n) with J from finite differences, both paths, every degree on every axis', () => {
    let worst = 0;
    for (const [q, degree] of sampleDegrees(9).entries()) {
      if (controlPointCount(degree) > 200 && q % 3) continue; // keep the finite differences cheap
      const v = randomVolume(degree, 500 + q, 'f64', 0.15);
      const pin = randomPoints(v, 6, q);
      const r = rng(q);
      const nin = new Float64Array(pin.length).map(() => r() - 0.5);
      for (const precision of ['f32', 'f64'] as const) {
        const j = job(v, pin, precision);
        j.normalsIn = nin; j.normalsOut = new Float64Array(nin.length);
        j.validate();
        j.run();
        for (let k = 0; k < 6; k++) {
          const p = vertex(pin, k), n = vertex(nin, k), got = vertex(j.normalsOut, k);
          if (!textbookInside(v, p)) { expect(got).toEqual(n); continue; }
          worst = Math.max(worst, dist(got, normalTransform(textbookJacobianFD(v, p), n)));
        }
      }
    }
    expect(worst).toBeLessThan(1e-6);
  });

  it('with blend and matrices: n\' = normalize((A_from (I + w (J - I)) A_to)^-T n)', () => {
    const v = randomVolume([3, 3, 3], 13, 'f32', 0.15);
    const ql = Math.hypot(0.2, 0.5, -0.3, 0.8); // a general rotation, non-uniform scale
    const M = <Float64Array>mat4.fromRotationTranslationScale(mat4.create(), [0.2 / ql, 0.5 / ql, -0.3 / ql, 0.8 / ql], [0.2, 0.1, -3], [0.8, 1.1, 1.4]);
    const Minv = mat4.invert(mat4.create(), M) as Float64Array;
    const local = randomPoints(v, 30, 14);
    const world = new Float32Array(local.length);
    for (let k = 0; k < 30; k++) world.set(mat4.transformPoint(new Float64Array(3), M, vertex(local, k)), k * 3);
    const r = rng(15);
    const nin = new Float32Array(world.length).map(() => r() - 0.5);
    const w = new Float32Array(30).map(() => r());
    for (const precision of ['f32', 'f64'] as const) {
      const j = job(v, world, precision, world.slice());
      j.toVolume = Minv; j.fromVolume = M; j.blend = w;
      j.normalsIn = nin; j.normalsOut = nin.slice(); // aliasing tested below
      j.validate();
      j.run();
      let checked = 0;
      for (let k = 0; k < 30; k++) {
        const q = vertex(local, k);
        if (!textbookInside(v, q)) { expect(vertex(j.normalsOut, k)).toEqual(vertex(nin, k)); continue; }
        const J = textbookJacobianFD(v, q);
        const Jw = J.map((row, a) => row.map((x, b) => (a === b ? 1 : 0) + w[k] * (x - (a === b ? 1 : 0))));
        const total = matMul3(lin(M), matMul3(Jw, lin(Minv)));
        expect(dist(vertex(j.normalsOut, k), normalTransform(total, vertex(nin, k)))).toBeLessThan(2e-6); // float32 storage
        checked++;
      }
      expect(checked).toBeGreaterThan(10);
      // normals in place give the same result
      const j2 = job(v, world, precision, world.slice());
      const inplace = nin.slice();
      j2.toVolume = Minv; j2.fromVolume = M; j2.blend = w; j2.normalsIn = inplace; j2.normalsOut = inplace;
      j2.run();
      expect(Array.from(inplace)).toEqual(Array.from(j.normalsOut));
    }
  });

  it('a mirroring lattice flips normals as J^-T does (sign of det J kept)', () => {
    // control points mirrored in s: X(s,t,u) = reflection of the rest map; J = diag(-1,1,1) in box axes
    const degree: Degree3 = [1, 2, 1];
    const rest = restGrid({ degree, origin: [0, 0, 0], axes: [1, 0, 0, 0, 1, 0, 0, 0, 1], size: [1, 1, 1] });
    const cp = rest.map((x, i) => (i % 3 === 0 ? 1 - x : x));
    const v = createVolume({ degree, origin: [0, 0, 0], size: [1, 1, 1], controlPoints: cp });
    for (const precision of ['f32', 'f64'] as const) {
      const j = job(v, new Float64Array([0.3, 0.5, 0.5]), precision);
      j.normalsIn = new Float64Array([1, 0, 0]); j.normalsOut = new Float64Array(3);
      j.run();
      expect(dist(j.positionsOut!, [0.7, 0.5, 0.5])).toBeLessThan(1e-15);
      expect(dist(j.normalsOut, [-1, 0, 0])).toBeLessThan(1e-15);
    }
  });
});

describe('FFDJob validation', () => {
  function ready(): FFDJob {
    const v = randomVolume([2, 2, 2], 1);
    const j = job(v, new Float64Array(12), 'f32');
    return j;
  }
  /** One test per case: the ready job, spoiled, fails validate() with an ElasticFFDError whose field and message match. */
  function rejects(list: [string, (j: FFDJob) => void, RegExp, RegExp][]): void {
    for (const [name, spoil, where, message] of list) {
      it(`validate() rejects ${name}`, () => {
        const j = ready();
        spoil(j);
        let err: unknown;
        try { j.validate(); } catch (e) { err = e; }
        expect(err).toBeInstanceOf(ElasticFFDError);
        expect((err as ElasticFFDError).where).toMatch(where);
        expect((err as Error).message).toMatch(message);
      });
    }
  }
  const cases: [string, (j: FFDJob) => void, RegExp, RegExp][] = [
    ['no volume', (j) => { j.volume = null; }, /FFDJob\.volume/, /BezierVolume/],
    ['wrong control point count', (j) => { j.volume!.controlPoints = new Float64Array(26 * 3); }, /FFDJob\.volume\.controlPoints/, /81 numbers for degree \[2, 2, 2\]/],
    ['degree 9', (j) => { j.volume!.degree = [2, 9, 2]; }, /FFDJob\.volume\.degree\[1\]/, /1 to 8/],
    ['negative count', (j) => { j.count = -1; }, /FFDJob\.count/, /integer >= 0/],
    ['short positionsIn', (j) => { j.positionsIn = new Float64Array(9); }, /FFDJob\.positionsIn/, /12 numbers, got 9/],
    ['missing positionsOut', (j) => { j.positionsOut = null; }, /FFDJob\.positionsOut/, /Float32Array or Float64Array/],
    ['index out of range', (j) => { j.indices = new Uint32Array([0, 4]); }, /FFDJob\.indices\[1\]/, /0 to 3, got 4/],
    ['negative index', (j) => { j.indices = new Int32Array([-1]); }, /FFDJob\.indices\[0\]/, /got -1/],
    ['repeated index', (j) => { j.indices = new Uint32Array([2, 0, 2]); }, /FFDJob\.indices\[2\]/, /vertex 2 is listed twice/],
    ['blend length', (j) => { j.indices = new Uint32Array([1, 2]); j.blend = new Float32Array(4); }, /FFDJob\.blend/, /\(2, indices\.length\), got 4/],
    ['blend weight', (j) => { j.blend = new Float32Array([0, 1, 1.5, 0]); }, /FFDJob\.blend\[2\]/, /\[0, 1\], got 1\.5/],
    ['normals without output', (j) => { j.normalsIn = new Float64Array(12); }, /FFDJob\.normalsOut/, /set both or neither/],
    ['toVolume alone', (j) => { j.toVolume = mat4.create(); }, /FFDJob\.fromVolume/, /set both or neither/],
    ['non-finite matrix', (j) => { j.toVolume = mat4.create(); j.fromVolume = mat4.create(); j.fromVolume[13] = NaN; }, /FFDJob\.fromVolume\[13\]/, /finite/],
    ['projective matrix', (j) => { j.toVolume = mat4.create(); j.toVolume[3] = 0.5; j.fromVolume = mat4.create(); }, /FFDJob\.toVolume/, /affine/],
    ['overlapping output', (j) => { const b = new Float64Array(15); j.positionsIn = b.subarray(0, 12); j.positionsOut = b.subarray(3, 15); }, /FFDJob\.positionsOut/, /overlaps/],
    ['normals into positions', (j) => { j.normalsIn = new Float64Array(12); j.normalsOut = j.positionsOut as Float64Array; }, /FFDJob\.normalsOut/, /overlaps the positions/],
    ['non-orthonormal volume axes', (j) => { j.volume!.axes[0] = 2; }, /FFDJob\.volume\.axes/, /orthonormal/],
    ['bad precision', (j) => { (j as { precision: string }).precision = 'f16'; }, /FFDJob\.precision/, /'f32' or 'f64'/],
  ];
  rejects(cases);

  // wasmOutput / wasmInput: byte addresses of blocks in linear memory (listed vertex v at positions + 12 (v - base)),
  // checked by validate() like the other fields (each case fails on a validate() that does not look at them). A job
  // listing vertices 1 and 3 of 4, with normals, blocks of 36 bytes (vertices 1..3) from the kernels' own allocator.
  const wk = wasmKernels();
  describe.skipIf(wk === null)('the linear-memory blocks (wasmOutput, wasmInput)', () => {
    const k = wk!;
    const blocks = Array.from({ length: 4 }, () => k.alloc(64));
    function resident(j: FFDJob, normals = true): void {
      j.indices = new Uint32Array([1, 3]);
      if (normals) { j.normalsIn = new Float64Array(12); j.normalsOut = new Float64Array(12); }
      j.wasmOutput = { positions: blocks[0], normals: blocks[1], base: 1 };
      j.wasmInput = { positions: blocks[2], normals: blocks[3], base: 1 };
    }
    const heap = k.exports.__heap_base.value;
    const wasmCases: [string, (j: FFDJob) => void, RegExp, RegExp][] = [
      ['wasmInput without wasmOutput', (j) => { resident(j); j.wasmOutput = null; }, /^FFDJob\.wasmInput$/, /together with wasmOutput/],
      ['wasmOutput without indices', (j) => { resident(j); j.indices = null; }, /^FFDJob\.wasmOutput$/, /needs indices/],
      ['a wasmOutput that is not an object', (j) => { resident(j); (j as { wasmOutput: unknown }).wasmOutput = 7; }, /^FFDJob\.wasmOutput$/, /expected \{positions, normals, base\}/],
      ['a fractional base', (j) => { resident(j); j.wasmOutput!.base = 0.5; }, /^FFDJob\.wasmOutput\.base$/, /integer >= 0\), got 0\.5/],
      ['a base past the least listed vertex', (j) => { resident(j); j.wasmInput!.base = 2; }, /^FFDJob\.wasmInput\.base$/, /at most the least listed vertex \(1\).*got 2/],
      ['a NaN address', (j) => { resident(j); j.wasmOutput!.positions = NaN; }, /^FFDJob\.wasmOutput\.positions$/, /integer >= 0\), got NaN/],
      ['a misaligned address', (j) => { resident(j); j.wasmInput!.normals += 2; }, /^FFDJob\.wasmInput\.normals$/, /4-byte aligned/],
      ["an address in the kernels' own data", (j) => { resident(j); j.wasmOutput!.positions = heap - 64; }, /^FFDJob\.wasmOutput\.positions$/, /__heap_base/],
      ['a block past the end of linear memory (36 bytes for vertices 1..3, 32 left)', (j) => { resident(j); j.wasmOutput!.normals = k.exports.memory.buffer.byteLength - 32; }, /^FFDJob\.wasmOutput\.normals$/, /\(12 bytes a vertex, vertices 1 to 3\) ends past linear memory/],
      ['the normals block over the positions block', (j) => { resident(j); j.wasmOutput!.normals = blocks[0] + 12; }, /^FFDJob\.wasmOutput\.normals$/, /overlaps wasmOutput\.positions/],
      ['an input block that overlaps its output block by part', (j) => { resident(j); j.wasmInput!.positions = blocks[0] + 12; }, /^FFDJob\.wasmInput\.positions$/, /overlaps wasmOutput\.positions .*without being the same block/],
      ['an input block at its output block with another base', (j) => { resident(j); j.wasmInput!.positions = blocks[0] + 12; j.wasmInput!.base = 0; }, /^FFDJob\.wasmInput\.positions$/, /without being the same block with the same base/],
      ['input normals over the output positions', (j) => { resident(j); j.wasmInput!.normals = blocks[0]; }, /^FFDJob\.wasmInput\.normals$/, /overlaps wasmOutput\.positions/],
    ];
    rejects(wasmCases);
    it('valid blocks pass: separate, in place (the input block is the output block), without normals (their address unread), and the run writes the output block', () => {
      const v = randomVolume([2, 2, 2], 1, 'f32');
      const pin = randomPoints(v, 4, 3, 'f32') as Float32Array;
      const copyOut = new FFDJob({ precision: 'f32' });
      copyOut.volume = v; copyOut.positionsIn = pin; copyOut.positionsOut = pin.slice(); copyOut.count = 4; copyOut.indices = new Uint32Array([1, 3]);
      copyOut.validate(); copyOut.run();
      for (const mode of ['separate', 'in place', 'no normals'] as const) {
        const j = new FFDJob({ precision: 'f32' });
        j.volume = v; j.positionsIn = pin; j.positionsOut = pin.slice(); j.count = 4;
        resident(j, false);
        if (mode === 'in place') j.wasmInput = { ...j.wasmOutput! };
        if (mode === 'no normals') { j.wasmOutput!.normals = -1; j.wasmInput!.normals = 0.5; }
        expect(() => j.validate(), mode).not.toThrow();
        k.f32.set(pin.subarray(3, 12), j.wasmInput!.positions >> 2); // vertices 1..3 into the input block
        j.run();
        expect(j.lastPath).toBe('wasm');
        const got = k.f32.slice(j.wasmOutput!.positions >> 2, (j.wasmOutput!.positions >> 2) + 9);
        for (const q of [1, 3]) expect(Array.from(got.subarray(3 * (q - 1), 3 * q)), `${mode}, vertex ${q}`).toEqual(Array.from(copyOut.positionsOut!.subarray(3 * q, 3 * q + 3)));
      }
    });
  });

  it('run() rejects a bad shape before writing anything', () => {
    const j = ready();
    const out = new Float64Array(12).fill(5);
    j.positionsIn = new Float64Array(12).fill(0.5);
    j.positionsOut = out;
    j.normalsIn = new Float64Array(12);
    j.normalsOut = new Float64Array(11);
    expect(() => j.run()).toThrow(/FFDJob\.normalsOut/);
    expect(Array.from(out)).toEqual(new Array(12).fill(5));
  });

  it('a valid job passes validate()', () => {
    const j = ready();
    j.indices = new Uint32Array([0, 3]);
    j.blend = new Float32Array([0, 1]);
    j.normalsIn = new Float32Array(12); j.normalsOut = j.normalsIn;
    j.toVolume = mat4.create(); j.fromVolume = mat4.create();
    expect(() => j.validate()).not.toThrow();
    expect(j.run()).toBe(j.insideCount);
  });
});
