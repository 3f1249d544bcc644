/**
 * Animation sampling, one core:
 * - 'sample': SamplingJob.run() playing a clip forward at 60 frames/s
 *   (looping), microseconds per frame: the built-in character's `walk`
 *   (13 bones, LINEAR, 30 keys/s) and a dense synthetic clip (100 bones,
 *   translation + rotation + scale each, 2,000 CUBICSPLINE keys per channel);
 * - 'blend': BlendJob.run() cross-fading two poses of the built-in skeleton
 *   (19 bones, slerp), microseconds per frame.
 */
import { BlendJob, SamplingJob, createLocalPose, type AnimationClip, type ClipChannel, createBuiltinCharacter, type SkeletonDesc } from 'elastic-ffd/core';
import { seededRandom, type BenchCase, type BenchSuite } from '../suite.ts';

function denseClip(bones: number, keys: number): { skeleton: SkeletonDesc; clip: AnimationClip } {
  const r = seededRandom(5);
  const skeleton: SkeletonDesc = {
    names: Array.from({ length: bones }, (_, i) => `b${i}`),
    parents: Int32Array.from({ length: bones }, (_, i) => i - 1),
    restTranslations: new Float64Array(3 * bones), restRotations: new Float64Array(4 * bones).map((_, i) => (i % 4 === 3 ? 1 : 0)),
    restScales: new Float64Array(3 * bones).fill(1), inverseBindMatrices: new Float64Array(16 * bones),
  };
  const channels: ClipChannel[] = [];
  const times = Float32Array.from({ length: keys }, (_, k) => k / 30);
  for (let b = 0; b < bones; b++) {
    for (const path of ['translation', 'rotation', 'scale'] as const) {
      const w = path === 'rotation' ? 4 : 3;
      const values = new Float32Array(3 * w * keys).map(() => r() - 0.5);
      channels.push({ bone: b, path, interpolation: 'CUBICSPLINE', times, values });
    }
  }
  return { skeleton, clip: { name: 'dense', duration: times[keys - 1], channels } };
}

function sampleCase(label: string, make: () => { skeleton: SkeletonDesc; clip: AnimationClip }): BenchCase {
  let job: SamplingJob | null = null;
  let t = 0;
  return {
    name: 'sample',
    params: { clip: label },
    unit: 'us',
    measure: 'time',
    setup() {
      const { skeleton, clip } = make();
      job = new SamplingJob();
      job.clip = clip; job.rest = skeleton; job.output = createLocalPose(skeleton); job.loop = true;
      job.validate();
      this.params.bones = skeleton.names.length;
      this.params.channels = clip.channels.length;
    },
    run() { t += 1 / 60; job!.time = t; job!.run(); },
    teardown() { job = null; },
  };
}

function blendCase(): BenchCase {
  let job: BlendJob | null = null;
  let t = 0;
  return {
    name: 'blend',
    params: { skeleton: 'builtin', rotation: 'slerp' },
    unit: 'us',
    measure: 'time',
    setup() {
      const model = createBuiltinCharacter();
      const a = createLocalPose(model.skeleton), b = createLocalPose(model.skeleton);
      const walk = new SamplingJob(), wave = new SamplingJob();
      walk.clip = model.clips![1]; walk.rest = model.skeleton; walk.output = a; walk.time = 0.3; walk.run();
      wave.clip = model.clips![2]; wave.rest = model.skeleton; wave.output = b; wave.time = 1.0; wave.run();
      job = new BlendJob();
      job.a = a; job.b = b; job.output = createLocalPose(model.skeleton);
      job.validate();
    },
    run() { t += 1 / 60; job!.weight = 0.5 + 0.5 * Math.sin(t); job!.run(); },
    teardown() { job = null; },
  };
}

export const suite: BenchSuite = {
  name: 'anim',
  description: 'animation sampling (SamplingJob) and cross-fading (BlendJob)',
  cases: () => [
    sampleCase('builtin-walk', () => { const m = createBuiltinCharacter(); return { skeleton: m.skeleton, clip: m.clips![1] }; }),
    sampleCase('dense-100-bones-cubic', () => denseClip(100, 2000)),
    blendCase(),
  ],
};
