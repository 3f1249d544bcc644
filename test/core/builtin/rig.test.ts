// The built-in character's default rig and joint limits, checked against its
// skeleton and mesh.
import { describe, expect, it } from 'vitest';
import * as quat from '../../../src/core/math/quat.ts';
import * as mat4 from '../../../src/core/math/mat4.ts';
import { LATTICE_RIG_DEFAULTS } from '../../../src/core/rig/types.ts';
import { BUILTIN_LIMITS, BUILTIN_RIG, createBuiltinCharacter, createBuiltinRig } from '../../../src/core/builtin/index.ts';
import { boneSegment, dot, len, point, restWorld, sub, weightOf, type V } from './helpers.ts';

const model = createBuiltinCharacter();
const sk = model.skeleton;
const world = restWorld(sk);
const bone = (name: string) => sk.names.indexOf(name);

function descendants(b: number): number[] {
  const out = [b];
  for (let i = b + 1; i < sk.parents.length; i++) if (out.includes(sk.parents[i])) out.push(i);
  return out;
}

describe('builtin rig', () => {
  it('has two arm limbs from the spine to the hand, each parent of the next, forearm elastic', () => {
    expect(BUILTIN_RIG.limbs.map((l) => l.name)).toEqual(['arm.L', 'arm.R']);
    for (const limb of BUILTIN_RIG.limbs) {
      const side = limb.name.slice(-1);
      expect(limb.chain).toEqual(['spine', 'chest', `shoulder.${side}`, `upperarm.${side}`, `forearm.${side}`, `hand.${side}`]);
      for (let k = 1; k < limb.chain.length; k++) expect(sk.parents[bone(limb.chain[k])]).toBe(bone(limb.chain[k - 1]));
      expect(limb.elastic).toEqual([`forearm.${side}`]);
    }
  });

  it('puts the effector at the middle of the hand', () => {
    for (const limb of BUILTIN_RIG.limbs) {
      const hand = limb.chain[limb.chain.length - 1];
      const { head, tail } = boneSegment(model, world, hand);
      const e = point(world[bone(hand)], limb.effectorOffset as V);
      const mid: V = [(head[0] + tail[0]) / 2, (head[1] + tail[1]) / 2, (head[2] + tail[2]) / 2];
      expect(len(sub(e, mid))).toBeLessThan(1e-12);
    }
  });

  it('has three lattices (both forearms, the neck) with the default lattice settings', () => {
    expect(BUILTIN_RIG.lattices.map((l) => l.bone)).toEqual(['forearm.L', 'forearm.R', 'neck']);
    for (const l of BUILTIN_RIG.lattices) {
      expect(sk.names).toContain(l.bone);
      expect(l.degree).toEqual(LATTICE_RIG_DEFAULTS.degree);
      expect(l.padding).toBe(LATTICE_RIG_DEFAULTS.padding);
      expect(l.selection).toEqual({ ...LATTICE_RIG_DEFAULTS.selection, includeDescendants: l.bone === 'neck' });
    }
    // every elastic bone has a lattice; the neck is not elastic (it only jiggles)
    const elastic = BUILTIN_RIG.limbs.flatMap((l) => l.elastic);
    for (const e of elastic) expect(BUILTIN_RIG.lattices.some((l) => l.bone === e)).toBe(true);
    expect(elastic).not.toContain('neck');
  });

  it('selects lattice vertex sets of useful size, the neck one carrying the head', () => {
    const nv = model.mesh.positions.length / 3;
    const select = (l: (typeof BUILTIN_RIG.lattices)[number], threshold: number) => {
      if (l.selection.mode !== 'weights') throw new Error('expected weights');
      const bones = l.selection.includeDescendants ? descendants(bone(l.bone)) : [bone(l.bone)];
      const out: number[] = [];
      for (let v = 0; v < nv; v++) { const w = weightOf(model, v, bones); if (w > 0 && w >= threshold) out.push(v); }
      return out;
    };
    for (const threshold of [0.5, LATTICE_RIG_DEFAULTS.selection.mode === 'weights' ? LATTICE_RIG_DEFAULTS.selection.threshold : 0.5]) {
      const counts = BUILTIN_RIG.lattices.map((l) => select(l, threshold).length);
      expect(counts[0]).toBe(counts[1]); // symmetric
      expect(counts[0]).toBeGreaterThanOrEqual(400);
      expect(counts[2]).toBeGreaterThanOrEqual(250);
    }
    // the neck lattice includes the head (its descendant): the top of the head is in it
    const neck = BUILTIN_RIG.lattices[2];
    let top = 0;
    for (let v = 1; v < nv; v++) if (model.mesh.positions[3 * v + 1] > model.mesh.positions[3 * top + 1]) top = v;
    expect(select(neck, 0.5)).toContain(top);
  });

  it('carries the joint limits', () => {
    expect(BUILTIN_RIG.limits).toEqual(BUILTIN_LIMITS);
  });

  it('is frozen, and createBuiltinRig returns an equal mutable copy', () => {
    expect(Object.isFrozen(BUILTIN_RIG)).toBe(true);
    expect(Object.isFrozen(BUILTIN_RIG.lattices[0].degree)).toBe(true);
    const a = createBuiltinRig(), b = createBuiltinRig();
    expect(a).toEqual(BUILTIN_RIG);
    a.lattices[0].degree[0] = 5;
    expect(b.lattices[0].degree[0]).toBe(LATTICE_RIG_DEFAULTS.degree[0]);
    expect(BUILTIN_RIG.lattices[0].degree[0]).toBe(LATTICE_RIG_DEFAULTS.degree[0]);
  });
});

