// FFDJob's WebAssembly kernel (src/core/wasm) against the JS f32 kernel (its
// reference: float64 arithmetic, itself tested against the textbook in
// test/core/bezier/job.test.ts) and against the textbook directly.
import { afterEach, describe, expect, it } from 'vitest';
import { FFDJob, createVolume, type BezierVolume, type Degree3 } from '../../../src/core/bezier/index.ts';
import { ElasticFFDError } from '../../../src/core/errors.ts';
import { mat4 } from '../../../src/core/math/index.ts';
import { initWasmKernels, resetWasmKernelsForTesting, wasmKernels, wasmSimdSupported } from '../../../src/core/wasm/runtime.ts';
import { randomAxes, restGrid, rng, sampleDegrees, textbookPoint } from '../bezier/textbook.ts';

const ORIGIN = [-0.3, 0.8, 1.1];
const SIZE = [1.2, 0.9, 2.0];
const BOX = Math.max(...SIZE);

/** Control points moved by up to `amp` of the box from rest (seeded). */
function randomVolume(degree: Degree3, seed: number, amp = 0.25): BezierVolume {
  const r = rng(seed);
  const axes = randomAxes(r);
  const rest = restGrid({ degree, origin: ORIGIN, axes, size: SIZE });
  return createVolume({ degree, origin: ORIGIN, size: SIZE, axes, controlPoints: rest.map((x) => x + (r() - 0.5) * 2 * amp), precision: 'f32' });
}

/** n points, local coordinates uniform in [-0.1, 1.1]^3 (most inside), and n random unit normals. */
function randomPoints(v: BezierVolume, n: number, seed: number): { p: Float32Array; nrm: Float32Array } {
  const r = rng(seed);
  const p = new Float32Array(n * 3), nrm = new Float32Array(n * 3);
  for (let q = 0; q < n; q++) {
    const f = [0, 1, 2].map((a) => (-0.1 + 1.2 * r()) * v.size[a]);
    for (let a = 0; a < 3; a++) p[q * 3 + a] = v.origin[a] + f[0] * v.axes[a] + f[1] * v.axes[3 + a] + f[2] * v.axes[6 + a];
    const x = r() - 0.5, y = r() - 0.5, z = r() - 0.5, l = Math.hypot(x, y, z);
    nrm[q * 3] = x / l; nrm[q * 3 + 1] = y / l; nrm[q * 3 + 2] = z / l;
  }
  return { p, nrm };
}

interface Setup {
  normals?: boolean; indices?: Uint32Array | null; blend?: Float32Array | null;
  to?: Float64Array | null; from?: Float64Array | null; inPlace?: boolean;
}

function runBoth(v: BezierVolume, p: Float32Array, nrm: Float32Array, s: Setup = {}) {
  const res = (['js', 'wasm'] as const).map((kernel) => {
    const j = new FFDJob({ kernel });
    j.volume = v; j.count = p.length / 3;
    j.positionsIn = s.inPlace ? p.slice() : p;
    j.positionsOut = s.inPlace ? j.positionsIn : new Float32Array(p.length).fill(7);
    if (s.normals) { j.normalsIn = s.inPlace ? nrm.slice() : nrm; j.normalsOut = s.inPlace ? j.normalsIn : new Float32Array(p.length).fill(7); }
    j.indices = s.indices ?? null; j.blend = s.blend ?? null;
    j.toVolume = s.to ?? null; j.fromVolume = s.from ?? null;
    j.validate();
    const inside = j.run();
    return { j, inside, pos: j.positionsOut as Float32Array, nrm: j.normalsOut as Float32Array | null };
  });
  return { js: res[0], wasm: res[1] };
}

function maxDiff(a: ArrayLike<number>, b: ArrayLike<number>): number {
  let e = 0;
  for (let i = 0; i < a.length; i++) e = Math.max(e, Math.abs(a[i] - b[i]));
  return e;
}

afterEach(() => resetWasmKernelsForTesting());

