import { describe, expect, it } from 'vitest';
import * as THREE from 'three';
import { LatticeHelper } from '../../src/three/lattice-helper.ts';
import { latticeEdges, latticeIndex, latticePointCount } from '../../src/three/lattice-layout.ts';
import { displacementColor } from '../../src/three/colors.ts';
import { lattice, view } from './synthetic.ts';

/** (i, j, k) of point number p, by search over the grid (independent of latticeIndex's formula). */
function ijkOf(p: number, d: number[]): [number, number, number] {
  let q = 0;
  for (let i = 0; i <= d[0]; i++) for (let j = 0; j <= d[1]; j++) for (let k = 0; k <= d[2]; k++) if (q++ === p) return [i, j, k];
  throw new Error('out of range');
}

describe('lattice layout', () => {
  it("numbers points as the core does, k fastest: ((i*(m+1)+j)*(n+1)+k)", () => {
    const d = [3, 2, 4];
    for (let p = 0; p < latticePointCount(d); p++) {
      const [i, j, k] = ijkOf(p, d);
      expect(latticeIndex(i, j, k, d)).toBe(p);
    }
  });

  it('lists every neighbour pair exactly once and nothing else', () => {
    for (const d of [[1, 1, 1], [3, 2, 2], [2, 4, 1]]) {
      const e = latticeEdges(d);
      const [l, m, n] = d;
      expect(e.length / 2).toBe(l * (m + 1) * (n + 1) + (l + 1) * m * (n + 1) + (l + 1) * (m + 1) * n);
      const seen = new Set<string>();
      for (let q = 0; q < e.length; q += 2) {
        const a = ijkOf(e[q], d), b = ijkOf(e[q + 1], d);
        const diff = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        expect(diff.map(Math.abs).reduce((s, x) => s + x, 0)).toBe(1); // neighbours along one axis
        const key = [Math.min(e[q], e[q + 1]), Math.max(e[q], e[q + 1])].join(',');
        expect(seen.has(key)).toBe(false);
        seen.add(key);
      }
    }
  });

  it('rejects a degree below 1', () => {
    expect(() => latticeEdges([0, 1, 1])).toThrow(/degree\[0\]/);
  });
});

describe('displacementColor', () => {
  it('is blue at rest, red at and beyond 1, and clamps', () => {
    const c = new Float32Array(3);
    displacementColor(c, 0);
    expect(c[2]).toBeGreaterThan(0.9);
    expect(c[0]).toBeLessThan(0.2);
    displacementColor(c, 1);
    expect(c[0]).toBeGreaterThan(0.9);
    expect(c[2]).toBeLessThan(0.1);
    const d = new Float32Array(3);
    displacementColor(d, 7);
    expect(Array.from(d)).toEqual(Array.from(c));
    displacementColor(d, -1);
    expect(Array.from(d)).toEqual(Array.from(displacementColor(new Float32Array(3), 0)));
  });

  it('writes at the offset given', () => {
    const c = new Float32Array(6).fill(-1);
    displacementColor(c, 0.5, 3);
    expect(Array.from(c.subarray(0, 3))).toEqual([-1, -1, -1]);
    expect(c[3]).toBeGreaterThanOrEqual(0);
  });
});

describe('LatticeHelper', () => {
  it("draws the control points in world space through the bone's world matrix", () => {
    const c = view(4);
    const m = new THREE.Matrix4().compose(
      new THREE.Vector3(1, 2, 3),
      new THREE.Quaternion().setFromAxisAngle(new THREE.Vector3(0, 0, 1), 0.7),
      new THREE.Vector3(1, 1, 1),
    );
    c.skeleton.world.set(m.elements, 16); // bone 1
    c.lattices.push(lattice(0, [1, 1, 1], [1, 1, 1]), lattice(1, [3, 2, 2], [0.3, 0.1, 0.1]));
    const h = new LatticeHelper(c);
    expect(h.latticeCount).toBe(2);
    expect(h.pointCount).toBe(8 + 36);
    const cp = c.lattices[1].volume.controlPoints;
    for (let p = 0; p < 36; p++) {
      const v = new THREE.Vector3(cp[3 * p], cp[3 * p + 1], cp[3 * p + 2]).applyMatrix4(m);
      const w = 3 * (8 + p);
      expect(h.positions[w]).toBeCloseTo(v.x, 5);
      expect(h.positions[w + 1]).toBeCloseTo(v.y, 5);
      expect(h.positions[w + 2]).toBeCloseTo(v.z, 5);
    }
    // Bone 0 is the identity: points where they are.
    expect(Array.from(h.positions.subarray(0, 24))).toEqual(Array.from(c.lattices[0].volume.controlPoints));
    // Edges: both lattices, the second offset by the first's 8 points.
    const lines = h.object.getObjectByName('lattice-edges') as THREE.LineSegments;
    const index = lines.geometry.getIndex()!.array;
    expect(index.length).toBe(latticeEdges([1, 1, 1]).length + latticeEdges([3, 2, 2]).length);
    expect(Math.min(...Array.from(index.subarray(latticeEdges([1, 1, 1]).length)))).toBe(8);
    h.dispose();
  });

  it('colours by displacement from rest, relative to the lattice extent', () => {
    const c = view(4);
    c.lattices.push(lattice(0, [2, 1, 1], [2, 1, 1]));
    const h = new LatticeHelper(c, { displacementScale: 0.5 });
    const rest = displacementColor(new Float32Array(3), 0);
    const full = displacementColor(new Float32Array(3), 1);
    for (let p = 0; p < 12; p++) expect(Array.from(h.colors.subarray(3 * p, 3 * p + 3))).toEqual(Array.from(rest));
    // Extent 2 (largest side); scale 0.5 -> a displacement of 1 is red, 0.5 is halfway.
    c.lattices[0].volume.controlPoints[3 * 5 + 1] += 1;
    c.lattices[0].volume.controlPoints[3 * 6 + 2] += 0.5;
    h.update();
    expect(Array.from(h.colors.subarray(15, 18))).toEqual(Array.from(full));
    expect(Array.from(h.colors.subarray(18, 21))).toEqual(Array.from(displacementColor(new Float32Array(3), 0.5)));
    expect(Array.from(h.colors.subarray(0, 3))).toEqual(Array.from(rest));
  });

  it('rebuilds when the core rebuilds its lattices, and toggles edges and points', () => {
    const c = view(4);
    c.lattices.push(lattice(0, [1, 1, 1], [1, 1, 1]));
    const h = new LatticeHelper(c);
    expect(h.pointCount).toBe(8);
    c.lattices = [lattice(0, [3, 3, 3], [1, 1, 1])];
    h.update();
    expect(h.pointCount).toBe(64);
    h.options.showEdges = false;
    h.update();
    expect(h.object.getObjectByName('lattice-edges')!.visible).toBe(false);
    expect(h.object.getObjectByName('lattice-points')!.visible).toBe(true);
  });

  it('rejects a lattice whose arrays do not match its degree', () => {
    const c = view(4);
    const bad = lattice(0, [2, 2, 2], [1, 1, 1]);
    c.lattices.push({ ...bad, volume: { ...bad.volume, degree: [3, 2, 2] } });
    expect(() => new LatticeHelper(c)).toThrow(/lattices\[0\]/);
  });
});
