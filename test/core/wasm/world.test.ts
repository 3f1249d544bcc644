// The WebAssembly write of kept lattice results to world space (kernels.c world_f32 through
// src/core/wasm/world.ts) against lattice-space.ts toWorldRange, the JS it replaces: every output
// float bit for bit (the kernel does the JS's float64 arithmetic in the same order, one rounding to
// float32), over many random W: rotations with uniform scale (the similarity shortcut, det > 0 and
// mirrored det < 0), non-uniform scale, shear and mirror (per-vertex renormalisation), a rank-2 W
// (normals with |cof(W) n| = 0: the l == 0 branch) and zero normals; runs of odd and even length
// (the kernel's scalar tail) and one longer than a kernel chunk. Random W alone hardly tell the order
// of a float64 sum once rounded to float32 (a reordered sum planted in the kernel passed them: the
// float64 results differ by an ulp of 2^-52, which moves the float32 rounding about once in 2^29), so
// the second case crafts the 22 parameters and the inputs from values at float32 rounding ties
// (1 + 2^-24, 2^-53, ...), where another order of a sum often rounds differently: it failed with the
// reordered sum ((a0 nx + c0 nz) + b0 ny) planted in the kernel's similarity loop (64 floats of the
// first case differ) and with (m0 x + (m4 y + m8 z)) + m12 planted in its positions loop (4 floats).
// Third: the Character with its kept results resident in WebAssembly memory against the same with them in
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
    const ties = [1 + 2 ** -24, 1 + 3 * 2 ** -24, 2 ** -53, 3 * 2 ** -54, 2 ** -52, 2 ** -30, 1.5, 0.75, 0, 1];
    const pick = (a: readonly number[]): number => (r() < 0.5 ? -1 : 1) * a[Math.floor(r() * a.length)];
    const inputs = [1, 2, 0.5, 1 + 2 ** -23, 4];
    const n = 4001;
    const bp = new Float32Array(3 * n), bn = new Float32Array(3 * n);
    for (let i = 0; i < 3 * n; i++) { bp[i] = pick(inputs); bn[i] = pick(inputs); }
    const block = kk.alloc(24 * n), srcP = block, srcN = block + 12 * n;
    kk.f32.set(bp, srcP >> 2); kk.f32.set(bn, srcN >> 2);
    const runs = Uint32Array.from([0, 1000, 1000, 2001, 2001, n]);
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
