// The rig description file: defaults filled in, and every rule of
// docs/rig-format.md enforced with an error that names the field.
import { describe, expect, it } from 'vitest';
import { ElasticFFDError } from '../../../src/core/errors.ts';
import { parseRig, resolveBoneName, threeSanitizeName } from '../../../src/core/rig/rigfile.ts';
import { LATTICE_RIG_DEFAULTS } from '../../../src/core/rig/types.ts';

// hips > spine > chest > {shoulder.L > upperarm.L > forearm.L > hand.L, neck > head}
const names = ['hips', 'spine', 'chest', 'shoulder.L', 'upperarm.L', 'forearm.L', 'hand.L', 'neck', 'head'];
const parents = Int32Array.from([-1, 0, 1, 2, 3, 4, 5, 2, 7]);
const skeleton = { names, parents };

const arm = { name: 'arm.L', chain: ['spine', 'chest', 'shoulder.L', 'upperarm.L', 'forearm.L', 'hand.L'], elastic: ['forearm.L'] };

function error(fn: () => unknown): ElasticFFDError {
  try { fn(); } catch (e) { if (e instanceof ElasticFFDError) return e; throw e; }
  throw new Error('expected an ElasticFFDError');
}

describe('parseRig', () => {
  it('fills in the defaults: a lattice with LATTICE_RIG_DEFAULTS on each elastic bone', () => {
    const rig = parseRig({ limbs: [arm] }, skeleton, 'rig.json');
    expect(rig.limbs).toEqual([arm]);
    expect(rig.lattices).toEqual([{ bone: 'forearm.L', ...LATTICE_RIG_DEFAULTS }]);
    expect(rig.limits).toBeUndefined();
    expect(rig.dynamics).toBeUndefined();
  });

  it("defaults a limb's elastic bone to the one above its effector, and keeps given lattice fields", () => {
    const rig = parseRig({
      limbs: [{ name: 'arm.L', chain: ['upperarm.L', 'forearm.L', 'hand.L'] }],
      lattices: [{ bone: 'forearm.L', degree: [4, 3, 3], padding: 0.2 }, { bone: 'neck', selection: { mode: 'weights', includeDescendants: true } }],
      dynamics: { frequency: 3, dampingRatio: 0.4, integrator: 'exact', maxStretch: 2, volumeExponent: -0.5 },
      limits: { 'forearm.L': { kind: 'hinge', axis: [1, 0, 0], min: 0, max: 2.5 }, 'upperarm.L': { kind: 'cone', maxAngle: 1.2 } },
    }, skeleton, 'rig.json');
    expect(rig.limbs[0].elastic).toEqual(['forearm.L']);
    expect(rig.lattices[0]).toEqual({ bone: 'forearm.L', degree: [4, 3, 3], padding: 0.2, selection: LATTICE_RIG_DEFAULTS.selection });
    expect(rig.lattices[1].selection).toEqual({ ...LATTICE_RIG_DEFAULTS.selection, includeDescendants: true });
    expect(rig.lattices.length).toBe(2); // forearm.L already has one: none added
    expect(rig.dynamics).toEqual({ frequency: 3, dampingRatio: 0.4, integrator: 'exact', maxStretch: 2, volumeExponent: -0.5 });
    expect(rig.limits!['forearm.L']).toEqual({ kind: 'hinge', axis: [1, 0, 0], min: 0, max: 2.5 });
  });

  it('shares nothing with its input', () => {
    const json = { limbs: [structuredClone(arm)], lattices: [{ bone: 'forearm.L', degree: [3, 2, 2] }] };
    const copy = structuredClone(json);
    const rig = parseRig(json, skeleton, 'rig.json');
    rig.limbs[0].chain.push('x');
    rig.lattices[0].degree[0] = 9;
    expect(json).toEqual(copy);
  });

  it("names the field of an unknown bone, with the bones and a suggestion", () => {
    const e = error(() => parseRig({ limbs: [{ ...arm, chain: ['spine', 'chest', 'forearm.X'] }] }, skeleton, 'rig.json'));
    expect(e.where).toBe('rig.json: limbs[0].chain[2]');
    expect(e.message).toBe(`rig.json: limbs[0].chain[2]: unknown bone 'forearm.X' (did you mean 'forearm.L'? bones: ${names.join(', ')})`);
  });

  it('checks that each chain bone is an ancestor of the next, and elastic bones are in the chain', () => {
    let e = error(() => parseRig({ limbs: [{ name: 'a', chain: ['neck', 'hand.L'] }] }, skeleton, 'rig.json'));
    expect(e.where).toBe('rig.json: limbs[0].chain[1]');
    expect(e.message).toMatch(/'hand\.L' is not a descendant of 'neck'/);
    e = error(() => parseRig({ limbs: [{ name: 'a', chain: ['hand.L', 'forearm.L'] }] }, skeleton, 'rig.json'));
    expect(e.where).toBe('rig.json: limbs[0].chain[1]');
    // skipping levels is allowed (an ancestor, not only the parent)
    expect(parseRig({ limbs: [{ name: 'a', chain: ['hips', 'forearm.L', 'hand.L'] }] }, skeleton, 'r').limbs[0].chain.length).toBe(3);
    e = error(() => parseRig({ limbs: [{ ...arm, elastic: ['neck'] }] }, skeleton, 'rig.json'));
    expect(e.where).toBe('rig.json: limbs[0].elastic[0]');
    expect(e.message).toMatch(/not in the limb's chain/);
    e = error(() => parseRig({ limbs: [{ ...arm, chain: ['spine', 'spine'] }] }, skeleton, 'rig.json'));
    expect(e.message).toMatch(/in the chain twice/);
  });

  it('can only check names (not ancestry) when given the names alone', () => {
    expect(parseRig({ limbs: [{ name: 'a', chain: ['neck', 'hand.L'] }] }, names, 'r').limbs[0].chain).toEqual(['neck', 'hand.L']);
    expect(error(() => parseRig({ limbs: [{ name: 'a', chain: ['nope'] }] }, names, 'r')).where).toBe('r: limbs[0].chain[0]');
  });

  const bad: [string, unknown, string, RegExp][] = [
    ['degree 0', { lattices: [{ bone: 'neck', degree: [0, 2, 2] }] }, 'rig.json: lattices[0].degree[0]', /integer degree 1\.\.8, got number 0/],
    ['degree 9', { lattices: [{ bone: 'neck', degree: [3, 9, 2] }] }, 'rig.json: lattices[0].degree[1]', /1\.\.8/],
    ['degree 2.5', { lattices: [{ bone: 'neck', degree: [3, 2, 2.5] }] }, 'rig.json: lattices[0].degree[2]', /integer/],
    ['degree of 2 axes', { lattices: [{ bone: 'neck', degree: [3, 2] }] }, 'rig.json: lattices[0].degree', /3 degrees/],
    ['padding < 0', { lattices: [{ bone: 'neck', padding: -0.1 }] }, 'rig.json: lattices[0].padding', />= 0/],
    ['threshold 1.5', { lattices: [{ bone: 'neck', selection: { mode: 'weights', threshold: 1.5 } }] }, 'rig.json: lattices[0].selection.threshold', /\[0, 1\]/],
    ['selection mode', { lattices: [{ bone: 'neck', selection: { mode: 'box' } }] }, 'rig.json: lattices[0].selection.mode', /"weights" or "list"/],
    ['list with both', { lattices: [{ bone: 'neck', selection: { mode: 'list', vertices: [1], file: 'a.json' } }] }, 'rig.json: lattices[0].selection', /not both/],
    ['list with neither', { lattices: [{ bone: 'neck', selection: { mode: 'list' } }] }, 'rig.json: lattices[0].selection', /needs 'vertices'/],
    ['list duplicate', { lattices: [{ bone: 'neck', selection: { vertices: [4, 5, 4] } }] }, 'rig.json: lattices[0].selection.vertices[2]', /listed twice \(first at vertices\[0\]\)/],
    ['list out of range', { lattices: [{ bone: 'neck', selection: { vertices: [4, 100] } }] }, 'rig.json: lattices[0].selection.vertices[1]', /out of range \(the mesh has 100 vertices: 0\.\.99\)/],
    ['two lattices on a bone', { lattices: [{ bone: 'neck' }, { bone: 'neck' }] }, 'rig.json: lattices[1].bone', /two lattices/],
    ['frequency 0', { dynamics: { frequency: 0 } }, 'rig.json: dynamics.frequency', /expected a finite number > 0 \(Hz\)/],
    ['dampingRatio < 0', { dynamics: { dampingRatio: -0.1 } }, 'rig.json: dynamics.dampingRatio', />= 0/],
    ['maxStretch < 1', { dynamics: { maxStretch: 0.9 } }, 'rig.json: dynamics.maxStretch', />= 1/],
    ['volumeExponent > 0', { dynamics: { volumeExponent: 0.5 } }, 'rig.json: dynamics.volumeExponent', /\[-1, 0\]/],
    ['volumeExponent < -1', { dynamics: { volumeExponent: -1.5 } }, 'rig.json: dynamics.volumeExponent', /\[-1, 0\]/],
    ['integrator', { dynamics: { integrator: 'euler' } }, 'rig.json: dynamics.integrator', /expected one of 'verlet', 'exact', got the string "euler"/],
    ['NaN-like frequency', { dynamics: { frequency: '3' } }, 'rig.json: dynamics.frequency', /finite number/],
    ['typo in a field', { lattices: [{ bone: 'neck', degre: [3, 2, 2] }] }, 'rig.json: lattices[0].degre', /unknown field 'degre'/],
    ['typo at the top', { limb: [] }, 'rig.json: limb', /unknown field 'limb'/],
    ['not an object', [1, 2], 'rig.json', /a rig description \(a JSON object\), got an array/],
    ['limbs not an array', { limbs: {} }, 'rig.json: limbs', /a JSON array/],
    ['duplicate limb', { limbs: [arm, arm] }, 'rig.json: limbs[1].name', /used twice/],
    ['empty chain', { limbs: [{ name: 'a', chain: [] }] }, 'rig.json: limbs[0].chain', /at least one bone/],
    ['effectorOffset', { limbs: [{ ...arm, effectorOffset: [0, 1] }] }, 'rig.json: limbs[0].effectorOffset', /3 numbers/],
    ['hinge min > max', { limits: { 'forearm.L': { kind: 'hinge', axis: [1, 0, 0], min: 1, max: 0 } } }, 'rig.json: limits.forearm.L.min', /min <= max/],
    ['hinge zero axis', { limits: { 'forearm.L': { kind: 'hinge', axis: [0, 0, 0], min: 0, max: 1 } } }, 'rig.json: limits.forearm.L.axis', /non-zero/],
    ['cone angle', { limits: { 'upperarm.L': { kind: 'cone', maxAngle: 4 } } }, 'rig.json: limits.upperarm.L.maxAngle', /\[0, π\]/],
    ['limit kind', { limits: { 'upperarm.L': { kind: 'ball' } } }, 'rig.json: limits.upperarm.L.kind', /"hinge" or "cone"/],
    ['limit bone', { limits: { elbow: { kind: 'cone', maxAngle: 1 } } }, 'rig.json: limits.elbow', /unknown bone 'elbow'/],
  ];
  for (const [what, json, where, message] of bad) {
    it(`rejects ${what} at ${where}`, () => {
      const e = error(() => parseRig(json, skeleton, 'rig.json', { vertexCount: 100 }));
      expect(e.where).toBe(where);
      expect(e.message).toMatch(message);
    });
  }

  it('ignores "comment" and "$..." fields', () => {
    const rig = parseRig({ $schema: 'x', comment: 'my rig', limbs: [{ ...arm, comment: 'left' }] }, skeleton, 'r');
    expect(rig.limbs[0].name).toBe('arm.L');
  });
});

describe('bone names in three.js spelling', () => {
  it('sanitises like three.js PropertyBinding.sanitizeNodeName', () => {
    expect(threeSanitizeName('Foot.L')).toBe('FootL');
    expect(threeSanitizeName('Bone.001')).toBe('Bone001');
    expect(threeSanitizeName('mixamorig:Left Arm')).toBe('mixamorigLeft_Arm');
    expect(threeSanitizeName('a[0]/b')).toBe('a0b');
  });

  it('matches a rig written with the file\'s names against three.js names, and the reverse', () => {
    const threeNames = ['Bone', 'Hips', 'Torso_1', 'ShoulderL', 'UpperArmL', 'LowerArmL', 'Palm2L'];
    const fileNames = ['Bone', 'Hips', 'Torso', 'Shoulder.L', 'UpperArm.L', 'LowerArm.L', 'Palm2.L'];
    const ps = Int32Array.from([-1, 0, 1, 2, 3, 4, 5]);
    const json = (n: string[]) => ({ limbs: [{ name: 'arm.L', chain: [n[2], n[3], n[4], n[5], n[6]], elastic: [n[5]] }] });
    const onThree = parseRig(json(fileNames), { names: threeNames, parents: ps }, 'rig.json');
    expect(onThree.limbs[0].chain).toEqual(threeNames.slice(2));
    expect(onThree.lattices[0].bone).toBe('LowerArmL');
    const onFile = parseRig(json(threeNames), { names: fileNames, parents: ps }, 'rig.json');
    expect(onFile.limbs[0].chain).toEqual(fileNames.slice(2));
  });

  it('resolveBoneName: exact first, then the unique sanitised match; ambiguous or different names fail', () => {
    expect(resolveBoneName('a.b', ['ab', 'a.b'])).toBe(1);
    expect(resolveBoneName('a.b', ['ab'])).toBe(0);
    expect(resolveBoneName('ab', ['a.b', 'a:b'])).toBe(-1);
    expect(resolveBoneName('Bone_2', ['Bone_1'])).toBe(-1);
    expect(resolveBoneName('Torso', ['Torso_1'])).toBe(0);
    expect(resolveBoneName('Torso_1', ['Torso'])).toBe(0);
    expect(resolveBoneName('Torso', ['Torsos'])).toBe(-1);
  });
});
