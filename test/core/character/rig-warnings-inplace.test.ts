// Review (s7-rev3) of Character.rigWarnings(_, inPlace) (s7-inspect2): the character that served as its own
// seam probe is claimed to be left as a new character stands. Truth: a new character of the same model, rig
// and options. Checked: the warnings equal the probe copy's; right after, positions, normals, the skeleton's
// world matrices, each lattice's control points and the hierarchy offsets equal bit for bit; then a scenario
// (a reach with a moving target, a poke, the release: springs, IK, offsets and the deform step's kept state in
// play) gives the same positions every frame; with the default options, with cpuDeform: false (inspect's), and with colliders and gravity.
import { describe, expect, it } from 'vitest';
import { BUILTIN_RIG, createBuiltinCharacter } from '../../../src/core/builtin/index.ts';
import { Character, type CharacterOptions } from '../../../src/core/character/index.ts';
import type { CharacterModel } from '../../../src/core/model.ts';
import { autoRig } from '../../../src/core/rig/autorig.ts';
import type { RigDesc } from '../../../src/core/rig/types.ts';
import { loadGltf } from '../../../src/io/gltf.ts';
import { HAVE_MODELS, modelPath } from '../../io/models.ts';

function same(a: ArrayLike<number>, b: ArrayLike<number>): boolean {
  if (a.length !== b.length) return false;
  for (let i = 0; i < a.length; i++) if (!Object.is(a[i], b[i])) return false;
  return true;
}

/** Fields of state compared right after rigWarnings(_, true); null where all equal. */
function diff(a: Character, b: Character): string | null {
  const out: string[] = [];
  if (!same(a.positions, b.positions)) out.push('positions');
  if (!same(a.normals, b.normals)) out.push('normals');
  if (!same(a.skeleton.world, b.skeleton.world)) out.push('skeleton.world');
  if (!same(a.skeleton.offsets, b.skeleton.offsets)) out.push('skeleton.offsets');
  // every typed array and number a lattice (springs, targets, stretch) and a limb hold, one level down too
  const walk = (x: object, y: object, path: string, depth: number) => {
    for (const k of Object.keys(x)) {
      if (/^(tmp|scratch)/i.test(k)) continue; // (scratch: no state)
      const u = (x as Record<string, unknown>)[k], v = (y as Record<string, unknown>)[k];
      if (ArrayBuffer.isView(u) && !(u instanceof DataView)) { if (!same(u as unknown as ArrayLike<number>, v as ArrayLike<number>)) out.push(`${path}.${k}`); }
      else if (typeof u === 'number' || typeof u === 'boolean') { if (!Object.is(u, v)) out.push(`${path}.${k} (${u} / ${v})`); }
      else if (depth > 0 && u !== null && typeof u === 'object' && !Array.isArray(u) && v !== null && typeof v === 'object' && k !== 'skeleton' && k !== 'mesh') walk(u, v as object, `${path}.${k}`, depth - 1);
    }
  };
  a.lattices.forEach((l, i) => walk(l, b.lattices[i], `lattices[${i}]`, 1));
  a.limbs.forEach((l, i) => walk(l, b.limbs[i], `limbs[${i}]`, 1));
  return out.length === 0 ? null : out.join(', ');
}

/** Frames (of 90) whose positions differ between a and b, through the same scenario. */
function scenario(a: Character, b: Character): number {
  let bad = 0;
  const limb = 0, h = a.handPosition([0, 0, 0], limb), R = a.restReach(limb);
  for (let f = 0; f < 90; f++) {
    for (const c of [a, b]) {
      if (f === 2) c.reach(limb, [h[0] + 0.9 * R, h[1] + 0.2 * R, h[2] + 0.5 * R]);
      if (f > 2 && f < 50) c.moveTarget(limb, [h[0] + (0.9 + 0.1 * Math.sin(f / 7)) * R, h[1] + 0.2 * R, h[2] + 0.5 * R]);
      if (f === 30) c.poke(c.handPosition([0, 0, 0], limb), [0, 0.2, 0]);
      if (f === 60) c.reach(limb, null);
      c.update(1 / 30);
    }
    if (!same(a.positions, b.positions) || !same(a.normals, b.normals) || !Object.is(a.penetration, b.penetration)) bad++;
  }
  return bad;
}

async function cases(): Promise<[string, CharacterModel, RigDesc][]> {
  const out: [string, CharacterModel, RigDesc][] = [['built-in', createBuiltinCharacter(), BUILTIN_RIG]];
  if (HAVE_MODELS) for (const f of ['CesiumMan.glb', 'BrainStem.glb']) { const { model } = await loadGltf(modelPath(f)); out.push([f, model, autoRig(model).rig]); }
  else console.log('rig-warnings-inplace: the shared models are absent (test/io/models.ts): the built-in character only');
  return out;
}

describe('rigWarnings(_, inPlace) leaves a new character (review)', async () => {
  const all = await cases();
  const opts: [string, Partial<CharacterOptions>][] = [['defaults', {}], ['cpuDeform: false', { cpuDeform: false }], ['colliders auto, gravity', { colliders: 'auto', gravity: [0, -9.8, 0] }]];
  for (const [name, model, rig] of all) {
    for (const [on, o] of opts) {
      it(`${name}, ${on}`, () => {
        const probed = new Character(model, rig, o), fresh = new Character(model, rig, o);
        const w = probed.rigWarnings(undefined, true);
        expect(w).toEqual(new Character(model, rig, o).rigWarnings());
        expect(diff(probed, fresh)).toBeNull();
        expect(scenario(probed, fresh)).toBe(0);
      });
    }
  }
});
