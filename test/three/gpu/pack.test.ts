/**
 * GPUDeformPack: what is uploaded (texture contents checked against their
 * definitions: float32 copies of the core's matrices, an inverse, cofactor
 * matrices, the LatticePack layout), when (only what changed), the vertex
 * membership, rebuilds, bad input, and no allocation per update.
 */
import { describe, expect, it } from 'vitest';
import { execFileSync } from 'node:child_process';
import { BUILTIN_RIG, createBuiltinCharacter } from '../../../src/core/builtin/index.ts';
import { Character } from '../../../src/core/character/character.ts';
import { ElasticFFDError } from '../../../src/core/errors.ts';
import { F_AXES, F_COF_FROM, F_COF_TO, F_FROM, F_ORIGIN, F_TO, FRAME_TEXELS, GPU_MAX_LATTICES_PER_VERTEX, type GPUCharacterView, type GPULatticeView } from '../../../src/three/gpu/layout.ts';
import { GPUDeformPack, UPLOAD_COLLIDERS, UPLOAD_FRAMES, UPLOAD_LAYOUT, UPLOAD_POINTS, UPLOAD_SKIN } from '../../../src/three/gpu/pack.ts';
import { root } from '../../helpers/browser.ts';
import { overlappingRig } from './rigs.ts';
import { stretchPose } from './poses.ts';

/** Frame texel `t` of lattice q as [x, y, z, w]. */
function texel(pack: GPUDeformPack, q: number, t: number): number[] {
  const o = 4 * (q * FRAME_TEXELS + t);
  return Array.from(pack.frames.subarray(o, o + 4));
}

/** 3x3 column c, row r of the matrix stored as column texels t0, t0+1, t0+2. */
function m3(pack: GPUDeformPack, q: number, t0: number, r: number, c: number): number {
  return texel(pack, q, t0 + c)[r];
}

function stretched(): Character {
  const ch = new Character(createBuiltinCharacter(), BUILTIN_RIG);
  stretchPose(ch);
  return ch;
}

