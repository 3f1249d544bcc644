/**
 * Which limbs are arms, and how far each reaches from its chain root (the shoulder):
 * measured on a Character in its rest pose (call before any reach), used to
 * place the objects (objects.ts) and to choose the nearer arm for a click.
 */
import type { Character } from 'elastic-ffd/core';
import type { ArmReach } from './objects.ts';

/** Limbs whose name says arm or hand (all limbs when none does), left (+X shoulder) first. */
export function findArms(character: Character): number[] {
  const all = character.limbs.map((_, i) => i);
  let arms = all.filter((i) => /arm|hand/i.test(character.limbs[i].name));
  if (arms.length === 0) arms = all;
  const x = new Map(arms.map((i) => [i, armReach(character, i).root[0]]));
  return arms.sort((a, b) => x.get(b)! - x.get(a)!);
}

/** Rest-pose reach of one limb from its chain root (Character.chainRoot / restReach / maxReach). */
export function armReach(character: Character, limb: number): ArmReach {
  const r = character.chainRoot([0, 0, 0], limb);
  return {
    limb,
    root: [r[0], r[1], r[2]],
    restReach: character.restReach(limb),
    maxReach: character.maxReach(limb),
    maxStretch: character.options.maxStretch,
  };
}
