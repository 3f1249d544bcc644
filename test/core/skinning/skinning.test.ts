import { describe, expect, it } from 'vitest';
import { SkinDirtyTracker, SkinningJob, normalizeSkinWeights } from '../../../src/core/skinning/index.ts';
import { Skeleton } from '../../../src/core/skeleton/index.ts';
import { ElasticFFDError } from '../../../src/core/errors.ts';
import { mat4, vec3 } from '../../../src/core/math/index.ts';
import { ARM, TREE, axisAngle, makeDesc, rand } from '../skeleton/fixtures.ts';

function errorOf(fn: () => unknown): ElasticFFDError {
  try { fn(); } catch (e) { expect(e).toBeInstanceOf(ElasticFFDError); return e as ElasticFFDError; }
  throw new Error('expected a throw');
}

/** A random mesh of n vertices with unit normals and `k` random influences among `bones` (normalised). */
function randomMesh(n: number, bones: number, k: number, seed: number) {
  const r = rand(seed);
  const positions = new Float32Array(3 * n), normals = new Float32Array(3 * n);
  const joints = new Uint16Array(8 * n), weights = new Float32Array(8 * n);
  for (let v = 0; v < n; v++) {
    const nv = vec3.normalize([0, 0, 0], [r() - 0.5, r() - 0.5, r() - 0.5]);
    positions.set([2 * r() - 1, 2 * r(), 2 * r() - 1], 3 * v);
    normals.set(nv, 3 * v);
    let sum = 0;
    for (let s = 0; s < k; s++) { joints[8 * v + s] = Math.floor(r() * bones); weights[8 * v + s] = r() + 0.01; sum += weights[8 * v + s]; }
    for (let s = 0; s < k; s++) weights[8 * v + s] /= sum;
  }
  return { positions, normals, joints, weights };
}

function job(skin: Float64Array, m: ReturnType<typeof randomMesh>, withNormals = true): SkinningJob {
  const j = new SkinningJob();
  j.skinMatrices = skin;
  j.positionsIn = m.positions; j.joints = m.joints; j.weights = m.weights;
  j.positionsOut = new Float32Array(m.positions.length);
  if (withNormals) { j.normalsIn = m.normals; j.normalsOut = new Float32Array(m.normals.length); }
  j.count = m.positions.length / 3;
  j.validate();
  return j;
}

const skinOf = (sk: Skeleton, b: number) => sk.skinMatrices.subarray(16 * b, 16 * b + 16);

function poseTree(sk: Skeleton, seed: number, scale = false): void {
  const r = rand(seed);
  for (let i = 0; i < sk.count; i++) {
    sk.localRotations.set(axisAngle([r() - 0.5, r() - 0.5, r() - 0.5], 2 * r()), 4 * i);
    if (scale) sk.localScales.set([0.5 + r(), 0.5 + r(), 0.5 + r()], 3 * i);
  }
  sk.updateWorld();
}