describe('builtin joint limits', () => {
  it('limit only chain bones, with sane ranges', () => {
    const chainBones = new Set(BUILTIN_RIG.limbs.flatMap((l) => l.chain));
    for (const [name, lim] of Object.entries(BUILTIN_LIMITS)) {
      expect(chainBones.has(name), name).toBe(true);
      if (lim.kind === 'cone') {
        expect(lim.maxAngle).toBeGreaterThan(0);
        expect(lim.maxAngle).toBeLessThanOrEqual(Math.PI);
      } else {
        expect(len(lim.axis as V)).toBeCloseTo(1, 12);
        expect(lim.min).toBeLessThan(lim.max);
      }
    }
    for (const b of chainBones) expect(BUILTIN_LIMITS[b], b).toBeDefined();
    expect(BUILTIN_LIMITS['upperarm.L'].kind === 'cone' && BUILTIN_LIMITS['upperarm.L'].maxAngle).toBeGreaterThan(
      BUILTIN_LIMITS['shoulder.L'].kind === 'cone' ? BUILTIN_LIMITS['shoulder.L'].maxAngle : Infinity,
    );
  });

  it('bends the elbow hinge forward, 0..150 degrees, about an axis perpendicular to the forearm', () => {
    for (const side of ['L', 'R']) {
      const lim = BUILTIN_LIMITS[`forearm.${side}`];
      expect(lim.kind).toBe('hinge');
      if (lim.kind !== 'hinge') continue;
      expect(lim.min).toBe(0);
      expect(lim.max).toBeCloseTo((150 * Math.PI) / 180, 12);
      const fi = bone(`forearm.${side}`);
      // the forearm's rest local rotation is the identity: the axis means the same in the upper arm's frame
      const q = sk.restRotations.subarray(4 * fi, 4 * fi + 4);
      expect(quat.angle(q)).toBeLessThan(1e-9);
      // perpendicular to the bone (local +Y)
      expect(Math.abs(lim.axis[1])).toBeLessThan(1e-12);
      // rotating the forearm by +90 degrees about the axis swings the wrist to the front (+Z), and keeps it level
      const rot = quat.setAxisAngle(quat.create(), lim.axis, Math.PI / 2);
      const local = mat4.fromRotationTranslationScale(mat4.create(), quat.multiply(quat.create(), q, rot), sk.restTranslations.subarray(3 * fi, 3 * fi + 3), [1, 1, 1]);
      const w = mat4.multiply(mat4.create(), world[sk.parents[fi]], local);
      const t = sk.tails!;
      const wrist = point(w, [0, t[3 * fi + 1], 0]);
      const elbow = point(w, [0, 0, 0]);
      const d = sub(wrist, elbow);
      expect(d[2] / len(d)).toBeGreaterThan(0.99);
      // the rest wrist, for comparison, is level with the elbow in z
      const rest = boneSegment(model, world, `forearm.${side}`);
      expect(Math.abs(rest.tail[2] - rest.head[2])).toBeLessThan(1e-12);
      expect(dot(d, sub(rest.tail, rest.head))).toBeCloseTo(0, 12);
    }
  });
});
