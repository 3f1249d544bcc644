// Placement of the demonstration objects (app/objects.ts), checked in Node:
// geometric invariants on synthetic arms, and, on the real built-in character
// and the core Character, that each object is what its kind says (reachable
// without stretching, only by stretching, or not at all).
import { describe, expect, it } from 'vitest';
import { placeObjects, type ArmReach } from '../../app/objects.ts';
import { armReach, findArms } from '../../app/arms.ts';
import { BUILTIN_RIG, createBuiltinCharacter } from '../../src/core/builtin/index.ts';
import { Character } from '../../src/core/character/index.ts';

const dist = (a: ArrayLike<number>, b: ArrayLike<number>) => Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);

function arm(limb: number, x: number, scale = 1): ArmReach {
  return { limb, root: [x * scale, 1.1 * scale, 0], restReach: 0.69 * scale, maxReach: 1.065 * scale, maxStretch: 2.5 };
}

describe('placeObjects', () => {
  it('places near objects inside the rest reach, stretch ones between rest and max, beyond ones past max', () => {
    for (const scale of [1, 0.01, 79]) {
      const arms = [arm(0, 0.04, scale), arm(1, -0.04, scale)];
      const specs = placeObjects(arms, 1.6 * scale, 0);
      expect(specs.length).toBeGreaterThanOrEqual(6);
      expect(specs.filter((s) => s.kind === 'near').length).toBeGreaterThanOrEqual(2);
      expect(specs.filter((s) => s.kind === 'stretch').length).toBeGreaterThanOrEqual(2);
      expect(specs.filter((s) => s.kind === 'beyond').length).toBeGreaterThanOrEqual(1);
      for (const s of specs) {
        const a = arms.find((x) => x.limb === s.limb)!;
        const d = dist(s.position, a.root);
        if (s.kind === 'near') expect(d).toBeLessThan(a.restReach);
        if (s.kind === 'stretch') {
          expect(d).toBeGreaterThan(a.restReach);
          expect(d).toBeLessThan(a.maxReach);
        }
        if (s.kind === 'beyond') expect(d).toBeGreaterThan(1.2 * a.maxReach);
        // Above the ground, in front of the character, on its arm's side.
        expect(s.position[1]).toBeGreaterThan(s.radius);
        expect(s.position[2]).toBeGreaterThan(0);
        expect(Math.sign(s.position[0])).toBe(Math.sign(a.root[0]));
        expect(s.radius).toBeCloseTo(0.045 * 1.6 * scale, 10);
      }
      expect(new Set(specs.map((s) => s.name)).size).toBe(specs.length);
    }
  });

  it('keeps stretch objects short of the maximum when maxStretch is small, and handles one arm or none', () => {
    const a: ArmReach = { ...arm(0, 0.04), maxStretch: 1.2, maxReach: 0.69 + 0.2 * 0.25 };
    for (const s of placeObjects([a], 1.6, 0)) {
      if (s.kind === 'stretch') expect(dist(s.position, a.root)).toBeLessThan(a.maxReach);
      expect(s.limb).toBe(0);
    }
    expect(placeObjects([], 1.6, 0)).toEqual([]);
  });
});

describe('placement on the built-in character (core Character)', () => {
  it('near objects are reached unstretched, stretch objects only by stretching (> 1.3), the beyond one never', () => {
    const probe = new Character(createBuiltinCharacter(), BUILTIN_RIG);
    const arms = findArms(probe);
    expect(arms.map((i) => probe.limbs[i].name)).toEqual(['arm.L', 'arm.R']);
    const specs = placeObjects(arms.map((l) => armReach(probe, l)), 1.6, 0);
    const hand = new Float64Array(3);
    for (const s of specs) {
      const c = new Character(createBuiltinCharacter(), BUILTIN_RIG);
      let reached = false;
      c.on('reached', (limb) => { if (limb === s.limb) reached = true; });
      c.reach(s.limb, s.position);
      for (let f = 0; f < 240; f++) c.update(1 / 60); // 4 s
      const d = dist(c.handPosition(hand, s.limb), s.position);
      const stretch = c.limbs[s.limb].stretch;
      const where = `${s.name} (${s.kind}): stretch ${stretch.toFixed(3)}, hand ${(d * 100).toFixed(2)} cm away`;
      if (s.kind === 'near') {
        expect(reached, where).toBe(true);
        expect(stretch, where).toBeLessThan(1.05);
        expect(d, where).toBeLessThan(0.02);
      } else if (s.kind === 'stretch') {
        expect(reached, where).toBe(true);
        expect(stretch, where).toBeGreaterThan(1.3);
        expect(stretch, where).toBeLessThan(0.98 * c.options.maxStretch);
        expect(d, where).toBeLessThan(0.02);
      } else {
        expect(reached, where).toBe(false);
        expect(stretch, where).toBeGreaterThan(0.98 * c.options.maxStretch);
        expect(d, where).toBeGreaterThan(0.1);
      }
    }
  });
});

describe('the large object (two hands)', () => {
  it('sits between the shoulders in front, and each hand at its side needs the planned stretch on the real character', async () => {
    const { largeObject, BALL_STRETCH } = await import('../../app/objects.ts');
    const { twoHandGrip } = await import('../../src/core/character/reaching.ts');
    const ch = new Character(createBuiltinCharacter(), BUILTIN_RIG);
    const arms = findArms(ch).map((l) => armReach(ch, l));
    const ball = largeObject(arms, 1.6, 0)!;
    expect(ball.large).toBe(true);
    expect(Math.abs(ball.position[0])).toBeLessThan(1e-9);
    expect(ball.position[2]).toBeGreaterThan(0.3);
    const grip = twoHandGrip(ch, ball.position, 0.8 * ball.radius)!;
    for (const k of [0, 1]) {
      const a = arms.find((x) => x.limb === grip.limbs[k])!;
      const d = dist(grip.targets[k], a.root);
      const elastic = (a.maxReach - a.restReach) / (a.maxStretch - 1);
      expect(1 + (d - a.restReach) / elastic).toBeCloseTo(BALL_STRETCH, 6);
    }
    expect(largeObject(arms.slice(0, 1), 1.6, 0)).toBeNull();
  });
});
