// The built-in character's clips: valid, seamless loops, finite, the rest
// pose and mesh untouched, and amplitudes that look like what they are named
// (checked on joint positions computed by the Skeleton from sampled poses).
import { describe, expect, it } from 'vitest';
import { SamplingJob, createLocalPose, validateClip, type AnimationClip } from '../../../src/core/anim/index.ts';
import { BUILTIN_CLIP_NAMES, BUILTIN_LIMITS, BUILTIN_PROPORTIONS, createBuiltinCharacter } from '../../../src/core/builtin/index.ts';
import { Skeleton } from '../../../src/core/skeleton/index.ts';
import { SkinningJob } from '../../../src/core/skinning/index.ts';
import type { CharacterModel } from '../../../src/core/model.ts';

const model = createBuiltinCharacter();
const clip = (name: string) => model.clips!.find((c) => c.name === name)!;

function posed(m: CharacterModel, c: AnimationClip, t: number, loop = true): Skeleton {
  const job = new SamplingJob();
  const pose = createLocalPose(m.skeleton);
  job.clip = c; job.rest = m.skeleton; job.output = pose; job.time = t; job.loop = loop;
  job.run();
  const sk = new Skeleton(m.skeleton);
  sk.localTranslations.set(pose.translations); sk.localRotations.set(pose.rotations); sk.localScales.set(pose.scales);
  sk.updateWorld();
  return sk;
}
const joint = (sk: Skeleton, name: string) => Array.from(sk.jointPosition(new Float64Array(3), sk.boneIndex(name)));
/** World position of a bone's tail. */
function tip(sk: Skeleton, name: string): number[] {
  const b = sk.boneIndex(name), w = sk.world.subarray(16 * b, 16 * b + 16), l = sk.localTail(new Float64Array(3), b);
  return [0, 1, 2].map((r) => w[r] * l[0] + w[4 + r] * l[1] + w[8 + r] * l[2] + w[12 + r]);
}
const dist = (a: number[], b: number[]) => Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
function times(c: AnimationClip, n = 60): number[] { return Array.from({ length: n + 1 }, (_, k) => (k / n) * c.duration); }

