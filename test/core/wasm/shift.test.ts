// kernels.c shift_out, shift_back and face_margin (the deform step's FFD inputs and kept results in
// linear memory, DeformJob on the 'wasm' kernel) against the JS they stand for: lattice-space.ts
// shiftOut / shiftBack and offset-bound.ts faceMargin, every output bit for bit.
// - Random inputs tell a different rounding of the shift (x - w d) and any reordered float64 sum of the
//   margin (its outputs are float64: no float32 rounding hides an ulp), but not a reordered shiftBack:
//   before + (after' - after) from float32 values is exact in float64 for operands of similar
//   magnitude, so both orders round to the same float32. The second case takes the three operands from
//   a grid of values at float32 rounding ties and far apart in magnitude (1 + 2^-23, 2^-53, 2^30, ...),
//   where (before + after') - after rounds differently in a few per cent of the triples: it failed with
//   that order planted in shift_back's x (513 floats of 600,000).
// - face_margin keeps faceMargin's comparison chain (`if (!(e >= m)) m = e`) and its NaN rule (a NaN
//   distance anywhere makes both outputs NaN, whatever the order: a NaN coordinate, an infinite one
//   on an axis-aligned box, an infinite size), and an empty set (Infinity, 0); both are checked
//   against a plain min/max of the distances too. Boxes with random rotations (an axis-aligned one
//   hides a reordered sum). Before the rule both kept the chain's order dependence (a NaN vertex made m
//   NaN and the next one's first distance replaced it), which the pool's per-range margins did not
//   share (test/parallel/deform-pool.test.ts); planted back in kernels.c's chain alone, the NaN cases
//   here fail.
// Seen to fail, each planted in kernels.c: shiftBack's sum reordered (above); the shift rounded in float32
// ((float)x - (float)(w dx)); a margin row summed rx a0 + (ry a1 + rz a2); the chain as `if (e < m)`
// (the NaN case); face_margin's two-lane loop without its fall back to the chain on a NaN (the NaN case)
// or on a zero margin (the signed zeros: order 0,1,2 gave +0 against the chain's -0).
// The deform step itself, resident against JS arrays every frame: test/core/wasm/world.test.ts.
import { describe, expect, it } from 'vitest';
import { shiftBack, shiftOut } from '../../../src/core/deformer/lattice-space.ts';
import { faceMargin } from '../../../src/core/deformer/offset-bound.ts';
import { createVolume } from '../../../src/core/bezier/index.ts';
import { wasmKernels, type WasmKernels } from '../../../src/core/wasm/runtime.ts';
import { rng } from '../../helpers/random.ts';

const k = wasmKernels();

/** Scattered position indices (3 v) of `count` of n vertices, ascending. */
function scattered(n: number, count: number, r: () => number): Uint32Array {
  const pick = new Uint8Array(n);
  let c = 0;
  while (c < count) { const v = Math.floor(r() * n); if (pick[v] === 0) { pick[v] = 1; c++; } }
  const at = new Uint32Array(count);
  for (let v = 0, q = 0; v < n; v++) if (pick[v] !== 0) at[q++] = 3 * v;
  return at;
}

/** Runs shift_out then shift_back in linear memory on a copy of P; returns P after each and the kept values. */
function wasmShift(kk: WasmKernels, P: Float32Array, at: Uint32Array, w: Float32Array, shift: Float64Array, ffd: (p: Float32Array) => void) {
  const n = at.length;
  const pP = kk.alloc(4 * P.length + 16), pAt = kk.alloc(4 * n + 16), pW = kk.alloc(4 * n + 16), pK = kk.alloc(24 * n + 16), pS = kk.alloc(32);
  kk.f32.set(P, pP >> 2); kk.u32.set(at, pAt >> 2); kk.f32.set(w, pW >> 2); kk.f64.set(shift, pS >> 3);
  kk.exports.shift_out(pP, pAt, pW, pK, n, pS);
  const shifted = kk.f32.slice(pP >> 2, (pP >> 2) + P.length), keep = kk.f32.slice(pK >> 2, (pK >> 2) + 6 * n);
  const mid = shifted.slice();
  ffd(mid); // the FFD's displacement (the same numbers on both sides)
  kk.f32.set(mid, pP >> 2);
  kk.exports.shift_back(pP, pAt, pK, n);
  const back = kk.f32.slice(pP >> 2, (pP >> 2) + P.length);
  for (const p of [pP, pAt, pW, pK, pS]) kk.free(p);
  return { shifted, keep, back };
}

