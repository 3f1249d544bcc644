// SkinningJob's WebAssembly kernel against its JS kernel (float64 arithmetic,
// itself tested against explicit matrix algebra in test/core/skinning), the
// subset mode against full skinning, and SkinDirtyTracker against a scan.
import { afterEach, describe, expect, it } from 'vitest';
import { SkinDirtyTracker, SkinningJob } from '../../../src/core/skinning/index.ts';
import { resetWasmKernelsForTesting, wasmKernels } from '../../../src/core/wasm/runtime.ts';
import { rng } from '../../helpers/random.ts';

interface Mesh { positions: Float32Array; normals: Float32Array; joints: Uint16Array; weights: Float32Array; count: number }

/** n vertices with `k` influences among `bones` (normalised; some slots zero, joints of zero slots garbage). */
function randomMesh(n: number, bones: number, k: number, seed: number): Mesh {
  const r = rng(seed);
  const positions = new Float32Array(3 * n), normals = new Float32Array(3 * n);
  const joints = new Uint16Array(8 * n), weights = new Float32Array(8 * n);
  for (let v = 0; v < n; v++) {
    for (let a = 0; a < 3; a++) positions[3 * v + a] = 4 * r() - 2;
    const x = r() - 0.5, y = r() - 0.5, z = r() - 0.5, l = Math.hypot(x, y, z);
    normals[3 * v] = x / l; normals[3 * v + 1] = y / l; normals[3 * v + 2] = z / l;
    let sum = 0;
    for (let s = 0; s < 8; s++) {
      joints[8 * v + s] = s < k ? Math.floor(r() * bones) : 60000; // unused slots: out of range, weight 0
      if (s < k && (s === 0 || r() > 0.2)) { weights[8 * v + s] = r() + 0.01; sum += weights[8 * v + s]; }
    }
    for (let s = 0; s < 8; s++) weights[8 * v + s] /= sum;
  }
  // one vertex with no weight at all (left as it is)
  weights.fill(0, 8 * (n >> 1), 8 * (n >> 1) + 8);
  return { positions, normals, joints, weights, count: n };
}

/** Skin matrices: random rotation-ish 3x3 with scale and shear, translation; column-major 4x4. */
function randomSkin(bones: number, seed: number): Float64Array {
  const r = rng(seed);
  const m = new Float64Array(bones * 16);
  for (let b = 0; b < bones; b++) {
    for (let c = 0; c < 3; c++) for (let rr = 0; rr < 3; rr++) m[b * 16 + c * 4 + rr] = (c === rr ? 0.8 + 0.4 * r() : 0) + 0.3 * (r() - 0.5);
    for (let rr = 0; rr < 3; rr++) m[b * 16 + 12 + rr] = 2 * (r() - 0.5);
    m[b * 16 + 15] = 1;
  }
  return m;
}

function makeJob(kernel: 'js' | 'wasm', mesh: Mesh, skin: Float64Array, normals: boolean, inPlace = false): SkinningJob {
  const j = new SkinningJob({ kernel });
  j.skinMatrices = skin; j.joints = mesh.joints; j.weights = mesh.weights; j.count = mesh.count;
  j.positionsIn = inPlace ? mesh.positions.slice() : mesh.positions;
  j.positionsOut = inPlace ? j.positionsIn : new Float32Array(3 * mesh.count);
  if (normals) { j.normalsIn = inPlace ? mesh.normals.slice() : mesh.normals; j.normalsOut = inPlace ? j.normalsIn : new Float32Array(3 * mesh.count); }
  j.validate();
  return j;
}

function maxDiff(a: ArrayLike<number>, b: ArrayLike<number>): number {
  let e = 0;
  for (let i = 0; i < a.length; i++) e = Math.max(e, Math.abs(a[i] - b[i]));
  return e;
}

afterEach(() => resetWasmKernelsForTesting());

