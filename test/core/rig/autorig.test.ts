// Auto-rigging: arm chains found from the usual naming conventions (checked
// against what each convention's bones are, written out by hand below), on
// the real test characters (their arms as listed in shared/models/README.md),
// from the geometry where there are no names (BrainStem), and the fallbacks.
import { describe, expect, it } from 'vitest';
import type { CharacterModel } from '../../../src/core/model.ts';
import { autoRig, classifyBoneName, restJointPositions, tokenizeBoneName } from '../../../src/core/rig/autorig.ts';
import { parseRig, threeSanitizeName } from '../../../src/core/rig/rigfile.ts';
import { LATTICE_RIG_DEFAULTS } from '../../../src/core/rig/types.ts';
import { loadGltf } from '../../../src/io/gltf.ts';
import { HAVE_MODELS, modelPath } from '../../io/models.ts';

type J = [name: string, parent: string | null, x: number, y: number, z?: number];

/** A model from joint world positions (identity rotations), with one vertex per bone. */
function skeletonModel(joints: J[]): CharacterModel {
  const names = joints.map((j) => j[0]);
  const parents = Int32Array.from(joints.map((j) => (j[1] === null ? -1 : names.indexOf(j[1]))));
  parents.forEach((p, i) => { if (p >= i) throw new Error(`bad test skeleton at ${names[i]}`); });
  const n = joints.length;
  const t = new Float64Array(n * 3), r = new Float64Array(n * 4), s = new Float64Array(n * 3).fill(1);
  const ibm = new Float64Array(n * 16);
  joints.forEach(([, , x, y, z = 0], i) => {
    const p = parents[i];
    const [px, py, pz] = p >= 0 ? [joints[p][2], joints[p][3], joints[p][4] ?? 0] : [0, 0, 0];
    t.set([x - px, y - py, z - pz], i * 3);
    r[i * 4 + 3] = 1;
    ibm.set([1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, -x, -y, -z, 1], i * 16);
  });
  const joint = new Uint16Array(n * 8), weights = new Float32Array(n * 8);
  for (let i = 0; i < n; i++) { joint[i * 8] = i; weights[i * 8] = 1; }
  return {
    name: 'test',
    skeleton: { names, parents, restTranslations: t, restRotations: r, restScales: s, inverseBindMatrices: ibm },
    mesh: { positions: new Float32Array(n * 3), normals: new Float32Array(n * 3), indices: new Uint32Array(0), joints: joint, weights },
  };
}

/** A humanoid in T-pose whose bones are named by `name(part, side)`; extra bones are appended by the caller. */
function humanoid(name: (part: string, side: 'L' | 'R' | '') => string, extra: J[] = []): CharacterModel {
  const j: J[] = [
    [name('hips', ''), null, 0, 1], [name('spine', ''), name('hips', ''), 0, 1.1], [name('spine1', ''), name('spine', ''), 0, 1.2],
    [name('chest', ''), name('spine1', ''), 0, 1.3], [name('neck', ''), name('chest', ''), 0, 1.5], [name('head', ''), name('neck', ''), 0, 1.6],
  ];
  for (const [s, x] of [['L', 1], ['R', -1]] as const) {
    j.push([name('shoulder', s), name('chest', ''), 0.05 * x, 1.45], [name('upperarm', s), name('shoulder', s), 0.15 * x, 1.45],
      [name('forearm', s), name('upperarm', s), 0.45 * x, 1.45], [name('hand', s), name('forearm', s), 0.7 * x, 1.45],
      [name('index', s), name('hand', s), 0.8 * x, 1.45], [name('thumb', s), name('hand', s), 0.75 * x, 1.45, 0.05]);
    j.push([name('thigh', s), name('hips', ''), 0.1 * x, 0.95], [name('shin', s), name('thigh', s), 0.1 * x, 0.5], [name('foot', s), name('shin', s), 0.1 * x, 0.08],
      [name('toe', s), name('foot', s), 0.1 * x, 0.02, 0.1]);
  }
  return skeletonModel([...j, ...extra]);
}

function limb(rig: ReturnType<typeof autoRig>['rig'], name: string) {
  const l = rig.limbs.find((x) => x.name === name);
  expect(l, `limb ${name}`).toBeDefined();
  return l!;
}

