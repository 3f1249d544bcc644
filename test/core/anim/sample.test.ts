// The sampler against the glTF 2.0 animation rules (spec 3.11, Appendix C),
// with values computed by hand here, and the cross-fade against its endpoints.
import { describe, expect, it } from 'vitest';
import { execFileSync } from 'node:child_process';
import { join } from 'node:path';
import { BlendJob, SamplingJob, createLocalPose, findKey, type AnimationClip, type ClipChannel, type LocalPose } from '../../../src/core/anim/index.ts';
import type { SkeletonDesc } from '../../../src/core/model.ts';
import { ElasticFFDError } from '../../../src/core/errors.ts';
import { rng } from '../../helpers/random.ts';

const root = join(import.meta.dirname, '../../..');

/** A 3-bone chain with distinctive rest values. */
function skeleton(): SkeletonDesc {
  return {
    names: ['a', 'b', 'c'],
    parents: Int32Array.from([-1, 0, 1]),
    restTranslations: Float64Array.from([0.5, 0.25, 0.125, 0, 1, 0, 0, 1, 0]),
    restRotations: Float64Array.from([0, 0, 0, 1, 0, 0, Math.SQRT1_2, Math.SQRT1_2, 0, 0, 0, 1]),
    restScales: Float64Array.from([1, 1, 1, 2, 2, 2, 1, 3, 1]),
    inverseBindMatrices: new Float64Array(48),
  };
}
function ch(bone: number, path: ClipChannel['path'], interpolation: ClipChannel['interpolation'], times: number[], values: number[]): ClipChannel {
  return { bone, path, interpolation, times: Float32Array.from(times), values: Float32Array.from(values) };
}
function clipOf(channels: ClipChannel[], name = 'c'): AnimationClip {
  let duration = 0;
  for (const c of channels) duration = Math.max(duration, c.times[c.times.length - 1]);
  return { name, duration, channels };
}
function sampler(clip: AnimationClip, loop = false): { job: SamplingJob; out: LocalPose; at: (t: number) => LocalPose } {
  const job = new SamplingJob();
  const out = createLocalPose(skeleton());
  job.clip = clip; job.rest = skeleton(); job.output = out; job.loop = loop;
  job.validate();
  return { job, out, at: (t) => { job.time = t; job.run(); return out; } };
}
const T = (p: LocalPose, b: number) => Array.from(p.translations.subarray(3 * b, 3 * b + 3));
const R = (p: LocalPose, b: number) => Array.from(p.rotations.subarray(4 * b, 4 * b + 4));
const S = (p: LocalPose, b: number) => Array.from(p.scales.subarray(3 * b, 3 * b + 3));
function close(a: number[], b: number[], eps = 1e-6): void {
  expect(a.length).toBe(b.length);
  for (let i = 0; i < a.length; i++) expect(Math.abs(a[i] - b[i]), `[${i}] ${a} vs ${b}`).toBeLessThanOrEqual(eps);
}
/** Same rotation (q and -q are one rotation). */
function sameRot(a: number[], b: number[], eps = 1e-6): void {
  const d = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3];
  close(d < 0 ? a.map((x) => -x) : a, b, eps);
}

