// Issue 12: a vertex list that covers only part of a bone no longer fails
// silently (the box holds the bone segment, the hand is carried), and the rig
// checks warn about what will look wrong.
import { describe, expect, it } from 'vitest';
import { BUILTIN_RIG, createBuiltinCharacter } from '../../../src/core/builtin/index.ts';
import { Character } from '../../../src/core/character/index.ts';
import { vec3 } from '../../../src/core/math/index.ts';
import type { RigDesc } from '../../../src/core/rig/types.ts';

const model = createBuiltinCharacter();
const base = new Character(model, BUILTIN_RIG);
const forearm = base.lattices.find((l) => l.boneName === 'forearm.L')!;
/** The forearm's selected vertices in its elbow half (rest tau < 0.5). */
const elbowHalf = Array.from(forearm.selection.indices).filter((v) => forearm.vertexTau(v) < 0.5);

function withForearmList(vertices: number[]): RigDesc {
  return { ...BUILTIN_RIG, lattices: BUILTIN_RIG.lattices.map((l) => (l.bone === 'forearm.L' ? { ...l, selection: { mode: 'list' as const, vertices } } : l)) };
}

describe('a vertex list covering only the elbow half of the forearm', () => {
  it('still carries the hand to a target that needs a stretch', () => {
    expect(elbowHalf.length).toBeGreaterThan(50);
    expect(elbowHalf.length).toBeLessThan(forearm.selection.indices.length * 0.7);
    const ch = new Character(model, withForearmList(elbowHalf));
    const li = ch.limbs.findIndex((l) => l.name.endsWith('L'));
    const root = ch.chainRoot(new Float64Array(3), li);
    const target = [root[0] + 1.5 * ch.restReach(li), root[1], root[2] + 0.1];
    let reached = false;
    ch.on('reached', () => { reached = true; });
    ch.reach(li, target);
    for (let i = 0; i < 180; i++) ch.update(1 / 60);
    // Before the fix: planned 2.38, measured 1.000, hand 0.35 m short, never 'reached'.
    expect(ch.limbs[li].stretch).toBeGreaterThan(1.3);
    expect(Math.abs(ch.limbs[li].stretch - ch.limbs[li].stretchTarget)).toBeLessThan(0.01);
    expect(vec3.distance(ch.handPosition(new Float64Array(3), li), target)).toBeLessThan(0.02 * ch.restReach(li));
    expect(reached).toBe(true);
  });

  it('the box holds the bone tail, and the rig check says why and where the seam tears', () => {
    const ch = new Character(model, withForearmList(elbowHalf));
    const lat = ch.lattices.find((l) => l.boneName === 'forearm.L')!;
    expect(lat.boxExtendedToTail).toBe(true);
    const warnings = ch.rigWarnings();
    const i = ch.rig.lattices.findIndex((l) => l.bone === 'forearm.L');
    const codes = warnings.filter((w) => w.where.startsWith(`rig.lattices[${i}]`)).map((w) => w.code).sort();
    expect(codes).toEqual(['seam-cut', 'tail-outside-selection']);
    const seam = warnings.find((w) => w.code === 'seam-cut')!;
    expect(seam.message).toMatch(/forearm\.L/);
    // The list was cut at the middle of the bone: the worst edge is there, and
    // its ends separate by about half the extra length (the elbow half moves
    // by up to half of it, the rest of the forearm not at all).
    expect(Math.abs(lat.vertexTau(seam.vertex!) - 0.5)).toBeLessThan(0.1);
    expect(seam.gap!).toBeGreaterThan(0.3);
  });
});

describe('rig checks', () => {
  it('the built-in rig: no warning (the wrist band seam of issue 11 is closed)', () => {
    // The wrist ring (weighted part to the hand, part to the forearm) used to
    // reach the lattice already moved by its share of the hand's offset, past
    // the box end, and missed its share of the stretch: the step ring of issue
    // 11, which this check found as two seam cuts. BoneLattice.deform() now
    // takes that offset out before the lattice: the seam check, measuring the
    // deformed mesh, finds nothing.
    expect(base.rigWarnings()).toEqual([]);
  });

  it('degree 1 along an elastic bone with volume preservation: low-degree', () => {
    const ch = new Character(model, BUILTIN_RIG, { degree: [1, 2, 2] });
    const w = ch.rigWarnings().filter((x) => x.code === 'low-degree');
    expect(w.length).toBe(2); // both forearms; the neck jiggles, it does not stretch
    expect(new Character(model, BUILTIN_RIG, { degree: [1, 2, 2], volumePreservation: false }).rigWarnings().filter((x) => x.code === 'low-degree')).toEqual([]);
  });

  it('two limbs stretching one bone: shared-lattice', () => {
    const rig: RigDesc = { ...BUILTIN_RIG, limbs: [...BUILTIN_RIG.limbs, { ...BUILTIN_RIG.limbs[0], name: 'arm.L.copy' }] };
    const w = new Character(model, rig).rigWarnings().filter((x) => x.code === 'shared-lattice');
    expect(w.length).toBeGreaterThan(0);
    expect(w[0].where).toBe(`rig.limbs[${BUILTIN_RIG.limbs.length}].elastic`);
  });
});