describe('WebAssembly FFD kernel', () => {
  it('is available in this Node (SIMD128)', () => {
    expect(wasmSimdSupported()).toBe(true);
    expect(wasmKernels()).not.toBeNull();
  });

  it('positions within 1e-6 of the box size of the JS f32 kernel on all 512 degree triples', () => {
    let worst = 0, inside = 0, total = 0;
    for (let l = 1; l <= 8; l++) for (let m = 1; m <= 8; m++) for (let n = 1; n <= 8; n++) {
      const v = randomVolume([l, m, n], l * 100 + m * 10 + n);
      const { p, nrm } = randomPoints(v, 13, l * 64 + m * 8 + n); // 13: three groups of 4 and a tail of 1
      const { js, wasm } = runBoth(v, p, nrm);
      expect(wasm.j.lastPath).toBe('wasm');
      expect(js.j.lastPath).not.toBe('wasm');
      expect(wasm.inside).toBe(js.inside);
      worst = Math.max(worst, maxDiff(wasm.pos, js.pos));
      inside += js.inside; total += 13;
    }
    expect(inside).toBeGreaterThan(total / 2);
    expect(inside).toBeLessThan(total);
    expect(worst / BOX).toBeLessThan(1e-6);
  });

  it('normals within 1e-6 of the JS kernel (unit vectors) and positions as above, every degree on every axis', () => {
    // amplitude 0.3 of a control-point spacing: a fold-free lattice, where J^-T n is well conditioned
    let worstP = 0, worstN = 0;
    for (const [q, degree] of sampleDegrees(11).entries()) {
      const amp = 0.3 * Math.min(...SIZE) / Math.max(...degree);
      const v = randomVolume(degree, 900 + q, amp);
      const { p, nrm } = randomPoints(v, 22, q);
      const { js, wasm } = runBoth(v, p, nrm, { normals: true });
      expect(wasm.j.lastPath).toBe('wasm');
      expect(wasm.inside).toBe(js.inside);
      worstP = Math.max(worstP, maxDiff(wasm.pos, js.pos));
      worstN = Math.max(worstN, maxDiff(wasm.nrm!, js.nrm!));
    }
    expect(worstP / BOX).toBeLessThan(1e-6);
    expect(worstN).toBeLessThan(1e-6);
  });

  it('normals path on both sides of the power form in t (kernels.c HORNER_MAX_M 2, HORNER_MAX_N 3): every l, m 1..3, n 1..4, contiguous and listed with blend, bone matrices, in place', () => {
    // Session 7 sums the middle axis by Horner (power form) on the normals path only where m <= 2 and
    // n <= 3: m = 1 (one Horner step, e_t = c_1), m = 2 (the shared product c_2 t) and the Bernstein
    // neighbours m = 3 and n = 4, specialised or generic (most of these triples are generic: ffd4 alone).
    // The truth is the JS f32 kernel (float64 arithmetic). Listed groups partly consecutive (kernels.c run_of)
    // and a tail of 1 (13 listed). Seen to fail with e_t's update planted at j < M (the derivative in t of every
    // m <= 2 triple wrong) and with power_mid's difference summed to j < q (its last term dropped).
    const bone = mat4.fromRotationTranslationScale(mat4.create(), [0.2, -0.1, Math.sin(0.3), Math.cos(0.3)], [0.3, 1, -0.2], [1.1, 0.9, 1.2]) as Float64Array;
    const inv = mat4.invert(mat4.create(), bone) as Float64Array;
    const idx = new Uint32Array([0, 1, 2, 3, 4, 6, 7, 8, 9, 10, 11, 12, 14]);
    const blend = new Float32Array(idx.length).map((_, q) => 0.25 + 0.75 * ((q * 37) % 13) / 12);
    let worstP = 0, worstN = 0, worstPfull = 0, triples = 0;
    for (let l = 1; l <= 8; l++) for (let m = 1; m <= 3; m++) for (let n = 1; n <= 4; n++) {
      const degree: Degree3 = [l, m, n];
      // positions on the normals path at full amplitude (the largest power-form coefficients)
      const full = randomVolume(degree, 500 + l * 16 + m * 4 + n);
      const fp = randomPoints(full, 13, l + 10 * m + 100 * n);
      const a = runBoth(full, fp.p, fp.nrm, { normals: true });
      expect(a.wasm.j.lastPath).toBe('wasm');
      expect(a.wasm.inside).toBe(a.js.inside);
      worstPfull = Math.max(worstPfull, maxDiff(a.wasm.pos, a.js.pos));
      // a fold-free lattice for the normals (J^-T n well conditioned)
      const v = randomVolume(degree, 700 + l * 16 + m * 4 + n, 0.3 * Math.min(...SIZE) / Math.max(...degree));
      const { p, nrm } = randomPoints(v, 15, l + 10 * m + 100 * n);
      const world = p.slice(), tmp = new Float64Array(3);
      for (let q = 0; q < 15; q++) { tmp.set(p.subarray(q * 3, q * 3 + 3)); mat4.transformPoint(tmp, bone, tmp); world.set(tmp, q * 3); }
      for (const s of [{ normals: true }, { normals: true, indices: idx, blend, to: inv, from: bone, inPlace: true }] as Setup[]) {
        const { js, wasm } = runBoth(v, s.to ? world : p, nrm, s);
        expect(wasm.j.lastPath).toBe('wasm');
        expect(wasm.inside).toBe(js.inside);
        worstP = Math.max(worstP, maxDiff(wasm.pos, js.pos));
        worstN = Math.max(worstN, maxDiff(wasm.nrm!, js.nrm!));
      }
      triples++;
    }
    expect(triples).toBe(96);
    expect(worstPfull / BOX).toBeLessThan(1e-6);
    expect(worstP / BOX).toBeLessThan(1e-6);
    expect(worstN).toBeLessThan(1e-6);
  });

  it('a lattice 1e3 and 1e4 m from the origin: positions within 1 float32 ulp of the coordinate, normals within the coordinate\'s resolution in the box', () => {
    // The 1e-6-of-the-box bound above holds for boxes near the origin. Far from it the float32 coordinates set the
    // error, whichever form the sums take: the output is a float32 (1 ulp of 1e4 is 9.8e-4 m, 4.9e-4 of this 2 m
    // box), and the kernel's box coordinates (x - origin, float32 with the origin rounded to float32) are off by up
    // to half an ulp of the coordinate, which moves the Jacobian, hence the normals. Measured (session 7, the same
    // with session 6's binary, so not from the power form in t): normals 1.1-2.7e-5 at 1e3 m, 0.9-2.0e-4 at 1e4 m,
    // against ~2e-7 near the origin; positions exactly 1 ulp of the coordinate at most. Seen to fail with the box
    // coordinates planted in ffd4's expanded form (x . a - origin . a, float32: the generic triples' normals 5.4e-4 at
    // 1e4 m), which every test near the origin passes.
    const ulp = (x: number) => 2 ** (Math.floor(Math.log2(Math.abs(x))) - 23);
    for (const off of [1e3, 1e4]) {
      let worstN = 0;
      for (const degree of [[4, 2, 2], [3, 2, 2], [2, 2, 2], [5, 2, 3], [3, 3, 3], [2, 5, 1]] as Degree3[]) {
        const r = rng(off + degree[0] * 100 + degree[1] * 10 + degree[2]);
        const axes = randomAxes(r), origin = [off + 0.37, -0.7 * off + 0.11, 0.3 * off - 0.2];
        const rest = restGrid({ degree, origin, axes, size: SIZE });
        const amp = 0.3 * Math.min(...SIZE) / Math.max(...degree);
        const v = createVolume({ degree, origin, size: SIZE, axes, controlPoints: rest.map((x) => x + (r() - 0.5) * 2 * amp), precision: 'f32' });
        // inside, 1% of the box or more from its faces (nearer than ~1 ulp of the coordinate the two kernels' inside
        // tests can disagree: with points in [-0.1, 1.1] one vertex of 203 at 1e4 m, its normal 0.076 off)
        const { p, nrm } = randomPoints(v, 203, off % 97 + degree[0]);
        for (let q = 0; q < 203; q++) {
          const f = [0, 1, 2].map((a) => (0.01 + 0.98 * r()) * v.size[a]);
          for (let a = 0; a < 3; a++) p[q * 3 + a] = v.origin[a] + f[0] * v.axes[a] + f[1] * v.axes[3 + a] + f[2] * v.axes[6 + a];
        }
        const { js, wasm } = runBoth(v, p, nrm, { normals: true });
        expect(js.inside).toBe(203);
        expect(wasm.j.lastPath).toBe('wasm');
        expect(wasm.inside).toBe(js.inside);
        for (let i = 0; i < p.length; i++) expect(Math.abs(wasm.pos[i] - js.pos[i])).toBeLessThanOrEqual(ulp(js.pos[i]));
        worstN = Math.max(worstN, maxDiff(wasm.nrm!, js.nrm!));
      }
      // measured 2.1e-5 and 9.8e-5 (the bounds 5e-5 and 3e-4 are below ulp / smallest size, 6.8e-5 and 1.1e-3)
      console.log(`[far] lattice ${off} m from the origin: normals within ${worstN.toExponential(2)} of the JS kernel's`);
      expect(worstN).toBeLessThan(off === 1e3 ? 5e-5 : 3e-4);
    }
  });

  it('specialised degrees (4,2,2 3,3,3 3,2,2 2,2,2 1,1,1: power bases, innermost axis by Horner) within 1e-6 in every mode', () => {
    // positions and normals; contiguous and listed; blend and bone matrices; the
    // full displacement amplitude (0.25 of the box: the largest power-form
    // coefficients, up to 12x the displacement at degree 3) for positions
    const bone = mat4.fromRotationTranslationScale(mat4.create(), [0, 0, Math.sin(0.3), Math.cos(0.3)], [0.3, 1, -0.2], [1, 1, 1]) as Float64Array;
    const inv = mat4.invert(mat4.create(), bone) as Float64Array;
    let worstP = 0, worstN = 0, worstPfull = 0;
    for (const degree of [[4, 2, 2], [3, 3, 3], [3, 2, 2], [2, 2, 2], [1, 1, 1]] as Degree3[]) {
      const full = randomVolume(degree, 31 + degree[0]);
      const pts = randomPoints(full, 403, 17);
      const a = runBoth(full, pts.p, pts.nrm);
      expect(a.wasm.inside).toBe(a.js.inside);
      worstPfull = Math.max(worstPfull, maxDiff(a.wasm.pos, a.js.pos));
      const v = randomVolume(degree, 61 + degree[0], 0.3 * Math.min(...SIZE) / Math.max(...degree));
      const { p, nrm } = randomPoints(v, 403, 23);
      const world = p.slice(), tmp = new Float64Array(3);
      for (let q = 0; q < 403; q++) { tmp.set(p.subarray(q * 3, q * 3 + 3)); mat4.transformPoint(tmp, bone, tmp); world.set(tmp, q * 3); }
      const idx = new Uint32Array(Array.from({ length: 403 }, (_, q) => q).filter((q) => q % 4 !== 2));
      const blend = new Float32Array(idx.length).map((_, q) => 0.2 + 0.8 * ((q * 7919) % 101) / 100);
      for (const s of [{ normals: true }, { normals: true, indices: idx, blend, to: inv, from: bone, inPlace: true }, { indices: idx, blend }] as Setup[]) {
        const { js, wasm } = runBoth(v, s.to ? world : p, nrm, s);
        expect(wasm.j.lastPath).toBe('wasm');
        expect(wasm.inside).toBe(js.inside);
        worstP = Math.max(worstP, maxDiff(wasm.pos, js.pos));
        if (s.normals) worstN = Math.max(worstN, maxDiff(wasm.nrm!, js.nrm!));
      }
    }
    // measured: 1.2e-7, 2.4e-7 and 1.8e-7 (a 2e-5 error planted in one power-form coefficient: 9.8e-6, 3.7e-6, 2.1e-5)
    expect(worstPfull / BOX).toBeLessThan(1e-6);
    expect(worstP / BOX).toBeLessThan(1e-6);
    expect(worstN).toBeLessThan(1e-6);
  });

  it('agrees with the float64 textbook within 1e-6 of the box size on sampled degrees (every degree on every axis)', () => {
    let worst = 0;
    for (const [q, degree] of sampleDegrees(5).entries()) {
      const v = randomVolume(degree, 400 + q);
      const { p, nrm } = randomPoints(v, 9, q);
      const { wasm } = runBoth(v, p, nrm);
      for (let k = 0; k < 9; k++) {
        const want = textbookPoint(v, [p[k * 3], p[k * 3 + 1], p[k * 3 + 2]]);
        for (let a = 0; a < 3; a++) worst = Math.max(worst, Math.abs(wasm.pos[k * 3 + a] - want[a]));
      }
    }
    expect(worst / BOX).toBeLessThan(1e-6);
  });

  it('deformer configuration (indices, blend, bone matrices, in place, normals) matches JS; unlisted vertices untouched', () => {
    for (const degree of [[3, 3, 3], [2, 5, 1], [8, 1, 4], [1, 1, 1]] as Degree3[]) {
      const amp = 0.3 * Math.min(...SIZE) / Math.max(...degree);
      const v = randomVolume(degree, 7, amp);
      const { p, nrm } = randomPoints(v, 301, 3);
      const r = rng(5);
      const bone = mat4.fromRotationTranslationScale(mat4.create(), [0, 0, Math.sin(0.3), Math.cos(0.3)], [0.3, 1, -0.2], [1, 1, 1]) as Float64Array;
      const inv = mat4.invert(mat4.create(), bone) as Float64Array;
      // world points = bone * volume points
      const tmp = new Float64Array(3);
      for (let q = 0; q < 301; q++) {
        tmp.set(p.subarray(q * 3, q * 3 + 3)); mat4.transformPoint(tmp, bone, tmp); p.set(tmp, q * 3);
      }
      const idx = new Uint32Array(Array.from({ length: 301 }, (_, q) => q).filter((q) => q % 3 !== 1));
      const blend = new Float32Array(idx.length).map(() => 0.3 + 0.7 * r());
      for (const inPlace of [false, true]) {
        const { js, wasm } = runBoth(v, p, nrm, { normals: true, indices: idx, blend, to: inv, from: bone, inPlace });
        expect(wasm.j.lastPath).toBe('wasm');
        expect(wasm.inside).toBe(js.inside);
        expect(maxDiff(wasm.pos, js.pos) / BOX).toBeLessThan(1e-6);
        expect(maxDiff(wasm.nrm!, js.nrm!)).toBeLessThan(1e-6);
        for (let q = 1; q < 301; q += 3) { // not listed: never written (7 where not in place, the input in place)
          for (let a = 0; a < 3; a++) expect(wasm.pos[q * 3 + a]).toBe(inPlace ? p[q * 3 + a] : 7);
        }
      }
    }
  });

  it('normals steps (hand-scheduled ffd_nrm*_LMN, 4 vertices) give the bits of the C path (ffd4) vertex by vertex: 4,2,2 3,3,3 3,2,2 2,2,2, listed or not, blend or not, bone matrices or not, in place or not, a group wholly outside', () => {
    // The reference is independent of the steps' code: one vertex per run goes through kernels.c's ffd4 (the tail
    // path, C: ffd_coords, basispd, ffd_finish around the same power-form sums), whose lanes compute what the steps' do.
    const bits = (a: ArrayLike<number>) => Array.from(new Uint32Array(Float32Array.from(a).buffer));
    // a rotation about a general axis and a non-uniform scale: no zero entries (each term of each product counts)
    const h = Math.sin(0.35) / Math.sqrt(3 * 3 + 2 * 2 + 1);
    const bone = mat4.fromRotationTranslationScale(mat4.create(), [3 * h, -2 * h, h, Math.cos(0.35)], [0.3, 1, -0.2], [1.1, 0.9, 1.2]) as Float64Array;
    const inv = mat4.invert(mat4.create(), bone) as Float64Array;
    let cases = 0;
    for (const degree of [[4, 2, 2], [3, 3, 3], [3, 2, 2], [2, 2, 2]] as Degree3[]) {
      const v = randomVolume(degree, 11, 0.3 * Math.min(...SIZE) / Math.max(...degree));
      const n = 41;
      const { p, nrm } = randomPoints(v, n, degree[0] + 3 * degree[1]);
      for (let q = 0; q < 4; q++) p[q * 3] += 10 * SIZE[0]; // the first group of four wholly outside (the C returns early there)
      const r = rng(n);
      // listed groups of four both ways: runs of consecutive vertices (through the contiguous steps, kernels.c run_of) and not
      const idx = new Uint32Array(Array.from({ length: n }, (_, q) => q).filter((q) => q % 10 !== 9));
      for (const listed of [false, true]) for (const withBlend of [false, true]) for (const matrices of [false, true]) for (const inPlace of [false, true]) {
        const count = listed ? idx.length : n;
        const blend = withBlend ? new Float32Array(count).map(() => 0.2 + 0.8 * r()) : null;
        const s: Setup = { normals: true, indices: listed ? idx : null, blend, inPlace, to: matrices ? inv : null, from: matrices ? bone : null };
        const all = runBoth(v, p, nrm, s).wasm;
        expect(all.j.lastPath).toBe('wasm');
        // vertex by vertex (count 1: the C tail path)
        const one = new FFDJob({ kernel: 'wasm' });
        one.volume = v; one.toVolume = s.to ?? null; one.fromVolume = s.from ?? null;
        let inside = 0;
        for (let q = 0; q < count; q++) {
          const vi = listed ? idx[q] : q, pi = p.slice(vi * 3, vi * 3 + 3), ni = nrm.slice(vi * 3, vi * 3 + 3);
          one.count = 1; one.positionsIn = pi; one.normalsIn = ni;
          one.positionsOut = inPlace ? pi : new Float32Array(3); one.normalsOut = inPlace ? ni : new Float32Array(3);
          one.blend = blend ? blend.subarray(q, q + 1) : null;
          one.validate();
          inside += one.run();
          expect(one.lastPath).toBe('wasm');
          expect(bits(all.pos.subarray(vi * 3, vi * 3 + 3))).toEqual(bits(one.positionsOut as Float32Array));
          expect(bits(all.nrm!.subarray(vi * 3, vi * 3 + 3))).toEqual(bits(one.normalsOut as Float32Array));
        }
        expect(all.inside).toBe(inside);
        cases++;
      }
    }
    expect(cases).toBe(64);
  });

  it('listed positions in groups of 12 (ffdg; 3,3,3 3,2,2 2,2,2): runs of consecutive vertices (the contiguous instance, run_of) and not give the bits of the C tail path (ffd4) vertex by vertex', () => {
    const bits = (a: ArrayLike<number>) => Array.from(new Uint32Array(Float32Array.from(a).buffer));
    for (const degree of [[3, 3, 3], [3, 2, 2], [2, 2, 2]] as Degree3[]) {
      const v = randomVolume(degree, 13);
      const n = 120;
      const { p, nrm } = randomPoints(v, n, 5 + degree[0]);
      // 0..35 consecutive (three runs of 12); then two groups consecutive but for one step (36..46, 48: the
      // last; 50, 51, 53..62: the third), then every other vertex (no run), the last 4 through the tail.
      // The two partly consecutive groups fail with run_of planted to look at the first two numbers only.
      const range = (a: number, b: number) => Array.from({ length: b - a }, (_, q) => a + q);
      const idx = new Uint32Array([...range(0, 36), ...range(36, 47), 48, 50, 51, ...range(53, 63), ...range(64, n).filter((q) => q % 2 === 0)]);
      expect(idx.length).toBe(7 * 12 + 4);
      const r = rng(3);
      for (const withBlend of [false, true]) {
        const blend = withBlend ? new Float32Array(idx.length).map(() => 0.2 + 0.8 * r()) : null;
        const all = runBoth(v, p, nrm, { indices: idx, blend }).wasm;
        expect(all.j.lastPath).toBe('wasm');
        const one = new FFDJob({ kernel: 'wasm' });
        one.volume = v;
        for (let q = 0; q < idx.length; q++) {
          const vi = idx[q];
          one.count = 1; one.positionsIn = p.slice(vi * 3, vi * 3 + 3); one.positionsOut = new Float32Array(3);
          one.blend = blend ? blend.subarray(q, q + 1) : null;
          one.validate(); one.run();
          expect(bits(all.pos.subarray(vi * 3, vi * 3 + 3))).toEqual(bits(one.positionsOut as Float32Array));
        }
      }
    }
  });

  it("listed vertices both ways: 'span' (memcpy of the index range) and 'gather' (a sparse list), in place and not", () => {
    const v = randomVolume([3, 2, 2], 12, 0.05);
    const { p, nrm } = randomPoints(v, 5000, 4);
    const r = rng(2);
    const dense = new Uint32Array(Array.from({ length: 900 }, (_, q) => 2000 + q).filter(() => r() < 0.7));
    const sparse = new Uint32Array([4999, 3, 1777, 250, 4000, 12, 2500]);
    for (const [idx, mode] of [[dense, 'span'], [sparse, 'gather']] as const) {
      for (const inPlace of [false, true]) {
        const { js, wasm } = runBoth(v, p, nrm, { normals: true, indices: idx, inPlace, blend: new Float32Array(idx.length).fill(0.75) });
        expect((wasm.j as unknown as { wasm: { lastMode: string } }).wasm.lastMode).toBe(mode);
        expect(wasm.inside).toBe(js.inside);
        expect(maxDiff(wasm.pos, js.pos) / BOX).toBeLessThan(1e-6);
        expect(maxDiff(wasm.nrm!, js.nrm!)).toBeLessThan(1e-6);
      }
    }
  });

  it('chunked runs (copy in, deform, copy out per chunk) give the one-chunk result bit for bit, in every mode', () => {
    const v = randomVolume([4, 2, 2], 14, 0.05);
    const { p, nrm } = randomPoints(v, 3001, 6);
    const r = rng(9);
    const sorted = new Uint32Array(Array.from({ length: 3001 }, (_, q) => q).filter(() => r() < 0.5));
    const unsorted = sorted.slice().reverse();
    for (let i = 0; i < unsorted.length; i += 7) { const j = Math.floor(r() * unsorted.length); const t = unsorted[i]; unsorted[i] = unsorted[j]; unsorted[j] = t; }
    type Runner = { chunk: number; lastChunks: number; lastMode: string };
    for (const idx of [null, sorted, unsorted]) {
      for (const inPlace of [false, true]) {
        for (const normals of [false, true]) {
          const out = [1e9, 18].map((chunk) => {
            const j = new FFDJob({ kernel: 'wasm' });
            j.volume = v; j.count = 3001; j.indices = idx;
            j.positionsIn = p.slice(); j.positionsOut = inPlace ? j.positionsIn : new Float32Array(p.length).fill(7);
            if (normals) { j.normalsIn = nrm.slice(); j.normalsOut = inPlace ? j.normalsIn : new Float32Array(p.length).fill(7); }
            j.blend = idx !== null ? new Float32Array(idx.length).map((_, q) => 0.3 + 0.6 * (q % 5) / 4) : null;
            j.validate();
            j.run(); // creates the runner
            const w = (j as unknown as { wasm: Runner }).wasm;
            w.chunk = chunk;
            j.positionsIn.set(p);
            if (normals) j.normalsIn!.set(nrm);
            j.run();
            return { pos: j.positionsOut as Float32Array, nrm: j.normalsOut as Float32Array | null, chunks: w.lastChunks, mode: w.lastMode };
          });
          expect(out[0].chunks).toBe(1);
          // sorted lists and all vertices in chunks of 18; an unsorted list's chunks overlap: one chunk
          expect(out[1].chunks).toBe(idx === unsorted ? 1 : Math.ceil((idx ?? p).length / (idx ? 1 : 3) / 18));
          expect(out[1].mode).toBe(idx === null ? 'all' : 'span');
          expect(Array.from(out[1].pos)).toEqual(Array.from(out[0].pos));
          if (normals) expect(Array.from(out[1].nrm!)).toEqual(Array.from(out[0].nrm!));
        }
      }
    }
  });

  // the runner keeps a list's index ranges from its first run until validate(); seen to fail with forget() left out
  // of validate() (the second list's vertices past the first list's range were not deformed)
  it('indices changed in place, then validate(): the run deforms the new list, as a fresh job does', () => {
    const v = randomVolume([4, 2, 2], 16, 0.05);
    const { p, nrm } = randomPoints(v, 2000, 9);
    const run = (j: FFDJob) => { (j.positionsIn as Float32Array).set(p); (j.normalsIn as Float32Array).set(nrm); j.run(); return [Array.from(j.positionsOut!), Array.from(j.normalsOut!)]; };
    const make = (idx: Uint32Array) => {
      const j = new FFDJob({ kernel: 'wasm' });
      j.volume = v; j.count = 2000; j.indices = idx;
      j.positionsIn = p.slice(); j.positionsOut = j.positionsIn; j.normalsIn = nrm.slice(); j.normalsOut = j.normalsIn;
      j.validate();
      return j;
    };
    const idx = new Uint32Array(Array.from({ length: 600 }, (_, q) => 100 + 2 * q)); // 100 .. 1298
    for (const chunk of [1e9, 64]) {
      const j = make(idx);
      (j as unknown as { wasm: { chunk: number } | null }).wasm = null;
      run(j);
      (j as unknown as { wasm: { chunk: number } }).wasm.chunk = chunk;
      run(j);
      idx.forEach((_, q) => { idx[q] = 700 + 2 * q; }); // 700 .. 1898: the same list, other values
      j.validate();
      const got = run(j);
      expect((j as unknown as { wasm: { lastMode: string } }).wasm.lastMode).toBe('span');
      const fresh = make(idx.slice());
      (fresh as unknown as { wasm: { chunk: number } | null }).wasm = null;
      run(fresh);
      (fresh as unknown as { wasm: { chunk: number } }).wasm.chunk = chunk;
      expect(got).toEqual(run(fresh));
      idx.forEach((_, q) => { idx[q] = 100 + 2 * q; });
    }
  });

  // seen to fail with each chunk after the first written one vertex off in the block (3,282 floats differ)
  it('wasmOutput (the output left in linear memory, no copy out): the listed vertices bit for bit the copy-out result, chunked or not, sorted or not, with normals or not', () => {
    const k = wasmKernels()!;
    const v = randomVolume([4, 2, 2], 15, 0.05);
    const n = 3001;
    const { p, nrm } = randomPoints(v, n, 8);
    const r = rng(10);
    const sorted = new Uint32Array(Array.from({ length: n - 40 }, (_, q) => q + 20).filter(() => r() < 0.6));
    const unsorted = sorted.slice().reverse();
    type Runner = { chunk: number; lastChunks: number };
    let cases = 0;
    for (const idx of [sorted, unsorted]) {
      const lo = sorted[0], span = sorted[sorted.length - 1] - lo + 1;
      for (const normals of [false, true]) {
        for (const chunk of [1e9, 18]) {
          const make = (): FFDJob => {
            const j = new FFDJob({ kernel: 'wasm' });
            j.volume = v; j.count = n; j.indices = idx;
            j.positionsIn = p; j.positionsOut = new Float32Array(p.length).fill(7);
            if (normals) { j.normalsIn = nrm; j.normalsOut = new Float32Array(p.length).fill(7); }
            j.blend = new Float32Array(idx.length).map((_, q) => 0.3 + 0.6 * (q % 5) / 4);
            j.validate();
            j.run();
            (j as unknown as { wasm: Runner }).wasm.chunk = chunk;
            return j;
          };
          const ref = make(), res = make();
          ref.run();
          const block = k.alloc(24 * span);
          res.wasmOutput = { positions: block, normals: normals ? block + 12 * span : 0, base: lo };
          const before = Array.from(res.positionsOut!);
          res.run();
          expect(Array.from(res.positionsOut!)).toEqual(before); // positionsOut untouched
          const F = k.f32, P = ref.positionsOut as Float32Array, N = ref.normalsOut as Float32Array | null;
          let diff = 0;
          for (const x of idx) {
            for (let c = 0; c < 3; c++) {
              if (!Object.is(F[(block >> 2) + 3 * (x - lo) + c], P[3 * x + c])) diff++;
              if (N && !Object.is(F[((block + 12 * span) >> 2) + 3 * (x - lo) + c], N[3 * x + c])) diff++;
            }
          }
          expect(diff).toBe(0);
          if (chunk === 18 && idx === sorted) expect((res as unknown as { wasm: Runner }).wasm.lastChunks).toBe(Math.ceil(idx.length / 18));
          k.free(block);
          cases++;
        }
      }
    }
    expect(cases).toBe(8);
  });

  it('specialised positions (3,3,3 3,2,2 2,2,2 in groups of 12 sharing the control points\' loads, 4,2,2 so when plain, otherwise and 1,1,1 in fours): every mode, counts around multiples of 12, groups wholly outside', () => {
    const bone = mat4.fromRotationTranslationScale(mat4.create(), [0, 0, Math.sin(0.3), Math.cos(0.3)], [0.3, 1, -0.2], [1, 1, 1]) as Float64Array;
    const inv = mat4.invert(mat4.create(), bone) as Float64Array;
    let worst = 0;
    for (const degree of [[4, 2, 2], [3, 3, 3], [3, 2, 2], [2, 2, 2], [1, 1, 1]] as Degree3[]) {
      const v = randomVolume(degree, 71 + degree[0], 0.3 * Math.min(...SIZE) / Math.max(...degree));
      for (const n of [11, 12, 13, 16, 23, 24, 25, 27, 43]) {
        const { p, nrm } = randomPoints(v, n, 5 + n);
        // vertices 0..3 and 12..23 far outside: a group of four and a group of twelve wholly outside
        for (let q = 0; q < n; q++) if (q < 4 || (q >= 12 && q < 24)) p[q * 3] = v.origin[0] - 10 - q;
        const world = p.slice(), tmp = new Float64Array(3);
        for (let q = 0; q < n; q++) { tmp.set(p.subarray(q * 3, q * 3 + 3)); mat4.transformPoint(tmp, bone, tmp); world.set(tmp, q * 3); }
        const idx = new Uint32Array(Array.from({ length: n }, (_, q) => q).filter((q) => q % 5 !== 3));
        const blend = new Float32Array(idx.length).map((_, q) => 0.2 + 0.8 * ((q * 7919) % 101) / 100);
        for (const s of [{}, { inPlace: true }, { indices: idx, blend }, { to: inv, from: bone }, { indices: idx, blend, to: inv, from: bone, inPlace: true }] as Setup[]) {
          const src = s.to ? world : p;
          const { js, wasm } = runBoth(v, src, nrm, s);
          expect(wasm.j.lastPath).toBe('wasm');
          expect(wasm.inside).toBe(js.inside);
          worst = Math.max(worst, maxDiff(wasm.pos, js.pos));
          for (let q = 0; q < Math.min(n, 24); q++) {
            if (q >= 4 && q < 12) continue;
            const listed = !s.indices || s.indices.includes(q);
            const want = listed ? src : (s.inPlace ? src : null);
            for (let a = 0; a < 3; a++) expect(wasm.pos[q * 3 + a]).toBe(want ? want[q * 3 + a] : 7);
          }
        }
      }
    }
    expect(worst / BOX).toBeLessThan(1e-6);
  });

  it('vertex counts that are not a multiple of 4 (the padded tail) and zero', () => {
    const v = randomVolume([3, 3, 3], 3);
    for (const n of [0, 1, 2, 3, 5, 6, 7]) {
      const { p, nrm } = randomPoints(v, n, n);
      const { js, wasm } = runBoth(v, p, nrm, { normals: true });
      expect(wasm.inside).toBe(js.inside);
      expect(maxDiff(wasm.pos, js.pos) / BOX).toBeLessThan(1e-6);
      expect(maxDiff(wasm.nrm!, js.nrm!)).toBeLessThan(1e-5);
    }
  });

  it('vertices outside the box come back bit-for-bit, and so do all at rest', () => {
    const v = randomVolume([3, 2, 4], 9);
    const { p, nrm } = randomPoints(v, 400, 1);
    const { js, wasm } = runBoth(v, p, nrm, { normals: true });
    let outside = 0;
    for (let q = 0; q < 400; q++) {
      if (js.pos[q * 3] !== p[q * 3] || js.pos[q * 3 + 1] !== p[q * 3 + 1] || js.pos[q * 3 + 2] !== p[q * 3 + 2]) continue;
      outside++;
      for (let a = 0; a < 3; a++) { expect(wasm.pos[q * 3 + a]).toBe(p[q * 3 + a]); expect(wasm.nrm![q * 3 + a]).toBe(nrm[q * 3 + a]); }
    }
    expect(outside).toBeGreaterThan(10);
    const rest = randomVolume([3, 3, 3], 1, 0);
    const r2 = runBoth(rest, p, nrm);
    expect(Array.from(r2.wasm.pos)).toEqual(Array.from(p));
  });

  it("kernel 'js', Float64Array data and an engine without WebAssembly SIMD use the JS kernels (same results)", () => {
    const v = randomVolume([3, 3, 3], 2);
    const { p, nrm } = randomPoints(v, 50, 2);
    const ref = runBoth(v, p, nrm, { normals: true }).js;
    const j = new FFDJob({ kernel: 'js' });
    j.volume = v; j.count = 50; j.positionsIn = p; j.positionsOut = new Float32Array(150);
    j.run();
    expect(j.lastPath).toBe('generated');
    const d = new FFDJob(); // default kernel 'wasm', Float64Array data
    d.volume = v; d.count = 50; d.positionsIn = Float64Array.from(p); d.positionsOut = new Float64Array(150);
    d.run();
    expect(d.lastPath).toBe('generated');
    // no WebAssembly at all, then WebAssembly without SIMD (validate() fails)
    for (const engine of [null, { validate: () => false } as never]) {
      resetWasmKernelsForTesting(engine);
      expect(wasmKernels()).toBeNull();
      const f = runBoth(v, p, nrm, { normals: true }).wasm;
      expect(f.j.lastPath).toBe('generated');
      expect(Array.from(f.pos)).toEqual(Array.from(ref.pos));
      expect(Array.from(f.nrm!)).toEqual(Array.from(ref.nrm!));
    }
  });

  it('where synchronous compilation is refused (a browser main thread), JS until initWasmKernels() resolves, then WASM', async () => {
    const W = (globalThis as unknown as { WebAssembly: { validate(b: Uint8Array): boolean; compile(b: Uint8Array): Promise<object>; Instance: unknown } }).WebAssembly;
    const refusing = {
      validate: (b: Uint8Array) => W.validate(b),
      Module: function Module() { throw new RangeError('WebAssembly.Module(): buffer size is larger than 4 KB on the main thread'); },
      Instance: W.Instance,
      compile: (b: Uint8Array) => W.compile(b),
    };
    resetWasmKernelsForTesting(refusing as never);
    expect(wasmKernels()).toBeNull();
    const v = randomVolume([3, 3, 3], 8);
    const { p, nrm } = randomPoints(v, 21, 8);
    const before = runBoth(v, p, nrm, { normals: true });
    expect(before.wasm.j.lastPath).toBe('generated');
    expect(await initWasmKernels()).not.toBeNull();
    const after = runBoth(v, p, nrm, { normals: true });
    expect(after.wasm.j.lastPath).toBe('wasm');
    expect(maxDiff(after.wasm.pos, after.js.pos) / BOX).toBeLessThan(1e-6);
  });

  it('survives linear-memory growth between runs (views rebuilt)', () => {
    const v = randomVolume([2, 3, 2], 4);
    const small = randomPoints(v, 37, 1);
    const a = runBoth(v, small.p, small.nrm, { normals: true }).wasm;
    const k = wasmKernels()!;
    const before = k.memoryBytes;
    const big = randomPoints(v, 200_000, 2); // 2.4 MB per array: grows the memory
    const b = runBoth(v, big.p, big.nrm, { normals: true });
    expect(k.memoryBytes).toBeGreaterThan(before);
    expect(maxDiff(b.wasm.pos, b.js.pos) / BOX).toBeLessThan(1e-6);
    a.j.run(); // the small job again, through rebuilt views
    const again = runBoth(v, small.p, small.nrm, { normals: true }).js;
    expect(maxDiff(a.pos, again.pos) / BOX).toBeLessThan(1e-6);
  });

  it('validate() rejects an unknown kernel, naming the field', () => {
    const j = new FFDJob({ kernel: 'gpu' as never });
    const v = randomVolume([1, 1, 1], 1);
    j.volume = v; j.count = 1; j.positionsIn = new Float32Array(3); j.positionsOut = new Float32Array(3);
    expect(() => j.validate()).toThrow(ElasticFFDError);
    expect(() => j.validate()).toThrow(/FFDJob\.kernel.*'wasm' or 'js'/);
  });
});
