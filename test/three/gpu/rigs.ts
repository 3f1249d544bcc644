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

/**
 * Moves part of every vertex's weight into influence slots 4..7 (to the
 * joint of slot 0, and to the bones 3 and 5 of the skeleton at a small
 * weight), so that the 8-influence path (effdJoints1 / effdWeights1) is used.
 * Sums stay 1. Changes the model in place and returns it.
 */
export function spreadWeights<T extends { mesh: { joints: Uint16Array; weights: Float32Array } }>(model: T): T {
  const { joints, weights } = model.mesh;
  for (let v = 0; v < weights.length / 8; v++) {
    const o = 8 * v, w0 = weights[o];
    weights[o] = w0 * 0.5;
    joints[o + 4 + (v % 4)] = joints[o];
    weights[o + 4 + (v % 4)] = w0 * 0.4;
    joints[o + 4 + ((v + 1) % 4)] = v % 2 ? 3 : 5;
    weights[o + 4 + ((v + 1) % 4)] = w0 * 0.1;
  }
  return model;
}