describe('GPUDeformPack contents', () => {
  it('skin texture: the float32 skin matrices, 4 column texels per bone', () => {
    const ch = stretched();
    const pack = new GPUDeformPack(ch);
    const m = ch.skeleton.skinMatrices;
    expect(pack.skin.length).toBeGreaterThanOrEqual(m.length);
    for (let i = 0; i < m.length; i++) expect(pack.skin[i]).toBe(Math.fround(m[i]));
    expect(pack.skinTexture.image.width * pack.skinTexture.image.height * 4).toBe(pack.skin.length);
  });

  it('frame texture: bone world matrix and its inverse, cofactors, box, sign, at-rest flag', () => {
    const ch = stretched();
    const pack = new GPUDeformPack(ch);
    ch.lattices.forEach((lat, q) => {
      expect(lat.atRest).toBe(false);
      const f32 = (a: ArrayLike<number>) => Array.from(a, (x) => Math.fround(x) + 0); // + 0: -0 and 0 are the same value here
      expect(texel(pack, q, F_ORIGIN)).toEqual([...f32(lat.volume.origin), 1]);
      const W = ch.skeleton.world.subarray(16 * lat.bone, 16 * lat.bone + 16);
      for (let c = 0; c < 4; c++) expect(texel(pack, q, F_FROM + c).map((x) => x + 0)).toEqual(f32(W.subarray(4 * c, 4 * c + 4)));
      // to * from = identity (float32 to, float64 from)
      for (let r = 0; r < 4; r++) for (let c = 0; c < 4; c++) {
        let s = 0;
        for (let k = 0; k < 4; k++) s += texel(pack, q, F_TO + k)[r] * W[4 * c + k];
        expect(Math.abs(s - (r === c ? 1 : 0))).toBeLessThan(1e-6);
      }
      for (let a = 0; a < 3; a++) {
        const t = texel(pack, q, F_AXES + a);
        expect(t.slice(0, 3).map((x) => x + 0)).toEqual(f32(lat.volume.axes.subarray(3 * a, 3 * a + 3)));
        expect(t[3]).toBe(Math.fround(1 / lat.volume.size[a]));
      }
      // cofactor C of a 3x3 M: C^T M = det(M) I (the definition: C = det(M) M^-T)
      for (const [tc, tm] of [[F_COF_TO, F_TO], [F_COF_FROM, F_FROM]]) {
        const M = (r: number, c: number) => m3(pack, q, tm, r, c), C = (r: number, c: number) => m3(pack, q, tc, r, c);
        const det = M(0, 0) * (M(1, 1) * M(2, 2) - M(1, 2) * M(2, 1)) - M(0, 1) * (M(1, 0) * M(2, 2) - M(1, 2) * M(2, 0)) + M(0, 2) * (M(1, 0) * M(2, 1) - M(1, 1) * M(2, 0));
        for (let r = 0; r < 3; r++) for (let c = 0; c < 3; c++) {
          let s = 0;
          for (let k = 0; k < 3; k++) s += C(k, r) * M(k, c);
          expect(Math.abs(s - (r === c ? det : 0))).toBeLessThan(1e-5 * Math.abs(det));
        }
      }
      expect(texel(pack, q, F_COF_TO)[3]).toBe(1); // det(to) det(from) = 1 > 0
    });
  });

  it('point texture: the LatticePack of the very control points (header [first, l, m, n], then [x, y, z, 1])', () => {
    const ch = stretched();
    const pack = new GPUDeformPack(ch);
    const pd = pack.points;
    ch.lattices.forEach((lat, q) => {
      const [first, l, m, n] = Array.from(pd.subarray(4 * q, 4 * q + 4));
      expect([l, m, n]).toEqual(Array.from(lat.volume.degree));
      const cp = lat.volume.controlPoints;
      for (let p = 0; p < cp.length / 3; p++) expect(Array.from(pd.subarray(4 * (first + p), 4 * (first + p) + 4))).toEqual([cp[3 * p], cp[3 * p + 1], cp[3 * p + 2], 1]);
    });
  });

  it('membership: each vertex lists its lattices in the core order with their blend weights, then -1', () => {
    const ch = new Character(createBuiltinCharacter(), overlappingRig());
    const pack = new GPUDeformPack(ch);
    const K = GPU_MAX_LATTICES_PER_VERTEX;
    const expected: [number, number][][] = Array.from({ length: ch.vertexCount }, () => []);
    ch.lattices.forEach((l, q) => l.selection.indices.forEach((v, i) => expected[v].push([q, l.selection.blend[i]])));
    for (let v = 0; v < ch.vertexCount; v++) {
      for (let k = 0; k < K; k++) {
        const e = expected[v][k];
        expect(pack.latticeIds[K * v + k]).toBe(e ? e[0] : -1);
        expect(pack.latticeBlend[K * v + k]).toBe(e ? e[1] : 0);
      }
    }
    expect(pack.maxLatticesPerVertex).toBe(Math.max(...expected.map((e) => e.length)));
    expect(pack.maxLatticesPerVertex).toBe(3);
  });
});