describe('SamplingJob: glTF interpolation rules', () => {
  it('STEP holds each key until the next one; clamps before the first and after the last key', () => {
    const { at } = sampler(clipOf([ch(1, 'translation', 'STEP', [0.5, 1, 2], [0, 0, 0, 1, 2, 3, 5, 5, 5])]));
    close(T(at(0), 1), [0, 0, 0]); // before the first key: the first value
    close(T(at(0.75), 1), [0, 0, 0]);
    close(T(at(1), 1), [1, 2, 3]); // at a key: that key
    close(T(at(1.999), 1), [1, 2, 3]);
    close(T(at(2), 1), [5, 5, 5]);
    close(T(at(7), 1), [5, 5, 5]); // after the last key
  });

  it('LINEAR lerps translation and scale by (t - t_k) / (t_k+1 - t_k)', () => {
    const { at } = sampler(clipOf([
      ch(0, 'translation', 'LINEAR', [1, 3], [0, 0, 0, 2, 4, -6]),
      ch(2, 'scale', 'LINEAR', [1, 3], [1, 1, 1, 3, 5, 1]),
    ]));
    close(T(at(1.5), 0), [0.5, 1, -1.5]); // u = 0.25
    close(S(at(2), 2), [2, 3, 1]); // u = 0.5
    close(T(at(0), 0), [0, 0, 0]);
    close(S(at(10), 2), [3, 5, 1]);
  });

  it('LINEAR rotations slerp at constant angular speed', () => {
    const s = Math.sin(Math.PI / 4), c = Math.cos(Math.PI / 4);
    // identity -> 90 degrees about z
    const { at } = sampler(clipOf([ch(0, 'rotation', 'LINEAR', [0, 1], [0, 0, 0, 1, 0, 0, s, c])]));
    for (const u of [0.1, 0.3, 0.5, 0.9]) {
      const h = (u * Math.PI / 2) / 2;
      close(R(at(u), 0), [0, 0, Math.sin(h), Math.cos(h)]);
    }
  });

  it('LINEAR rotations take the shortest path when the keys have opposite signs', () => {
    // key 1 is -(90 degrees about z), stored as 270 degrees about z: the same rotation;
    // the shortest path passes 45 degrees about z, the long way would pass 135 degrees
    const s = Math.sin(3 * Math.PI / 4), c = Math.cos(3 * Math.PI / 4);
    const { at } = sampler(clipOf([ch(0, 'rotation', 'LINEAR', [0, 1], [0, 0, 0, 1, 0, 0, s, c])]));
    const h = Math.PI / 8; // the midpoint is -45 degrees about z: half angle pi/8
    sameRot(R(at(0.5), 0), [0, 0, -Math.sin(h), Math.cos(h)]);
    // and the end key itself as stored
    sameRot(R(at(1), 0), [0, 0, s, c]);
  });

  it('CUBICSPLINE is the Hermite spline with tangents scaled by the key interval', () => {
    // key 0: in-tangent (ignored), value (0, 1, 2), out-tangent (1, 0, 0);
    // key 1 at t = 2: in-tangent (2, 0, -3), value (4, 1, 0), out-tangent (ignored)
    const { at } = sampler(clipOf([ch(1, 'translation', 'CUBICSPLINE', [0, 2], [9, 9, 9, 0, 1, 2, 1, 0, 0, 2, 0, -3, 4, 1, 0, 7, 7, 7])]));
    // t = 0.5, u = 0.25, td = 2: h00 = 0.84375, h10*td = 0.28125, h01 = 0.15625, h11*td = -0.09375
    // x = 0.28125*1 + 0.15625*4 - 0.09375*2 = 0.71875; y = 0.84375 + 0.15625 = 1; z = 0.84375*2 + 0.09375*3 = 1.96875
    close(T(at(0.5), 1), [0.71875, 1, 1.96875]);
    close(T(at(0), 1), [0, 1, 2]);
    close(T(at(2), 1), [4, 1, 0]);
    close(T(at(-1), 1), [0, 1, 2]); // before: key 0's value, not its tangent
    close(T(at(3), 1), [4, 1, 0]); // after: the last value, not its tangent
    // the slope at the ends is the stored tangent itself (dp/dt = b_0 at t = 0, a_1 at t = 2)
    const e = 1e-3;
    const d0 = T(at(e), 1).map((v, i) => (v - [0, 1, 2][i]) / e);
    close(d0, [1, 0, 0], 1e-2);
    const d1 = T(at(2 - e), 1).map((v, i) => ([4, 1, 0][i] - v) / e);
    close(d1, [2, 0, -3], 1e-2);
  });

  it('CUBICSPLINE rotations are normalised after the Hermite step', () => {
    const s = Math.SQRT1_2;
    // identity -> 90 degrees about x, zero tangents: the Hermite blend of the two quaternions, normalised
    const { at } = sampler(clipOf([ch(2, 'rotation', 'CUBICSPLINE', [0, 1], [0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0, 0, s, 0, 0, s, 0, 0, 0, 0])]));
    const u = 0.3, h01 = -2 * u ** 3 + 3 * u ** 2, h00 = 1 - h01;
    const q = [h01 * s, 0, 0, h00 + h01 * s];
    const l = Math.hypot(...q);
    const got = R(at(0.3), 2);
    close(got, q.map((x) => x / l));
    expect(Math.abs(Math.hypot(...got) - 1)).toBeLessThan(1e-12);
  });

  it('bones and paths the clip does not animate keep the rest pose (a SkeletonDesc or a LocalPose)', () => {
    const clip = clipOf([ch(1, 'rotation', 'LINEAR', [0, 1], [0, 0, 0, 1, 0, 0, 1, 0])]);
    const { at } = sampler(clip);
    const p = at(0.5), rest = skeleton();
    close(Array.from(p.translations), Array.from(rest.restTranslations), 0);
    close(Array.from(p.scales), Array.from(rest.restScales), 0);
    close(R(p, 0), [0, 0, 0, 1], 0); close(R(p, 2), [0, 0, 0, 1], 0);
    // a LocalPose as rest
    const job = new SamplingJob();
    const restPose = createLocalPose(skeleton());
    restPose.translations[6] = 42;
    job.clip = clip; job.rest = restPose; job.output = createLocalPose(skeleton()); job.time = 0.5;
    job.run();
    expect(job.output.translations[6]).toBe(42);
  });
});