describe('WebAssembly skinning kernel', () => {
  it('positions and normals match the JS kernel for 1..8 influences (float32: within 1e-6 of the coordinates\' scale, 1e-6 on unit normals)', () => {
    const bones = 23, skin = randomSkin(bones, 3);
    for (let k = 1; k <= 8; k++) {
      const mesh = randomMesh(203, bones, k, k);
      for (const normals of [false, true]) {
        const js = makeJob('js', mesh, skin, normals), wasm = makeJob('wasm', mesh, skin, normals);
        js.run(); wasm.run();
        expect(js.lastPath).toBe('js');
        expect(wasm.lastPath).toBe('wasm');
        expect(wasm.usedSlots).toBe(k);
        expect(maxDiff(wasm.positionsOut!, js.positionsOut!) / 4).toBeLessThan(1e-6); // coordinates span ~4 units
        if (normals) expect(maxDiff(wasm.normalsOut!, js.normalsOut!)).toBeLessThan(1e-6);
        const v0 = 203 >> 1; // the weightless vertex stays where it is
        for (let a = 0; a < 3; a++) expect(wasm.positionsOut![3 * v0 + a]).toBe(mesh.positions[3 * v0 + a]);
      }
    }
  });

  it('in place gives the same result; skin matrices changed between runs are picked up', () => {
    const bones = 9, mesh = randomMesh(50, bones, 4, 2);
    const skin = randomSkin(bones, 1);
    const ref = makeJob('js', mesh, skin, true), w = makeJob('wasm', mesh, skin, true, true);
    ref.run(); w.run();
    expect(maxDiff(w.positionsOut!, ref.positionsOut!)).toBeLessThan(4e-6);
    skin.set(randomSkin(bones, 2));
    const w2 = makeJob('wasm', mesh, skin, true);
    w2.run(); ref.run();
    expect(maxDiff(w2.positionsOut!, ref.positionsOut!)).toBeLessThan(4e-6);
    expect(maxDiff(w2.normalsOut!, ref.normalsOut!)).toBeLessThan(1e-6);
  });

  it('is bit for bit the float32 blend (single-influence table, blended vertices, the weightless one; 1..8 influences)', () => {
    // The kernel's operations, emulated in float32 with Math.fround (each +, *, /, sqrt of float32 values
    // rounded once: exact in float64 first, so fround gives the correctly rounded float32, as WebAssembly):
    // c = 0 + w0 S0 + w1 S1 ... over the nonzero weights in slot order, then the transform, the cofactor
    // columns, det, r, |r| and r * (sign(det) / |r|). A single-influence vertex (weight 1) goes through the
    // per-run bone table in the kernel: the same bits are its claim (kernels.c, skin_prep).
    const f = Math.fround;
    const bones = 17, plain = randomSkin(bones, 5);
    // and with mirrored bones (det < 0: every third, column 0 negated) and singular ones (det 0, +0 or -0:
    // every fifth, column 2 zero; the normal comes back unchanged), the sign and zero tests of each lane
    const odd = plain.slice();
    for (let b = 0; b < bones; b++) {
      if (b % 3 === 1) for (let i = 0; i < 3; i++) odd[16 * b + i] = -odd[16 * b + i];
      if (b % 5 === 2) for (let i = 8; i < 11; i++) odd[16 * b + i] = 0;
    }
    let mirrored = 0, singular = 0;
    for (const [skin, k] of [1, 2, 3, 4, 8].flatMap((k) => [[plain, k], [odd, k]] as const)) {
      const mesh = randomMesh(401, bones, k, 40 + k);
      const w = makeJob('wasm', mesh, skin, true); w.run();
      let singles = 0;
      for (let v = 0; v < mesh.count; v++) {
        const c = new Array<number>(16).fill(0);
        let used = 0, any = false;
        for (let s = 0; s < 8; s++) {
          const wt = mesh.weights[8 * v + s];
          if (wt === 0) continue;
          used++; any = true;
          for (let i = 0; i < 16; i++) c[i] = f(c[i] + f(wt * f(skin[16 * mesh.joints[8 * v + s] + i])));
        }
        if (!any) for (let i = 0; i < 16; i++) c[i] = i % 5 === 0 ? 1 : 0;
        if (used === 1) singles++;
        const col = (j: number, i: number): number => c[4 * j + i];
        const p = [0, 1, 2].map((a) => mesh.positions[3 * v + a]);
        for (let i = 0; i < 3; i++) {
          const x = f(f(f(col(3, i) + f(col(0, i) * p[0])) + f(col(1, i) * p[1])) + f(col(2, i) * p[2]));
          expect(Object.is(w.positionsOut![3 * v + i], x)).toBe(true);
        }
        const cross = (a: number, b: number): number[] => [0, 1, 2].map((i) => f(f(col(a, (i + 1) % 3) * col(b, (i + 2) % 3)) - f(col(a, (i + 2) % 3) * col(b, (i + 1) % 3))));
        const A = cross(1, 2), B = cross(2, 0), C = cross(0, 1);
        const det = f(f(f(col(0, 0) * A[0]) + f(col(0, 1) * A[1])) + f(col(0, 2) * A[2]));
        if (det < 0) mirrored++;
        if (det === 0) singular++;
        const n = [0, 1, 2].map((a) => mesh.normals[3 * v + a]);
        const r = [0, 1, 2].map((i) => f(f(f(A[i] * n[0]) + f(B[i] * n[1])) + f(C[i] * n[2])));
        const l = f(Math.sqrt(f(f(f(r[0] * r[0]) + f(r[1] * r[1])) + f(r[2] * r[2]))));
        const kk = f((det < 0 ? -1 : 1) / l);
        for (let i = 0; i < 3; i++) {
          const x = l > 0 && det !== 0 ? f(r[i] * kk) : n[i];
          expect(Object.is(w.normalsOut![3 * v + i], x)).toBe(true);
        }
      }
      if (k <= 3) expect(singles).toBeGreaterThanOrEqual(k === 1 ? 400 : 10); // the fast path is exercised (4+ slots: rarely a single)
    }
    expect(mirrored).toBeGreaterThan(100);
    expect(singular).toBeGreaterThan(50);
  });

  it('keeps the bind-space inputs in WebAssembly memory: new arrays, validate() and inputsChanged() are picked up; in place copies every run', () => {
    const bones = 12, skin = randomSkin(bones, 8);
    const a = randomMesh(900, bones, 2, 31), b = randomMesh(900, bones, 2, 32);
    const mesh = { ...a, positions: a.positions.slice(), normals: a.normals.slice() };
    const w = makeJob('wasm', mesh, skin, true), js = makeJob('js', mesh, skin, true);
    const check = (): void => {
      js.run(); w.run();
      expect(maxDiff(w.positionsOut!, js.positionsOut!) / 4).toBeLessThan(1e-6);
      expect(maxDiff(w.normalsOut!, js.normalsOut!)).toBeLessThan(1e-6);
    };
    check();
    // other arrays: a fresh copy
    w.positionsIn = js.positionsIn = b.positions; w.normalsIn = js.normalsIn = b.normals;
    check();
    // the same arrays written in place: the kept copy stays until inputsChanged()
    const before = w.positionsOut!.slice();
    b.positions.set(a.positions); b.normals.set(a.normals);
    w.run();
    expect(Array.from(w.positionsOut!)).toEqual(Array.from(before));
    w.inputsChanged();
    check();
    b.positions.reverse(); w.validate();
    check();
    // subset modes ('blocks', 'gather') read the kept copy too
    const runs = Array.from({ length: 600 }, (_, q) => q + 150), sparse = [899, 5, 444, 300];
    for (const list of [runs, sparse]) {
      b.positions.reverse(); w.inputsChanged();
      w.indices = js.indices = Uint32Array.from(list);
      check();
    }
    // in place: the inputs are last run's outputs, copied each run
    const ip = makeJob('wasm', a, skin, true, true), ipjs = makeJob('js', a, skin, true, true);
    for (const list of [null, runs, sparse]) {
      ip.indices = ipjs.indices = list === null ? null : Uint32Array.from(list);
      for (let frame = 0; frame < 2; frame++) {
        ip.run(); ipjs.run();
        expect(maxDiff(ip.positionsOut!, ipjs.positionsOut!)).toBeLessThan(1e-4); // compounded: 6 runs in place
        expect(maxDiff(ip.normalsOut!, ipjs.normalsOut!)).toBeLessThan(1e-5);
      }
    }
  });

  it('all vertices in chunks (the last one short) give the bits of one pass, resident inputs and in place', () => {
    const bones = 10, skin = randomSkin(bones, 6), mesh = randomMesh(1000, bones, 2, 61);
    const chunkOf = (j: SkinningJob): { chunk: number; lastMode: string } => (j as unknown as { wasm: { chunk: number; lastMode: string } }).wasm;
    for (const inPlace of [false, true]) {
      const one = makeJob('wasm', mesh, skin, true, inPlace), cut = makeJob('wasm', mesh, skin, true, inPlace);
      chunkOf(cut).chunk = 97; // 10 full chunks and one of 30
      for (let frame = 0; frame < 2; frame++) {
        one.run(); cut.run();
        expect(chunkOf(cut).lastMode).toBe('all');
        expect(Array.from(cut.positionsOut!)).toEqual(Array.from(one.positionsOut!));
        expect(Array.from(cut.normalsOut!)).toEqual(Array.from(one.normalsOut!));
      }
    }
  });

  it('falls back to the JS kernel without WebAssembly (and before validate())', () => {
    const bones = 5, mesh = randomMesh(40, bones, 3, 4), skin = randomSkin(bones, 4);
    const ref = makeJob('js', mesh, skin, true); ref.run();
    resetWasmKernelsForTesting(null);
    const j = makeJob('wasm', mesh, skin, true); j.run();
    expect(j.lastPath).toBe('js');
    expect(Array.from(j.positionsOut!)).toEqual(Array.from(ref.positionsOut!));
    resetWasmKernelsForTesting();
    const n = new SkinningJob();
    n.skinMatrices = skin; n.joints = mesh.joints; n.weights = mesh.weights; n.count = 40;
    n.positionsIn = mesh.positions; n.positionsOut = new Float32Array(120);
    n.run();
    expect(n.lastPath).toBe('js');
  });
});

