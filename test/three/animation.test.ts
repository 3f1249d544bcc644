// Clips read from real files, checked against three.js itself:
// - the Node reader (gltf-transform) and the three.js route (GLTFLoader's
//   AnimationClips through modelFromThree) give the same clips and the same
//   sampled pose;
// - with no reach, the core's deformed positions (SamplingJob -> Skeleton ->
//   SkinningJob) equal what three.js computes for the same clip played by its
//   AnimationMixer on GLTFLoader's scene (SkinnedMesh.applyBoneTransform and
//   matrixWorld, the CPU version of its skinning shader), within 1e-5 of the
//   model height, at 12 times spread over the clip and one past its end
//   (looping).
// Morph targets are not deformed by the core, so three.js's vertices are
// taken without their morph offsets (the base position attribute through
// applyBoneTransform; RobotExpressive's Head has morph targets whose weights
// its clips animate).
import { describe, expect, it } from 'vitest';
import { readFileSync } from 'node:fs';
import { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';
import type { GLTF } from 'three/examples/jsm/loaders/GLTFLoader.js';
import { AnimationMixer, Vector3, type Mesh, type Object3D, type SkinnedMesh } from 'three';
import { SamplingJob, createLocalPose, type AnimationClip, type LocalPose } from '../../src/core/anim/index.ts';
import type { CharacterModel } from '../../src/core/model.ts';
import { Skeleton } from '../../src/core/skeleton/index.ts';
import { SkinningJob } from '../../src/core/skinning/index.ts';
import { loadGltf } from '../../src/io/gltf.ts';
import { modelFromThree } from '../../src/three/model-from-three.ts';
import { ThreePoseJob } from '../../src/three/pose-from-three.ts';
import type { LoadReport } from '../../src/core/scene/report.ts';
import { HAVE_MODELS, glbWithoutTextures, modelPath, modelStats } from '../io/models.ts';

function parse(file: string): Promise<GLTF> {
  const data = glbWithoutTextures(readFileSync(modelPath(file)));
  return new Promise((resolve, reject) => new GLTFLoader().parse(data, '', resolve, reject));
}
const height = (file: string) => modelStats().find((s) => s.file === file)!.threejs!.restPoseBox.size[1];

function sample(model: CharacterModel, clip: AnimationClip, t: number, out = createLocalPose(model.skeleton)): LocalPose {
  const job = new SamplingJob();
  job.clip = clip; job.rest = model.skeleton; job.output = out; job.time = t; job.loop = true;
  job.run();
  return out;
}

/** World positions from the core: sampled pose (or the given one) -> Skeleton.updateWorld -> SkinningJob. */
function coreDeform(model: CharacterModel, clip: AnimationClip, t: number, given?: LocalPose): Float32Array {
  const sk = new Skeleton(model.skeleton);
  const pose = given ?? sample(model, clip, t);
  sk.localTranslations.set(pose.translations); sk.localRotations.set(pose.rotations); sk.localScales.set(pose.scales);
  sk.updateWorld();
  const job = new SkinningJob();
  job.skinMatrices = sk.skinMatrices; job.positionsIn = model.mesh.positions; job.joints = model.mesh.joints; job.weights = model.mesh.weights;
  job.positionsOut = new Float32Array(model.mesh.positions.length); job.count = model.mesh.positions.length / 3;
  job.validate(); job.run();
  return job.positionsOut;
}

/** World positions three.js gives the same vertices (the report's parts in order), morph targets left out. */
function threeDeform(gltf: GLTF, report: LoadReport): Float32Array {
  gltf.scene.updateMatrixWorld(true);
  const byPart = new Map<string, Mesh>();
  gltf.scene.traverse((o: Object3D) => {
    const a = gltf.parser.associations.get(o);
    if ((o as Mesh).isMesh && a?.meshes !== undefined) byPart.set(`${a.meshes}/${a.primitives ?? 0}`, o as Mesh);
  });
  const out = new Float32Array(report.vertices * 3);
  const v = new Vector3();
  for (const p of report.parts) {
    const m = byPart.get(`${p.mesh}/${p.primitive}`)!;
    expect(m, p.where).toBeDefined();
    const pos = m.geometry.getAttribute('position');
    expect(pos.count).toBe(p.vertexCount);
    const skinned = (m as SkinnedMesh).isSkinnedMesh;
    for (let i = 0; i < p.vertexCount; i++) {
      v.fromBufferAttribute(pos, i);
      if (skinned) (m as SkinnedMesh).applyBoneTransform(i, v);
      v.applyMatrix4(m.matrixWorld);
      out.set([v.x, v.y, v.z], (p.firstVertex + i) * 3);
    }
  }
  return out;
}

function maxDist(a: Float32Array, b: Float32Array): number {
  let d = 0;
  for (let i = 0; i < a.length; i += 3) d = Math.max(d, Math.hypot(a[i] - b[i], a[i + 1] - b[i + 1], a[i + 2] - b[i + 2]));
  return d;
}

const CASES: { file: string; clips: string[] }[] = [
  { file: 'CesiumMan.glb', clips: ['clip0'] },
  { file: 'RobotExpressive.glb', clips: ['Walking', 'Wave', 'Dance'] },
  { file: 'BrainStem.glb', clips: ['clip0'] },
];

describe.skipIf(!HAVE_MODELS)('glTF clips against three.js', () => {
  const routeFiles = modelStats().map((s) => s.file).filter((f) => f.endsWith('.glb'));
  for (const file of routeFiles) {
    it(`${file}: the Node and three.js routes read the same clips and sample the same pose`, async () => {
      const gltf = await parse(file);
      const three = modelFromThree(gltf.scene, file, { associations: gltf.parser.associations, animations: gltf.animations });
      const node = await loadGltf(modelPath(file));
      const a = three.model.clips!, b = node.model.clips!;
      expect(a.map((c) => c.name)).toEqual(b.map((c) => c.name));
      expect(a.length).toBe(gltf.animations.length);
      const size = height(file);
      for (let c = 0; c < a.length; c++) {
        expect(a[c].duration).toBeCloseTo(b[c].duration, 6);
        expect(a[c].duration).toBeCloseTo(gltf.animations[c].duration, 6);
        expect(a[c].channels.map((x) => [x.bone, x.path, x.interpolation, x.times.length])).toEqual(b[c].channels.map((x) => [x.bone, x.path, x.interpolation, x.times.length]));
        for (let k = 0; k < 10; k++) {
          const t = a[c].duration * (k + 0.5) / 10;
          const pa = sample(three.model, a[c], t), pb = sample(node.model, b[c], t);
          for (let i = 0; i < pa.translations.length; i++) expect(Math.abs(pa.translations[i] - pb.translations[i])).toBeLessThan(1e-6 * size);
          for (let i = 0; i < pa.rotations.length; i += 4) {
            const d = Math.abs(pa.rotations[i] * pb.rotations[i] + pa.rotations[i + 1] * pb.rotations[i + 1] + pa.rotations[i + 2] * pb.rotations[i + 2] + pa.rotations[i + 3] * pb.rotations[i + 3]);
            expect(d).toBeGreaterThan(1 - 1e-9);
          }
        }
      }
    });
  }

  for (const { file, clips } of CASES) {
    for (const name of clips) {
      it(`${file} '${name}': core skinning of the sampled pose equals three.js SkinnedMesh + AnimationMixer within 1e-5 of the height`, async () => {
        const gltf = await parse(file);
        const { model, report } = await loadGltf(modelPath(file));
        const clip = model.clips!.find((c) => c.name === name)!;
        const index = model.clips!.indexOf(clip);
        const mixer = new AnimationMixer(gltf.scene);
        mixer.clipAction(gltf.animations[index]).play();
        const size = height(file);
        const times = Array.from({ length: 12 }, (_, k) => clip.duration * (k + 0.37) / 12);
        times.push(clip.duration * 1.29); // past the end: both loop
        let worst = 0, worstUnit = 0;
        for (const t of times) {
          mixer.setTime(t);
          const truth = threeDeform(gltf, report);
          const ours = coreDeform(model, clip, t);
          const d = maxDist(ours, truth);
          worst = Math.max(worst, d);
          expect(d, `t = ${t}`).toBeLessThan(1e-5 * size);
          // three.js composes bone matrices from the interpolated quaternions as they are; the core normalises
          // them (glTF rotations are unit quaternions). BrainStem's keys are up to 1e-5 off unit length, which is
          // most of the difference above: with three's bone quaternions normalised the routes agree ~10x closer.
          const saved: [Object3D, number[]][] = [];
          gltf.scene.traverse((o) => { if ((o as { isBone?: boolean }).isBone) { saved.push([o, o.quaternion.toArray()]); o.quaternion.normalize(); } });
          worstUnit = Math.max(worstUnit, maxDist(ours, threeDeform(gltf, report)));
          for (const [o, q] of saved) o.quaternion.fromArray(q);
        }
        expect(worstUnit).toBeLessThan(1e-6 * size);
        // the clip does move the mesh (not a comparison of two rest poses)
        const rest = threeDeform(await parse(file), report);
        expect(maxDist(coreDeform(model, clip, times[5]), rest)).toBeGreaterThan(0.01 * size);
        console.log(`${file} '${name}': worst core vs three.js distance ${(worst / size).toExponential(2)} of the height over ${times.length} times (${(worstUnit / size).toExponential(2)} with three's bone quaternions normalised)`);
      });
    }
  }

  for (const { file, clips } of CASES) {
    it(`${file} '${clips[0]}': AnimationMixer driving three.js's bones, read back with ThreePoseJob, gives the sampled pose`, async () => {
      const gltf = await parse(file);
      const { model, report, bones } = modelFromThree(gltf.scene, file, { associations: gltf.parser.associations, animations: gltf.animations });
      const clip = model.clips!.find((c) => c.name === clips[0])!;
      const mixer = new AnimationMixer(gltf.scene);
      mixer.clipAction(gltf.animations[model.clips!.indexOf(clip)]).play();
      const job = new ThreePoseJob();
      job.skeleton = model.skeleton; job.bones = bones; job.output = createLocalPose(model.skeleton);
      job.validate();
      const size = height(file);
      expect(report.joints).toBe(bones.length);
      for (let k = 0; k < 10; k++) {
        const t = clip.duration * (k + 0.43) / 10;
        mixer.setTime(t);
        gltf.scene.updateMatrixWorld(true);
        job.run();
        const sampled = sample(model, clip, t);
        for (let i = 0; i < sampled.translations.length; i++) expect(Math.abs(job.output.translations[i] - sampled.translations[i])).toBeLessThan(1e-5 * size);
        // the two poses skin the mesh to the same place (three.js leaves BrainStem's slightly non-unit keys unnormalised: 1e-5)
        expect(maxDist(coreDeform(model, clip, t, job.output), coreDeform(model, clip, t))).toBeLessThan(1e-5 * size);
      }
    });
  }
});