describe('SamplingJob: time', () => {
  const clip = clipOf([ch(0, 'translation', 'LINEAR', [0, 2], [0, 0, 0, 2, 0, 0])]);
  it('looping wraps time into [0, duration): t, t + k*duration and negative times agree', () => {
    const { at } = sampler(clip, true);
    close(T(at(0.5), 0), [0.5, 0, 0]);
    close(T(at(2.5), 0), [0.5, 0, 0]);
    close(T(at(20.5), 0), [0.5, 0, 0], 1e-5);
    close(T(at(-0.5), 0), [1.5, 0, 0]);
    close(T(at(2), 0), [0, 0, 0]); // time = duration is time 0 (three.js LoopRepeat)
  });
  it('without looping each channel clamps at its first and last key', () => {
    const { at } = sampler(clip, false);
    close(T(at(2.5), 0), [2, 0, 0]);
    close(T(at(-3), 0), [0, 0, 0]);
  });
  it('the key cursor gives the same result playing forward, backward and seeking at random', () => {
    const r = rng(7);
    const times: number[] = [], values: number[] = [];
    let t = 0;
    for (let k = 0; k < 60; k++) { t += 0.01 + 0.1 * r(); times.push(t); values.push(r(), r(), r()); }
    const c = clipOf([ch(0, 'translation', 'LINEAR', times, values)]);
    const a = sampler(c), ref = sampler(c);
    const probe = (x: number) => {
      const got = T(a.at(x), 0);
      ref.job.validate(); // resets the cursors: a fresh search
      close(got, T(ref.at(x), 0), 1e-12);
    };
    for (let x = -0.2; x < t + 0.5; x += 1 / 60) probe(x);
    for (let x = t + 0.5; x > -0.2; x -= 1 / 144) probe(x);
    for (let i = 0; i < 200; i++) probe(-0.5 + (t + 1) * r());
  });
  it('findKey returns the k with times[k] <= t < times[k+1] for any hint', () => {
    const times = Float32Array.from([0, 0.5, 1, 1.5, 4]);
    const brute = (x: number) => { let k = 0; while (k + 1 < times.length && times[k + 1] <= x) k++; return k; };
    for (const x of [-1, 0, 0.2, 0.5, 0.9, 1, 1.49, 1.5, 3, 4, 9]) for (let h = -1; h <= 6; h++) expect(findKey(times, x, h), `t=${x} hint=${h}`).toBe(brute(x));
  });
});

describe('SamplingJob.validate', () => {
  const good = () => clipOf([ch(1, 'translation', 'LINEAR', [0, 1], [0, 0, 0, 1, 1, 1])]);
  const expectErr = (mutate: (job: SamplingJob) => void, where: string) => {
    const job = new SamplingJob();
    job.clip = good(); job.rest = skeleton(); job.output = createLocalPose(skeleton());
    mutate(job);
    let err: unknown;
    try { job.validate(); } catch (e) { err = e; }
    expect(err).toBeInstanceOf(ElasticFFDError);
    expect((err as ElasticFFDError).where).toBe(where);
  };
  it('names the field at fault', () => {
    expectErr((j) => { j.clip = null; }, 'SamplingJob.clip');
    expectErr((j) => { j.rest = null; }, 'SamplingJob.rest');
    expectErr((j) => { j.output = null; }, 'SamplingJob.output');
    expectErr((j) => { j.output!.rotations = new Float64Array(8); }, 'SamplingJob.output.rotations');
    expectErr((j) => { j.time = NaN; }, 'SamplingJob.time');
    expectErr((j) => { j.rest = createLocalPose(skeleton()); j.output = j.rest; }, 'SamplingJob.output');
    expectErr((j) => { j.clip!.channels[0].bone = 3; }, 'SamplingJob.clip.channels[0].bone');
    expectErr((j) => { j.clip!.channels[0].times = Float32Array.from([0, 0]); }, 'SamplingJob.clip.channels[0].times[1]');
    expectErr((j) => { j.clip!.channels[0].times = Float32Array.from([-1, 0]); }, 'SamplingJob.clip.channels[0].times[0]');
    expectErr((j) => { j.clip!.channels[0].values = new Float32Array(5); }, 'SamplingJob.clip.channels[0].values');
    expectErr((j) => { j.clip!.channels[0].values[4] = NaN; }, 'SamplingJob.clip.channels[0].values[1][1]');
    expectErr((j) => { j.clip!.channels[0].interpolation = 'CUBIC' as never; }, 'SamplingJob.clip.channels[0].interpolation');
    expectErr((j) => { j.clip!.channels.push(ch(1, 'translation', 'STEP', [0], [0, 0, 0])); }, 'SamplingJob.clip.channels[1]');
    expectErr((j) => { j.clip!.duration = -1; }, 'SamplingJob.clip.duration');
  });
  it('run() validates by itself when the clip changes, and refuses a non-finite time', () => {
    const job = new SamplingJob();
    job.clip = good(); job.rest = skeleton(); job.output = createLocalPose(skeleton());
    job.time = 0.5; job.run();
    expect(job.output.translations[3]).toBeCloseTo(0.5);
    job.clip = { name: 'bad', duration: 1, channels: [ch(9, 'scale', 'STEP', [0], [1, 1, 1])] };
    expect(() => job.run()).toThrow(/SamplingJob.clip.channels\[0\].bone/);
    job.clip = good(); job.time = Infinity;
    expect(() => job.run()).toThrow(/SamplingJob.time/);
  });
});

