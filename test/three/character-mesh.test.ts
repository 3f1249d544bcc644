import { describe, expect, it } from 'vitest';
import * as THREE from 'three';
import { CharacterMesh } from '../../src/three/character-mesh.ts';
import { ElasticFFDError } from '../../src/core/errors.ts';
import { BUILTIN_RIG, createBuiltinCharacter } from '../../src/core/builtin/index.ts';
import { Character } from '../../src/core/character/index.ts';
import { view, lattice } from './synthetic.ts';

function attr(cm: CharacterMesh, name: string): THREE.BufferAttribute {
  return cm.geometry.getAttribute(name) as THREE.BufferAttribute;
}

/** Vertex ranges [start, count] that three will upload, read back from the attribute (floats / 3). */
function uploadRanges(a: THREE.BufferAttribute): [number, number][] {
  return a.updateRanges.map((r) => [r.start / 3, r.count / 3]);
}

describe('CharacterMesh', () => {
  it("shares the core's arrays as attribute arrays (no copy) and draws in world space", () => {
    const c = view(10);
    const cm = new CharacterMesh(c);
    expect(attr(cm, 'position').array).toBe(c.positions);
    expect(attr(cm, 'normal').array).toBe(c.normals);
    expect(cm.geometry.getIndex()!.array).toBe(c.model.mesh.indices);
    expect(cm.mesh.matrixAutoUpdate).toBe(false);
    expect(cm.mesh.matrixWorld.equals(new THREE.Matrix4())).toBe(true);
    cm.dispose();
  });

  it('uploads nothing when nothing changed', () => {
    const c = view(50);
    const cm = new CharacterMesh(c);
    const v0 = attr(cm, 'position').version;
    expect(cm.sync()).toBe(0);
    expect(attr(cm, 'position').version).toBe(v0);
    expect(attr(cm, 'position').updateRanges.length).toBe(0);
  });

  it("changes: 'compare' uploads exactly the changed vertices, positions and normals alike", () => {
    const c = view(200);
    const cm = new CharacterMesh(c, undefined, { changes: 'compare', gapVertices: 1 });
    const v0 = attr(cm, 'position').version;
    c.positions[3 * 5 + 1] += 0.5; // vertex 5
    c.positions[3 * 6] += 0.5; // vertex 6
    c.normals[3 * 150 + 2] = 1; // vertex 150: normal only
    expect(cm.sync()).toBe(3);
    expect(attr(cm, 'position').version).toBe(v0 + 1);
    expect(uploadRanges(attr(cm, 'position'))).toEqual([[5, 2], [150, 1]]);
    expect(uploadRanges(attr(cm, 'normal'))).toEqual([[5, 2], [150, 1]]);
    // The same values again: nothing more to upload.
    attr(cm, 'position').clearUpdateRanges(); // what the renderer does after uploading
    expect(cm.sync()).toBe(0);
  });

  it("changes: 'compare' merges runs closer than gapVertices and caps the number of ranges; every change stays covered", () => {
    let seed = 12345;
    const rnd = () => ((seed = (seed * 1103515245 + 12345) >>> 0) / 2 ** 32);
    for (let trial = 0; trial < 40; trial++) {
      const n = 500;
      const c = view(n);
      const gap = Math.floor(rnd() * 20);
      const maxRanges = 1 + Math.floor(rnd() * 6);
      const cm = new CharacterMesh(c, undefined, { changes: 'compare', gapVertices: gap, maxRanges });
      const changed = new Set<number>();
      const k = Math.floor(rnd() * 40);
      for (let q = 0; q < k; q++) {
        const v = Math.floor(rnd() * n);
        changed.add(v);
        c.positions[3 * v] += 1;
      }
      cm.sync();
      const ranges = uploadRanges(attr(cm, 'position'));
      expect(ranges.length).toBeLessThanOrEqual(maxRanges);
      for (const v of changed) expect(ranges.some(([s, len]) => v >= s && v < s + len)).toBe(true);
      // Ranges are ordered, disjoint, start and end on changed vertices.
      for (let r = 0; r < ranges.length; r++) {
        const [s, len] = ranges[r];
        expect(changed.has(s) && changed.has(s + len - 1)).toBe(true);
        if (r > 0) expect(s).toBeGreaterThan(ranges[r - 1][0] + ranges[r - 1][1] - 1);
        // Ranges split only where the gap of unchanged vertices is >= gapVertices.
        if (r > 0 && ranges.length < maxRanges) expect(s - (ranges[r - 1][0] + ranges[r - 1][1])).toBeGreaterThanOrEqual(gap);
      }
      if (changed.size === 0) expect(ranges.length).toBe(0);
    }
  });

  it('uploads everything when change tracking is off', () => {
    const c = view(30);
    const cm = new CharacterMesh(c, undefined, { trackChanges: false });
    const v0 = attr(cm, 'position').version;
    expect(cm.sync()).toBe(30);
    expect(attr(cm, 'position').version).toBe(v0 + 1);
    expect(attr(cm, 'position').updateRanges.length).toBe(0); // no ranges = whole buffer
  });

  it('rebinds when the core replaces its arrays', () => {
    const c = view(20);
    const cm = new CharacterMesh(c);
    c.positions = new Float32Array(60);
    c.normals = new Float32Array(60);
    expect(cm.sync()).toBe(20);
    expect(attr(cm, 'position').array).toBe(c.positions);
    expect(attr(cm, 'normal').array).toBe(c.normals);
  });

  it('rejects bad options and mismatched arrays with ElasticFFDError naming the field', () => {
    expect(() => new CharacterMesh(view(5), undefined, { maxRanges: 0 })).toThrow(/maxRanges/);
    expect(() => new CharacterMesh(view(5), undefined, { blockVertices: 0 })).toThrow(/CharacterMeshOptions\.blockVertices/);
    expect(() => new CharacterMesh(view(5), undefined, { changes: 'scan' as 'compare' })).toThrow(/CharacterMeshOptions\.changes: expected 'inputs' or 'compare'/);
    const c = view(5);
    c.normals = new Float32Array(3);
    expect(() => new CharacterMesh(c)).toThrow(ElasticFFDError);
    expect(() => new CharacterMesh(c)).toThrow(/character\.normals/);
  });

  it('uses vertex colours when the model has them', () => {
    const c = view(4);
    c.model.mesh.colors = new Float32Array(12).fill(0.5);
    const cm = new CharacterMesh(c);
    expect((cm.material as THREE.MeshStandardMaterial).vertexColors).toBe(true);
    expect(attr(cm, 'color').array).toBe(c.model.mesh.colors);
  });

  /**
   * What the GPU holds, replayed from what sync() hands three.js: the whole
   * buffer when the attribute is marked with no ranges, else only the ranges.
   */
  function gpuMirror(cm: CharacterMesh, c: { positions: Float32Array; normals: Float32Array }) {
    const gpu = { p: c.positions.slice(), n: c.normals.slice() };
    const pa = attr(cm, 'position'), na = attr(cm, 'normal');
    let seen = pa.version;
    return {
      gpu,
      /** Applies the last sync's upload; returns the vertices it moved. */
      upload(): void {
        if (pa.version === seen) return; // nothing marked
        seen = pa.version;
        if (pa.updateRanges.length === 0) { gpu.p.set(c.positions); gpu.n.set(c.normals); return; }
        for (const r of pa.updateRanges) gpu.p.set(c.positions.subarray(r.start, r.start + r.count), r.start);
        for (const r of na.updateRanges) gpu.n.set(c.normals.subarray(r.start, r.start + r.count), r.start);
        pa.clearUpdateRanges(); // as the renderer does after uploading
        na.clearUpdateRanges();
      },
      /** Vertices whose uploaded position or normal differs from the core's. */
      stale(): number {
        let k = 0;
        for (let i = 0; i < gpu.p.length; i += 3) {
          if (gpu.p[i] !== c.positions[i] || gpu.p[i + 1] !== c.positions[i + 1] || gpu.p[i + 2] !== c.positions[i + 2] ||
              gpu.n[i] !== c.normals[i] || gpu.n[i + 1] !== c.normals[i + 1] || gpu.n[i + 2] !== c.normals[i + 2]) k++;
        }
        return k;
      },
    };
  }

  it("changes: 'inputs' (the default) reads no vertex: a change made behind its back, with no bone, lattice or version moving, is not seen", () => {
    const c = view(300);
    const cm = new CharacterMesh(c);
    expect(cm.options.changes).toBe('inputs');
    c.positions[3 * 7] += 1;
    c.normals[3 * 250 + 1] = -1;
    expect(cm.sync()).toBe(0);
    // 'compare' sees the same change (the two differ in what they look at, not in the test).
    const cc = new CharacterMesh(view(300), undefined, { changes: 'compare' });
    (cc.source as ReturnType<typeof view>).positions[3 * 7] += 1;
    expect(cc.sync()).toBe(1);
  });

  it("changes: 'inputs': a moved bone uploads the blocks weighted to it; a moved lattice its selection's blocks; a moved version alone everything", () => {
    const n = 640; // 10 blocks of 64
    const c = view(n);
    const J = c.model.mesh.joints, W = c.model.mesh.weights;
    // Vertices 100..199 are weighted to bone 1 (and 0), the rest to bone 0 alone.
    for (let v = 0; v < n; v++) { J[8 * v] = 0; W[8 * v] = 1; if (v >= 100 && v < 200) { J[8 * v + 1] = 1; W[8 * v] = 0.5; W[8 * v + 1] = 0.5; } }
    const lat = { ...lattice(0, [1, 1, 1], [1, 1, 1]), selection: { indices: Uint32Array.from({ length: 20 }, (_, q) => 600 + q) } };
    c.lattices.push(lat);
    const cv = c as typeof c & { outputVersion: number; options: object };
    cv.outputVersion = 0;
    cv.options = {};
    const cm = new CharacterMesh(c, undefined, { gapVertices: 0 });
    expect(cm.sync()).toBe(0); // version unchanged: nothing looked at
    // Bone 1 moves: blocks 1..3 (vertices 64..255) hold its vertices 100..199.
    c.skeleton.world[16 + 12] += 0.1;
    cv.outputVersion++;
    expect(cm.sync()).toBe(192);
    expect(uploadRanges(attr(cm, 'position'))).toEqual([[64, 192]]);
    expect(uploadRanges(attr(cm, 'normal'))).toEqual([[64, 192]]);
    attr(cm, 'position').clearUpdateRanges();
    attr(cm, 'normal').clearUpdateRanges();
    // A lattice control point moves: its selection 600..619 lies in block 9 (576..639).
    lat.volume.controlPoints[4] += 0.01;
    cv.outputVersion++;
    expect(cm.sync()).toBe(64);
    expect(uploadRanges(attr(cm, 'position'))).toEqual([[576, 64]]);
    // The lattice's bone moves: bone 0 is in every block anyway: everything, as ranges.
    c.skeleton.world[12] += 0.1;
    cv.outputVersion++;
    expect(cm.sync()).toBe(n);
    // The version moves with no input moving (a cause it cannot see): everything, as one whole-buffer upload.
    cv.outputVersion++;
    const v0 = attr(cm, 'position').version;
    expect(cm.sync()).toBe(n);
    expect(attr(cm, 'position').version).toBe(v0 + 1);
    expect(attr(cm, 'position').updateRanges.length).toBe(0);
    // New options (a new object): everything.
    cv.options = {};
    cv.outputVersion++;
    expect(cm.sync()).toBe(n);
    expect(attr(cm, 'position').updateRanges.length).toBe(0);
    // Nothing new: nothing.
    expect(cm.sync()).toBe(0);
  });

  it('on the real Character: what it uploads keeps the GPU copy equal to the core output through a reach, a hold, a release and the spring-back, syncing every frame or every third', () => {
    for (const every of [1, 3]) {
      const ch = new Character(createBuiltinCharacter(), BUILTIN_RIG);
      const cm = new CharacterMesh(ch);
      const m = gpuMirror(cm, ch);
      const n = ch.vertexCount;
      const limb = ch.limbs.findIndex((l) => l.name === 'arm.L');
      const target = new Float64Array(3);
      ch.handPosition(target, limb);
      target[0] += 0.35; target[1] += 0.45; target[2] += 0.3; // beyond the rest reach: the forearm stretches
      let uploaded = 0, frames = 0, partial = 0;
      for (let f = 0; f < 360; f++) {
        if (f === 10) ch.reach(limb, target);
        if (f === 150) ch.reach(limb, null);
        ch.update(1 / 60);
        if (f % every !== 0) continue;
        const k = cm.sync();
        m.upload();
        expect(m.stale(), `frame ${f}, syncing every ${every}`).toBe(0);
        uploaded += k;
        frames++;
        if (k > 0 && k < n) partial++;
      }
      // One arm moving: most frames upload part of the mesh, not all of it; at rest, nothing.
      expect(partial).toBeGreaterThan(frames / 2);
      expect(uploaded).toBeLessThan(0.6 * frames * n);
      ch.update(1 / 60);
      expect(cm.sync()).toBe(0);
    }
  });

  it('on the real Character: a lattice rebuild (new degree) and an options change upload everything, and the copy stays equal', () => {
    const ch = new Character(createBuiltinCharacter(), BUILTIN_RIG);
    const cm = new CharacterMesh(ch);
    const m = gpuMirror(cm, ch);
    ch.reach(0, [0.9, 1.3, 0.5]);
    for (let f = 0; f < 30; f++) { ch.update(1 / 60); cm.sync(); m.upload(); }
    ch.setOptions({ degree: [5, 2, 2] });
    ch.update(1 / 60);
    expect(cm.sync()).toBe(ch.vertexCount);
    m.upload();
    expect(m.stale()).toBe(0);
    for (let f = 0; f < 30; f++) { ch.update(1 / 60); cm.sync(); m.upload(); expect(m.stale()).toBe(0); }
    ch.setOptions({ volumePreservation: false });
    ch.update(1 / 60);
    expect(cm.sync()).toBe(ch.vertexCount);
    m.upload();
    expect(m.stale()).toBe(0);
  });
});