const conventions: { label: string; name: (p: string, s: 'L' | 'R' | '') => string }[] = [
  {
    label: 'Mixamo (mixamorig:LeftForeArm)',
    name: (p, s) => `mixamorig:${{ L: 'Left', R: 'Right', '': '' }[s]}${{ hips: 'Hips', spine: 'Spine', spine1: 'Spine1', chest: 'Spine2', neck: 'Neck', head: 'Head', shoulder: 'Shoulder', upperarm: 'Arm', forearm: 'ForeArm', hand: 'Hand', index: 'HandIndex1', thumb: 'HandThumb1', thigh: 'UpLeg', shin: 'Leg', foot: 'Foot', toe: 'ToeBase' }[p]}`,
  },
  {
    label: 'Mixamo as three.js spells it (mixamorigLeftForeArm)',
    name: (p, s) => threeSanitizeName(conventions[0].name(p, s)),
  },
  {
    label: 'Blender .L/.R (upper_arm.L, forearm.L, hand.L)',
    name: (p, s) => `${{ hips: 'hips', spine: 'spine', spine1: 'spine.001', chest: 'chest', neck: 'neck', head: 'head', shoulder: 'shoulder', upperarm: 'upper_arm', forearm: 'forearm', hand: 'hand', index: 'f_index.01', thumb: 'thumb.01', thigh: 'thigh', shin: 'shin', foot: 'foot', toe: 'toe' }[p]}${s ? `.${s}` : ''}`,
  },
  {
    label: 'Blender .L/.R as three.js spells it (upper_armL)',
    name: (p, s) => threeSanitizeName(conventions[2].name(p, s)),
  },
  {
    label: 'Unreal _l/_r (clavicle_l, upperarm_l, lowerarm_l, hand_l)',
    name: (p, s) => `${{ hips: 'pelvis', spine: 'spine_01', spine1: 'spine_02', chest: 'spine_03', neck: 'neck_01', head: 'head', shoulder: 'clavicle', upperarm: 'upperarm', forearm: 'lowerarm', hand: 'hand', index: 'index_01', thumb: 'thumb_01', thigh: 'thigh', shin: 'calf', foot: 'foot', toe: 'ball' }[p]}${s ? `_${s.toLowerCase()}` : ''}`,
  },
  {
    label: 'Left/Right words with _L/_R-free names (LeftUpperArm, LeftLowerArm, LeftPalm)',
    name: (p, s) => `${{ L: 'Left', R: 'Right', '': '' }[s]}${{ hips: 'Hips', spine: 'Spine', spine1: 'Spine1', chest: 'Chest', neck: 'Neck', head: 'Head', shoulder: 'Shoulder', upperarm: 'UpperArm', forearm: 'LowerArm', hand: 'Palm', index: 'IndexFinger1', thumb: 'Thumb1', thigh: 'UpperLeg', shin: 'LowerLeg', foot: 'Foot', toe: 'Toes' }[p]}`,
  },
  {
    label: 'Bip01 (Bip01 L UpperArm, Bip01 L Forearm)',
    name: (p, s) => `Bip01 ${s ? `${s} ` : ''}${{ hips: 'Pelvis', spine: 'Spine', spine1: 'Spine1', chest: 'Spine2', neck: 'Neck', head: 'Head', shoulder: 'Clavicle', upperarm: 'UpperArm', forearm: 'Forearm', hand: 'Hand', index: 'Finger1', thumb: 'Finger0', thigh: 'Thigh', shin: 'Calf', foot: 'Foot', toe: 'Toe0' }[p]}`,
  },
];

