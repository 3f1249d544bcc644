// Rig file fields of issue 10: per-lattice dynamics (frequency, dampingRatio,
// stiffnessProfile) and body colliders, checked like every rig field: the
// error names the file and the field path.
import { describe, expect, it } from 'vitest';
import { parseRig } from '../../../src/core/rig/rigfile.ts';

const names = ['hips', 'spine', 'chest', 'shoulder.L', 'upperarm.L', 'forearm.L', 'hand.L', 'neck', 'head'];
const parents = Int32Array.from([-1, 0, 1, 2, 3, 4, 5, 2, 7]);
const skeleton = { names, parents };
const arm = { name: 'arm.L', chain: ['shoulder.L', 'upperarm.L', 'forearm.L', 'hand.L'], elastic: ['forearm.L'] };

describe('rig: per-lattice dynamics', () => {
  it('are parsed and kept', () => {
    const rig = parseRig({ limbs: [arm], lattices: [{ bone: 'forearm.L', dynamics: { frequency: 3, dampingRatio: 0.2, stiffnessProfile: [1, 0.6, 0.3] } }] }, skeleton, 'rig.json');
    expect(rig.lattices[0].dynamics).toEqual({ frequency: 3, dampingRatio: 0.2, stiffnessProfile: [1, 0.6, 0.3] });
  });
  it('bad values name the field', () => {
    const bad: [unknown, RegExp][] = [
      [{ frequency: 0 }, /rig\.json: lattices\[0\]\.dynamics\.frequency/],
      [{ dampingRatio: -0.1 }, /lattices\[0\]\.dynamics\.dampingRatio/],
      [{ stiffnessProfile: [] }, /lattices\[0\]\.dynamics\.stiffnessProfile/],
      [{ stiffnessProfile: [1, -2] }, /lattices\[0\]\.dynamics\.stiffnessProfile\[1\]/],
      [{ stiffnessProfile: [1, 'x'] }, /lattices\[0\]\.dynamics\.stiffnessProfile\[1\]/],
      [{ stiffness: 1 }, /lattices\[0\]\.dynamics\.stiffness/],
      [[1], /lattices\[0\]\.dynamics/],
    ];
    for (const [dynamics, re] of bad) {
      expect(() => parseRig({ limbs: [arm], lattices: [{ bone: 'forearm.L', dynamics }] }, skeleton, 'rig.json')).toThrow(re);
    }
  });
});

describe('rig: colliders', () => {
  it('spheres and capsules are parsed (shape from the presence of a tail)', () => {
    const rig = parseRig({ limbs: [arm], colliders: [
      { bone: 'chest', offset: [0, 0.1, 0], radius: 0.12 },
      { bone: 'spine', shape: 'capsule', offset: [0, 0, 0], tail: [0, 0.2, 0], radius: 0.1 },
      { bone: 'head', radius: 0.1 },
    ] }, skeleton, 'rig.json');
    expect(rig.colliders).toEqual([
      { bone: 'chest', offset: [0, 0.1, 0], radius: 0.12 },
      { bone: 'spine', offset: [0, 0, 0], tail: [0, 0.2, 0], radius: 0.1 },
      { bone: 'head', offset: [0, 0, 0], radius: 0.1 },
    ]);
  });
  it('bad colliders name the field', () => {
    const bad: [unknown, RegExp][] = [
      [{ bone: 'chset', radius: 0.1 }, /colliders\[0\]\.bone.*did you mean 'chest'/],
      [{ bone: 'chest', radius: 0 }, /colliders\[0\]\.radius/],
      [{ bone: 'chest', radius: 0.1, offset: [0, 0] }, /colliders\[0\]\.offset/],
      [{ bone: 'chest', radius: 0.1, shape: 'capsule' }, /colliders\[0\]\.tail/],
      [{ bone: 'chest', radius: 0.1, shape: 'sphere', tail: [0, 1, 0] }, /colliders\[0\]\.tail/],
      [{ bone: 'chest', radius: 0.1, shape: 'box' }, /colliders\[0\]\.shape/],
      [{ bone: 'chest', radius: 0.1, size: 2 }, /colliders\[0\]\.size/],
    ];
    for (const [c, re] of bad) expect(() => parseRig({ limbs: [arm], colliders: [c] }, skeleton, 'rig.json')).toThrow(re);
    expect(() => parseRig({ limbs: [arm], colliders: {} }, skeleton, 'rig.json')).toThrow(/rig\.json: colliders/);
  });
});
