// The WebAssembly write of kept lattice results to world space (kernels.c world_f32 through
// src/core/wasm/world.ts) against lattice-space.ts toWorldRange, its JS reference: every output float bit
// for bit (both compute in float32, every product, sum, sqrt and quotient rounded to float32, in the same
// order: f32x4 lanes in the kernel, Math.fround in the JS), over many random W: rotations with uniform
// scale (the similarity shortcut, det > 0 and mirrored det < 0), non-uniform scale, shear and mirror
// (per-vertex renormalisation), a rank-2 W (normals with |cof(W) n| = 0: the l == 0 branch) and zero
// normals; runs of length 1 to 3 mod 4 (the kernel's scalar tail) and one longer than a kernel chunk.
// The second case crafts the 22 parameters and the inputs from values at float32 rounding ties
// (1 + 2^-24 rounds to 1, 2^-24 + 2^-24 + 1 does not; (1 + 2^-23)^2 is inexact), where another order of
// a sum often rounds differently (random W in float64 arithmetic hardly told the order of a sum; in
// float32 they do too). Planted and seen to fail, floats differing in the first failing W of the random
// case / the crafted case: the reordered sum ((a0 nx + c0 nz) + b0 ny) in the kernel's similarity loop
// 2,420 / 335; (m0 x + (m4 y + m8 z)) + m12 in its positions loop 1,386 / 676; the JS reference in
// float64 (the session-5 arithmetic, the kernel float32) 20,080 / 1,318 (and 2,360,028 in the fourth
// case).
// Third: accuracy. The float32 arithmetic against the float64 W p and C n (C from the float64
// parameters; what session 5 computed, rounded once): positions within 5 u S of it (u = 2^-24, S =
// |m_x x| + |m_y y| + |m_z z| + |t|: one rounding of each parameter, of each product and of each of the
// three sums, first order), normals within 4 u T of C n (similarity; T = sum of |c n| of the row) or
// within 4.5 u + 4 u |T| / l of C n / l (renormalised; |T| over the three rows, l = |C n|); the worst
// ratio to the bound is printed (0.64 positions, 0.73 / 0.36 normals). A bias of 2^-20 of the
// translation planted in the JS (16 float32 ulps of it) fails it: 3.48 of the bound.
// Fourth: the Character with its kept results resident in WebAssembly memory against the same with them in
// JS arrays (DeformJob.residentResults false), every frame (seen to fail with the resident path's
// hierarchy-offset shift back dropped: 898,005 floats differ).
import { describe, expect, it } from 'vitest';
import { paperModel } from '../../../bench/suites/workload.ts';
import { BUILTIN_RIG } from '../../../src/core/builtin/index.ts';
import { Character } from '../../../src/core/character/index.ts';
import { toWorldRange, toWorldRangeParams, WORLD_PARAMS, worldParams } from '../../../src/core/deformer/lattice-space.ts';
import { mat4 } from '../../../src/core/math/index.ts';
import { wasmKernels } from '../../../src/core/wasm/runtime.ts';
import { WORLD_CHUNK, WasmWorldRunner } from '../../../src/core/wasm/world.ts';
import { rng } from '../../helpers/random.ts';

const k = wasmKernels();

function randomQuat(r: () => number): Float64Array {
  const q = [r() - 0.5, r() - 0.5, r() - 0.5, r() - 0.5], l = Math.hypot(...q);
  return Float64Array.from(q.map((x) => x / l));
}