describe('autoRig on naming conventions', () => {
  for (const c of conventions) {
    it(`finds both arms (and legs, neck) with ${c.label}`, () => {
      const model = humanoid(c.name, [[c.name('upperarm', 'L') + '_twist', c.name('upperarm', 'L'), 0.3, 1.45]]);
      const { rig, found } = autoRig(model, { legs: true, neck: true });
      for (const s of ['L', 'R'] as const) {
        const arm = limb(rig, `arm.${s}`);
        expect(arm.chain).toEqual([c.name('spine1', ''), c.name('chest', ''), c.name('shoulder', s), c.name('upperarm', s), c.name('forearm', s), c.name('hand', s)]);
        expect(arm.elastic).toEqual([c.name('forearm', s)]);
        const leg = limb(rig, `leg.${s}`);
        expect(leg.chain).toEqual([c.name('thigh', s), c.name('shin', s), c.name('foot', s)]);
        expect(leg.elastic).toEqual([c.name('shin', s)]);
      }
      expect(limb(rig, 'neck').chain).toEqual([c.name('neck', ''), c.name('head', '')]);
      expect(rig.lattices.map((l) => l.bone)).toContain(c.name('forearm', 'L'));
      expect(found.some((f) => f.startsWith('arm.L: by name'))).toBe(true);
    });
  }

  it('puts one lattice with LATTICE_RIG_DEFAULTS on each elastic bone, and its rig passes parseRig unchanged', () => {
    const model = humanoid(conventions[2].name);
    const { rig } = autoRig(model);
    expect(rig.lattices).toEqual([{ bone: 'forearm.L', ...LATTICE_RIG_DEFAULTS }, { bone: 'forearm.R', ...LATTICE_RIG_DEFAULTS }]);
    expect(parseRig(JSON.parse(JSON.stringify(rig)), model.skeleton, 'auto')).toEqual(rig);
  });

  it('takes spineBones bones above the shoulder, never the root', () => {
    const model = humanoid(conventions[2].name);
    expect(limb(autoRig(model, { spineBones: 0 }).rig, 'arm.L').chain[0]).toBe('shoulder.L');
    expect(limb(autoRig(model, { spineBones: 1 }).rig, 'arm.L').chain[0]).toBe('chest');
    expect(limb(autoRig(model, { spineBones: 9 }).rig, 'arm.L').chain[0]).toBe('spine');
  });

  it('splits names into tokens and classifies them', () => {
    expect(tokenizeBoneName('mixamorig:LeftForeArm')).toEqual(['left', 'fore', 'arm']);
    expect(tokenizeBoneName('UpperArmL')).toEqual(['upper', 'arm', 'l']);
    expect(tokenizeBoneName('Skeleton_arm_joint_L__4_')).toEqual(['skeleton', 'arm', 'joint', 'l', '4']);
    expect(classifyBoneName('Palm2L')).toEqual({ side: 'L', part: 'hand' });
    expect(classifyBoneName('mixamorig:RightHandIndex1')).toEqual({ side: 'R', part: 'finger' });
    expect(classifyBoneName('PoleTarget.L')).toEqual({ side: 'L', part: 'other' });
    expect(classifyBoneName('upperarm_twist_01_l')).toEqual({ side: 'L', part: 'other' });
    expect(classifyBoneName('torso_joint_3')).toEqual({ side: null, part: 'spine' });
  });
});

describe('autoRig from the geometry', () => {
  it('finds mirrored arm chains without names, and tells arms from legs by height', () => {
    const ids = new Map<string, string>();
    const unnamed = (p: string, s: string) => {
      if (!ids.has(p + s)) ids.set(p + s, `joint_${ids.size}`); // names that say nothing
      return ids.get(p + s)!;
    };
    const model = humanoid(unnamed);
    const { rig, found } = autoRig(model, { legs: true });
    const P = restJointPositions(model.skeleton);
    const arm = limb(rig, 'arm.L');
    expect(arm.chain.slice(-4)).toEqual([unnamed('shoulder', 'L'), unnamed('upperarm', 'L'), unnamed('forearm', 'L'), unnamed('hand', 'L')]);
    expect(arm.elastic).toEqual([unnamed('forearm', 'L')]);
    expect(P[model.skeleton.names.indexOf(arm.elastic[0]) * 3]).toBeGreaterThan(0); // left is +X
    expect(limb(rig, 'leg.R').chain).toEqual([unnamed('thigh', 'R'), unnamed('shin', 'R'), unnamed('foot', 'R')]);
    expect(found.some((f) => /from the geometry/.test(f))).toBe(true);
  });
});