describe('SkinningJob', () => {
  it('leaves the mesh unchanged in the rest pose', () => {
    const sk = new Skeleton(makeDesc(TREE));
    const m = randomMesh(500, sk.count, 4, 1);
    const j = job(sk.skinMatrices, m);
    j.run();
    for (let i = 0; i < m.positions.length; i++) {
      expect(j.positionsOut![i]).toBeCloseTo(m.positions[i], 6);
      expect(j.normalsOut![i]).toBeCloseTo(m.normals[i], 6);
    }
  });

  it('moves a vertex bound 100% to one bone rigidly with that bone', () => {
    const sk = new Skeleton(makeDesc(TREE));
    poseTree(sk, 2);
    const m = randomMesh(200, sk.count, 1, 3); // one influence, weight 1
    const j = job(sk.skinMatrices, m);
    j.run();
    const p = [0, 0, 0], q = [0, 0, 0];
    for (let v = 0; v < 200; v++) {
      const b = m.joints[8 * v];
      expect(m.weights[8 * v]).toBe(1);
      mat4.transformPoint(p, skinOf(sk, b), vec3.fromFlat(q, m.positions, v));
      for (let c = 0; c < 3; c++) expect(j.positionsOut![3 * v + c]).toBeCloseTo(p[c], 5);
    }
    // rigid: distances between vertices on the same bone are kept
    for (let v = 0; v < 199; v++) {
      if (m.joints[8 * v] !== m.joints[8 * v + 8]) continue;
      const before = vec3.distance(vec3.fromFlat([0, 0, 0], m.positions, v), vec3.fromFlat([0, 0, 0], m.positions, v + 1));
      const after = vec3.distance(vec3.fromFlat([0, 0, 0], j.positionsOut!, v), vec3.fromFlat([0, 0, 0], j.positionsOut!, v + 1));
      expect(after).toBeCloseTo(before, 5);
    }
  });

  it('blends linearly over all 8 influences (JOINTS_0 and JOINTS_1)', () => {
    const sk = new Skeleton(makeDesc(TREE));
    poseTree(sk, 4, true);
    const m = randomMesh(300, sk.count, 8, 5);
    const j = job(sk.skinMatrices, m, false);
    j.run();
    const x = [0, 0, 0], p = [0, 0, 0];
    for (let v = 0; v < 300; v++) {
      const expected = [0, 0, 0];
      vec3.fromFlat(p, m.positions, v);
      for (let s = 0; s < 8; s++) {
        mat4.transformPoint(x, skinOf(sk, m.joints[8 * v + s]), p);
        vec3.scaleAndAdd(expected, expected, x, m.weights[8 * v + s]);
      }
      for (let c = 0; c < 3; c++) expect(j.positionsOut![3 * v + c]).toBeCloseTo(expected[c], 5);
    }
  });

  it('gives unit normals that agree with the skinned tangent plane, under non-uniform scale', () => {
    // Triangles whose three vertices share the same weights: the skinned triangle is the
    // image of the rest triangle under one affine map, so its face normal is the truth.
    const sk = new Skeleton(makeDesc(TREE));
    poseTree(sk, 6, true);
    const r = rand(8);
    const tris = 100;
    const positions = new Float32Array(9 * tris), normals = new Float32Array(9 * tris);
    const joints = new Uint16Array(24 * tris), weights = new Float32Array(24 * tris);
    for (let t = 0; t < tris; t++) {
      const a = [r(), r(), r()], b = [r(), r(), r()], c = [r(), r(), r()];
      const nrm = vec3.normalize([0, 0, 0], vec3.cross([0, 0, 0], vec3.sub([0, 0, 0], b, a), vec3.sub([0, 0, 0], c, a)));
      const j0 = Math.floor(r() * sk.count), j1 = Math.floor(r() * sk.count), w = r();
      [a, b, c].forEach((pt, k) => {
        const v = 3 * t + k;
        positions.set(pt, 3 * v); normals.set(nrm, 3 * v);
        joints.set([j0, j1], 8 * v); weights.set([w, 1 - w], 8 * v);
      });
    }
    const j = job(sk.skinMatrices, { positions, normals, joints, weights });
    j.run();
    const P = j.positionsOut!, N = j.normalsOut!;
    for (let t = 0; t < tris; t++) {
      const a = vec3.fromFlat([0, 0, 0], P, 3 * t), b = vec3.fromFlat([0, 0, 0], P, 3 * t + 1), c = vec3.fromFlat([0, 0, 0], P, 3 * t + 2);
      const face = vec3.normalize([0, 0, 0], vec3.cross([0, 0, 0], vec3.sub([0, 0, 0], b, a), vec3.sub([0, 0, 0], c, a)));
      for (let k = 0; k < 3; k++) {
        const n = vec3.fromFlat([0, 0, 0], N, 3 * t + k);
        expect(vec3.length(n)).toBeCloseTo(1, 6);
        expect(vec3.dot(n, face)).toBeGreaterThan(1 - 1e-4);
      }
    }
  });

  it('keeps normals pointing outward through a mirroring bone', () => {
    // a sphere on a bone scaled (-1, 1, 1): the outward normal of the mirrored sphere is its position direction
    const sk = new Skeleton(makeDesc(ARM));
    sk.localScales.set([-1, 1, 1], 0);
    sk.updateWorld();
    const r = rand(9), n = 50;
    const positions = new Float32Array(3 * n), normals = new Float32Array(3 * n);
    const joints = new Uint16Array(8 * n), weights = new Float32Array(8 * n);
    for (let v = 0; v < n; v++) {
      const d = vec3.normalize([0, 0, 0], [r() - 0.5, r() - 0.5, r() - 0.5]);
      positions.set(d, 3 * v); normals.set(d, 3 * v); weights[8 * v] = 1;
    }
    const j = job(sk.skinMatrices, { positions, normals, joints, weights });
    j.run();
    for (let v = 0; v < n; v++) {
      const p = vec3.fromFlat([0, 0, 0], j.positionsOut!, v), nn = vec3.fromFlat([0, 0, 0], j.normalsOut!, v);
      expect(p[0]).toBeCloseTo(-positions[3 * v], 6);
      for (let c = 0; c < 3; c++) expect(nn[c]).toBeCloseTo(p[c], 5);
    }
  });

  it('skins in place exactly as into separate buffers', () => {
    const sk = new Skeleton(makeDesc(TREE));
    poseTree(sk, 10);
    const m = randomMesh(100, sk.count, 4, 11);
    const sep = job(sk.skinMatrices, m);
    sep.run();
    const inPlace = new SkinningJob();
    const pos = m.positions.slice(), nor = m.normals.slice();
    Object.assign(inPlace, { skinMatrices: sk.skinMatrices, positionsIn: pos, positionsOut: pos, normalsIn: nor, normalsOut: nor, joints: m.joints, weights: m.weights, count: 100 });
    inPlace.validate();
    inPlace.run();
    expect(Array.from(pos)).toEqual(Array.from(sep.positionsOut!));
    expect(Array.from(nor)).toEqual(Array.from(sep.normalsOut!));
  });

  it('copies a vertex with no weight unchanged and writes nothing past count', () => {
    const sk = new Skeleton(makeDesc(ARM));
    sk.localRotations.set(axisAngle([0, 0, 1], 1), 0);
    sk.updateWorld();
    const m = randomMesh(4, 3, 2, 12);
    m.weights.fill(0, 8, 16); // vertex 1 bound to nothing
    const j = job(sk.skinMatrices, m);
    j.count = 3;
    j.positionsOut!.fill(7);
    j.run();
    for (let c = 0; c < 3; c++) { expect(j.positionsOut![3 + c]).toBe(m.positions[3 + c]); expect(j.normalsOut![3 + c]).toBe(m.normals[3 + c]); }
    expect(Array.from(j.positionsOut!.subarray(9))).toEqual([7, 7, 7]);
  });
});

