import { describe, expect, it } from 'vitest';
import * as THREE from 'three';
import { CharacterMesh } from '../../src/three/character-mesh.ts';
import { ElasticFFDError } from '../../src/core/errors.ts';
import { view } from './synthetic.ts';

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

  it('uploads exactly the changed vertices, positions and normals alike', () => {
    const c = view(200);
    const cm = new CharacterMesh(c, undefined, { gapVertices: 1 });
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

  it('merges runs closer than gapVertices and caps the number of ranges; every change stays covered', () => {
    let seed = 12345;
    const rnd = () => ((seed = (seed * 1103515245 + 12345) >>> 0) / 2 ** 32);
    for (let trial = 0; trial < 40; trial++) {
      const n = 500;
      const c = view(n);
      const gap = Math.floor(rnd() * 20);
      const maxRanges = 1 + Math.floor(rnd() * 6);
      const cm = new CharacterMesh(c, undefined, { gapVertices: gap, maxRanges });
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
});