describe.skipIf(!HAVE_MODELS)('autoRig on the real test characters', () => {
  it('CesiumMan: arm_joint chains by hierarchy, not by the (asymmetric) numbers', async () => {
    const { model } = await loadGltf(modelPath('CesiumMan.glb'));
    const { rig } = autoRig(model);
    expect(limb(rig, 'arm.L').chain.slice(-3)).toEqual(['Skeleton_arm_joint_L__4_', 'Skeleton_arm_joint_L__3_', 'Skeleton_arm_joint_L__2_']);
    expect(limb(rig, 'arm.L').elastic).toEqual(['Skeleton_arm_joint_L__3_']);
    expect(limb(rig, 'arm.R').chain.slice(-3)).toEqual(['Skeleton_arm_joint_R', 'Skeleton_arm_joint_R__2_', 'Skeleton_arm_joint_R__3_']);
    expect(limb(rig, 'arm.R').elastic).toEqual(['Skeleton_arm_joint_R__2_']);
    expect(limb(rig, 'arm.L').chain.slice(0, 2)).toEqual(['Skeleton_torso_joint_2', 'torso_joint_3']);
  });

  it('RiggedFigure: arm_joint_X_1 > _2 > _3', async () => {
    const { model } = await loadGltf(modelPath('RiggedFigure.glb'));
    const { rig } = autoRig(model);
    for (const s of ['L', 'R']) {
      expect(limb(rig, `arm.${s}`).chain.slice(-3)).toEqual([`arm_joint_${s}_1`, `arm_joint_${s}_2`, `arm_joint_${s}_3`]);
      expect(limb(rig, `arm.${s}`).elastic).toEqual([`arm_joint_${s}_2`]);
    }
  });

  it('RobotExpressive: Shoulder > UpperArm > LowerArm > Palm, in the file\'s and in three.js\'s spelling', async () => {
    const { model } = await loadGltf(modelPath('RobotExpressive.glb'));
    for (const spell of [(n: string) => n, (n: string) => (n === 'Torso' ? 'Torso_1' : threeSanitizeName(n))]) {
      const renamed = { ...model, skeleton: { ...model.skeleton, names: model.skeleton.names.map(spell) } };
      const { rig } = autoRig(renamed);
      for (const s of ['L', 'R']) {
        const arm = limb(rig, `arm.${s}`);
        expect(arm.chain).toEqual(['Abdomen', 'Torso', `Shoulder.${s}`, `UpperArm.${s}`, `LowerArm.${s}`, `Palm2.${s}`].map(spell));
        expect(arm.elastic).toEqual([spell(`LowerArm.${s}`)]);
      }
    }
  });

  it('BrainStem (no names): arms from two mirrored chains on the upper spine; left on +X', async () => {
    const { model } = await loadGltf(modelPath('BrainStem.glb'));
    const { rig, found } = autoRig(model, { legs: true });
    const P = restJointPositions(model.skeleton);
    const x = (n: string) => P[model.skeleton.names.indexOf(n) * 3];
    const y = (n: string) => P[model.skeleton.names.indexOf(n) * 3 + 1];
    const L = limb(rig, 'arm.L'), R = limb(rig, 'arm.R');
    // the hierarchy, read by hand: joint_12 (upper spine) > joint_13 > joint_14 > three claws on the left,
    // joint_12 > joint_18 > joint_19 (a gun arm, no hand) on the right
    expect(L.chain.slice(0, 3)).toEqual(['joint_12', 'joint_13', 'joint_14']);
    expect(L.elastic).toEqual(['joint_14']);
    expect(R.chain).toEqual(['joint_12', 'joint_18', 'joint_19']);
    expect(R.elastic).toEqual(['joint_19']);
    expect(x('joint_14')).toBeGreaterThan(0.3);
    expect(x('joint_19')).toBeLessThan(-0.3);
    const legL = limb(rig, 'leg.L');
    expect(y(legL.chain[0])).toBeLessThan(y('joint_13'));
    expect(x(legL.chain[0])).toBeGreaterThan(0);
    expect(found.some((f) => /arm\.L: from the geometry/.test(f))).toBe(true);
  });

  it('RiggedSimple (a 2-bone cylinder): its bone chain as one limb; SimpleSkin: the strip\'s upper joint', async () => {
    const simple = autoRig((await loadGltf(modelPath('RiggedSimple.glb'))).model);
    expect(simple.rig.limbs).toEqual([{ name: 'limb', chain: ['Bone', 'Bone.001'], elastic: ['Bone'] }]);
    expect(simple.found[0]).toMatch(/no arms found/);
    // SimpleSkin's two joints sit at the same point: the parent has no length, the child (with a tail from the mesh) stretches
    const skin = autoRig((await loadGltf(modelPath('SimpleSkin.glb'))).model);
    expect(skin.rig.limbs).toEqual([{ name: 'limb', chain: ['joint_1', 'joint_2'], elastic: ['joint_2'] }]);
    expect(skin.found.join('\n')).toMatch(/no arms found/);
  });
});