describe('SkinningJob.validate', () => {
  const sk = new Skeleton(makeDesc(ARM));
  const fresh = () => job(sk.skinMatrices, randomMesh(5, 3, 4, 13));
  const cases: [string, (j: SkinningJob) => void, string, string][] = [
    ['missing skin matrices', (j) => { j.skinMatrices = null; }, 'SkinningJob.skinMatrices', 'null'],
    ['non-finite skin matrices', (j) => { j.skinMatrices = sk.skinMatrices.slice(); j.skinMatrices[21] = NaN; }, 'SkinningJob.skinMatrices[1][5]', 'finite'],
    ['a short positionsOut', (j) => { j.positionsOut = new Float32Array(14); }, 'SkinningJob.positionsOut', 'at least 15'],
    ['a short weights array', (j) => { j.weights = new Float32Array(39); }, 'SkinningJob.weights', 'at least 40'],
    ['normalsIn without normalsOut', (j) => { j.normalsOut = null; }, 'SkinningJob.normalsOut', 'both or neither'],
    ['a joint out of range', (j) => { j.joints![8 * 3 + 2] = 3; }, 'SkinningJob.joints[3][2]', 'vertex 3, slot 2'],
    ['a negative weight', (j) => { j.weights![8 * 4 + 1] = -0.1; }, 'SkinningJob.weights[4][1]', '>= 0'],
    ['a NaN weight', (j) => { j.weights![0] = NaN; }, 'SkinningJob.weights[0][0]', 'finite'],
    ['overlapping positions', (j) => { const b = new Float32Array(30); j.positionsIn = b.subarray(0, 15); j.positionsOut = b.subarray(3, 18); }, 'SkinningJob.positionsOut', 'overlaps'],
    ['normals written over positions', (j) => { j.normalsOut = j.positionsOut; }, 'SkinningJob.normalsOut', 'overlaps'],
    ['a fractional count', (j) => { j.count = 2.5; }, 'SkinningJob.count', 'integer'],
  ];
  for (const [what, edit, where, text] of cases) {
    it(`rejects ${what}, naming ${where}`, () => {
      const j = fresh();
      edit(j);
      const e = errorOf(() => j.validate());
      expect(e.where).toBe(where);
      expect(e.message).toContain(text);
    });
  }
  it('run refuses a job without buffers', () => {
    expect(errorOf(() => new SkinningJob().run()).where).toBe('SkinningJob');
  });
});