describe('BlendJob', () => {
  function poses(): { a: LocalPose; b: LocalPose } {
    const a = createLocalPose(skeleton()), b = createLocalPose(skeleton());
    const r = rng(3);
    for (const p of [a, b]) {
      for (let i = 0; i < p.translations.length; i++) { p.translations[i] = r() * 2 - 1; p.scales[i] = 0.5 + r(); }
      for (let o = 0; o < p.rotations.length; o += 4) {
        const q = [r() - 0.5, r() - 0.5, r() - 0.5, r() - 0.5], l = Math.hypot(...q);
        for (let i = 0; i < 4; i++) p.rotations[o + i] = q[i] / l;
      }
    }
    return { a, b };
  }
  const blend = (a: LocalPose, b: LocalPose, w: number, out: LocalPose, rotation: 'slerp' | 'nlerp' = 'slerp') => {
    const j = new BlendJob(); j.a = a; j.b = b; j.weight = w; j.output = out; j.rotation = rotation; j.validate(); j.run(); return out;
  };
  it('weight 0 gives a and weight 1 gives b (rotations up to sign)', () => {
    const { a, b } = poses();
    for (const mode of ['slerp', 'nlerp'] as const) {
      const o0 = blend(a, b, 0, createLocalPose(skeleton()), mode), o1 = blend(a, b, 1, createLocalPose(skeleton()), mode);
      close(Array.from(o0.translations), Array.from(a.translations), 1e-15);
      close(Array.from(o1.scales), Array.from(b.scales), 1e-15);
      for (let k = 0; k < 3; k++) { sameRot(R(o0, k), R(a, k), 1e-12); sameRot(R(o1, k), R(b, k), 1e-12); }
    }
  });
  it('lerps translations and scales; slerps rotations along the shorter arc', () => {
    const { a, b } = poses();
    const o = blend(a, b, 0.25, createLocalPose(skeleton()));
    for (let i = 0; i < 9; i++) {
      expect(o.translations[i]).toBeCloseTo(0.75 * a.translations[i] + 0.25 * b.translations[i], 14);
      expect(o.scales[i]).toBeCloseTo(0.75 * a.scales[i] + 0.25 * b.scales[i], 14);
    }
    // identity -> 90 degrees about y given as its negative: the result is 22.5 degrees about +y
    const s = Math.SQRT1_2;
    a.rotations.set([0, 0, 0, 1], 0); b.rotations.set([0, -s, 0, -s], 0);
    for (const mode of ['slerp', 'nlerp'] as const) {
      const q = R(blend(a, b, 0.5, createLocalPose(skeleton()), mode), 0);
      sameRot(q, [0, Math.sin(Math.PI / 8), 0, Math.cos(Math.PI / 8)], 1e-12); // at the midpoint nlerp equals slerp
    }
    const q = R(blend(a, b, 0.25, createLocalPose(skeleton())), 0);
    sameRot(q, [0, Math.sin(Math.PI / 16), 0, Math.cos(Math.PI / 16)], 1e-12);
  });
  it('is alias-safe: output may be a or b', () => {
    const { a, b } = poses();
    const ref = blend(a, b, 0.4, createLocalPose(skeleton()));
    const a2 = createLocalPose(skeleton()), b2 = createLocalPose(skeleton());
    for (const [dst, src] of [[a2, a], [b2, b]]) { dst.translations.set(src.translations); dst.rotations.set(src.rotations); dst.scales.set(src.scales); }
    blend(a2, b, 0.4, a2);
    blend(a, b2, 0.4, b2);
    for (const o of [a2, b2]) {
      close(Array.from(o.translations), Array.from(ref.translations), 1e-15);
      close(Array.from(o.rotations), Array.from(ref.rotations), 1e-15);
      close(Array.from(o.scales), Array.from(ref.scales), 1e-15);
    }
  });
  it('validate names the field at fault', () => {
    const { a, b } = poses();
    const j = new BlendJob(); j.a = a; j.b = b; j.output = createLocalPose(skeleton());
    j.weight = 1.5; expect(() => j.validate()).toThrow(/^BlendJob.weight/);
    j.weight = 0.5; j.b = { translations: new Float64Array(6), rotations: new Float64Array(8), scales: new Float64Array(6) };
    expect(() => j.validate()).toThrow(/^BlendJob.b.translations/);
    j.b = b; j.output = { translations: a.translations.subarray(3), rotations: new Float64Array(12), scales: new Float64Array(9) };
    expect(() => j.validate()).toThrow(/^BlendJob.output.translations/);
    j.output = null; expect(() => j.validate()).toThrow(/^BlendJob.output/);
  });
});