function jsShift(P: Float32Array, at: Uint32Array, w: Float32Array, shift: Float64Array, ffd: (p: Float32Array) => void) {
  const p = P.slice(), keep = new Float64Array(6 * at.length);
  shiftOut(p, at, w, keep, shift);
  const shifted = p.slice();
  ffd(p);
  shiftBack(p, at, keep);
  return { shifted, keep, back: p };
}

const bitsDiffer = (a: Float32Array, b: Float32Array): number => {
  const x = new Uint32Array(a.buffer, a.byteOffset, a.length), y = new Uint32Array(b.buffer, b.byteOffset, b.length);
  let d = 0;
  for (let i = 0; i < x.length; i++) if (x[i] !== y[i]) d++;
  return d;
};

describe.skipIf(k === null)('kernels.c shift_out / shift_back / face_margin against the JS loops', () => {
  it('shift_out and shift_back: the same bits as shiftOut and shiftBack on random positions, weights and shifts (kept values included)', () => {
    const kk = k!, r = rng(41);
    const n = 20_000, P = new Float32Array(3 * n);
    for (let i = 0; i < P.length; i++) P[i] = 4 * (r() - 0.5) * (r() < 0.1 ? 1000 : 1);
    for (const count of [0, 1, 7, 5_000, n]) {
      const at = scattered(n, count, r), w = Float32Array.from({ length: count }, () => (r() < 0.2 ? 1 : r()));
      const shift = Float64Array.of(r() - 0.5, 1e-3 * (r() - 0.5), 1e-7 * (r() - 0.5));
      // a stand-in for the FFD's displacement, the same on both sides (the same seeded draws)
      const seed = Math.floor(r() * 1e9);
      const mk = (): ((p: Float32Array) => void) => { const rr = rng(seed); return (p) => { for (let i = 0; i < at.length; i++) { p[at[i]] += 1e-3 * rr(); p[at[i] + 2] -= 2e-5; } }; };
      const a = jsShift(P, at, w, shift, mk()), b = wasmShift(kk, P, at, w, shift, mk());
      expect(bitsDiffer(a.shifted, b.shifted), `shifted, ${count} listed`).toBe(0);
      expect(bitsDiffer(Float32Array.from(a.keep), b.keep), `kept values, ${count} listed`).toBe(0);
      expect(bitsDiffer(a.back, b.back), `shifted back, ${count} listed`).toBe(0);
      // the kept values are float32 numbers: the JS's Float64Array holds nothing a Float32Array does not
      let wide = 0;
      for (let i = 0; i < a.keep.length; i++) if (Math.fround(a.keep[i]) !== a.keep[i]) wide++;
      expect(wide).toBe(0);
    }
  });

  it('shift_back: the same bits as shiftBack on operands at float32 rounding ties and far apart in magnitude (where the order of its sum shows)', () => {
    const kk = k!, r = rng(43);
    const grid: number[] = [];
    for (const e of [0, -1, -12, -23, -24, -25, -29, -30, -40, -53, 12, 24, 29, 30]) {
      for (const m of [1, 1 + 2 ** -23, 1 + 2 ** -22, 1.5, 1.75 - 2 ** -23]) for (const s of [1, -1]) grid.push(Math.fround(s * m * 2 ** e));
    }
    // vertex q: before (P, then shifted by 0: w = 0), after (the FFD's output) from the grid; keep[3..6) = before
    // (shift 0), so shiftBack computes before + (out - before'): triples (before, out, before') with before' = before
    // do not exercise the order, so the kept "after" values are set from the grid too (written into keep directly)
    const n = 200_000, P = new Float32Array(3 * n), out = new Float32Array(3 * n), keep = new Float64Array(6 * n);
    const at = Uint32Array.from({ length: n }, (_, q) => 3 * q);
    const g = (): number => grid[Math.floor(r() * grid.length)];
    for (let q = 0; q < n; q++) for (let c = 0; c < 3; c++) { keep[6 * q + c] = g(); keep[6 * q + 3 + c] = g(); out[3 * q + c] = g(); }
    const js = out.slice();
    shiftBack(js, at, keep);
    const pP = kk.alloc(12 * n), pAt = kk.alloc(4 * n), pK = kk.alloc(24 * n);
    kk.f32.set(out, pP >> 2); kk.u32.set(at, pAt >> 2); kk.f32.set(Float32Array.from(keep), pK >> 2);
    kk.exports.shift_back(pP, pAt, pK, n);
    const wa = kk.f32.slice(pP >> 2, (pP >> 2) + 3 * n);
    for (const p of [pP, pAt, pK]) kk.free(p);
    expect(bitsDiffer(js, wa)).toBe(0);
    // the grid does tell the order: (before + out) - after rounds differently in some of these triples
    let differs = 0;
    for (let q = 0; q < n; q++) for (let c = 0; c < 3; c++) {
      const b = keep[6 * q + c], a = keep[6 * q + 3 + c], o = out[3 * q + c];
      if (!Object.is(Math.fround(b + (o - a)), Math.fround((b + o) - a))) differs++;
    }
    expect(differs).toBeGreaterThan(100);
  });

  it('face_margin: the same numbers as faceMargin (random boxes, points inside and outside, NaN vertices, an empty set)', () => {
    const kk = k!, r = rng(47);
    const n = 10_000, P = new Float32Array(3 * n);
    for (let i = 0; i < P.length; i++) P[i] = 3 * (r() - 0.5);
    const cases: { at: Uint32Array; P: Float32Array }[] = [];
    for (const count of [0, 1, 3, 999, n]) cases.push({ at: scattered(n, count, r), P });
    const withNaN = P.slice(); withNaN[3 * 17 + 1] = NaN;
    cases.push({ at: Uint32Array.from({ length: 40 }, (_, q) => 3 * q), P: withNaN }); // NaN in the middle
    cases.push({ at: Uint32Array.from({ length: 18 }, (_, q) => 3 * q), P: withNaN }); // NaN last
    cases.push({ at: Uint32Array.from({ length: 40 }, (_, q) => 3 * (q + 17)), P: withNaN }); // NaN first
    cases.push({ at: Uint32Array.from({ length: 999 }, (_, q) => 3 * q), P: withNaN }); // the two-lane loop's range
    const withInf = P.slice(); withInf[3 * 5] = Infinity; // a box coordinate Infinity (rotated) or NaN (axis-aligned: Infinity * 0)
    cases.push({ at: Uint32Array.from({ length: 40 }, (_, q) => 3 * q), P: withInf });
    /** The margin by definition: [NaN, NaN] if a distance is NaN, else the least distance and the largest |p|. */
    const byDefinition = (cs: { at: Uint32Array; P: Float32Array }, vol: { origin: Float64Array; axes: Float64Array; size: Float64Array }): number[] => {
      let m = Infinity, r2 = 0;
      for (const v of cs.at) {
        const x = cs.P[v], y = cs.P[v + 1], z = cs.P[v + 2], rx = x - vol.origin[0], ry = y - vol.origin[1], rz = z - vol.origin[2];
        for (let a = 0; a < 3; a++) {
          const c = rx * vol.axes[3 * a] + ry * vol.axes[3 * a + 1] + rz * vol.axes[3 * a + 2];
          const d = [Math.abs(c), Math.abs(vol.size[a] - c)];
          if (d.some(Number.isNaN)) return [NaN, NaN];
          m = Math.min(m, ...d);
        }
        r2 = Math.max(r2, x * x + y * y + z * z);
      }
      return [m, Math.sqrt(r2)];
    };
    const pP = kk.alloc(4 * P.length), pAt = kk.alloc(4 * n), pV = kk.alloc(15 * 8), pO = kk.alloc(16);
    let tried = 0;
    for (let b = 0; b < 32; b++) {
      // a random rotation (every axis component nonzero: a reordered sum shows)
      const q = [r() - 0.5, r() - 0.5, r() - 0.5, r() - 0.5], ql = Math.hypot(...q), [x, y, z, w] = q.map((e) => e / ql);
      const axes = [
        1 - 2 * (y * y + z * z), 2 * (x * y + z * w), 2 * (x * z - y * w),
        2 * (x * y - z * w), 1 - 2 * (x * x + z * z), 2 * (y * z + x * w),
        2 * (x * z + y * w), 2 * (y * z - x * w), 1 - 2 * (x * x + y * y),
      ];
      // box 30 axis-aligned (Infinity * 0 = NaN in a box coordinate), box 31 with an infinite size (set after the checks)
      const volume = createVolume({ degree: [4, 2, 2], origin: [r() - 1, r() - 1, r() - 1], size: [0.5 + r(), 0.5 + r(), 0.5 + r()], axes: b === 30 ? [1, 0, 0, 0, 1, 0, 0, 0, 1] : axes });
      // (and the infinite point's sign such that its axis-1 coordinate is +Infinity: Infinity - Infinity in that distance only)
      if (b === 31) { volume.size[1] = Infinity; withInf[3 * 5] = volume.axes[3] > 0 ? Infinity : -Infinity; }
      for (const cs of cases) {
        const js = new Float64Array(2);
        faceMargin(js, cs.P, cs.at, volume);
        const want = byDefinition(cs, volume);
        expect((js[0] === want[0] || (js[0] !== js[0] && want[0] !== want[0])) && Object.is(js[1], want[1]), `box ${b}, ${cs.at.length} points: faceMargin ${js[0]} ${js[1]} vs ${want[0]} ${want[1]}`).toBe(true);
        kk.f32.set(cs.P, pP >> 2); kk.u32.set(cs.at, pAt >> 2);
        const F = kk.f64, v = pV >> 3;
        for (let i = 0; i < 3; i++) { F[v + i] = volume.origin[i]; F[v + 12 + i] = volume.size[i]; }
        for (let i = 0; i < 9; i++) F[v + 3 + i] = volume.axes[i];
        kk.exports.face_margin(pO, pP, pAt, cs.at.length, pV);
        const wa = kk.f64.slice(pO >> 3, (pO >> 3) + 2);
        expect(Object.is(wa[0], js[0]) && Object.is(wa[1], js[1]), `box ${b}, ${cs.at.length} points: ${wa[0]} ${wa[1]} vs ${js[0]} ${js[1]}`).toBe(true);
        tried++;
      }
    }
    expect(tried).toBe(32 * cases.length);
    // signed zeros: the chain keeps the first of -0 and +0 (they compare equal); points exactly on the faces of the
    // unit box at the origin: (-0, -0.1, -0.1) has c0 = -0 (a distance -0), (0, 0.5, 0.5) has +0, (0.5, 0.5, 0.5) none
    const unit = createVolume({ degree: [1, 1, 1], origin: [0, 0, 0], size: [1, 1, 1] });
    const Z = Float32Array.of(0.5, 0.5, 0.5, -0, -0.1, -0.1, 0, 0.5, 0.5, 0.5, 0.5, 0.5);
    for (const order of [[0, 1, 2], [0, 2, 1], [1, 2, 0], [2, 1, 0], [0, 1, 2, 3], [3, 2, 1, 0]]) {
      const at = Uint32Array.from(order, (v) => 3 * v), js = new Float64Array(2);
      faceMargin(js, Z, at, unit);
      kk.f32.set(Z, pP >> 2); kk.u32.set(at, pAt >> 2);
      const F = kk.f64, v = pV >> 3;
      for (let i = 0; i < 3; i++) { F[v + i] = unit.origin[i]; F[v + 12 + i] = unit.size[i]; }
      for (let i = 0; i < 9; i++) F[v + 3 + i] = unit.axes[i];
      kk.exports.face_margin(pO, pP, pAt, at.length, pV);
      const wa = kk.f64[pO >> 3];
      expect(js[0] === 0).toBe(true); // -0 or +0 by the order
      expect(Object.is(wa, js[0]), `order ${order}: ${Object.is(wa, -0) ? '-0' : '+0'} against ${Object.is(js[0], -0) ? '-0' : '+0'}`).toBe(true);
    }
    for (const p of [pP, pAt, pV, pO]) kk.free(p);
  });
});
