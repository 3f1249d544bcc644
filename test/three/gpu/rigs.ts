// Rigs of the built-in character for the GPU tests (shared by the Node tests and the browser page).
import { createBuiltinRig } from '../../../src/core/builtin/index.ts';
import type { RigDesc } from '../../../src/core/rig/types.ts';

/**
 * The built-in rig plus overlapping lattices on the left arm: the upper arm
 * is elastic too (its lattice meets the forearm's at the elbow), the hand and
 * the chest (with its descendants: the whole upper body) get jiggle
 * lattices. Vertices of the left forearm end up in up to four lattices.
 */
export function overlappingRig(): RigDesc {
  const rig = createBuiltinRig();
  rig.limbs[0].elastic = ['upperarm.L', 'forearm.L'];
  const base = rig.lattices[0];
  rig.lattices.unshift({ ...base, bone: 'chest', selection: { mode: 'weights', threshold: 0.05, includeDescendants: true } });
  rig.lattices.push({ ...base, bone: 'upperarm.L' }, { ...base, bone: 'hand.L' });
  return rig;
}
