// Review (s7-rev3) of SkinningJob.mask / vertexClass / classSkin (kernels.c skin_f32_masked, wasm/skinning.ts
// runMasked) driven directly, not through DeformJob: the truth is the same job's full 'wasm' run with no skip
// and no mask (skin_f32_masked claims the same per-vertex arithmetic, so the same bits). Masked ranges start at
// the mesh's start, cross chunk edges, and end at the mesh's end with a count that is a multiple of neither
// 8,192 nor 256; chunks of the default size, 256 and an odd 100. Outputs of the unskinned classes must keep a
// sentinel; the others equal the truth bit for bit.
import { afterEach, describe, expect, it } from 'vitest';
import { SkinningJob } from '../../../src/core/skinning/index.ts';
import { ElasticFFDError } from '../../../src/core/errors.ts';
import { resetWasmKernelsForTesting, wasmKernels } from '../../../src/core/wasm/runtime.ts';
import { rng } from '../../helpers/random.ts';

const N = 2 * 8192 + 300, BONES = 12, CLASSES = 7;

function mesh(seed: number) {
  const r = rng(seed);
  const positions = new Float32Array(3 * N), normals = new Float32Array(3 * N);
  const joints = new Uint16Array(8 * N), weights = new Float32Array(8 * N), cls = new Uint16Array(N);
  for (let v = 0; v < N; v++) {
    for (let a = 0; a < 3; a++) { positions[3 * v + a] = 4 * r() - 2; normals[3 * v + a] = r() - 0.5; }
    const k = 1 + (v % 3);
    let sum = 0;
    for (let s = 0; s < k; s++) { joints[8 * v + s] = Math.floor(r() * BONES); weights[8 * v + s] = r() + 0.01; sum += weights[8 * v + s]; }
    for (let s = 0; s < k; s++) weights[8 * v + s] /= sum;
    if (k === 1) weights[8 * v] = 1;
    cls[v] = Math.floor(r() * CLASSES);
  }
  const skin = new Float64Array(16 * BONES);
  for (let b = 0; b < BONES; b++) {
    for (let c = 0; c < 3; c++) for (let q = 0; q < 3; q++) skin[16 * b + 4 * c + q] = (c === q ? 1 : 0) + 0.3 * (r() - 0.5);
    for (let q = 0; q < 3; q++) skin[16 * b + 12 + q] = r() - 0.5;
    skin[16 * b + 15] = 1;
  }
  return { positions, normals, joints, weights, cls, skin };
}

type M = ReturnType<typeof mesh>;
function job(m: M, normals: boolean, kernel: 'wasm' | 'js' = 'wasm'): SkinningJob {
  const j = new SkinningJob({ kernel });
  j.skinMatrices = m.skin; j.joints = m.joints; j.weights = m.weights; j.count = N;
  j.positionsIn = m.positions; j.positionsOut = new Float32Array(3 * N);
  if (normals) { j.normalsIn = m.normals; j.normalsOut = new Float32Array(3 * N); }
  j.validate();
  return j;
}

const MASK = new Uint32Array([0, 5, 300, 301, 8000, 8500, 8700, 16384, 16600, N]);
const SENTINEL = 7.25;

/** Runs j masked (skip = mask) with `skinCls`, outputs pre-filled with the sentinel; returns how many floats are wrong. */
function check(j: SkinningJob, truthP: Float32Array, truthN: Float32Array | null, cls: Uint16Array, skinCls: Uint8Array, expectMasked = true): number {
  j.positionsOut!.fill(SENTINEL); j.normalsOut?.fill(SENTINEL);
  j.skip = MASK; j.skipCount = MASK.length >> 1;
  j.mask = MASK; j.maskCount = MASK.length >> 1; j.vertexClass = cls; j.classSkin = skinCls;
  j.run();
  expect(j.lastMasked).toBe(expectMasked);
  let bad = 0;
  const inMask = new Uint8Array(N);
  for (let i = 0; i < MASK.length; i += 2) inMask.fill(1, MASK[i], MASK[i + 1]);
  for (let v = 0; v < N; v++) {
    const keep = expectMasked && inMask[v] === 1 && skinCls[cls[v]] === 0;
    for (let a = 0; a < 3; a++) {
      const want = keep ? SENTINEL : truthP[3 * v + a];
      if (!Object.is(j.positionsOut![3 * v + a], want)) bad++;
      if (truthN !== null) { const wn = keep ? SENTINEL : truthN[3 * v + a]; if (!Object.is(j.normalsOut![3 * v + a], wn)) bad++; }
    }
  }
  return bad;
}