describe('normalizeSkinWeights', () => {
  it('rescales weights to sum 1, leaves normalised ones alone and counts both kinds', () => {
    const joints = new Uint16Array(8 * 4), weights = new Float32Array(8 * 4);
    weights.set([0.5, 0.5], 0);                 // already 1
    weights.set([1, 1, 2], 8);                  // sum 4
    weights.set([0.2, 0, 0, 0, 0.2, 0.1], 16);  // sum 0.5, spread over JOINTS_1 too
    joints.set([2, 1, 0, 0, 1, 2], 16);
    // vertex 3: nothing
    joints[24] = 2;
    const res = normalizeSkinWeights(joints, weights, 3);
    expect(res).toEqual({ renormalized: 2, zeroWeight: 1 });
    expect(Array.from(weights.subarray(0, 2))).toEqual([0.5, 0.5]);
    expect(Array.from(weights.subarray(8, 11))).toEqual([0.25, 0.25, 0.5]);
    const w2 = Array.from(weights.subarray(16, 24));
    [0.4, 0, 0, 0, 0.4, 0.2, 0, 0].forEach((x, s) => expect(w2[s]).toBeCloseTo(x, 6));
    expect(Array.from(weights.subarray(24, 32))).toEqual([1, 0, 0, 0, 0, 0, 0, 0]);
    for (let v = 0; v < 4; v++) expect(weights.subarray(8 * v, 8 * v + 8).reduce((a, b) => a + b, 0)).toBeCloseTo(1, 6);
  });

  it('binds a weightless vertex rigidly to its slot-0 joint', () => {
    const sk = new Skeleton(makeDesc(ARM));
    sk.localRotations.set(axisAngle([0, 1, 0], 0.8), 4);
    sk.updateWorld();
    const joints = new Uint16Array(8), weights = new Float32Array(8);
    joints[0] = 1;
    normalizeSkinWeights(joints, weights, 3);
    const j = new SkinningJob();
    Object.assign(j, { skinMatrices: sk.skinMatrices, positionsIn: Float32Array.from([1.5, 0.2, 0.1]), positionsOut: new Float32Array(3), joints, weights, count: 1 });
    j.validate(); j.run();
    const expected = mat4.transformPoint([0, 0, 0], skinOf(sk, 1), [1.5, 0.2, 0.1]);
    for (let c = 0; c < 3; c++) expect(j.positionsOut![c]).toBeCloseTo(expected[c], 6);
  });

  const cases: [string, (j: Uint16Array, w: Float32Array) => void, string, string][] = [
    ['a joint index out of range', (j) => { j[8 * 2 + 5] = 3; }, 'hero.glb: mesh 0.joints[2][5]', 'vertex 2, slot 5'],
    ['a negative weight', (_j, w) => { w[8 + 3] = -0.5; }, 'hero.glb: mesh 0.weights[1][3]', '>= 0'],
    ['a NaN weight', (_j, w) => { w[7] = NaN; }, 'hero.glb: mesh 0.weights[0][7]', 'finite'],
    ['an infinite weight', (_j, w) => { w[16] = Infinity; }, 'hero.glb: mesh 0.weights[2][0]', 'finite'],
  ];
  for (const [what, edit, where, text] of cases) {
    it(`rejects ${what}, naming the vertex and slot, and changes nothing`, () => {
      const joints = new Uint16Array(24), weights = new Float32Array(24).fill(0.5);
      edit(joints, weights);
      const before = Array.from(weights);
      const e = errorOf(() => normalizeSkinWeights(joints, weights, 3, 'hero.glb: mesh 0'));
      expect(e.where).toBe(where);
      expect(e.message).toContain(text);
      expect(Array.from(weights)).toEqual(before);
    });
  }

  it('rejects arrays that are not 8 per vertex', () => {
    expect(errorOf(() => normalizeSkinWeights(new Uint16Array(12), new Float32Array(12), 2)).where).toBe('mesh.weights');
    expect(errorOf(() => normalizeSkinWeights(new Uint16Array(8), new Float32Array(16), 2)).where).toBe('mesh.joints');
  });
});

