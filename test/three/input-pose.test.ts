// The two animation routes into a Character (issue 9): the core playing
// model.clips (ClipPlayer: SamplingJob), and three.js's AnimationMixer driving
// GLTFLoader's scene, read back with ThreePoseJob and fed as the input pose
// (Character.setInputPose). Same model, rig and reach on both: the deformed
// positions agree within 1e-5 of the model height at every checked frame.
import { describe, expect, it } from 'vitest';
import { readFileSync } from 'node:fs';
import { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';
import type { GLTF } from 'three/examples/jsm/loaders/GLTFLoader.js';
import { AnimationMixer } from 'three';
import { createLocalPose } from '../../src/core/anim/pose.ts';
import { Character } from '../../src/core/character/index.ts';
import { autoRig } from '../../src/core/rig/autorig.ts';
import { modelFromThree } from '../../src/three/model-from-three.ts';
import { ThreePoseJob } from '../../src/three/pose-from-three.ts';
import { HAVE_MODELS, glbWithoutTextures, modelPath } from '../io/models.ts';

function parse(file: string): Promise<GLTF> {
  const data = glbWithoutTextures(readFileSync(modelPath(file)));
  return new Promise((resolve, reject) => new GLTFLoader().parse(data, '', resolve, reject));
}

describe.skipIf(!HAVE_MODELS)('Character: clip player vs AnimationMixer input pose', () => {
  it('CesiumMan walking and reaching: the same output from either route', async () => {
    const gltf = await parse('CesiumMan.glb');
    const { model, bones } = modelFromThree(gltf.scene, 'CesiumMan', { associations: gltf.parser.associations, animations: gltf.animations });
    const rig = autoRig(model).rig;
    const a = new Character(model, rig), b = new Character(model, rig);
    a.play(0, { crossFade: 0 });
    const mixer = new AnimationMixer(gltf.scene);
    mixer.clipAction(gltf.animations[0]).play();
    const job = new ThreePoseJob();
    const input = createLocalPose(model.skeleton);
    job.skeleton = model.skeleton; job.bones = bones; job.output = input;
    job.validate();
    b.setInputPose(input);
    let lo = Infinity, hi = -Infinity;
    for (let i = 1; i < a.positions.length; i += 3) { lo = Math.min(lo, a.positions[i]); hi = Math.max(hi, a.positions[i]); }
    const tol = 1e-5 * (hi - lo);
    const root = a.chainRoot(new Float64Array(3), 0);
    const target = [root[0] + 0.3 * (hi - lo), root[1], root[2] + 0.2 * (hi - lo)];
    a.reach(0, target); b.reach(0, target);
    const dt = 1 / 30;
    let worst = 0;
    for (let f = 1; f <= 75; f++) {
      mixer.update(dt); gltf.scene.updateMatrixWorld(true); job.run();
      a.update(dt); b.update(dt);
      if (f % 5 === 0) for (let i = 0; i < a.positions.length; i++) worst = Math.max(worst, Math.abs(a.positions[i] - b.positions[i]));
      if (f === 45) { a.reach(0, null); b.reach(0, null); }
    }
    console.log(`[input-pose] CesiumMan: worst vertex difference ${worst.toExponential(2)} (1e-5 of the height: ${tol.toExponential(2)})`);
    expect(a.limbs[0].stretch).toBeGreaterThan(1); // the reach did something
    expect(worst).toBeLessThan(tol);
  });
});
