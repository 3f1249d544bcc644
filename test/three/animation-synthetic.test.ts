// Clips on a small file made here (gltf-transform's Document API) that uses
// what the real models do not: STEP and CUBICSPLINE samplers, a joint below a
// folded non-joint node with a rotation and a uniform scale, a constant
// channel on a node above the skeleton that differs from its rest transform,
// and channels the core cannot use (a moving non-joint node above the joints,
// morph weights, a node that is not above any joint). Truth: three.js's
// GLTFLoader + AnimationMixer + SkinnedMesh.applyBoneTransform on the same
// bytes; and both loader routes must read the same clips.
import { describe, expect, it, beforeAll, afterAll } from 'vitest';
import { mkdtempSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { Document, NodeIO } from '@gltf-transform/core';
import type { Node as GNode } from '@gltf-transform/core';
import { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';
import type { GLTF } from 'three/examples/jsm/loaders/GLTFLoader.js';
import { AnimationMixer, Vector3, type SkinnedMesh } from 'three';
import { SamplingJob, createLocalPose, type AnimationClip, type LocalPose } from '../../src/core/anim/index.ts';
import { mat4 } from '../../src/core/math/index.ts';
import type { CharacterModel } from '../../src/core/model.ts';
import { Skeleton } from '../../src/core/skeleton/index.ts';
import { SkinningJob } from '../../src/core/skinning/index.ts';
import { loadGltf } from '../../src/io/gltf.ts';
import { modelFromThree } from '../../src/three/model-from-three.ts';
import { ThreePoseJob } from '../../src/three/pose-from-three.ts';
import { rng } from '../helpers/random.ts';

let dir: string;
beforeAll(() => { dir = mkdtempSync(join(tmpdir(), 'effd-anim-')); });
afterAll(() => { rmSync(dir, { recursive: true, force: true }); });

function unit(q: number[]): number[] { const l = Math.hypot(...q); return q.map((x) => x / l); }
function axisAngle(ax: number[], a: number): number[] { const s = Math.sin(a / 2), l = Math.hypot(...ax); return [ax[0] / l * s, ax[1] / l * s, ax[2] / l * s, Math.cos(a / 2)]; }

/** The file: Top -> Armature -> root -> elbow -> helper (non-joint) -> hand; a skinned strip along the arm. */
function makeDoc(): Uint8Array | Promise<Uint8Array> {
  const doc = new Document();
  const buf = doc.createBuffer();
  const acc = (type: 'SCALAR' | 'VEC3' | 'VEC4' | 'MAT4', a: Float32Array | Uint16Array) => doc.createAccessor().setType(type).setArray(a).setBuffer(buf);
  const top = doc.createNode('Top').setRotation(axisAngle([0, 1, 0], 0.3) as never);
  const armature = doc.createNode('Armature').setRotation(axisAngle([1, 0, 0], -Math.PI / 2) as never).setScale([2, 2, 2]).setTranslation([0, 0.5, 0]);
  const root = doc.createNode('root').setTranslation([0, 0, 0.2]);
  const elbow = doc.createNode('elbow').setTranslation([0.5, 0, 0]).setRotation(axisAngle([0, 0, 1], 0.2) as never);
  const helper = doc.createNode('helper').setRotation(axisAngle([1, 1, 0], 0.7) as never).setScale([1.5, 1.5, 1.5]).setTranslation([0.1, 0.05, 0]);
  const hand = doc.createNode('hand').setTranslation([0.3, 0, 0]).setRotation(axisAngle([0, 1, 1], -0.4) as never).setScale([1, 1.2, 0.9]);
  const loose = doc.createNode('loose').setTranslation([3, 0, 0]);
  top.addChild(armature); armature.addChild(root); root.addChild(elbow); elbow.addChild(helper); helper.addChild(hand);
  const skinned = doc.createNode('skinned');
  const scene = doc.createScene('scene').addChild(top).addChild(skinned).addChild(loose);
  doc.getRoot().setDefaultScene(scene);
  const joints: GNode[] = [root, elbow, hand];
  const ibm = new Float32Array(48);
  joints.forEach((j, k) => { const inv = mat4.create(); mat4.invert(inv, j.getWorldMatrix()); ibm.set(inv, k * 16); });
  const skin = doc.createSkin('skin').setInverseBindMatrices(acc('MAT4', ibm)).setSkeleton(root);
  for (const j of joints) skin.addJoint(j);
  skinned.setSkin(skin);
  // a strip of 24 vertices around the arm's rest world positions, weights blended between neighbouring joints
  const r = rng(11);
  const pos: number[] = [], J: number[] = [], W: number[] = [], idx: number[] = [];
  for (let i = 0; i < 24; i++) {
    const j = i % 3, wp = joints[j].getWorldMatrix();
    pos.push(wp[12] + 0.2 * r() - 0.1, wp[13] + 0.2 * r() - 0.1, wp[14] + 0.2 * r() - 0.1);
    const w = 0.4 + 0.6 * r();
    J.push(j, (j + 1) % 3, 0, 0); W.push(w, 1 - w, 0, 0);
    if (i >= 2) idx.push(i - 2, i - 1, i);
  }
  const prim = doc.createPrimitive()
    .setAttribute('POSITION', acc('VEC3', Float32Array.from(pos)))
    .setAttribute('JOINTS_0', acc('VEC4', Uint16Array.from(J)))
    .setAttribute('WEIGHTS_0', acc('VEC4', Float32Array.from(W)))
    .setIndices(acc('SCALAR', Uint16Array.from(idx)));
  skinned.setMesh(doc.createMesh('arm').addPrimitive(prim));

  const channel = (anim: ReturnType<Document['createAnimation']>, node: GNode, path: 'translation' | 'rotation' | 'scale' | 'weights', interp: 'STEP' | 'LINEAR' | 'CUBICSPLINE', times: number[], values: number[], width: number) => {
    const sampler = doc.createAnimationSampler().setInput(acc('SCALAR', Float32Array.from(times))).setOutput(acc(width === 4 ? 'VEC4' : width === 3 ? 'VEC3' : 'SCALAR', Float32Array.from(values))).setInterpolation(interp);
    anim.addSampler(sampler).addChannel(doc.createAnimationChannel().setTargetNode(node).setTargetPath(path).setSampler(sampler));
  };
  // 'mixed': STEP, CUBICSPLINE (rotation and translation, with tangents), LINEAR scale under the folded helper,
  // and a constant rotation on Top that differs from Top's rest rotation
  const mixed = doc.createAnimation('mixed');
  const T = [0, 0.4, 0.9, 1.5];
  channel(mixed, root, 'translation', 'STEP', T, [0, 0, 0.2, 0.1, 0, 0.2, 0.1, 0.1, 0.3, -0.1, 0, 0.2], 3);
  const cubicRot: number[] = [];
  for (let k = 0; k < T.length; k++) {
    cubicRot.push(...[0.1 * r(), 0.2 * r(), -0.1 * r(), 0.05 * r()]); // in-tangent
    cubicRot.push(...axisAngle([0, 0, 1], 0.2 + 0.6 * Math.sin(k)));
    cubicRot.push(...[0.2 * r(), -0.1 * r(), 0.1 * r(), -0.05 * r()]); // out-tangent
  }
  channel(mixed, elbow, 'rotation', 'CUBICSPLINE', T, cubicRot, 4);
  const cubicT: number[] = [];
  for (let k = 0; k < T.length; k++) cubicT.push(r() - 0.5, r() - 0.5, r() - 0.5, 0.3 + 0.1 * k, 0.05 * k, -0.02 * k, r() - 0.5, r() - 0.5, r() - 0.5);
  channel(mixed, hand, 'translation', 'CUBICSPLINE', T, cubicT, 3);
  channel(mixed, hand, 'scale', 'LINEAR', [0.2, 1.2], [1, 1.2, 0.9, 1.3, 0.8, 1.1], 3);
  const topRot = axisAngle([0, 1, 0], 0.9);
  channel(mixed, top, 'rotation', 'LINEAR', [0, 1.5], [...topRot, ...topRot], 4);
  // unnamed: LINEAR rotations through the folded helper (keys with opposite signs: the shortest path), plus
  // channels the core cannot use: a moving non-joint above the joints is not in this clip (see 'moving');
  // a node above no joint and morph weights are
  const un = doc.createAnimation('');
  const q1 = axisAngle([0, 1, 1], -0.4), q2 = axisAngle([1, 0, 1], 2.5).map((x) => -x);
  channel(un, hand, 'rotation', 'LINEAR', [0, 1, 2], [...q1, ...q2, ...unit([0.1, 0.2, 0.3, 0.9])], 4);
  channel(un, loose, 'translation', 'LINEAR', [0, 2], [3, 0, 0, 3, 1, 0], 3);
  channel(un, skinned, 'weights', 'LINEAR', [0, 2], [0, 1], 1);
  const moving = doc.createAnimation('moving');
  channel(moving, top, 'rotation', 'LINEAR', [0, 1], [...axisAngle([0, 1, 0], 0.3), ...axisAngle([0, 1, 0], 1.3)], 4);
  channel(moving, elbow, 'rotation', 'STEP', [0, 0.5], [...axisAngle([0, 0, 1], 0.2), ...axisAngle([0, 0, 1], 0.8)], 4);
  return new NodeIO().writeBinary(doc);
}

function sampleInto(sk: Skeleton, model: CharacterModel, clip: AnimationClip, t: number): void {
  const job = new SamplingJob();
  const pose = createLocalPose(model.skeleton);
  job.clip = clip; job.rest = model.skeleton; job.output = pose; job.time = t;
  job.run();
  sk.localTranslations.set(pose.translations); sk.localRotations.set(pose.rotations); sk.localScales.set(pose.scales);
  sk.updateWorld();
}
function core(model: CharacterModel, clip: AnimationClip, t: number, pose?: LocalPose): Float32Array {
  const sk = new Skeleton(model.skeleton);
  if (pose) {
    sk.localTranslations.set(pose.translations); sk.localRotations.set(pose.rotations); sk.localScales.set(pose.scales);
    sk.updateWorld();
  } else sampleInto(sk, model, clip, t);
  const job = new SkinningJob();
  job.skinMatrices = sk.skinMatrices; job.positionsIn = model.mesh.positions; job.joints = model.mesh.joints; job.weights = model.mesh.weights;
  job.positionsOut = new Float32Array(model.mesh.positions.length); job.count = model.mesh.positions.length / 3;
  job.validate(); job.run();
  return job.positionsOut;
}
function threePositions(gltf: GLTF): Float32Array {
  gltf.scene.updateMatrixWorld(true);
  let mesh: SkinnedMesh | null = null;
  gltf.scene.traverse((o) => { if ((o as SkinnedMesh).isSkinnedMesh) mesh = o as SkinnedMesh; });
  const m = mesh!, pos = m.geometry.getAttribute('position'), out = new Float32Array(pos.count * 3), v = new Vector3();
  for (let i = 0; i < pos.count; i++) {
    v.fromBufferAttribute(pos, i); m.applyBoneTransform(i, v); v.applyMatrix4(m.matrixWorld);
    out[3 * i] = v.x; out[3 * i + 1] = v.y; out[3 * i + 2] = v.z;
  }
  return out;
}
const maxDist = (a: Float32Array, b: Float32Array) => { let d = 0; for (let i = 0; i < a.length; i += 3) d = Math.max(d, Math.hypot(a[i] - b[i], a[i + 1] - b[i + 1], a[i + 2] - b[i + 2])); return d; };

describe('clips from a synthetic glTF', () => {
  async function load() {
    const bytes = await makeDoc();
    const path = join(dir, 'anim.glb');
    writeFileSync(path, bytes);
    const node = await loadGltf(path);
    const ab = bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength) as ArrayBuffer;
    const gltf = await new Promise<GLTF>((resolve, reject) => new GLTFLoader().parse(ab, '', resolve, reject));
    const three = modelFromThree(gltf.scene, 'anim.glb', { associations: gltf.parser.associations, animations: gltf.animations });
    return { node, gltf, three };
  }

  it('reads every animation, names the unnamed one clip1, keeps the interpolations and reports what it cannot use', async () => {
    const { node, three } = await load();
    const clips = node.model.clips!;
    expect(clips.map((c) => c.name)).toEqual(['mixed', 'clip1', 'moving']);
    expect(three.model.clips!.map((c) => c.name)).toEqual(['mixed', 'clip1', 'moving']);
    const names = node.model.skeleton.names;
    const desc = (c: AnimationClip) => c.channels.map((ch) => `${names[ch.bone]}.${ch.path}:${ch.interpolation}:${ch.times.length}`).sort();
    // root: its STEP translation plus constant rotation and scale (the Top fold changed for this clip)
    expect(desc(clips[0])).toEqual(['elbow.rotation:CUBICSPLINE:4', 'hand.scale:LINEAR:2', 'hand.translation:CUBICSPLINE:4', 'root.rotation:STEP:1', 'root.scale:STEP:1', 'root.translation:STEP:4']);
    expect(desc(clips[1])).toEqual(['hand.rotation:LINEAR:3']);
    expect(desc(clips[2])).toEqual(['elbow.rotation:STEP:2']);
    expect(clips[0].duration).toBeCloseTo(1.5, 6);
    expect(clips[1].duration).toBeCloseTo(2, 6);
    const w = node.report.warnings.join('\n');
    expect(w).toMatch(/morph-target weights channels not used .*clip1.*'skinned'/);
    expect(w).toMatch(/neither joints nor above a joint not used, in 1 clip\(s\) \(clip1\): nodes\[\d+\] 'loose' translation/);
    expect(w).toMatch(/changing values on non-joint nodes above joints not used .*\(moving\): nodes\[\d+\] 'Top' rotation/);
    expect(w).toMatch(/constant channels on non-joint nodes above joints folded exactly .*\(mixed\): nodes\[\d+\] 'Top' rotation/);
    expect(w).not.toMatch(/animation\(s\) in the file, not used/);
    // the same channels on the three.js route, the same sampled values
    const tc = three.model.clips!;
    for (let c = 0; c < 3; c++) {
      expect(desc(tc[c])).toEqual(desc(clips[c]));
      for (let k = 0; k < clips[c].channels.length; k++) {
        const a = clips[c].channels[k], b = tc[c].channels[k];
        for (let i = 0; i < a.values.length; i++) expect(Math.abs(a.values[i] - b.values[i])).toBeLessThan(1e-6);
      }
    }
  });

  for (const [index, name] of [[0, 'mixed'], [1, 'clip1']] as const) {
    it(`'${name}': core skinning equals three.js AnimationMixer at 14 times (STEP, CUBICSPLINE, folds, looping)`, async () => {
      const { node, gltf } = await load();
      const clip = node.model.clips![index];
      const mixer = new AnimationMixer(gltf.scene);
      mixer.clipAction(gltf.animations[index]).play();
      const times = Array.from({ length: 12 }, (_, k) => clip.duration * (k + 0.31) / 12);
      times.push(0, clip.duration * 1.37);
      let worst = 0, moved = 0;
      const rest = core(node.model, { name: 'rest', duration: 0, channels: [] }, 0);
      for (const t of times) {
        mixer.setTime(t);
        const truth = threePositions(gltf), ours = core(node.model, clip, t);
        worst = Math.max(worst, maxDist(ours, truth));
        moved = Math.max(moved, maxDist(ours, rest));
      }
      // the arm is ~2 units long (the Armature scales it by 2)
      expect(worst).toBeLessThan(2e-5);
      expect(moved).toBeGreaterThan(0.1);
    });
  }

  it("ThreePoseJob reads what three.js's mixer plays, even the moving node above the skeleton that clips cannot fold", async () => {
    const { gltf, three } = await load();
    const model = three.model, clip = model.clips![2];
    expect(clip.name).toBe('moving');
    const mixer = new AnimationMixer(gltf.scene);
    mixer.clipAction(gltf.animations[2]).play();
    const job = new ThreePoseJob();
    job.skeleton = model.skeleton; job.bones = three.bones; job.output = createLocalPose(model.skeleton);
    job.validate();
    let worst = 0, sampledOff = 0;
    for (const t of [0.1, 0.3, 0.55, 0.8, 0.95]) {
      mixer.setTime(t);
      const truth = threePositions(gltf);
      job.run();
      worst = Math.max(worst, maxDist(core(model, clip, t, job.output), truth));
      sampledOff = Math.max(sampledOff, maxDist(core(model, clip, t), truth));
    }
    expect(worst).toBeLessThan(2e-5);
    expect(sampledOff).toBeGreaterThan(0.1); // the clip dropped Top's rotation (reported): three.js turns the whole arm
  });

  it('refuses key times that do not increase, naming the animation, channel and sampler', async () => {
    const doc = new Document();
    const buf = doc.createBuffer();
    const a = (type: 'SCALAR' | 'VEC3' | 'VEC4' | 'MAT4', x: Float32Array | Uint16Array) => doc.createAccessor().setType(type).setArray(x).setBuffer(buf);
    const j = doc.createNode('j'), m = doc.createNode('m');
    doc.getRoot().setDefaultScene(doc.createScene().addChild(j).addChild(m));
    const skin = doc.createSkin().addJoint(j);
    m.setSkin(skin).setMesh(doc.createMesh().addPrimitive(doc.createPrimitive()
      .setAttribute('POSITION', a('VEC3', new Float32Array([0, 0, 0, 1, 0, 0, 0, 1, 0])))
      .setAttribute('JOINTS_0', a('VEC4', new Uint16Array(12)))
      .setAttribute('WEIGHTS_0', a('VEC4', new Float32Array([1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0])))));
    const s = doc.createAnimationSampler().setInput(a('SCALAR', new Float32Array([0, 0.5, 0.5]))).setOutput(a('VEC3', new Float32Array(9)));
    doc.createAnimation('bad').addSampler(s).addChannel(doc.createAnimationChannel().setTargetNode(j).setTargetPath('translation').setSampler(s));
    const path = join(dir, 'bad-times.glb');
    writeFileSync(path, await new NodeIO().writeBinary(doc));
    await expect(loadGltf(path)).rejects.toThrow(/animations\[0\] 'bad'\.channels\[0\] \(.*samplers\[0\]\): sampler input\[2\]: expected strictly increasing key times/);
  });
});