describe('SkinningJob subset mode', () => {
  for (const kernel of ['js', 'wasm'] as const) {
    it(`${kernel}: skins exactly the listed vertices as full skinning does, and writes no other`, () => {
      const bones = 11, mesh = randomMesh(300, bones, 4, 9), skin = randomSkin(bones, 9);
      const full = makeJob(kernel, mesh, skin, true); full.run();
      const sub = makeJob(kernel, mesh, skin, true);
      sub.positionsOut!.fill(5); sub.normalsOut!.fill(5);
      const list = new Uint32Array(300);
      let n = 0;
      for (let v = 299; v >= 0; v -= 3) list[n++] = v; // unsorted, 100 of them
      sub.indices = list; sub.indexCount = n;
      sub.validate(); sub.run();
      expect(sub.lastPath).toBe(kernel);
      for (let v = 0; v < 300; v++) {
        const listed = (299 - v) % 3 === 0;
        for (let a = 0; a < 3; a++) {
          expect(sub.positionsOut![3 * v + a]).toBe(listed ? full.positionsOut![3 * v + a] : 5);
          expect(sub.normalsOut![3 * v + a]).toBe(listed ? full.normalsOut![3 * v + a] : 5);
        }
      }
    });
  }

  it("wasm: both subset copies, 'blocks' (runs of the mesh, the short last block) and 'gather' (a sparse list), equal full skinning; no other vertex written", () => {
    const bones = 13, count = 5000, mesh = randomMesh(count, bones, 4, 21), skin = randomSkin(bones, 21);
    const full = makeJob('wasm', mesh, skin, true); full.run();
    const runs: number[] = [];
    for (let v = 4990; v < count; v++) runs.push(v); // in the mesh's last, short block (5000 = 19 * 256 + 136)
    for (let v = 700; v < 1900; v++) if (v % 5 !== 0) runs.push(v);
    const sparse = [4999, 3, 1777, 250, 4000, 12, 2500, 3333];
    for (const [list, mode] of [[runs, 'blocks'], [sparse, 'gather']] as const) {
      const sub = makeJob('wasm', mesh, skin, true);
      sub.positionsOut!.fill(5); sub.normalsOut!.fill(5);
      sub.indices = Uint32Array.from(list); sub.validate();
      for (let frame = 0; frame < 2; frame++) { // twice: the cached block views
        sub.run();
        expect((sub as unknown as { wasm: { lastMode: string } }).wasm.lastMode).toBe(mode);
        const listed = new Set(list);
        for (let v = 0; v < count; v++) {
          for (let a = 0; a < 3; a++) {
            expect(sub.positionsOut![3 * v + a]).toBe(listed.has(v) ? full.positionsOut![3 * v + a] : 5);
            expect(sub.normalsOut![3 * v + a]).toBe(listed.has(v) ? full.normalsOut![3 * v + a] : 5);
          }
        }
      }
    }
  });

  it('rejects an index out of range and a bad indexCount, naming the field', () => {
    const mesh = randomMesh(10, 3, 2, 1), skin = randomSkin(3, 1);
    for (const kernel of ['js', 'wasm'] as const) {
      const j = makeJob(kernel, mesh, skin, false);
      j.indices = new Uint32Array([1, 10]);
      expect(() => j.run()).toThrow(/SkinningJob\.indices\[1\].*0\.\.9, got 10/);
      j.indexCount = 3;
      expect(() => j.run()).toThrow(/SkinningJob\.indexCount/);
    }
  });
});

