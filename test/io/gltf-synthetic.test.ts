// glTF loading on small files made here with gltf-transform's Document API,
// each built to exercise one rule: 8 influences with normalised unsigned
// weights, non-indexed and strip primitives, missing normals, points, a rigid
// mesh under a joint, a static mesh, a non-joint node between two joints,
// unnamed and duplicate joint names, and two skins whose inverse bind
// matrices differ by one common transform (or by different ones).
import { describe, expect, it, beforeAll, afterAll } from 'vitest';
import { mkdtempSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { Document, NodeIO } from '@gltf-transform/core';
import type { Node as GNode } from '@gltf-transform/core';
import { mat4, quat } from '../../src/core/math/index.ts';
import { loadGltf } from '../../src/io/gltf.ts';
import { restWorlds, skinAtRest } from './models.ts';

let dir: string;
beforeAll(() => { dir = mkdtempSync(join(tmpdir(), 'effd-gltf-')); });
afterAll(() => { rmSync(dir, { recursive: true, force: true }); });

async function write(doc: Document, name: string): Promise<string> {
  const path = join(dir, name);
  await new NodeIO().write(path, doc);
  return path;
}

/** Inverse of a node's rest world matrix: the IBM of a joint bound in its rest pose. */
function ibmOf(node: GNode): Float64Array {
  const inv = mat4.create();
  mat4.invert(inv, node.getWorldMatrix());
  return inv;
}

interface Arm {
  doc: Document;
  joints: GNode[];
  skinned: GNode;
  helper: GNode;
}

/**
 * Three joints along +x (root at x=0, 'elbow' at 1, 'hand' at 2) under an
 * 'Armature' node rotated and scaled, with a non-joint 'helper' node between
 * the elbow and the hand (a quarter turn about z that the hand undoes).
 */
function armDoc(): Arm {
  const doc = new Document();
  const buf = doc.createBuffer();
  const armature = doc.createNode('Armature').setRotation([0, 0, Math.SQRT1_2, Math.SQRT1_2]).setScale([2, 2, 2]).setTranslation([0, 1, 0]);
  const root = doc.createNode('root');
  const elbow = doc.createNode('elbow').setTranslation([1, 0, 0]);
  const helper = doc.createNode('helper').setRotation([0, 0, Math.SQRT1_2, Math.SQRT1_2]);
  const hand = doc.createNode('hand').setTranslation([0, -1, 0]).setRotation([0, 0, -Math.SQRT1_2, Math.SQRT1_2]);
  armature.addChild(root); root.addChild(elbow); elbow.addChild(helper); helper.addChild(hand);
  const skinned = doc.createNode('skinned');
  const scene = doc.createScene('scene').addChild(armature).addChild(skinned);
  doc.getRoot().setDefaultScene(scene);
  const joints = [root, elbow, hand];
  const ibm = new Float32Array(48);
  joints.forEach((j, k) => ibm.set(ibmOf(j), k * 16));
  const skin = doc.createSkin('skin').setInverseBindMatrices(doc.createAccessor().setType('MAT4').setArray(ibm).setBuffer(buf)).setSkeleton(root);
  for (const j of joints) skin.addJoint(j);
  skinned.setSkin(skin);
  return { doc, joints, skinned, helper };
}

function acc(doc: Document, type: 'SCALAR' | 'VEC2' | 'VEC3' | 'VEC4' | 'MAT4', array: Float32Array | Uint8Array | Uint16Array | Uint32Array, normalized = false) {
  return doc.createAccessor().setType(type).setArray(array).setBuffer(doc.getRoot().listBuffers()[0]).setNormalized(normalized);
}

describe('glTF rules on synthetic files', () => {
  it('reads 8 influences (JOINTS_0/1, WEIGHTS_0/1) with normalised unsigned-byte weights, and renormalises', async () => {
    const { doc, skinned } = armDoc();
    // 2 vertices; vertex 0 spreads over 8 slots, vertex 1 sums to 0.5 (255-scale: 64+64)
    const positions = new Float32Array([0, 0, 0, 1, 0, 0, 0, 1, 0]);
    const j0 = new Uint8Array([0, 1, 2, 0, 1, 2, 0, 0, 0, 0, 0, 0]);
    const j1 = new Uint8Array([1, 2, 0, 1, 0, 0, 0, 0, 0, 0, 0, 0]);
    const w0 = new Uint8Array([32, 32, 32, 32, 64, 64, 0, 0, 255, 0, 0, 0]);
    const w1 = new Uint8Array([32, 32, 32, 31, 0, 0, 0, 0, 0, 0, 0, 0]);
    const prim = doc.createPrimitive()
      .setAttribute('POSITION', acc(doc, 'VEC3', positions))
      .setAttribute('JOINTS_0', acc(doc, 'VEC4', j0)).setAttribute('JOINTS_1', acc(doc, 'VEC4', j1))
      .setAttribute('WEIGHTS_0', acc(doc, 'VEC4', w0, true)).setAttribute('WEIGHTS_1', acc(doc, 'VEC4', w1, true))
      .setIndices(acc(doc, 'SCALAR', new Uint16Array([0, 1, 2])));
    skinned.setMesh(doc.createMesh('m').addPrimitive(prim));
    const { model, report } = await loadGltf(await write(doc, 'eight.glb'));
    const W = model.mesh.weights, J = model.mesh.joints;
    const names = model.skeleton.names;
    const raw0 = [32, 32, 32, 32, 32, 32, 32, 31];
    const sum0 = raw0.reduce((a, b) => a + b, 0);
    for (let k = 0; k < 8; k++) expect(W[k]).toBeCloseTo(raw0[k] / sum0, 6);
    expect([...J.subarray(0, 8)].map((j) => names[j])).toEqual(['root', 'elbow', 'hand', 'root', 'elbow', 'hand', 'root', 'elbow']);
    expect(W[8]).toBeCloseTo(0.5, 6); expect(W[9]).toBeCloseTo(0.5, 6);
    expect(W[16]).toBe(1);
    expect(report.warnings.some((w) => /^1 vertex weight set\(s\) did not sum to 1/.test(w))).toBe(true);
  });

  it('folds a non-joint node between joints into the child and puts the Armature transform in rootMatrix', async () => {
    const { doc, skinned, joints } = armDoc();
    skinned.setMesh(doc.createMesh('m').addPrimitive(doc.createPrimitive()
      .setAttribute('POSITION', acc(doc, 'VEC3', new Float32Array([0, 0, 0, 1, 0, 0, 2, 0, 0])))
      .setAttribute('JOINTS_0', acc(doc, 'VEC4', new Uint8Array([0, 0, 0, 0, 1, 0, 0, 0, 2, 0, 0, 0])))
      .setAttribute('WEIGHTS_0', acc(doc, 'VEC4', new Float32Array([1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0])))));
    const { model } = await loadGltf(await write(doc, 'fold.glb'));
    expect(model.skeleton.names).toEqual(['root', 'elbow', 'hand']);
    expect(Array.from(model.skeleton.parents)).toEqual([-1, 0, 1]);
    const W = restWorlds(model.skeleton);
    joints.forEach((j, b) => {
      const want = j.getWorldMatrix();
      for (let k = 0; k < 16; k++) expect(W[b * 16 + k]).toBeCloseTo(want[k], 6);
    });
    // the helper's quarter turn and the hand's opposite one cancel: the hand's local rotation is the identity
    expect(Math.abs(model.skeleton.restRotations[2 * 4 + 3])).toBeCloseTo(1, 6);
    // rootMatrix is the Armature's world transform (scale 2)
    expect(Math.hypot(model.skeleton.rootMatrix![0], model.skeleton.rootMatrix![1], model.skeleton.rootMatrix![2])).toBeCloseTo(2, 9);
  });

  it('generates indices, converts strips, computes normals, skips points and static meshes, binds a rigid mesh to its joint', async () => {
    const { doc, skinned, joints } = armDoc();
    const quad = new Float32Array([0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0]); // a unit square in z = 0
    const skinAttrs = (p: ReturnType<Document['createPrimitive']>, n: number) => p
      .setAttribute('JOINTS_0', acc(doc, 'VEC4', new Uint8Array(n * 4)))
      .setAttribute('WEIGHTS_0', acc(doc, 'VEC4', new Float32Array(Array.from({ length: n * 4 }, (_, i) => (i % 4 === 0 ? 1 : 0)))));
    // non-indexed triangle list (6 vertices), a triangle strip (4 vertices), points
    const list = skinAttrs(doc.createPrimitive().setAttribute('POSITION', acc(doc, 'VEC3', new Float32Array([0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0]))), 6);
    const strip = skinAttrs(doc.createPrimitive().setMode(5).setAttribute('POSITION', acc(doc, 'VEC3', quad)), 4);
    const points = skinAttrs(doc.createPrimitive().setMode(0).setAttribute('POSITION', acc(doc, 'VEC3', quad)), 4);
    skinned.setMesh(doc.createMesh('skinnedMesh').addPrimitive(list).addPrimitive(strip).addPrimitive(points));
    // a rigid mesh under the elbow, moved and turned; and a static one under no joint
    const rigid = doc.createNode('rigidNode').setTranslation([0.5, 0.25, 0]).setRotation([Math.SQRT1_2, 0, 0, Math.SQRT1_2])
      .setMesh(doc.createMesh('rigidMesh').addPrimitive(doc.createPrimitive().setAttribute('POSITION', acc(doc, 'VEC3', quad)).setIndices(acc(doc, 'SCALAR', new Uint16Array([0, 1, 2, 2, 1, 3])))));
    joints[1].addChild(rigid);
    const stat = doc.createNode('static').setMesh(doc.createMesh('staticMesh').addPrimitive(doc.createPrimitive().setAttribute('POSITION', acc(doc, 'VEC3', quad))));
    doc.getRoot().listScenes()[0].addChild(stat);
    const { model, report } = await loadGltf(await write(doc, 'rules.glb'));

    // scene depth-first order: the Armature (with the rigid mesh under the elbow) comes before 'skinned'
    expect(report.parts.map((p) => p.where.replace(/^.*: /, ''))).toEqual([
      "meshes[1] 'rigidMesh'.primitives[0]", "meshes[0] 'skinnedMesh'.primitives[0]", "meshes[0] 'skinnedMesh'.primitives[1]",
    ]);
    expect(report.skipped.some((s) => /primitives\[2\].*POINTS/.test(s))).toBe(true);
    expect(report.skipped.some((s) => /staticMesh.*not under any joint/.test(s))).toBe(true);
    const [rigidPart, listPart, stripPart] = report.parts;
    const tri = (p: typeof listPart) => Array.from(model.mesh.indices.subarray(p.firstIndex, p.firstIndex + p.indexCount)).map((i) => i - p.firstVertex);
    // generated indices 0..5; strip triangles per the glTF spec: {0,1,2}, {1,3,2}
    expect(tri(listPart)).toEqual([0, 1, 2, 3, 4, 5]);
    expect(tri(stripPart)).toEqual([0, 1, 2, 1, 3, 2]);
    expect(tri(rigidPart)).toEqual([0, 1, 2, 2, 1, 3]);
    // computed normals of the squares in z = 0, counter-clockwise: +z
    for (let v = listPart.firstVertex; v < stripPart.firstVertex + stripPart.vertexCount; v++) {
      expect(Array.from(model.mesh.normals.subarray(v * 3, v * 3 + 3)).map((x) => +x.toFixed(6) + 0)).toEqual([0, 0, 1]);
    }
    expect(report.warnings.some((w) => /no indices: generated/.test(w))).toBe(true);
    expect(report.warnings.some((w) => /strip\/fan/.test(w))).toBe(true);
    expect(report.warnings.some((w) => /no normals: computed/.test(w))).toBe(true);

    // the rigid mesh is bound 100% to the elbow and skins at rest to where its node puts it
    const part = rigidPart;
    expect(part.bone).toBe('elbow');
    const rest = skinAtRest(model);
    const world = rigid.getWorldMatrix();
    const p = new Float64Array(3);
    for (let v = 0; v < 4; v++) {
      p.set(quad.subarray(v * 3, v * 3 + 3));
      mat4.transformPoint(p, world, p);
      for (let k = 0; k < 3; k++) expect(rest[(part.firstVertex + v) * 3 + k]).toBeCloseTo(p[k], 5);
      expect(model.mesh.joints[(part.firstVertex + v) * 8]).toBe(1);
      expect(model.mesh.weights[(part.firstVertex + v) * 8]).toBe(1);
    }
    // its normals turned with the node: the quad's +z goes to -y under a quarter turn about x, then the armature's
    const n = new Float64Array([0, 0, 1]);
    mat4.transformDirection(n, world, n);
    const l = Math.hypot(n[0], n[1], n[2]);
    for (let k = 0; k < 3; k++) expect(model.mesh.normals[part.firstVertex * 3 + k]).toBeCloseTo(n[k] / l, 5);
  });

  it('names unnamed joints joint_<node index> and makes duplicate names unique', async () => {
    const { doc, skinned, joints } = armDoc();
    joints[0].setName('');
    joints[1].setName('hand'); // now two joints are called 'hand'
    skinned.setMesh(doc.createMesh('m').addPrimitive(doc.createPrimitive()
      .setAttribute('POSITION', acc(doc, 'VEC3', new Float32Array([0, 0, 0, 1, 0, 0, 2, 0, 0])))
      .setAttribute('JOINTS_0', acc(doc, 'VEC4', new Uint8Array(12)))
      .setAttribute('WEIGHTS_0', acc(doc, 'VEC4', new Float32Array([1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0])))));
    const path = await write(doc, 'names.glb');
    const { model, report } = await loadGltf(path);
    const nodeIndex = (await new NodeIO().read(path)).getRoot().listNodes().findIndex((n) => n.getName() === '' && n.listChildren().length > 0);
    expect(model.skeleton.names).toEqual([`joint_${nodeIndex}`, 'hand', 'hand_2']);
    expect(report.warnings.some((w) => /unnamed joint/.test(w))).toBe(true);
    expect(report.warnings.some((w) => /duplicate joint name/.test(w))).toBe(true);
  });

  it('moves the vertices of a second skin whose IBMs differ by one common transform into the first skin\'s bind space', async () => {
    const { doc, skinned, joints } = armDoc();
    const pos = new Float32Array([0, 0, 0, 1, 0.1, 0, 2, 0, 0.1]);
    const weights = new Float32Array([1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0]);
    const jointsAttr = new Uint8Array([0, 0, 0, 0, 1, 0, 0, 0, 2, 0, 0, 0]);
    const mk = (p: Float32Array) => doc.createPrimitive().setAttribute('POSITION', acc(doc, 'VEC3', p))
      .setAttribute('JOINTS_0', acc(doc, 'VEC4', jointsAttr)).setAttribute('WEIGHTS_0', acc(doc, 'VEC4', weights));
    skinned.setMesh(doc.createMesh('a').addPrimitive(mk(pos)));
    // skin B: same joints (reversed order), vertices stored in another space: p_B = C^-1 p, IBM_B = IBM * C
    const C = mat4.create();
    mat4.fromRotationTranslationScale(C, quat.setAxisAngle(quat.create(), [0, 1, 0], 0.7), [3, -1, 2], [1, 1, 1]);
    const Cinv = mat4.invert(mat4.create(), C)!;
    const posB = new Float32Array(9);
    const v = new Float64Array(3);
    for (let i = 0; i < 3; i++) { v.set(pos.subarray(i * 3, i * 3 + 3)); mat4.transformPoint(v, Cinv, v); posB.set(v, i * 3); }
    const order = [2, 1, 0];
    const ibmB = new Float32Array(48);
    order.forEach((j, k) => ibmB.set(mat4.multiply(mat4.create(), ibmOf(joints[j]), C), k * 16));
    const skinB = doc.createSkin('B').setInverseBindMatrices(acc(doc, 'MAT4', ibmB));
    for (const j of order) skinB.addJoint(joints[j]);
    const jointsB = new Uint8Array([2, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0]); // skin B's indices of root, elbow, hand
    const nodeB = doc.createNode('skinnedB').setSkin(skinB).setMesh(doc.createMesh('b').addPrimitive(doc.createPrimitive()
      .setAttribute('POSITION', acc(doc, 'VEC3', posB)).setAttribute('JOINTS_0', acc(doc, 'VEC4', jointsB)).setAttribute('WEIGHTS_0', acc(doc, 'VEC4', weights))));
    doc.getRoot().listScenes()[0].addChild(nodeB);
    const { model, report } = await loadGltf(await write(doc, 'twoskins.glb'));
    expect(model.skeleton.names).toEqual(['root', 'elbow', 'hand']);
    expect(model.mesh.positions.length).toBe(18);
    for (let i = 0; i < 9; i++) expect(model.mesh.positions[9 + i]).toBeCloseTo(pos[i], 5);
    expect(Array.from(model.mesh.joints.filter((_, i) => i % 8 === 0))).toEqual([0, 1, 2, 0, 1, 2]);
    expect(report.warnings.some((w) => /common transform/.test(w))).toBe(true);
    expect(report.skipped).toEqual([]);
  });

  it('skips (and reports) a second skin whose IBMs differ by different transforms per joint', async () => {
    const { doc, skinned, joints } = armDoc();
    const weights = new Float32Array([1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0]);
    const jointsAttr = new Uint8Array([0, 0, 0, 0, 1, 0, 0, 0, 2, 0, 0, 0]);
    const mk = () => doc.createPrimitive().setAttribute('POSITION', acc(doc, 'VEC3', new Float32Array([0, 0, 0, 1, 0, 0, 2, 0, 0])))
      .setAttribute('JOINTS_0', acc(doc, 'VEC4', jointsAttr)).setAttribute('WEIGHTS_0', acc(doc, 'VEC4', weights));
    skinned.setMesh(doc.createMesh('a').addPrimitive(mk()));
    const ibmB = new Float32Array(48);
    joints.forEach((j, k) => ibmB.set(mat4.multiply(mat4.create(), ibmOf(j), mat4.fromTranslation(mat4.create(), [k, 0, 0])), k * 16));
    const skinB = doc.createSkin('B').setInverseBindMatrices(acc(doc, 'MAT4', ibmB));
    for (const j of joints) skinB.addJoint(j);
    doc.getRoot().listScenes()[0].addChild(doc.createNode('skinnedB').setSkin(skinB).setMesh(doc.createMesh('b').addPrimitive(mk())));
    const { model, report } = await loadGltf(await write(doc, 'badskins.glb'));
    expect(model.mesh.positions.length).toBe(9);
    expect(report.skipped.some((s) => /skins\[1\] 'B'.*not those of the first skin/.test(s))).toBe(true);
  });

  it('loads a .gltf whose buffer is a .bin next to it, as the same file in .glb', async () => {
    const { doc, skinned } = armDoc();
    skinned.setMesh(doc.createMesh('m').addPrimitive(doc.createPrimitive()
      .setAttribute('POSITION', acc(doc, 'VEC3', new Float32Array([0, 0, 0, 1, 0, 0, 2, 0, 0])))
      .setAttribute('JOINTS_0', acc(doc, 'VEC4', new Uint8Array([0, 0, 0, 0, 1, 0, 0, 0, 2, 0, 0, 0])))
      .setAttribute('WEIGHTS_0', acc(doc, 'VEC4', new Float32Array([1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0])))));
    const a = await loadGltf(await write(doc, 'sep.gltf'));
    const b = await loadGltf(await write(doc, 'sep.glb'));
    expect(Array.from(a.model.mesh.positions)).toEqual(Array.from(b.model.mesh.positions));
    expect(Array.from(a.model.skeleton.inverseBindMatrices)).toEqual(Array.from(b.model.skeleton.inverseBindMatrices));
    expect(a.model.name).toBe('sep');
  });
});
