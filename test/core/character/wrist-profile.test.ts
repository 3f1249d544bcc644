// Issue 11: the squash and stretch profile is smooth where the stretched
// forearm meets the unstretched hand and upper arm. Measured from the output
// mesh only (test/helpers/wrist-profile.ts): the mean distance of each ring of
// arm vertices from the forearm's bone axis, stretched over rest, along the bone.
//
// - On a built-in character with dense forearm rings (100 rings, one per 1% of
//   the forearm), no two neighbouring rings differ by more than 3% of their
//   rest radius at stretch 1.5, 2 and 2.5: any step or crease would show as a
//   jump, while a smooth squash changes little over 1% of the length.
// - On meshes with coarse rings (the default built-in, CesiumMan,
//   RobotExpressive: 0.05 to 0.3 forearm lengths between rings) a smooth
//   squash may change more between two rings far apart; the bound is 3% plus
//   what the steepest admissible smooth profile changes over that distance
//   (a section squashed to at most 1 - MAX_SQUASH, fading out with zero slope
//   at both ends: slope <= 3.08 * MAX_SQUASH per forearm length).
// - Nowhere does a ring grow by more than 3% (no bell at the wrist).
// Before the fix (lattice evaluated at the hand-offset position, profile
// 1 - 4c tau(1-tau)) the built-in showed a 27% step at the wrist at 2.5 and
// CesiumMan's wrist a 2.03x bell; both fail these checks.
import { describe, expect, it } from 'vitest';
import { Character } from '../../../src/core/character/index.ts';
import { BUILTIN_RIG, createBuiltinCharacter } from '../../../src/core/builtin/index.ts';
import { MAX_SQUASH } from '../../../src/core/deformer/stretch.ts';
import { loadGltfCharacter } from '../../../src/io/load-character.ts';
import { HAVE_MODELS, modelPath } from '../../io/models.ts';
import { wristProfile, type RingProfile } from '../../helpers/wrist-profile.ts';

const STRETCHES = [1.5, 2, 2.5];
const SMOOTH_SLOPE = 3.08 * MAX_SQUASH;

function table(name: string, lambda: number, p: RingProfile): string {
  return `${name} stretch ${lambda}: ` + p.tau.map((t, i) => `${t.toFixed(2)}:${(p.deformed[i] / p.rest[i]).toFixed(3)}`).join(' ');
}

function check(name: string, ch: Character, bins: number, slope: number): void {
  for (let limb = 0; limb < Math.min(2, ch.limbs.length); limb++) {
    for (const lambda of STRETCHES) {
      const p = wristProfile(ch, limb, lambda, bins);
      if (limb === 0) console.log(table(name, lambda, p));
      expect(p.tau.length).toBeGreaterThanOrEqual(6);
      const k = p.deformed.map((d, i) => d / p.rest[i]);
      // it does squash (the middle of the forearm is thinner) ...
      expect(Math.min(...k)).toBeLessThan(0.95);
      for (let i = 0; i < k.length; i++) {
        // ... never bulges ...
        expect(k[i], `${name} limb ${limb} stretch ${lambda}: ring at tau ${p.tau[i].toFixed(2)} grew`).toBeLessThanOrEqual(1.03);
        if (i === 0) continue;
        // ... and has no step between neighbouring rings
        const allowed = 0.03 + slope * (p.tau[i] - p.tau[i - 1]);
        expect(Math.abs(k[i] - k[i - 1]), `${name} limb ${limb} stretch ${lambda}: jump between rings at tau ${p.tau[i - 1].toFixed(2)} and ${p.tau[i].toFixed(2)}`).toBeLessThanOrEqual(allowed);
      }
      // the unstretched hand keeps its section (rings well past the wrist, where the mesh has them)
      for (let i = 0; i < k.length; i++) if (p.tau[i] > 1.2) expect(Math.abs(k[i] - 1)).toBeLessThan(0.02);
    }
  }
}

describe('wrist profile: smooth squash and stretch where the lattice meets the hand and the upper arm', () => {
  it('built-in character with 100 forearm rings: no jump above 3% between neighbouring rings at 1.5, 2, 2.5', () => {
    check('built-in (100 rings)', new Character(createBuiltinCharacter({ forearmRings: 100 }), BUILTIN_RIG), 160, 0);
  });

  it('built-in character as shipped (20 forearm rings)', () => {
    check('built-in', new Character(createBuiltinCharacter(), BUILTIN_RIG), 32, SMOOTH_SLOPE);
  });

  for (const file of ['CesiumMan.glb', 'RobotExpressive.glb']) {
    it.skipIf(!HAVE_MODELS)(`${file}, auto-rigged: no step ring and no bell at the wrist`, async () => {
      const src = await loadGltfCharacter(modelPath(file), null);
      check(file, new Character(src.model, src.rig, {}, src.vertexLists), 32, SMOOTH_SLOPE);
    });
  }
});
