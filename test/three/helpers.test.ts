import { describe, expect, it } from 'vitest';
import * as THREE from 'three';
import { BoneHelper } from '../../src/three/skeleton-helper.ts';
import { TargetHelper } from '../../src/three/target-helper.ts';
import { LatticePack } from '../../src/three/lattice-pack.ts';
import { latticeIndex } from '../../src/three/lattice-layout.ts';
import { lattice } from './synthetic.ts';

describe('BoneHelper', () => {
  it("puts a joint at each bone's world translation and a line to its parent", () => {
    const world = new Float64Array(16 * 3);
    const parents = new Int32Array([-1, 0, 1]);
    const ms = [new THREE.Matrix4().makeTranslation(0, 1, 0), new THREE.Matrix4().makeRotationY(1).setPosition(0, 1.5, 0.2), new THREE.Matrix4().makeTranslation(0.3, 1.5, 0.2)];
    ms.forEach((m, b) => world.set(m.elements, 16 * b));
    const h = new BoneHelper({ world, parents });
    expect(Array.from(h.joints)).toEqual([0, 1, 0, 0, 1.5, 0.2, 0.3, 1.5, 0.2].map(Math.fround));
    expect(Array.from(h.pairs)).toEqual([1, 0, 2, 1]);
    world[16 * 2 + 12] = 0.7;
    h.update();
    expect(h.joints[6]).toBeCloseTo(0.7, 6);
    h.dispose();
  });
});

describe('TargetHelper', () => {
  it('shows a marker at each target and a line from the hand, hides it without one', () => {
    const limbs: { target: Float64Array | null }[] = [{ target: null }, { target: new Float64Array([1, 2, 3]) }];
    const hands = [[0.1, 0.2, 0.3], [0.5, 1, 0]];
    const src = {
      limbs,
      handPosition(out: Float64Array, limb: number) {
        out.set(hands[limb]);
        return out;
      },
    };
    const h = new TargetHelper(src);
    expect(h.markers[0].visible).toBe(false);
    expect(h.markers[1].visible).toBe(true);
    expect(h.markers[1].position.toArray()).toEqual([1, 2, 3]);
    expect(Array.from(h.linePositions.subarray(6, 12))).toEqual([0.5, 1, 0, 1, 2, 3]);
    expect(Array.from(h.linePositions.subarray(0, 6))).toEqual([0, 0, 0, 0, 0, 0]);
    limbs[1].target = null;
    h.update();
    expect(h.markers[1].visible).toBe(false);
    h.dispose();
  });
});

describe('LatticePack', () => {
  it('packs all control points as RGBA texels after a header, in the core order', () => {
    const a = lattice(2, [1, 1, 1], [1, 1, 1]);
    const b = lattice(5, [3, 2, 2], [0.3, 0.1, 0.2]);
    const pack = new LatticePack([a, b], 16);
    const L = 2;
    expect(pack.pointCount).toBe(8 + 36);
    expect(pack.height).toBe(Math.ceil((2 * L + 44) / 16));
    expect(pack.data.length).toBe(4 * 16 * pack.height);
    expect(Array.from(pack.data.subarray(0, 8))).toEqual([4, 1, 1, 1, 12, 3, 2, 2]);
    expect(Array.from(pack.data.subarray(8, 16))).toEqual([2, 8, 0, 0, 5, 36, 0, 0]);
    // Point (i, j, k) = (2, 1, 0) of lattice b.
    const p = latticeIndex(2, 1, 0, [3, 2, 2]);
    const t = 4 * (12 + p);
    expect(Array.from(pack.data.subarray(t, t + 4))).toEqual([Math.fround(0.2), Math.fround(0.05), 0, 1]);
    // update() follows the core's arrays.
    b.volume.controlPoints[3 * p + 2] = 9;
    const v = pack.texture.version;
    pack.update();
    expect(pack.data[t + 2]).toBe(9);
    expect(pack.texture.version).toBe(v + 1);
    expect(pack.texture.image.data).toBe(pack.data);
  });
});
