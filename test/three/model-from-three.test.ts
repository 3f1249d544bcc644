// modelFromThree on scenes that three.js's GLTFLoader parsed (in Node, with
// the textures taken out of the files: loading images needs a browser),
// compared with the gltf-transform path on the same files: same bones, same
// vertex count and order, same bind-space positions, inverse bind matrices
// and weights. Then the rig rules on three.js's spelling of the names.
import { describe, expect, it } from 'vitest';
import { readFileSync } from 'node:fs';
import { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';
import type { GLTF } from 'three/examples/jsm/loaders/GLTFLoader.js';
import { Bone, BufferAttribute, BufferGeometry, Group, Matrix4, Mesh, Skeleton, SkinnedMesh } from 'three';
import { autoRig } from '../../src/core/rig/autorig.ts';
import { parseRig } from '../../src/core/rig/rigfile.ts';
import { loadGltf } from '../../src/io/gltf.ts';
import { modelFromThree } from '../../src/three/model-from-three.ts';
import { HAVE_MODELS, glbWithoutTextures, modelPath, modelStats } from '../io/models.ts';

function parse(file: string): Promise<GLTF> {
  const data = glbWithoutTextures(readFileSync(modelPath(file)));
  return new Promise((resolve, reject) => new GLTFLoader().parse(data, '', resolve, reject));
}

function maxDiff(a: ArrayLike<number>, b: ArrayLike<number>): number {
  expect(a.length).toBe(b.length);
  let d = 0;
  for (let i = 0; i < a.length; i++) d = Math.max(d, Math.abs(a[i] - b[i]));
  return d;
}

describe.skipIf(!HAVE_MODELS)('modelFromThree on GLTFLoader scenes', () => {
  for (const s of modelStats().filter((x) => x.file.endsWith('.glb'))) {
    it(`${s.file}: the same model as the gltf-transform loader`, async () => {
      const gltf = await parse(s.file);
      const three = modelFromThree(gltf.scene, s.file, { associations: gltf.parser.associations });
      const node = await loadGltf(modelPath(s.file));
      const a = three.model, b = node.model;
      expect(a.skeleton.names.length).toBe(s.uniqueJoints);
      expect(a.skeleton.names.length).toBe(b.skeleton.names.length);
      expect(a.mesh.positions.length / 3).toBe(s.vertices);
      expect(a.mesh.indices.length / 3).toBe(s.triangles);
      expect(Array.from(a.skeleton.parents)).toEqual(Array.from(b.skeleton.parents));
      const size = Math.max(...s.threejs!.restPoseBox.size);
      expect(maxDiff(a.mesh.positions, b.mesh.positions)).toBeLessThan(1e-5 * size);
      expect(maxDiff(a.skeleton.inverseBindMatrices, b.skeleton.inverseBindMatrices)).toBeLessThan(1e-5);
      expect(maxDiff(a.skeleton.restTranslations, b.skeleton.restTranslations)).toBeLessThan(1e-5 * size);
      expect(maxDiff(a.mesh.weights, b.mesh.weights)).toBeLessThan(1e-6);
      expect(Array.from(a.mesh.joints)).toEqual(Array.from(b.mesh.joints));
      expect(Array.from(a.mesh.indices)).toEqual(Array.from(b.mesh.indices));
      expect(three.report.parts.map((p) => [p.mesh, p.primitive, p.vertexCount])).toEqual(node.report.parts.map((p) => [p.mesh, p.primitive, p.vertexCount]));
      // names: three.js's sanitised spelling of the same bones (unnamed ones: joint_<node index>, as in Node)
      const sanitize = (n: string) => n.replace(/\s/g, '_').replace(/[[\].:/]/g, '');
      a.skeleton.names.forEach((n, i) => expect(n.replace(/_\d+$/, '')).toBe(sanitize(b.skeleton.names[i]).replace(/_\d+$/, '')));
    });
  }

  it('RobotExpressive in three.js names: a rig written with the file\'s names parses, and the auto-rig finds the arms', async () => {
    const gltf = await parse('RobotExpressive.glb');
    const { model } = modelFromThree(gltf.scene, 'RobotExpressive');
    expect(model.skeleton.names).toContain('Torso_1');
    expect(model.skeleton.names).toContain('ShoulderL');
    const { rig } = autoRig(model);
    expect(rig.limbs.find((l) => l.name === 'arm.L')!.chain).toEqual(['Abdomen', 'Torso_1', 'ShoulderL', 'UpperArmL', 'LowerArmL', 'Palm2L']);
    const fromFile = parseRig({ limbs: [{ name: 'arm.L', chain: ['Torso', 'Shoulder.L', 'UpperArm.L', 'LowerArm.L', 'Palm2.L'], elastic: ['LowerArm.L'] }] }, model.skeleton, 'rig.json');
    expect(fromFile.limbs[0].chain).toEqual(['Torso_1', 'ShoulderL', 'UpperArmL', 'LowerArmL', 'Palm2L']);
  });
});

describe('modelFromThree on a scene built in code', () => {
  it('uses the bind matrix, binds a plain Mesh under a Bone rigidly, and names unnamed bones by traversal', () => {
    const root = new Group();
    const b0 = new Bone(); b0.position.set(0, 1, 0);
    const b1 = new Bone(); b1.name = 'tip'; b1.position.set(0, 1, 0);
    b0.add(b1); root.add(b0);
    root.updateMatrixWorld(true);
    const geo = new BufferGeometry();
    geo.setAttribute('position', new BufferAttribute(new Float32Array([0, 0, 0, 1, 0, 0, 0, 1, 0]), 3));
    geo.setAttribute('skinIndex', new BufferAttribute(new Uint16Array([0, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0]), 4));
    geo.setAttribute('skinWeight', new BufferAttribute(new Float32Array([1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0]), 4));
    const skinned = new SkinnedMesh(geo);
    root.add(skinned);
    const bind = new Matrix4().makeTranslation(0, 0, 2);
    skinned.bind(new Skeleton([b0, b1]), bind);
    const rigid = new Mesh(geo.clone());
    rigid.position.set(1, 0, 0);
    b1.add(rigid);
    const { model, report } = modelFromThree(root, 'built');
    expect(model.skeleton.names).toEqual(['joint_1', 'tip']);
    // bind space = bindMatrix * position
    const sk = report.parts.find((p) => p.skin >= 0)!;
    expect(Array.from(model.mesh.positions.subarray(sk.firstVertex * 3, sk.firstVertex * 3 + 9))).toEqual([0, 0, 2, 1, 0, 2, 0, 1, 2]);
    const part = report.parts.find((p) => p.skin < 0)!;
    expect(part.bone).toBe('tip');
    expect(model.mesh.weights[part.firstVertex * 8]).toBe(1);
    expect(report.warnings.some((w) => /no normals: computed/.test(w))).toBe(true);
  });
});
