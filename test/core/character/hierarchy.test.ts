// Paper section 3 and 3.1 on a hand-made arm: lattices follow their bones,
// stretching the forearm translates everything below it, nothing else moves,
// the seam stays closed, and unselected vertices inside a box stay untouched.
import { describe, expect, it } from 'vitest';
import { Character } from '../../../src/core/character/index.ts';
import { quat } from '../../../src/core/math/index.ts';
import type { RigDesc } from '../../../src/core/rig/types.ts';
import { makeArmModel, meshVolume } from '../../helpers/arm-model.ts';

const lattice = (bone: string) => ({ bone, degree: [3, 2, 2] as [number, number, number], padding: 0.08, selection: { mode: 'weights' as const, threshold: 0.05, includeDescendants: false } });
const rig: RigDesc = { limbs: [{ name: 'arm', chain: ['upper', 'fore', 'hand'], elastic: ['fore'] }], lattices: [lattice('fore'), lattice('hand')] };

function setStretch(ch: Character, bone: string, lambda: number, exponent = 0) {
  const lat = ch.lattices.find((l) => l.boneName === bone)!;
  lat.setStretchTarget(lambda, exponent);
  lat.snapToTargets();
  ch.refresh();
}

describe('hierarchy of deformations', () => {
  it('stretching the forearm by 0.2 m moves the hand, its vertices and its lattice by exactly 0.2 m along the forearm', () => {
    const model = makeArmModel();
    const ch = new Character(model, rig);
    const rest = Float32Array.from(ch.positions);
    const handBone = ch.skeleton.boneIndex('hand');
    const handLatticeBefore = Float64Array.from(ch.skeleton.world.subarray(handBone * 16, handBone * 16 + 16));
    setStretch(ch, 'fore', 1 + 0.2 / model.lengths.fore);
    // hand vertices: translated by (0.2, 0, 0), the forearm direction
    const [h0, h1] = model.parts.hand;
    for (let v = h0; v < h1; v++) {
      expect(ch.positions[v * 3] - rest[v * 3]).toBeCloseTo(0.2, 6);
      expect(ch.positions[v * 3 + 1] - rest[v * 3 + 1]).toBeCloseTo(0, 6);
      expect(ch.positions[v * 3 + 2] - rest[v * 3 + 2]).toBeCloseTo(0, 6);
    }
    // the hand's lattice rides on the hand bone: its frame moved by the same 0.2 m, not rotated
    const after = ch.skeleton.world.subarray(handBone * 16, handBone * 16 + 16);
    for (let i = 0; i < 12; i++) expect(after[i]).toBeCloseTo(handLatticeBefore[i], 12);
    // (control points are packed as float32: exact to ~1e-8 m)
    expect(after[12] - handLatticeBefore[12]).toBeCloseTo(0.2, 7);
    // the upper arm and the body are untouched
    for (const part of ['upper', 'body'] as const) {
      const [a, b] = model.parts[part];
      for (let i = a * 3; i < b * 3; i++) expect(ch.positions[i]).toBe(rest[i]);
    }
    // forearm: stretched along x only, by the stretch map (its far ring at +0.2)
    const [f0, f1] = model.parts.fore;
    for (let v = f0; v < f1; v++) {
      const x = rest[v * 3] - 0.5; // from the elbow
      expect(ch.positions[v * 3] - 0.5).toBeCloseTo(x * (1 + 0.2 / 0.3), 5);
    }
  });

  it('leaves no gap at the wrist: coincident forearm and hand vertices stay within 1e-6, with squash on', () => {
    const model = makeArmModel();
    const ch = new Character(model, rig);
    setStretch(ch, 'fore', 1.8, -0.5);
    const [f0, f1] = model.parts.fore, [h0, h1] = model.parts.hand;
    const rest = model.mesh.positions;
    let pairs = 0;
    for (let a = f0; a < f1; a++) for (let b = h0; b < h1; b++) {
      if (Math.hypot(rest[a * 3] - rest[b * 3], rest[a * 3 + 1] - rest[b * 3 + 1], rest[a * 3 + 2] - rest[b * 3 + 2]) < 1e-7) {
        pairs++;
        const d = Math.hypot(ch.positions[a * 3] - ch.positions[b * 3], ch.positions[a * 3 + 1] - ch.positions[b * 3 + 1], ch.positions[a * 3 + 2] - ch.positions[b * 3 + 2]);
        expect(d).toBeLessThan(1e-6);
      }
    }
    expect(pairs).toBeGreaterThanOrEqual(16);
  });

  it('lattices follow their bone: a rotated elbow with a stretch equals the rotated stretched arm', () => {
    const model = makeArmModel();
    const a = new Character(model, rig), b = new Character(model, rig);
    setStretch(a, 'fore', 1.5);
    // rotate the forearm 60 degrees about z at the elbow
    const fore = b.skeleton.boneIndex('fore');
    quat.setAxisAngle(b.skeleton.localRotations.subarray(fore * 4, fore * 4 + 4), [0, 0, 1], Math.PI / 3);
    setStretch(b, 'fore', 1.5);
    const c = Math.cos(Math.PI / 3), s = Math.sin(Math.PI / 3);
    const [f0, h1] = [model.parts.fore[0], model.parts.hand[1]];
    for (let v = f0; v < h1; v++) {
      const x = a.positions[v * 3] - 0.5, y = a.positions[v * 3 + 1] - 1.4, z = a.positions[v * 3 + 2];
      expect(b.positions[v * 3] - 0.5).toBeCloseTo(c * x - s * y, 5);
      expect(b.positions[v * 3 + 1] - 1.4).toBeCloseTo(s * x + c * y, 5);
      expect(b.positions[v * 3 + 2]).toBeCloseTo(z, 5);
    }
  });

  it('vertices that are not selected are never deformed, even inside the lattice box (paper figure 2)', () => {
    const model = makeArmModel({ pocket: true });
    const ch = new Character(model, rig);
    const lat = ch.lattices.find((l) => l.boneName === 'fore')!;
    const [p0, p1] = model.parts.pocket;
    expect(p1 - p0).toBeGreaterThan(0);
    // the pocket is inside the box
    const { origin, axes, size } = lat.volume;
    let inside = 0;
    for (let v = p0; v < p1; v++) {
      const p = [model.mesh.positions[v * 3] - 0.5 - origin[0], model.mesh.positions[v * 3 + 1] - 1.4 - origin[1], model.mesh.positions[v * 3 + 2] - origin[2]];
      const loc = [0, 1, 2].map((k) => (p[0] * axes[k * 3] + p[1] * axes[k * 3 + 1] + p[2] * axes[k * 3 + 2]) / size[k]);
      if (loc.every((x) => x >= 0 && x <= 1)) inside++;
    }
    expect(inside).toBe(p1 - p0);
    const rest = Float32Array.from(ch.positions);
    setStretch(ch, 'fore', 2, -0.5);
    for (let i = p0 * 3; i < p1 * 3; i++) expect(ch.positions[i]).toBe(rest[i]);
    // while the forearm itself did move
    expect(ch.positions[(model.parts.fore[1] - 1) * 3]).not.toBe(rest[(model.parts.fore[1] - 1) * 3]);
  });

  it('squash and stretch keeps the volume of a closed segment within 5% at stretch 2', () => {
    const model = makeArmModel({ rings: 24, around: 32 });
    const ch = new Character(model, rig);
    // triangles of the forearm tube: they index only forearm vertices
    const [f0, f1] = model.parts.fore;
    const tris: number[] = [];
    const idx = model.mesh.indices;
    for (let t = 0; t < idx.length / 3; t++) if (idx[t * 3] >= f0 && idx[t * 3] < f1) tris.push(idx[t * 3], idx[t * 3 + 1], idx[t * 3 + 2]);
    const v0 = meshVolume(ch.positions, tris);
    setStretch(ch, 'fore', 2, -0.5);
    const v2 = meshVolume(ch.positions, tris);
    expect(Math.abs(v2 / v0 - 1)).toBeLessThan(0.05);
    // and without volume preservation it doubles
    setStretch(ch, 'fore', 2, 0);
    expect(meshVolume(ch.positions, tris) / v0).toBeCloseTo(2, 2);
  });
});

describe('a limb whose effector bone is itself elastic', () => {
  it('carries its effector point with the stretch, so the limb can still reach', () => {
    const model = makeArmModel();
    const oneBone: RigDesc = { limbs: [{ name: 'fore', chain: ['upper', 'fore'], elastic: ['fore'], effectorOffset: [0.3, 0, 0] }], lattices: [lattice('fore')] };
    const ch = new Character(model, oneBone);
    // straight out along the arm, 0.2 m beyond the forearm's tip: only stretching gets there
    const target = [0.2 + 0.3 + 0.3 + 0.2, 1.4, 0];
    ch.reach(0, target);
    for (let i = 0; i < 240; i++) ch.update(1 / 60);
    const hand = ch.handPosition(new Float64Array(3), 0);
    expect(Math.hypot(hand[0] - target[0], hand[1] - target[1], hand[2] - target[2])).toBeLessThan(0.01);
    expect(ch.limbs[0].stretch).toBeGreaterThan(1.6);
  });
});
