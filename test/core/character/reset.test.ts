// Character.reset(): the limbs, lattices and springs go back to the state a new character starts in, so a
// scenario run after a reset gives a new character's frames and summary, bit for bit. Checked after a reach
// with the other limb (the shared spine and the other lattice's springs disturbed), with the default options
// and with gravity (forces on the springs), on the built-in character and, where present, on
// shared models (BrainStem's effector offset is what a reset that only re-snapped the springs missed).
// Before this test, a reset left the inertial shift in the spring targets, the springs' last step size and
// cached energy, the tail offsets and the effector points of the last frame: 0 of 66 such scenarios equal.
import { describe, expect, it } from 'vitest';
import { BUILTIN_RIG, createBuiltinCharacter } from '../../../src/core/builtin/index.ts';
import { Character, type CharacterOptions } from '../../../src/core/character/index.ts';
import { runScenario, type ScenarioOptions } from '../../../src/core/character/scenario.ts';
import type { CharacterModel } from '../../../src/core/model.ts';
import { autoRig } from '../../../src/core/rig/autorig.ts';
import type { RigDesc } from '../../../src/core/rig/types.ts';
import { loadGltf } from '../../../src/io/gltf.ts';
import { HAVE_MODELS, modelPath } from '../../io/models.ts';

function scenario(c: Character, limb: number, far: number): ScenarioOptions {
  const h = c.handPosition([0, 0, 0], limb), R = c.restReach(limb);
  return { limb: c.limbs[limb].name, target: [h[0] + far * R, h[1] + 0.2 * far * R, h[2] + 0.5 * R], hold: 1, duration: 1.5, fps: 30 };
}

async function cases(): Promise<[string, CharacterModel, RigDesc][]> {
  const out: [string, CharacterModel, RigDesc][] = [['built-in', createBuiltinCharacter(), BUILTIN_RIG]];
  if (HAVE_MODELS) for (const f of ['BrainStem.glb', 'CesiumMan.glb']) { const { model } = await loadGltf(modelPath(f)); out.push([f, model, autoRig(model).rig]); }
  return out;
}

describe('Character.reset()', () => {
  // (not wind: its gusts follow simTime, which a reset does not rewind)
  const options: [string, Partial<CharacterOptions>][] = [['default options', {}], ['gravity', { gravity: [0, -9.81, 0] }]];
  it.each(options)('a scenario after a reach and a reset is a new character\'s, bit for bit (%s)', async (_name, opts) => {
    let checked = 0;
    for (const [name, model, rig] of await cases()) {
      const used = new Character(model, rig, opts);
      if (used.limbs.length < 2) continue;
      for (const [first, then] of [[0, 1], [1, 0]]) {
        runScenario(used, { ...scenario(used, first, 0.4), hold: 1.5 }); // the other limb reaches first, still stretched at the end
        used.reset();
        const sc = scenario(used, then, 0.4);
        const fresh = runScenario(new Character(model, rig, opts), sc), after = runScenario(used, sc);
        expect(after.frames, `${name}: limb ${then} after limb ${first}`).toEqual(fresh.frames);
        expect(after.summary, `${name}: limb ${then} after limb ${first}`).toEqual(fresh.summary);
        checked++;
        used.reset();
      }
    }
    expect(checked).toBeGreaterThanOrEqual(2);
  });
});
