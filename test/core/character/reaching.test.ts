// Issue 12: which limb reaches (arms by default, a leg near the floor, the
// neck at face height, or a forced role), two hands on a large object, and
// grab-and-carry: the hand stays on the carried object along a timed path.
import { describe, expect, it } from 'vitest';
import { BUILTIN_RIG, createBuiltinCharacter } from '../../../src/core/builtin/index.ts';
import { Character } from '../../../src/core/character/index.ts';
import { chooseLimb, limbRole, twoHandGrip } from '../../../src/core/character/reaching.ts';
import { carryPointAt, runScenario, validateCarryPath } from '../../../src/core/character/scenario.ts';
import { vec3 } from '../../../src/core/math/index.ts';
import { autoRig } from '../../../src/core/rig/autorig.ts';

const model = createBuiltinCharacter();
const full = autoRig(model, { legs: true, neck: true }).rig;

describe('limb roles and choice', () => {
  it('names the roles the rig and the auto-rigger write', () => {
    expect(['arm.L', 'arm.R', 'leg.L', 'neck', 'tail', 'limb'].map(limbRole)).toEqual(['arm', 'arm', 'leg', 'neck', 'tail', 'other']);
  });

  it('arms by default, the nearer arm to each side; a leg below the knee; the neck above its root', () => {
    const ch = new Character(model, full);
    const names = ch.limbs.map((l) => l.name);
    expect(names.some((n) => limbRole(n) === 'leg')).toBe(true);
    expect(names.some((n) => limbRole(n) === 'neck')).toBe(true);
    const pick = (t: number[], prefer?: 'leg' | 'arm') => ch.limbs[chooseLimb(ch, t, prefer ? { prefer } : {})].name;
    // the built-in character: +X is its left, 1.6 m tall, shoulders at 1.10 m, knees 0.38 m, head joint 1.26 m
    expect(pick([0.7, 1.2, 0.3])).toBe('arm.L');
    expect(pick([-0.7, 1.2, 0.3])).toBe('arm.R');
    expect(limbRole(pick([0.15, 0.1, 0.4]))).toBe('leg');
    expect(pick([0.15, 0.1, 0.4])).toMatch(/L$/);
    expect(limbRole(pick([0, 1.45, 0.3]))).toBe('neck');
    expect(limbRole(pick([0.9, 1.45, 0.3]))).toBe('arm'); // face height, but out of the head's reach
    // forced: an arm for the object on the floor
    expect(limbRole(pick([0.15, 0.1, 0.4], 'arm'))).toBe('arm');
    expect(() => chooseLimb(ch, [0, 1, 0], { prefer: 'wing' as never })).toThrow(/limbChoice\.prefer/);
  });

  it('a rig with arms only: the arms reach for everything (no leg, no neck)', () => {
    const ch = new Character(model, BUILTIN_RIG);
    for (const t of [[0.15, 0.1, 0.4], [0, 1.62, 0.35], [0.5, 1, 0.5]]) expect(limbRole(ch.limbs[chooseLimb(ch, t)].name)).toBe('arm');
  });
});

describe('two hands', () => {
  it('each hand to its side of a large object, both reach it, stretching as needed', () => {
    const ch = new Character(model, BUILTIN_RIG);
    const center = [0, 1.15, 0.75], half = 0.18;
    const grip = twoHandGrip(ch, center, half)!;
    expect(ch.limbs[grip.limbs[0]].name).toBe('arm.L');
    expect(ch.limbs[grip.limbs[1]].name).toBe('arm.R');
    expect(grip.targets[0][0]).toBeCloseTo(half, 9); // left hand on +X
    expect(grip.targets[1][0]).toBeCloseTo(-half, 9);
    grip.limbs.forEach((l, k) => ch.reach(l, grip.targets[k]));
    for (let i = 0; i < 180; i++) ch.update(1 / 60);
    grip.limbs.forEach((l, k) => {
      const hand = ch.handPosition(new Float64Array(3), l);
      expect(vec3.distance(hand, grip.targets[k])).toBeLessThan(0.02 * ch.restReach(l));
      expect(ch.limbs[l].stretch).toBeGreaterThan(1.1); // 0.75 m in front is past plain reach
    });
    expect(twoHandGrip(new Character(model, { ...BUILTIN_RIG, limbs: BUILTIN_RIG.limbs.slice(0, 1) }), center, half)).toBeNull();
  });
});

describe('grab and carry', () => {
  it('the path is linear between its timed points and held at both ends', () => {
    const path = [{ time: 1, target: [0, 0, 0] as [number, number, number] }, { time: 3, target: [2, 4, 6] as [number, number, number] }];
    const out: [number, number, number] = [0, 0, 0];
    expect(carryPointAt(out, path, 0)).toEqual([0, 0, 0]);
    expect(carryPointAt(out, path, 2)).toEqual([1, 2, 3]);
    expect(carryPointAt(out, path, 9)).toEqual([2, 4, 6]);
    expect(() => validateCarryPath([{ time: 1, target: [0, 0, 0] }, { time: 0.5, target: [0, 0, 0] }], 'p')).toThrow(/p\[1\]\.time: expected times in ascending order/);
    expect(() => validateCarryPath([{ time: 0, target: [0, NaN, 0] }], 'p')).toThrow(/p\[0\]\.target/);
    expect(() => validateCarryPath([], 'p')).toThrow(/at least one point/);
  });

  it('the hand reaches the object, carries it along the path within 2 cm, and springs back after release', () => {
    const ch = new Character(model, BUILTIN_RIG);
    const start: [number, number, number] = [0.75, 1.1, 0.35];
    // a smooth drag (eased, sampled every 0.1 s like pointer events), out to
    // where the arm must stretch further, then back in front: 2.4 s, peak 0.3 m/s
    const far: [number, number, number] = [0.85, 1.3, 0.5], back: [number, number, number] = [0.55, 1.0, 0.6];
    const path: { time: number; target: [number, number, number] }[] = [];
    for (let k = 0; k <= 24; k++) {
      const s = k / 12, leg = s <= 1 ? [start, far] : [far, back], f = (1 - Math.cos(Math.PI * (s <= 1 ? s : s - 1))) / 2;
      path.push({ time: 1 + 0.1 * k, target: [0, 1, 2].map((a) => leg[0][a] + f * (leg[1][a] - leg[0][a])) as [number, number, number] });
    }
    const { frames, summary } = runScenario(ch, { limb: null, target: start, path, hold: 4, duration: 6, fps: 60 });
    expect(summary.limb).toBe('arm.L');
    expect(summary.carryDistance).not.toBeNull();
    // 2 cm on the 1.6 m character (the bound, scaled by height / 1.8 m)
    expect(summary.carryDistance!).toBeLessThan(0.02 * (1.6 / 1.8));
    // the object really moved with the hand: at the end of the hold it is at the last point
    const held = frames[Math.round(4 * 60)];
    expect(vec3.distance(held.target!, back)).toBeLessThan(1e-12);
    expect(vec3.distance(held.hand, back)).toBeLessThan(0.02);
    expect(Math.max(...frames.map((f) => Math.max(...f.stretch)))).toBeGreaterThan(1.1);
    expect(frames[frames.length - 1].target).toBeNull();
  });

  it('without a path the summary has no carry figure', () => {
    const ch = new Character(model, BUILTIN_RIG);
    expect(runScenario(ch, { limb: null, target: [0.6, 1.1, 0.3], hold: 1, duration: 1.5, fps: 60 }).summary.carryDistance).toBeNull();
  });
});