/** Random bone-to-world matrices of the kinds the test names (column-major 4x4). */
function matrices(r: () => number): { name: string; W: Float64Array }[] {
  const out: { name: string; W: Float64Array }[] = [];
  const t = (): number[] => [10 * (r() - 0.5), 10 * (r() - 0.5), 10 * (r() - 0.5)];
  for (let i = 0; i < 40; i++) {
    const W = new Float64Array(16), s = 0.01 + 3 * r();
    mat4.fromRotationTranslationScale(W, randomQuat(r), t(), [s, s, s]);
    out.push({ name: `rotation, scale ${s}`, W });
    const M = new Float64Array(16);
    mat4.fromRotationTranslationScale(M, randomQuat(r), t(), [-s, s, s]);
    out.push({ name: `mirrored rotation, scale ${s}`, W: M });
    const N = new Float64Array(16);
    mat4.fromRotationTranslationScale(N, randomQuat(r), t(), [0.2 + r(), 0.2 + r(), r() < 0.5 ? -(0.2 + r()) : 0.2 + r()]);
    out.push({ name: 'non-uniform scale', W: N });
    const S = new Float64Array(16);
    for (let c = 0; c < 3; c++) for (let rr = 0; rr < 3; rr++) S[4 * c + rr] = 2 * (r() - 0.5);
    S.set(t(), 12); S[15] = 1;
    out.push({ name: 'general affine', W: S });
  }
  // rank 2 (z column 0): cof(W) n = 0 for normals in the xy plane, the l == 0 branch
  const D = Float64Array.from([1, 0.2, 0, 0, -0.3, 1, 0, 0, 0, 0, 0, 0, 1, 2, 3, 1]);
  out.push({ name: 'rank 2', W: D });
  const I = new Float64Array(16); mat4.identity(I);
  out.push({ name: 'identity', W: I });
  return out;
}

