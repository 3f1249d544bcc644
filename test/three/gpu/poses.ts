// Poses for the GPU tests (shared by the Node tests and the browser page).
import type { Character } from '../../../src/core/character/character.ts';

/**
 * The first two limbs (the arms) sent beyond their rest reach (limb 0: 1.7 x
 * its rest reach, limb 1: 1.5 x, to the sides and forward), then `frames`
 * frames of 1/60 s: the elastic segments stretch toward maxStretch while
 * the springs still move (40 frames: mid-motion), jiggle lattices (the
 * built-in neck) move with the body's lean. Deterministic.
 */
export function stretchPose(ch: Character, frames = 40): void {
  const dirs = [[0.8, 0.1, 0.6, 1.7], [-0.9, 0.3, 0.4, 1.5]];
  for (let i = 0; i < Math.min(2, ch.limbs.length); i++) {
    const r = ch.chainRoot([0, 0, 0], i), R = ch.restReach(i), [x, y, z, k] = dirs[i];
    ch.reach(i, [r[0] + k * R * x, r[1] + k * R * y, r[2] + k * R * z]);
  }
  for (let i = 0; i < frames; i++) ch.update(1 / 60);
}

/**
 * The left arm (limb 'arm.L') sent across and into the body (its rest hand
 * moved by (-0.5, 0.1, -0.1) m), then 14 frames of 1/60 s: on the built-in
 * character with `colliders: 'auto'` the forearm then presses into the torso
 * and the colliders' final push moves its vertices (depthBefore 1.1 cm
 * after the merge of s4-ccd; 1.3 cm before it at 12 frames).
 * Deterministic.
 */
export function pushPose(ch: Character, frames = 14): number {
  const limb = ch.limbs.findIndex((l) => l.name === 'arm.L');
  const hand = ch.handPosition(new Float64Array(3), limb);
  ch.reach(limb, [hand[0] - 0.5, hand[1] + 0.1, hand[2] - 0.1]);
  for (let i = 0; i < frames; i++) ch.update(1 / 60);
  return limb;
}