afterEach(() => resetWasmKernelsForTesting());

describe('SkinningJob.mask (review)', () => {
  for (const normals of [false, true]) {
    it.skipIf(wasmKernels() === null)(`classes skinned bit for bit as a full run, the others kept; chunk edges and the mesh's end (normals ${normals})`, () => {
      const m = mesh(11);
      const t = job(m, normals); t.run();
      const truthP = t.positionsOut!.slice(), truthN = normals ? t.normalsOut!.slice() : null;
      for (const chunk of [8192, 256, 100]) {
        const j = job(m, normals);
        (j as unknown as { wasm: { chunk: number } }).wasm.chunk = chunk;
        expect(check(j, truthP, truthN, m.cls, new Uint8Array([1, 0, 1, 1, 0, 0, 1])), `chunk ${chunk}`).toBe(0);
        expect(check(j, truthP, truthN, m.cls, new Uint8Array([0, 0, 0, 0, 0, 0, 0])), `chunk ${chunk}, none`).toBe(0);
        expect(check(j, truthP, truthN, m.cls, new Uint8Array([1, 1, 1, 1, 1, 1, 1, 0, 0])), `chunk ${chunk}, all (classSkin longer)`).toBe(0);
      }
    });
  }

  it.skipIf(wasmKernels() === null)('vertexClass written in place: inputsChanged() makes the next run read it', () => {
    const m = mesh(12);
    const t = job(m, true); t.run();
    const truthP = t.positionsOut!.slice(), truthN = t.normalsOut!.slice();
    const j = job(m, true), cls = m.cls.slice(), skinCls = new Uint8Array([1, 0, 0, 0, 0, 0, 0, 0, 0, 0]);
    expect(check(j, truthP, truthN, cls, skinCls)).toBe(0);
    for (let v = 0; v < N; v += 3) cls[v] = 0; // more of class 0 (skinned)
    cls[N - 1] = 9; // a new class, beyond the old maximum
    j.inputsChanged();
    expect(check(j, truthP, truthN, cls, skinCls)).toBe(0);
  });

  it.skipIf(wasmKernels() === null)('a class without a classSkin entry, a short vertexClass, bad ranges: ElasticFFDError naming the field', () => {
    const m = mesh(13);
    const j = job(m, false);
    j.skip = MASK; j.skipCount = MASK.length >> 1;
    j.mask = MASK; j.maskCount = MASK.length >> 1; j.vertexClass = m.cls; j.classSkin = new Uint8Array(CLASSES - 1);
    expect(() => j.run()).toThrow(ElasticFFDError);
    expect(() => j.run()).toThrow(/SkinningJob\.classSkin/);
    // thrown before any output was written (the run over the other vertices included)
    j.positionsOut!.fill(SENTINEL);
    expect(() => j.run()).toThrow(/SkinningJob\.classSkin/);
    expect(j.positionsOut!.every((x) => x === SENTINEL)).toBe(true);
    j.classSkin = new Uint8Array(CLASSES);
    j.vertexClass = m.cls.subarray(0, N - 1);
    expect(() => j.run()).toThrow(/SkinningJob\.vertexClass/);
    j.vertexClass = m.cls;
    j.mask = new Uint32Array([10, 5]); j.maskCount = 1;
    expect(() => j.run()).toThrow(/SkinningJob\.mask\[0\]/);
    j.mask = new Uint32Array([0, N + 1]);
    expect(() => j.run()).toThrow(/SkinningJob\.mask\[0\]/);
  });

  it('the js kernel ignores the mask: every vertex skinned, lastMasked false', () => {
    const m = mesh(14);
    const t = job(m, true, 'js'); t.run();
    const j = job(m, true, 'js');
    expect(check(j, t.positionsOut!.slice(), t.normalsOut!.slice(), m.cls, new Uint8Array(CLASSES), false)).toBe(0);
  });
});