describe('SkinDirtyTracker', () => {
  it('lists each vertex influenced by a marked bone exactly once (against a scan of all vertices)', () => {
    const bones = 17, mesh = randomMesh(500, bones, 5, 12);
    const t = new SkinDirtyTracker(mesh.joints, mesh.weights, 500, bones);
    const r = rng(3);
    for (let frame = 0; frame < 20; frame++) {
      const marked = new Set<number>();
      const k = Math.floor(r() * 4);
      for (let i = 0; i < k; i++) { const b = Math.floor(r() * bones); marked.add(b); t.markBone(b); t.markBone(b); }
      const n = t.collect();
      const got = Array.from(t.vertices.subarray(0, n));
      expect(new Set(got).size).toBe(n); // no repeats
      const want: number[] = [];
      for (let v = 0; v < 500; v++) {
        let hit = false;
        for (let s = 0; s < 8; s++) if (mesh.weights[8 * v + s] > 0 && marked.has(mesh.joints[8 * v + s])) hit = true;
        if (hit) want.push(v);
      }
      expect(got.sort((a, b) => a - b)).toEqual(want);
    }
  });

  it('markChangedMatrices marks all bones first, then only those whose matrix changed', () => {
    const bones = 6, mesh = randomMesh(100, bones, 2, 2);
    const t = new SkinDirtyTracker(mesh.joints, mesh.weights, 100, bones);
    const skin = randomSkin(bones, 1);
    expect(t.markChangedMatrices(skin)).toBe(bones);
    const all = t.collect();
    expect(all).toBe(99); // every vertex but the weightless one
    expect(t.markChangedMatrices(skin)).toBe(0);
    expect(t.collect()).toBe(0);
    skin[2 * 16 + 13] += 0.5;
    expect(t.markChangedMatrices(skin)).toBe(1);
    const n = t.collect();
    expect(n).toBe(t.boneStart[3] - t.boneStart[2]);
  });

  it('addVertices appends after collect() without repeats and rejects an index out of range', () => {
    const bones = 4, mesh = randomMesh(60, bones, 1, 3);
    const t = new SkinDirtyTracker(mesh.joints, mesh.weights, 60, bones);
    t.markBone(2);
    const n = t.collect();
    const first = Array.from(t.vertices.subarray(0, n));
    const extra = [first[0] ?? 0, 59, 30, 59, 0];
    const total = t.addVertices(extra);
    const got = Array.from(t.vertices.subarray(0, total));
    expect(got.slice(0, n)).toEqual(first);
    expect(new Set(got).size).toBe(total);
    expect(new Set(got)).toEqual(new Set([...first, ...extra]));
    expect(() => t.addVertices([60])).toThrow(/SkinDirtyTracker\.addVertices\[0\].*0\.\.59, got 60/);
    t.collect(); // a new frame: nothing listed, the stamps no longer count
    expect(t.addVertices([59])).toBe(1);
  });

  it('tracker + subset skinning equals full skinning every frame while bones move one at a time', () => {
    for (const kernel of ['js', 'wasm'] as const) {
      const bones = 8, mesh = randomMesh(400, bones, 3, 5);
      const skin = randomSkin(bones, 5);
      const full = makeJob(kernel, mesh, skin, true);
      const sub = makeJob(kernel, mesh, skin, true);
      const t = new SkinDirtyTracker(mesh.joints, mesh.weights, 400, bones);
      sub.indices = t.vertices;
      // the weightless vertex belongs to no bone: skin everything once (frame 0)
      sub.indexCount = -1; sub.indices = null; sub.run(); sub.indices = t.vertices;
      t.markChangedMatrices(skin); t.collect();
      const r = rng(8);
      for (let frame = 0; frame < 10; frame++) {
        const b = Math.floor(r() * bones);
        skin[b * 16 + 12] += 0.1 * (r() - 0.5);
        skin[b * 16 + 1] += 0.05 * (r() - 0.5);
        t.markChangedMatrices(skin);
        sub.indexCount = t.collect();
        sub.run(); full.run();
        expect(Array.from(sub.positionsOut!)).toEqual(Array.from(full.positionsOut!));
        expect(Array.from(sub.normalsOut!)).toEqual(Array.from(full.normalsOut!));
      }
    }
  });
});