describe('built-in clips', () => {
  it('are idle, walk and wave, valid for the skeleton, with finite keys', () => {
    expect(model.clips!.map((c) => c.name)).toEqual([...BUILTIN_CLIP_NAMES]);
    for (const c of model.clips!) {
      validateClip(c, model.skeleton.names.length, c.name); // throws on any non-finite or malformed key
      expect(c.duration).toBeGreaterThan(0.5);
      expect(c.channels.length).toBeGreaterThan(3);
    }
  });

  it('loop without a seam: the pose at the duration is the pose at 0, and the motion is continuous across the wrap', () => {
    for (const c of model.clips!) {
      const a = posed(model, c, 0, false), b = posed(model, c, c.duration, false);
      for (let i = 0; i < a.world.length; i++) expect(Math.abs(a.world[i] - b.world[i]), `${c.name} world[${i}]`).toBeLessThan(1e-12);
      // one key step before and after the wrap moves the hands and feet as little as one key step anywhere
      const dt = 1 / 60;
      let step = 0;
      for (const t of times(c, 40)) step = Math.max(step, dist(tip(posed(model, c, t), 'hand.L'), tip(posed(model, c, t + dt), 'hand.L')));
      const across = dist(tip(posed(model, c, c.duration - dt / 2), 'hand.L'), tip(posed(model, c, c.duration + dt / 2), 'hand.L'));
      expect(across).toBeLessThanOrEqual(step * 1.01 + 1e-9);
    }
  });

  it('leave the rest pose and mesh of the model as they were (clips are extra data)', () => {
    const rest = new Skeleton(model.skeleton);
    const other = createBuiltinCharacter();
    expect(Array.from(other.mesh.positions)).toEqual(Array.from(model.mesh.positions));
    // the wave starts and ends at rest
    const w0 = posed(model, clip('wave'), 0, false);
    for (let i = 0; i < w0.world.length; i++) expect(Math.abs(w0.world[i] - rest.world[i])).toBeLessThan(1e-6);
  });

  it('idle: breathing and a weight shift of millimetres to a few centimetres, the feet nearly still', () => {
    const c = clip('idle'), rest = new Skeleton(model.skeleton);
    let maxHead = 0, maxHips = 0, maxFoot = 0, maxHand = 0;
    for (const t of times(c)) {
      const sk = posed(model, c, t);
      maxHead = Math.max(maxHead, dist(tip(sk, 'head'), tip(rest, 'head')));
      maxHips = Math.max(maxHips, dist(joint(sk, 'hips'), joint(rest, 'hips')));
      maxFoot = Math.max(maxFoot, dist(tip(sk, 'foot.L'), tip(rest, 'foot.L')), dist(tip(sk, 'foot.R'), tip(rest, 'foot.R')));
      maxHand = Math.max(maxHand, dist(tip(sk, 'hand.L'), tip(rest, 'hand.L')));
    }
    expect(maxHips).toBeGreaterThan(0.008); expect(maxHips).toBeLessThan(0.03);
    expect(maxHead).toBeGreaterThan(0.01); expect(maxHead).toBeLessThan(0.08);
    expect(maxHand).toBeGreaterThan(0.01); expect(maxHand).toBeLessThan(0.1);
    expect(maxFoot).toBeLessThan(0.03);
  });

  it('walk: the feet alternate forward and back by tens of centimetres, lift off in the swing, stay above the ground, arms swing against the legs', () => {
    const c = clip('walk');
    let minZ = Infinity, maxZ = -Infinity, maxLift = 0, minY = Infinity;
    let opposite = 0, samples = 0;
    const ts = times(c);
    const handZ = ts.map((t) => tip(posed(model, c, t), 'hand.L')[2]);
    const meanZ = handZ.reduce((a, b) => a + b, 0) / handZ.length;
    for (const [k, t] of ts.entries()) {
      const sk = posed(model, c, t);
      const fl = joint(sk, 'foot.L'), fr = joint(sk, 'foot.R');
      minZ = Math.min(minZ, fl[2]); maxZ = Math.max(maxZ, fl[2]);
      maxLift = Math.max(maxLift, fl[1] - BUILTIN_PROPORTIONS.ankleY);
      minY = Math.min(minY, tip(sk, 'foot.L')[1], tip(sk, 'foot.R')[1], fl[1], fr[1]);
      // left hand forward when the right knee is forward (the knee follows the thigh alone)
      const hl = handZ[k] - meanZ;
      const kr = joint(sk, 'shin.R')[2];
      if (Math.abs(kr) > 0.03) { samples++; if (Math.sign(hl) === Math.sign(kr)) opposite++; }
    }
    expect(maxZ - minZ).toBeGreaterThan(0.2); expect(maxZ - minZ).toBeLessThan(0.6);
    expect(maxLift).toBeGreaterThan(0.03);
    expect(minY).toBeGreaterThan(-0.03);
    expect(opposite / samples).toBeGreaterThan(0.9);
    // in place: the hips do not travel
    const h0 = joint(posed(model, c, 0), 'hips'), h1 = joint(posed(model, c, 0.5), 'hips');
    expect(Math.hypot(h0[0] - h1[0], h0[2] - h1[2])).toBeLessThan(1e-6);
  });

  it('wave: the right hand goes up above the head and moves side to side, the left arm keeps its rest pose', () => {
    const c = clip('wave');
    const left = ['shoulder.L', 'upperarm.L', 'forearm.L', 'hand.L'].map((n) => model.skeleton.names.indexOf(n));
    const xs: number[] = [];
    for (const t of [0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.1, 1.2, 1.3, 1.4, 1.5]) {
      const sk = posed(model, c, t);
      const h = tip(sk, 'hand.R');
      expect(h[1], `t = ${t}`).toBeGreaterThan(BUILTIN_PROPORTIONS.headY);
      expect(h[0]).toBeLessThan(-0.2); // out to the right side
      xs.push(h[0]);
      for (const b of left) for (let i = 0; i < 4; i++) expect(sk.localRotations[4 * b + i]).toBe(model.skeleton.restRotations[4 * b + i]);
    }
    expect(Math.max(...xs) - Math.min(...xs)).toBeGreaterThan(0.08);
  });

  it('keep every joint inside BUILTIN_LIMITS (cones about the bone, the elbow hinge 0..150 degrees)', () => {
    for (const c of model.clips!) {
      for (const t of times(c, 80)) {
        const sk = posed(model, c, t);
        for (const [bone, limit] of Object.entries(BUILTIN_LIMITS)) {
          const b = sk.boneIndex(bone);
          const r = model.skeleton.restRotations.subarray(4 * b, 4 * b + 4), q = sk.localRotations.subarray(4 * b, 4 * b + 4);
          // D = rest^-1 * q, in the joint's rest frame
          const [ax, ay, az, aw] = [-r[0], -r[1], -r[2], r[3]], [bx, by, bz, bw] = q;
          let d = [aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw, aw * bw - ax * bx - ay * by - az * bz];
          if (d[3] < 0) d = d.map((x) => -x);
          const at = `${c.name} t=${t.toFixed(3)} ${bone}`;
          if (limit.kind === 'hinge') {
            expect(Math.hypot(d[1], d[2]), at).toBeLessThan(1e-6); // about local x only
            const angle = 2 * Math.atan2(d[0], d[3]);
            expect(angle, at).toBeGreaterThanOrEqual(limit.min! - 1e-9);
            expect(angle, at).toBeLessThanOrEqual(limit.max!);
          } else {
            // swing: the bone's direction (local +y) turned by D, angle to the rest direction
            const [x, y, z, w] = d;
            const dy = [2 * (x * y - w * z), 1 - 2 * (x * x + z * z), 2 * (y * z + w * x)];
            expect(Math.acos(Math.min(1, dy[1])), at).toBeLessThanOrEqual(limit.maxAngle);
          }
        }
      }
    }
  });

  it('deform the mesh finitely at every key time (skinning the sampled poses)', () => {
    const job = new SkinningJob();
    job.positionsIn = model.mesh.positions; job.joints = model.mesh.joints; job.weights = model.mesh.weights;
    job.positionsOut = new Float32Array(model.mesh.positions.length); job.count = model.mesh.positions.length / 3;
    for (const c of model.clips!) {
      for (const t of times(c, 12)) {
        job.skinMatrices = posed(model, c, t).skinMatrices;
        job.validate(); job.run();
        let bad = 0;
        for (const v of job.positionsOut) if (!Number.isFinite(v)) bad++;
        expect(bad, `${c.name} at ${t}`).toBe(0);
      }
    }
  });
});