describe('GPUDeformPack.update uploads only what changed', () => {
  it('idle: nothing; reaching: skin, frames and points; the at-rest flag follows the core', () => {
    const ch = new Character(createBuiltinCharacter(), BUILTIN_RIG);
    const pack = new GPUDeformPack(ch);
    const versions = () => [pack.skinTexture.version, pack.frameTexture.version, pack.pointTexture.version];
    ch.update(1 / 60); // (the first frame moves a few joints by ~1e-9: the rest lattices' float noise in the hierarchy offsets)
    pack.update();
    const v0 = versions();
    for (let i = 0; i < 3; i++) ch.update(1 / 60);
    expect(pack.update()).toBe(0);
    expect(versions()).toEqual(v0);
    ch.lattices.forEach((_, q) => expect(texel(pack, q, F_ORIGIN)[3]).toBe(0));

    ch.reach(0, [ch.chainRoot([0, 0, 0], 0)[0] + 1.6 * ch.restReach(0), 1.2, 0.3]);
    ch.update(1 / 60);
    ch.update(1 / 60);
    const flags = pack.update();
    expect(flags).toBe(UPLOAD_SKIN | UPLOAD_FRAMES | UPLOAD_POINTS);
    expect(versions()).toEqual(v0.map((v) => v + 1));
    ch.lattices.forEach((l, q) => expect(texel(pack, q, F_ORIGIN)[3]).toBe(l.atRest ? 0 : 1));
    expect(ch.lattices.some((l) => !l.atRest)).toBe(true);
    expect(pack.update()).toBe(0); // nothing moved since

    // release, settle, and run until the core itself recomputes nothing (its outputVersion stays): nothing to upload either
    ch.reach(0, null);
    let settled = false;
    ch.on('settled', () => { settled = true; });
    for (let i = 0; i < 60 * 20 && !settled; i++) ch.update(1 / 60);
    expect(settled).toBe(true);
    let idle = 0;
    for (let i = 0; i < 60 * 20 && idle < 2; i++) {
      const before = ch.outputVersion;
      ch.update(1 / 60);
      idle = ch.outputVersion === before ? idle + 1 : 0;
      pack.update();
    }
    expect(idle).toBe(2);
    ch.lattices.forEach((l, q) => expect(texel(pack, q, F_ORIGIN)[3]).toBe(l.atRest ? 0 : 1));
    const v1 = versions();
    ch.update(1 / 60);
    expect(pack.update()).toBe(0);
    expect(versions()).toEqual(v1);
  });

  it('a rebuild of the core lattices (new degree) lays the pack out again', () => {
    const ch = stretched();
    const pack = new GPUDeformPack(ch);
    const ids = pack.latticeIds, layout = pack.layoutVersion, oldPoints = pack.points.length;
    ch.setOptions({ degree: [6, 3, 3] });
    ch.update(1 / 60);
    expect(pack.update() & UPLOAD_LAYOUT).toBe(UPLOAD_LAYOUT);
    expect(pack.layoutVersion).toBe(layout + 1);
    expect(pack.latticeIds).not.toBe(ids);
    expect(pack.points.length).toBeGreaterThan(oldPoints);
    expect(pack.update() & UPLOAD_LAYOUT).toBe(0);
  });

  it('allocates nothing per update (10,000 updates with changing inputs, child process, no GC)', () => {
    // change a skin matrix, a bone world matrix and a control point in place each time (no core work, no allocation there)
    const { growth, flags } = packUpdateGrowth('', `
      const m = ch.skeleton.skinMatrices, w = ch.skeleton.world, cp = ch.lattices[0].volume.controlPoints, b = 16 * ch.lattices[0].bone;
      const step = (i) => { const d = (i & 1) ? 1e-3 : -1e-3; m[12] += d; w[b + 12] += d; cp[5] += d; flags |= pack.update(); };`);
    expect(flags).toBe(UPLOAD_SKIN | UPLOAD_FRAMES | UPLOAD_POINTS); // the changing path was exercised
    expect(growth / 10000).toBeLessThan(64); // measured: ~3 B per update
  });
});

describe('GPUDeformPack with body colliders (issue 10)', () => {
  it('packs each limb vertex\'s limb and ignored colliders, the colliders and the pushed limbs; a colliders rebuild re-lays', () => {
    const ch = new Character(createBuiltinCharacter(), BUILTIN_RIG, { colliders: 'auto' });
    ch.reach(0, [1.2, 1.3, 0.5]);
    ch.update(1 / 60);
    const pack = new GPUDeformPack(ch);
    const col = ch.collision!, nc = col.colliders.count, lc = col.limbs[0]!;
    expect(pack.colliderCount).toBe(nc);
    expect(pack.limbsOn).toBe(1); // limb 0 reaches
    for (let q = 0; q < lc.vertices.length; q += 37) {
      const v = lc.vertices[q];
      expect(pack.collide[2 * v]).toBe(1);
      let bits = 0;
      for (let c = 0; c < nc; c++) if (lc.vertexSkip[q * nc + c]) bits |= 1 << c;
      expect(pack.collide[2 * v + 1]).toBe(bits);
    }
    for (let c = 0; c < nc; c++) {
      expect(pack.colliderA[4 * c + 3]).toBe(Math.fround(col.colliders.radius[c]));
      expect(pack.colliderB[4 * c + 1]).toBe(Math.fround(col.colliders.world[6 * c + 4]));
    }
    const layout = pack.layoutVersion;
    ch.setOptions({ colliders: 'none' });
    expect(pack.update() & UPLOAD_LAYOUT).toBe(UPLOAD_LAYOUT);
    expect(pack.layoutVersion).toBe(layout + 1);
    expect(pack.colliderCount).toBe(0);
    expect(pack.collide.every((x) => x === 0)).toBe(true);
  });

  it('allocates nothing per update with colliders moving (10,000 updates, child process, no GC)', () => {
    const { growth, flags } = packUpdateGrowth(", { colliders: 'auto' }", `
      const W = ch.collision.colliders.world, R = ch.collision.colliders.radius, l = ch.limbs[1];
      const step = (i) => { const d = (i & 1) ? 1e-3 : -1e-3; W[0] += d; R[1] += d; l.settling = (i & 2) !== 0; flags |= pack.update(); };`);
    expect(flags & UPLOAD_COLLIDERS).toBe(UPLOAD_COLLIDERS); // the colliders' path was exercised
    expect(growth / 10000).toBeLessThan(64);
  });
});