describe('SkinDirtyTracker: excluded vertices, pending, clear (the deform step\'s use)', () => {
  // 6 vertices: 0,1 on bone 0; 2,3 on bone 1; 4 on bones 0 and 1; 5 on bone 2
  const J = new Uint16Array(6 * 8), Wt = new Float32Array(6 * 8);
  const bind = (v: number, bones: number[]) => bones.forEach((b, s) => { J[v * 8 + s] = b; Wt[v * 8 + s] = 1 / bones.length; });
  bind(0, [0]); bind(1, [0]); bind(2, [1]); bind(3, [1]); bind(4, [0, 1]); bind(5, [2]);
  const listed = (t: SkinDirtyTracker, n: number) => Array.from(t.vertices.subarray(0, n)).sort((a, b) => a - b);

  it('an excluded vertex belongs to no row: collect() never lists it, addVertices does (once)', () => {
    const t = new SkinDirtyTracker(J, Wt, 6, 3, Uint8Array.from([0, 1, 0, 0, 1, 0]));
    t.markBone(0); t.markBone(1);
    expect(listed(t, t.collect())).toEqual([0, 2, 3]);
    t.markBone(0);
    t.collect();
    expect(listed(t, t.addVertices([1, 0, 1]))).toEqual([0, 1]);
    expect(() => new SkinDirtyTracker(J, Wt, 6, 3, new Uint8Array(5))).toThrow(/SkinDirtyTracker\.exclude: expected one flag per vertex \(6\)/);
  });

  it('pending() is the marked rows\' length (an upper bound of collect()); clear() drops the marks and lists nothing', () => {
    const t = new SkinDirtyTracker(J, Wt, 6, 3);
    t.markBone(0); t.markBone(1);
    expect(t.pending()).toBe(6); // rows 0: {0,1,4}, 1: {2,3,4}
    t.clear();
    expect(t.pending()).toBe(0);
    expect(t.collect()).toBe(0);
    expect(t.addVertices([5])).toBe(1); // a fresh frame after clear()
  });

  it('markLike() marks what another tracker\'s markChangedMatrices marked: the lists equal its own comparison\'s', () => {
    // three trackers over the same bones: `a` compares, `b` copies a's marks, `c` compares too (the truth for b)
    const ex = Uint8Array.from([1, 0, 1, 0, 0, 1]);
    const a = new SkinDirtyTracker(J, Wt, 6, 3), b = new SkinDirtyTracker(J, Wt, 6, 3, ex), c = new SkinDirtyTracker(J, Wt, 6, 3, ex);
    const S = new Float64Array(48);
    for (let f = 0; f < 4; f++) {
      if (f === 1) S[16 * 1 + 12] = 0.5; // bone 1 moves
      if (f === 3) { S[16 * 0 + 5] = 2; S[16 * 2 + 13] = -1; } // bones 0 and 2
      a.markChangedMatrices(S); b.markLike(a); c.markChangedMatrices(S);
      expect(b.pending()).toBe(c.pending());
      expect(listed(b, b.collect())).toEqual(listed(c, c.collect()));
      a.collect();
    }
    expect(() => b.markLike(new SkinDirtyTracker(J, Wt, 6, 4))).toThrow(/SkinDirtyTracker\.markLike: expected a tracker over 3 bones, got 4/);
  });
});