describe('SkinningJob.skip (full runs on the WebAssembly kernel)', () => {
  // ranges at the mesh's ends, inside a chunk, across the 8,192-vertex chunk boundary, one vertex, adjacent ranges
  const RANGES = [0, 5, 100, 8190, 8190, 8200, 12000, 12001, 15000, 16384, 19990, 20000];
  // 100 ranges: more gaps copied out than the runner keeps views of (64; the others by a loop: skinning.ts MemViews)
  const MANY = Array.from({ length: 200 }, (_, i) => 50 + 150 * (i >> 1) + (i % 2 === 0 ? 0 : 9));
  it('every vertex outside the ranges is the full run\'s bit for bit; the ranges are not skinned', () => {
    const bones = 19, skin = randomSkin(bones, 5);
    for (const [k, R] of [[1, RANGES], [2, RANGES], [4, RANGES], [2, MANY], [4, MANY]] as const) {
      const mesh = randomMesh(20000, bones, k, 40 + k);
      const full = makeJob('wasm', mesh, skin, true), part = makeJob('wasm', mesh, skin, true);
      part.positionsOut!.fill(NaN); part.normalsOut!.fill(NaN);
      part.skip = Uint32Array.from(R); part.skipCount = R.length / 2;
      part.run(); part.run(); // (the second run: the kept views and the loop)
      full.run(); // after: the scratch the skipped vertices are copied from holds other vertices' values
      expect(part.lastPath).toBe('wasm');
      const inRange = new Uint8Array(mesh.count);
      for (let i = 0; i < R.length; i += 2) inRange.fill(1, R[i], R[i + 1]);
      let differ = 0, skinnedInRange = 0;
      for (let v = 0; v < mesh.count; v++) {
        let same = true;
        for (let a = 0; a < 3; a++) {
          if (!Object.is(part.positionsOut![3 * v + a], full.positionsOut![3 * v + a])) same = false;
          if (!Object.is(part.normalsOut![3 * v + a], full.normalsOut![3 * v + a])) same = false;
        }
        if (inRange[v] === 0 && !same) differ++;
        if (inRange[v] === 1 && same) skinnedInRange++;
      }
      expect(differ).toBe(0);
      // a range's vertices come out as whatever the shared scratch held (other vertices' values), not their own
      // skinning (all but a few that a stale value could match)
      expect(skinnedInRange).toBeLessThan(10);
    }
  });

  it('the gaps\' outputs after the scratch region moved (a larger one asked for) are this run\'s, not copies from the old place', () => {
    // the kept views of the gaps are relative to the chunk's output in scratch (skinning.ts MemViews): seen to fail
    // with them kept across the move (the gaps came from where the scratch region was)
    const bones = 19, skin = randomSkin(bones, 7), k = wasmKernels()!, mesh = randomMesh(20000, bones, 2, 51);
    const full = makeJob('wasm', mesh, skin, true), part = makeJob('wasm', mesh, skin, true);
    part.skip = Uint32Array.from(RANGES); part.skipCount = RANGES.length / 2;
    part.run(); full.run(); // (each job's first run allocates its resident inputs)
    const size = (k as unknown as { scratchSize: number }).scratchSize, before = k.scratch(0);
    k.free(k.alloc(4 * size)); // room for a larger scratch region without growing the memory
    part.run(); // the views of the gaps, in this buffer (a growth above dropped the first run's)
    const buffer = k.exports.memory.buffer;
    k.scratch(2 * size); // a larger scratch region: allocated elsewhere (the old one freed)
    // another skin: the old place still holds the first run's outputs
    skin.set(randomSkin(bones, 8));
    part.run(); full.run();
    expect(k.scratch(0)).not.toBe(before);
    expect(k.exports.memory.buffer === buffer, 'the memory did not grow since the views were made (that would drop them anyway)').toBe(true);
    const inRange = new Uint8Array(mesh.count);
    for (let i = 0; i < RANGES.length; i += 2) inRange.fill(1, RANGES[i], RANGES[i + 1]);
    let differ = 0;
    for (let v = 0; v < mesh.count; v++) {
      if (inRange[v] === 1) continue;
      for (let a = 0; a < 3; a++) {
        if (!Object.is(part.positionsOut![3 * v + a], full.positionsOut![3 * v + a])) differ++;
        if (!Object.is(part.normalsOut![3 * v + a], full.normalsOut![3 * v + a])) differ++;
      }
    }
    expect(differ).toBe(0);
  });

  it('the JS kernel skins every vertex (skip is a WebAssembly full-run saving only); subset mode ignores it', () => {
    const bones = 7, skin = randomSkin(bones, 8), mesh = randomMesh(300, bones, 2, 9);
    const full = makeJob('js', mesh, skin, true), part = makeJob('js', mesh, skin, true);
    part.skip = Uint32Array.from([10, 200]); part.skipCount = 1;
    full.run(); part.run();
    expect(Array.from(part.positionsOut!)).toEqual(Array.from(full.positionsOut!));
    const w = makeJob('wasm', mesh, skin, true), ref = makeJob('wasm', mesh, skin, true);
    w.skip = Uint32Array.from([0, 300]); w.skipCount = 1;
    w.indices = Uint32Array.from([3, 50, 150]); ref.indices = w.indices;
    w.run(); ref.run();
    for (const v of [3, 50, 150]) for (let a = 0; a < 3; a++) expect(w.positionsOut![3 * v + a]).toBe(ref.positionsOut![3 * v + a]);
  });

  it('skipTo: a range with addresses is skinned into those blocks of linear memory, bit for bit the full run\'s outputs; the rest as with skip; a chunk wholly in ranges is not copied out', () => {
    const bones = 19, skin = randomSkin(bones, 6), k = wasmKernels()!;
    // chunk 2 ([16384, 24576)) lies wholly in two ranges (one redirected, one skipped), a redirected range crosses a chunk boundary
    const R = [0, 5, 100, 8190, 8190, 8200, 12000, 20000, 20000, 24576, 29990, 30000], to = [false, true, false, true, false, true];
    for (const [kk, normals] of [[1, true], [2, true], [4, true], [2, false]] as const) {
      const mesh = randomMesh(30000, bones, kk, 60 + kk);
      const full = makeJob('wasm', mesh, skin, normals), part = makeJob('wasm', mesh, skin, normals);
      part.positionsOut!.fill(NaN); part.normalsOut?.fill(NaN);
      part.skip = Uint32Array.from(R); part.skipCount = R.length / 2;
      const addr = new Int32Array(R.length), blocks: number[] = [];
      for (let i = 0; i < R.length; i += 2) {
        if (!to[i / 2]) continue;
        const bytes = 12 * (R[i + 1] - R[i]), p = k.alloc(bytes), q = normals ? k.alloc(bytes) : 0;
        addr[i] = p; addr[i + 1] = q; blocks.push(p, q);
      }
      part.skipTo = addr;
      part.run(); full.run();
      expect(part.lastPath).toBe('wasm');
      const inRange = new Uint8Array(mesh.count);
      for (let i = 0; i < R.length; i += 2) inRange.fill(1 + i / 2, R[i], R[i + 1]);
      let differ = 0, redirected = 0, untouched = 0;
      const F = k.f32;
      for (let v = 0; v < mesh.count; v++) {
        const r = inRange[v] - 1;
        for (let a = 0; a < 3; a++) {
          const fp = full.positionsOut![3 * v + a], fn = normals ? full.normalsOut![3 * v + a] : 0;
          if (r < 0) {
            if (!Object.is(part.positionsOut![3 * v + a], fp)) differ++;
            if (normals && !Object.is(part.normalsOut![3 * v + a], fn)) differ++;
          } else if (to[r]) {
            const o = 3 * (v - R[2 * r]) + a;
            if (!Object.is(F[(addr[2 * r] >> 2) + o], fp)) differ++; else redirected++;
            if (normals && !Object.is(F[(addr[2 * r + 1] >> 2) + o], fn)) differ++;
          }
          if (v >= 16384 && v < 24576 && Number.isNaN(part.positionsOut![3 * v + a])) untouched++;
        }
      }
      expect(differ).toBe(0);
      expect(redirected).toBe(3 * (8090 + 8000 + 10)); // [100, 8190), [12000, 20000), [29990, 30000)
      expect(untouched).toBe(3 * 8192); // chunk 2 not copied out: the outputs hold what they held
      for (const b of blocks) if (b !== 0) k.free(b);
    }
  });

  it('skipTo: an address that is not 4-byte aligned or whose block passes the memory\'s end, or a range with one address of two: an error naming it', () => {
    const bones = 5, skin = randomSkin(bones, 2), mesh = randomMesh(100, bones, 2, 3), k = wasmKernels()!;
    const ok = k.alloc(12 * 100);
    for (const [a, where] of [[[ok + 2, ok], 'skipTo[0]'], [[ok, k.memoryBytes - 8], 'skipTo[1]'], [[ok, 0], 'skipTo[0]'], [[-4, 0], 'skipTo[0]']] as const) {
      const j = makeJob('wasm', mesh, skin, true);
      j.skip = Uint32Array.from([10, 20]); j.skipCount = 1; j.skipTo = Int32Array.from(a);
      expect(() => j.run()).toThrow(where);
    }
    k.free(ok);
  });

  it('ranges out of order, overlapping or past the mesh: an error naming the range', () => {
    const bones = 5, skin = randomSkin(bones, 2), mesh = randomMesh(100, bones, 2, 3);
    for (const [r, where] of [[[0, 10, 5, 20], 'skip[2]'], [[20, 10], 'skip[0]'], [[90, 101], 'skip[0]']] as const) {
      const j = makeJob('wasm', mesh, skin, true);
      j.skip = Uint32Array.from(r); j.skipCount = r.length / 2;
      expect(() => j.run()).toThrow(where);
    }
    const j = makeJob('wasm', mesh, skin, true);
    j.skip = Uint32Array.from([0, 10]); j.skipCount = 2;
    expect(() => j.run()).toThrow('SkinningJob.skipCount');
  });
});