/**
 * Heap growth (bytes) over 10,000 GPUDeformPack.update() calls in a child process (--expose-gc),
 * after 3,000 warm-up calls and a GC: the built-in character (`options`: source text of the Character
 * options argument) after 30 frames of a reach; `steps`: source defining step(i), which changes the
 * inputs and ORs pack.update()'s result into `flags`.
 */
function packUpdateGrowth(options: string, steps: string): { growth: number; flags: number } {
  const script = `
    import { BUILTIN_RIG, createBuiltinCharacter } from './src/core/builtin/index.ts';
    import { Character } from './src/core/character/index.ts';
    import { GPUDeformPack } from './src/three/gpu/pack.ts';
    const ch = new Character(createBuiltinCharacter(), BUILTIN_RIG${options});
    ch.reach(0, [1.2, 1.3, 0.5]);
    for (let i = 0; i < 30; i++) ch.update(1 / 60);
    const pack = new GPUDeformPack(ch);
    let flags = 0;
    ${steps}
    for (let i = 0; i < 3000; i++) step(i);
    globalThis.gc();
    const before = process.memoryUsage().heapUsed;
    for (let i = 0; i < 10000; i++) step(i);
    const after = process.memoryUsage().heapUsed;
    console.log(JSON.stringify({ growth: after - before, flags }));
  `;
  const out = execFileSync(process.execPath, ['--expose-gc', '--max-semi-space-size=512', '--import', 'tsx', '--input-type=module', '-e', script], { cwd: root, encoding: 'utf8' });
  return JSON.parse(out.trim().split('\n').pop()!);
}

describe('GPUDeformPack input checks', () => {
  const ch = new Character(createBuiltinCharacter(), BUILTIN_RIG);
  const base = ch.lattices[0];
  const fake = (over: Omit<Partial<GPULatticeView>, 'volume'> & { volume?: Partial<GPULatticeView['volume']> }): GPULatticeView => ({
    bone: base.bone, boneName: base.boneName, restControlPoints: base.restControlPoints, selection: base.selection,
    ...over,
    volume: { ...base.volume, ...(over.volume ?? {}) } as GPULatticeView['volume'],
  });
  const view = (lattices: GPULatticeView[]): GPUCharacterView => ({ model: ch.model, skeleton: ch.skeleton, lattices });
  const throwsAt = (v: GPUCharacterView, where: RegExp, message: RegExp, options = {}) => {
    let err: unknown = null;
    try { new GPUDeformPack(v, options); } catch (e) { err = e; }
    expect(err).toBeInstanceOf(ElasticFFDError);
    expect((err as ElasticFFDError).where).toMatch(where);
    expect((err as ElasticFFDError).message).toMatch(message);
  };

  it('a vertex in more than four lattices: refused, naming the lattice and the vertex', () => {
    const one = { indices: Uint32Array.from([7]), blend: Float32Array.from([1]) };
    throwsAt(view([0, 1, 2, 3, 4].map(() => fake({ selection: one }))), /lattices\[4\].*selection\.indices\[0\]/, /vertex 7 is in more than 4 lattices.*CharacterMesh/);
  });
  it('bad degree, duplicate vertex, blend outside [0, 1], bone out of range, texture width', () => {
    throwsAt(view([fake({ volume: { degree: [9, 2, 2] } })]), /lattices\[0\].*volume\.degree\[0\]/, /integer from 1 to 8, got 9/);
    throwsAt(view([fake({ selection: { indices: [3, 3], blend: [1, 1] } })]), /selection\.indices\[1\]/, /vertex 3 is listed twice/);
    throwsAt(view([fake({ selection: { indices: [3], blend: [1.5] } })]), /selection\.blend\[0\]/, /weight in \[0, 1\], got 1.5/);
    throwsAt(view([fake({ bone: 99 })]), /lattices\[0\].*\.bone/, /bone index 0\.\.18, got 99/);
    throwsAt(view([]), /textureWidth/, /integer >= 1, got 0/, { textureWidth: 0 });
  });
  it('a core character as it is: accepted; four influences where slots 4..7 are unused', () => {
    const pack = new GPUDeformPack(ch);
    expect(pack.influences).toBe(4);
    expect(pack.maxLatticesPerVertex).toBe(1);
  });
});