describe('allocation', () => {
  it('sampling (all three interpolations, looping) and blending allocate nothing per frame', () => {
    const script = `
      import { SamplingJob, BlendJob, createLocalPose } from './src/core/anim/index.ts';
      import { createBuiltinCharacter } from './src/core/builtin/index.ts';
      const model = createBuiltinCharacter();
      const sk = model.skeleton, n = sk.parents.length;
      const channels = [];
      const kinds = ['STEP', 'LINEAR', 'CUBICSPLINE'];
      for (let b = 0; b < n; b++) {
        for (const path of ['translation', 'rotation', 'scale']) {
          const interpolation = kinds[(b + path.length) % 3], w = path === 'rotation' ? 4 : 3, K = 40;
          const times = new Float32Array(K), values = new Float32Array(K * w * (interpolation === 'CUBICSPLINE' ? 3 : 1));
          for (let k = 0; k < K; k++) times[k] = k * 0.05;
          for (let i = 0; i < values.length; i++) values[i] = Math.sin(i * 0.37 + b);
          channels.push({ bone: b, path, interpolation, times, values });
        }
      }
      const clip = { name: 'x', duration: 39 * 0.05, channels };
      const s1 = new SamplingJob(), s2 = new SamplingJob(), bl = new BlendJob();
      s1.clip = clip; s1.rest = sk; s1.output = createLocalPose(sk);
      s2.clip = clip; s2.rest = sk; s2.output = createLocalPose(sk);
      bl.a = s1.output; bl.b = s2.output; bl.output = createLocalPose(sk);
      s1.validate(); s2.validate(); bl.validate();
      const clock = new Float64Array(1); // (a float in a closure variable is a new 16 B number each frame: it read 16.0 B a frame)
      const step = () => {
        const t = (clock[0] += 1 / 60);
        s1.time = t; s1.run();
        s2.time = 1.7 * t + 0.3; s2.run();
        bl.weight = 0.5 + 0.5 * Math.sin(t); bl.run();
      };
      for (let i = 0; i < 3000; i++) step();
      globalThis.gc();
      const windows = [];
      for (let w = 0; w < 3; w++) {
        const before = process.memoryUsage().heapUsed;
        for (let i = 0; i < 10000; i++) step();
        windows.push((process.memoryUsage().heapUsed - before) / 10000);
      }
      console.log(JSON.stringify({ windows, bones: n }));
      console.error('sample/blend heap growth per frame in 3 windows', windows.join(', '));
    `;
    // Synchronous compilation and the best of three windows, as in test/core/character/allocation.test.ts:
    // with one window and background compilers, a late tier-up landed in the window once on a loaded
    // clean-clone run (148.7 B a frame, 2026-12-18 20:08 UTC); an allocation per frame shows in every window.
    const out = execFileSync(process.execPath, ['--expose-gc', '--max-semi-space-size=512', '--no-concurrent-recompilation', '--no-concurrent-osr', '--import', 'tsx', '--input-type=module', '-e', script], { cwd: root, encoding: 'utf8' });
    const { windows } = JSON.parse(out.trim().split('\n').pop()!) as { windows: number[] };
    expect(Math.min(...windows), `B/frame in 3 windows of 10,000 frames: ${windows.join(', ')}`).toBeLessThan(64);
  });
});