describe.skipIf(k === null)('world_f32 (WebAssembly toWorldRange)', () => {
  it('equals toWorldRange bit for bit: similarity, mirrored, non-uniform, general and rank-2 W; zero normals; odd, even and chunked runs', () => {
    const kk = k!;
    const r = rng(14);
    const n = WORLD_CHUNK + 2000, base = 37;
    const bp = new Float32Array(3 * n), bn = new Float32Array(3 * n);
    for (let i = 0; i < 3 * n; i++) bp[i] = 4 * (r() - 0.5);
    for (let v = 0; v < n; v++) {
      const x = r() - 0.5, y = r() - 0.5, z = r() - 0.5, l = Math.hypot(x, y, z);
      const flat = v % 97 === 5, zero = v % 101 === 7;
      bn[3 * v] = zero ? 0 : x / l; bn[3 * v + 1] = zero ? 0 : y / l; bn[3 * v + 2] = zero || flat ? 0 : z / l;
    }
    // the kept results resident in linear memory, vertex v at 12 (v - base)
    const cnt = n - base;
    const block = kk.alloc(24 * cnt), srcP = block, srcN = block + 12 * cnt;
    kk.f32.set(bp.subarray(3 * base), srcP >> 2);
    kk.f32.set(bn.subarray(3 * base), srcN >> 2);
    // runs: odd and even lengths, length 1, one longer than a chunk
    const runs = Uint32Array.from([base, base + 1, 40, 41 + 100, 200, 200 + 333, 600, 600 + 1, 700, 700 + WORLD_CHUNK + 7, n - 6, n]);
    const runner = new WasmWorldRunner(), M = new Float64Array(WORLD_PARAMS);
    let cases = 0, similarCases = 0, zeroL = 0;
    for (const { name, W } of matrices(r)) {
      const P1 = new Float32Array(3 * n).fill(-7), N1 = new Float32Array(3 * n).fill(-7);
      const P2 = new Float32Array(3 * n).fill(-7), N2 = new Float32Array(3 * n).fill(-7);
      for (let q = 0; q < runs.length; q += 2) toWorldRange(W, runs[q], runs[q + 1], bp, bn, P1, N1);
      const similar = worldParams(W, M);
      runner.run(kk, M, similar, runs, runs.length, srcP, srcN, base, P2, N2);
      const a = new Uint32Array(P1.buffer), b = new Uint32Array(P2.buffer), c = new Uint32Array(N1.buffer), d = new Uint32Array(N2.buffer);
      let diff = 0;
      for (let i = 0; i < a.length; i++) if (a[i] !== b[i] || c[i] !== d[i]) diff++;
      expect(diff, name).toBe(0);
      cases++; if (similar) similarCases++;
      // rank 2: r = cof(W) n = 0 for the normals with nz = 0 (and the zero normals): l == 0, N = r
      if (name === 'rank 2') for (let q = 0; q < runs.length; q += 2) for (let v = runs[q]; v < runs[q + 1]; v++) if (bn[3 * v + 2] === 0 && N1[3 * v] === 0 && N1[3 * v + 1] === 0 && N1[3 * v + 2] === 0) zeroL++;
    }
    kk.free(block);
    // the kinds were there: similarity and not, the l == 0 branch taken; outside the runs both left the -7 fill (compared above)
    expect(cases).toBe(162);
    expect(similarCases).toBeGreaterThanOrEqual(81);
    expect(similarCases).toBeLessThan(cases);
    expect(zeroL).toBeGreaterThan(50);
  });

  it('equals toWorldRangeParams bit for bit on crafted parameters at float32 rounding ties (any other order of a sum shows)', () => {
    const kk = k!;
    const r = rng(41);
    // float32 numbers whose sums and products land on float32 rounding ties or inexact products
    const ties = [1, 1 + 2 ** -23, 1 + 3 * 2 ** -23, 2 ** -24, 3 * 2 ** -25, 2 ** -23, 2 ** -12, 1 + 2 ** -12, 1.5, 0.75, 0];
    const pick = (a: readonly number[]): number => (r() < 0.5 ? -1 : 1) * a[Math.floor(r() * a.length)];
    const inputs = [1, 2, 0.5, 1 + 2 ** -23, 1 - 2 ** -24, 4];
    const n = 4001;
    const bp = new Float32Array(3 * n), bn = new Float32Array(3 * n);
    for (let i = 0; i < 3 * n; i++) { bp[i] = pick(inputs); bn[i] = pick(inputs); }
    const block = kk.alloc(24 * n), srcP = block, srcN = block + 12 * n;
    kk.f32.set(bp, srcP >> 2); kk.f32.set(bn, srcN >> 2);
    const runs = Uint32Array.from([0, 1003, 1003, 2005, 2005, 3006, 3006, n]); // lengths 3, 2, 1 and 3 mod 4: every tail
    const runner = new WasmWorldRunner(), M = new Float64Array(WORLD_PARAMS);
    let floats = 0;
    for (let c = 0; c < 60; c++) {
      for (let i = 0; i < 21; i++) M[i] = pick(ties);
      M[21] = r() < 0.5 ? -1 : 1;
      const similar = c % 2 === 0;
      const P1 = new Float32Array(3 * n), N1 = new Float32Array(3 * n), P2 = new Float32Array(3 * n), N2 = new Float32Array(3 * n);
      for (let q = 0; q < runs.length; q += 2) toWorldRangeParams(M, similar, runs[q], runs[q + 1], bp, bn, P1, N1);
      runner.run(kk, M, similar, runs, runs.length, srcP, srcN, 0, P2, N2);
      const a = new Uint32Array(P1.buffer), b = new Uint32Array(P2.buffer), x = new Uint32Array(N1.buffer), y = new Uint32Array(N2.buffer);
      let dp = 0, dn = 0;
      for (let i = 0; i < a.length; i++) { if (a[i] !== b[i]) dp++; if (x[i] !== y[i]) dn++; }
      expect(dp, `positions, case ${c}`).toBe(0);
      expect(dn, `normals, case ${c} (similar ${similar})`).toBe(0);
      floats += a.length;
    }
    kk.free(block);
    expect(floats).toBe(60 * 3 * n);
  });

  it('is within float32 rounding of the float64 W p and C n (normalised unless a similarity): positions 5 u S, normals 4 u T or 4.5 u + 4 u |T| / l', () => {
    const r = rng(23), u = 2 ** -24;
    const n = 3000, bp = new Float32Array(3 * n), bn = new Float32Array(3 * n);
    for (let i = 0; i < 3 * n; i++) bp[i] = 4 * (r() - 0.5);
    for (let v = 0; v < n; v++) {
      const x = r() - 0.5, y = r() - 0.5, z = r() - 0.5, l = Math.hypot(x, y, z);
      bn[3 * v] = x / l; bn[3 * v + 1] = y / l; bn[3 * v + 2] = z / l;
    }
    const M = new Float64Array(WORLD_PARAMS), P = new Float32Array(3 * n), N = new Float32Array(3 * n);
    let worstP = 0, worstN = 0, worstNS = 0, maxP = 0, maxN = 0;
    for (const { W } of matrices(r)) {
      const similar = worldParams(W, M);
      toWorldRange(W, 0, n, bp, bn, P, N);
      for (let v = 0; v < n; v++) {
        const o = 3 * v, x = bp[o], y = bp[o + 1], z = bp[o + 2], nx = bn[o], ny = bn[o + 1], nz = bn[o + 2];
        const rc = [0, 0, 0], T = [0, 0, 0];
        for (let c = 0; c < 3; c++) {
          const px = M[c] * x, py = M[3 + c] * y, pz = M[6 + c] * z, t = M[9 + c];
          const S = Math.abs(px) + Math.abs(py) + Math.abs(pz) + Math.abs(t);
          const e = Math.abs(P[o + c] - (px + py + pz + t));
          maxP = Math.max(maxP, e);
          if (S > 0) worstP = Math.max(worstP, e / (5 * u * S));
          else expect(P[o + c]).toBe(0);
          const qx = M[12 + c] * nx, qy = M[15 + c] * ny, qz = M[18 + c] * nz;
          rc[c] = qx + qy + qz; T[c] = Math.abs(qx) + Math.abs(qy) + Math.abs(qz);
        }
        const l = Math.hypot(rc[0], rc[1], rc[2]), lt = Math.hypot(T[0], T[1], T[2]);
        for (let c = 0; c < 3; c++) {
          if (similar) {
            const e = Math.abs(N[o + c] - rc[c]);
            maxN = Math.max(maxN, e);
            if (T[c] > 0) worstNS = Math.max(worstNS, e / (4 * u * T[c]));
          } else if (l > 1e3 * u * lt) { // not the l == 0 branch nor within rounding of it
            const e = Math.abs(N[o + c] - M[21] * rc[c] / l);
            maxN = Math.max(maxN, e);
            worstN = Math.max(worstN, e / (4.5 * u + 4 * u * lt / l));
          }
        }
      }
    }
    console.log(`float32 world write against float64: positions ${worstP.toFixed(3)} of the bound (largest ${maxP.toExponential(2)}), `
      + `normals ${worstNS.toFixed(3)} (similarity) / ${worstN.toFixed(3)} (renormalised) of theirs (largest ${maxN.toExponential(2)})`);
    expect(worstP).toBeLessThanOrEqual(1);
    expect(worstNS).toBeLessThanOrEqual(1);
    expect(worstN).toBeLessThanOrEqual(1);
    expect(worstP).toBeGreaterThan(0.05); // the bound is not vacuous: the float32 roundings show
  });

  it('the deform step with the kept results in WebAssembly memory (FFD output there, world_f32) gives the same bits as with them in JS arrays (toWorldRange), every frame of a paper-workload reach, switching in the middle, the memory grown under it', () => {
    const model = paperModel();
    const a = new Character(model, BUILTIN_RIG, { kernel: 'wasm' }), b = new Character(model, BUILTIN_RIG, { kernel: 'wasm' });
    b.deformJob.residentResults = false;
    const root = a.chainRoot(new Float64Array(3), 0), radius = 0.5 * (a.restReach(0) + a.maxReach(0)), target = new Float64Array(3);
    let t = 0, frames = 0, written = 0, differ = 0, grown = 0;
    for (let f = 0; f < 240; f++) {
      if (f === 120) { a.deformJob.residentResults = false; b.deformJob.residentResults = true; }
      if (f === 60 || f === 180) {
        // linear memory grows (every view of the old buffer detaches): the job keeps only pointers, its views are re-made
        const kk = k!, before = kk.memoryBytes;
        grown = kk.alloc(kk.memoryBytes);
        expect(kk.memoryBytes).toBeGreaterThan(before);
      }
      t += 1 / 60;
      target[0] = root[0] + radius * (0.8 + 0.1 * Math.cos(t)); target[1] = root[1] + 0.1 * Math.sin(2 * t); target[2] = root[2] + radius * 0.5;
      for (const c of [a, b]) { c.reach(0, target); c.update(1 / 60); }
      const [r, j] = f < 120 ? [a, b] : [b, a];
      expect(r.deformJob.worldPath).toBe('wasm');
      expect(j.deformJob.worldPath).toBe('js');
      written += a.deformJob.writtenLattices;
      for (const key of ['positions', 'normals'] as const) {
        const x = new Uint32Array(a[key].buffer, a[key].byteOffset, a[key].length), y = new Uint32Array(b[key].buffer, b[key].byteOffset, b[key].length);
        for (let i = 0; i < x.length; i++) if (x[i] !== y[i]) differ++;
      }
      frames++;
    }
    expect(differ).toBe(0);
    expect(grown).toBeGreaterThan(0);
    expect(written).toBeGreaterThan(2 * frames); // the three lattices are written nearly every frame (the lean moves their bones)
  });
});
