// The elastic reach layered on the character's own animation (issue 9):
// the IK starts from the animated pose, a per-limb weight fades it in and
// out, a release hands the arm back to the clip, frame-rate independence and
// the CesiumMan walk (must-show). Truths: the clip's own pose (a twin
// Character playing the same clip with no reach), the SamplingJob on its own,
// the options' fade law.
import { describe, expect, it } from 'vitest';
import { createLocalPose } from '../../../src/core/anim/pose.ts';
import { SamplingJob } from '../../../src/core/anim/sample.ts';
import { BUILTIN_RIG, createBuiltinCharacter } from '../../../src/core/builtin/index.ts';
import { Character } from '../../../src/core/character/index.ts';
import { runScenario } from '../../../src/core/character/scenario.ts';
import { vec3 } from '../../../src/core/math/index.ts';
import type { CharacterModel } from '../../../src/core/model.ts';
import { loadGltfCharacter } from '../../../src/io/load-character.ts';
import { clipsOf } from '../../helpers/clips.ts';
import { swingClip } from '../../helpers/swing-clip.ts';
import { HAVE_MODELS, modelPath } from '../../io/models.ts';

const base = createBuiltinCharacter();
const model: CharacterModel = { ...base, clips: [...(base.clips ?? []), swingClip(base, ['upperarm.L', 'upperarm.R'], 'hips')] };
const SWING = model.clips!.length - 1;
const make = (o = {}) => new Character(model, BUILTIN_RIG, o);

function height(ch: Character): number {
  let lo = Infinity, hi = -Infinity;
  for (let i = 1; i < ch.positions.length; i += 3) { lo = Math.min(lo, ch.positions[i]); hi = Math.max(hi, ch.positions[i]); }
  return hi - lo;
}

/** From the limb's own root along its rest arm, `factor` x its rest reach (rest pose). */
function targetBeyond(ch: Character, limb: number, factor: number): [number, number, number] {
  const root = ch.chainRoot(new Float64Array(3), limb), hand = ch.handPosition(new Float64Array(3), limb);
  const d = vec3.normalize(new Float64Array(3), [hand[0] - root[0], hand[1] - root[1], hand[2] - root[2]]);
  const r = ch.restReach(limb) * factor;
  return [root[0] + d[0] * r, root[1] + d[1] * r, root[2] + d[2] * r];
}

function maxDiff(a: ArrayLike<number>, b: ArrayLike<number>): number {
  let m = 0;
  for (let i = 0; i < a.length; i++) m = Math.max(m, Math.abs(a[i] - b[i]));
  return m;
}

describe('playing clips', () => {
  it('with no reach, the pose is the clip sampled at the clock (SamplingJob on its own)', () => {
    const ch = make();
    ch.play(SWING, { crossFade: 0 });
    const job = new SamplingJob();
    job.clip = model.clips![SWING]; job.rest = model.skeleton; job.output = createLocalPose(model.skeleton);
    for (let i = 1; i <= 50; i++) {
      ch.update(1 / 30);
      job.time = i / 30; job.run();
      expect(maxDiff(ch.pose.rotations, job.output.rotations)).toBeLessThan(1e-12);
      expect(maxDiff(ch.pose.translations, job.output.translations)).toBeLessThan(1e-12);
    }
    expect(ch.clip).toBe('swing');
    expect(ch.clipTime).toBeCloseTo(50 / 30, 12);
    // with no reach the hand is where the animation has it
    for (let l = 0; l < ch.limbs.length; l++) {
      expect(vec3.distance(ch.animatedHandPosition(new Float64Array(3), l), ch.handPosition(new Float64Array(3), l))).toBeLessThan(1e-6); // float32 lattice at rest: ~1e-8
    }
  });

  it('an input pose (as three.js AnimationMixer would give) drives the same output as the clip', () => {
    const a = make(), b = make();
    a.play(SWING, { crossFade: 0 });
    const job = new SamplingJob();
    const input = createLocalPose(model.skeleton);
    job.clip = model.clips![SWING]; job.rest = model.skeleton; job.output = input;
    b.setInputPose(input);
    for (let i = 1; i <= 40; i++) {
      job.time = i / 60; job.run();
      a.update(1 / 60); b.update(1 / 60);
    }
    expect(maxDiff(a.positions, b.positions)).toBe(0);
    expect(() => b.setInputPose({ translations: new Float64Array(3), rotations: new Float64Array(4), scales: new Float64Array(3) })).toThrow(/setInputPose: pose.translations.*57 values/);
  });

  it('pause holds the clip, seek moves it, speed scales its clock', () => {
    const ch = make();
    ch.play(SWING, { crossFade: 0, speed: 2 });
    ch.update(0.25);
    expect(ch.clipTime).toBeCloseTo(0.5, 12);
    ch.pause();
    const held = Float64Array.from(ch.pose.rotations);
    ch.update(0.3);
    expect(maxDiff(ch.pose.rotations, held)).toBe(0);
    ch.seek(0.1); ch.resume(); ch.setClipSpeed(1);
    ch.update(0.1);
    expect(ch.clipTime).toBeCloseTo(0.2, 12);
  });

  it('a cross-fade goes from the previous pose to the new clip over its time', () => {
    const ch = make(), twin = make();
    ch.play(SWING, { crossFade: 0 }); ch.update(0.3);
    const before = Float64Array.from(ch.pose.rotations);
    ch.stop(0.5); // back to rest over 0.5 s
    ch.update(0.25);
    const rest = model.skeleton.restRotations;
    // half way: neither the clip nor the rest pose
    expect(maxDiff(ch.pose.rotations, before)).toBeGreaterThan(1e-3);
    expect(maxDiff(ch.pose.rotations, rest)).toBeGreaterThan(1e-3);
    ch.update(0.3);
    expect(maxDiff(ch.animatedPose.rotations, rest)).toBeLessThan(1e-12);
    expect(ch.clip).toBe(null);
    twin.update(0.1);
    expect(maxDiff(ch.positions, twin.positions)).toBeLessThan(1e-6);
  });

  it('an unknown clip is refused with the list of valid ones', () => {
    const ch = make();
    expect(() => ch.play('nope')).toThrow(/no clip named "nope" \(clips: .*"swing"/);
    expect(() => ch.play(99)).toThrow(/no clip with index 99/);
    expect(() => ch.play(SWING, { crossFade: -1 })).toThrow(/crossFade/);
    expect(() => make({ reachFadeIn: -1 })).toThrow(/options.reachFadeIn/);
    expect(() => make({ reachEasing: 'bouncy' as 'linear' })).toThrow(/options.reachEasing/);
  });
});

describe('the reach layered on a clip', () => {
  it('fades in from wherever the clip has the arm, and a release hands the arm back to the clip', () => {
    const o = { reachFadeIn: 0.25, reachFadeOut: 0.25, reachEasing: 'linear' as const };
    const ch = make(o), twin = make(o);
    for (const c of [ch, twin]) { c.play(SWING, { crossFade: 0 }); c.update(1 / 60); }
    const limb = 0;
    ch.reach(limb, targetBeyond(ch, limb, 1.3));
    ch.update(1 / 60); twin.update(1 / 60);
    // first frame: weight 1/15 of the way (linear fade over 0.25 s at 60 fps)
    expect(ch.limbs[limb].weight).toBeCloseTo(1 / 15, 9);
    for (let i = 0; i < 14; i++) { ch.update(1 / 60); twin.update(1 / 60); }
    expect(ch.limbs[limb].weight).toBe(1);
    for (let i = 0; i < 60; i++) { ch.update(1 / 60); twin.update(1 / 60); }
    ch.reach(limb, null);
    // after the fade-out the chain's rotations are the clip's again, exactly
    for (let i = 0; i < 15; i++) { ch.update(1 / 60); twin.update(1 / 60); }
    expect(ch.limbs[limb].weight).toBe(0);
    const j = ch.limbs[limb].chain.joints;
    for (const b of j) for (let c = 0; c < 4; c++) expect(ch.pose.rotations[b * 4 + c]).toBe(twin.pose.rotations[b * 4 + c]);
    // while reaching, the animated hand is the twin's hand (the clip's), not the IK'd one
    expect(vec3.distance(ch.animatedHandPosition(new Float64Array(3), limb), twin.handPosition(new Float64Array(3), limb))).toBeLessThan(1e-6);
    // while the lattice springs back: 3 s later the whole mesh is on the clip's pose
    for (let i = 0; i < 180; i++) { ch.update(1 / 60); twin.update(1 / 60); }
    expect(maxDiff(ch.positions, twin.positions)).toBeLessThan((1e-3 * height(twin)) / 1.8);
  });

  it('30 vs 144 fps: the hand paths agree within 1% of the stretch while animated (the built-in walk)', () => {
    const walk = model.clips!.findIndex((c) => c.name === 'walk');
    expect(walk).toBeGreaterThanOrEqual(0);
    const traj = (fps: number) => {
      const ch = make();
      const t = targetBeyond(ch, 0, 1.5);
      const { frames } = runScenario(ch, { limb: 0, target: t, hold: 1.5, duration: 3, fps, clip: walk, clipTime: 0.2 });
      return { frames, stretchLength: (Math.max(...frames.map((f) => Math.max(...f.stretch))) - 1) * ch.limbs[0].elasticLength };
    };
    const ref = traj(144), other = traj(30);
    expect(ref.stretchLength).toBeGreaterThan(0);
    let worst = 0;
    for (let k = 0; k <= 18; k++) {
      const time = k / 6; // common to 30 and 144 fps
      const a = ref.frames[Math.round(time * 144)], b = other.frames[Math.round(time * 30)];
      expect(Math.abs(a.time - b.time)).toBeLessThan(1e-9);
      worst = Math.max(worst, vec3.distance(a.hand, b.hand));
    }
    console.log(`[layering] 30 vs 144 fps on the built-in walk: worst hand distance ${worst.toExponential(2)} (1% of the stretch: ${(0.01 * ref.stretchLength).toExponential(2)})`);
    expect(worst).toBeLessThan(0.01 * ref.stretchLength);
  });

  it('the lattice springs feel the animated bone motion (a jiggle lattice moves off its rest grid while the clip plays)', () => {
    const ch = make();
    ch.play(SWING, { crossFade: 0 });
    for (let i = 0; i < 60; i++) ch.update(1 / 60);
    const jiggle = ch.lattices.filter((l) => !l.elastic);
    expect(jiggle.length).toBeGreaterThan(0);
    expect(jiggle.some((l) => !l.atRest)).toBe(true);
    // the swinging upper arm shakes the elastic forearm across the bone, not along it:
    // its tail (the hierarchy offset, the hand) stays put
    const fore = ch.lattices.filter((l) => l.elastic);
    expect(fore.length).toBe(2);
    let across = 0, along = 0;
    for (let i = 0; i < 60; i++) {
      ch.update(1 / 60);
      for (const l of fore) {
        const cp = l.volume.controlPoints, rest = l.restControlPoints;
        for (let k = 0; k < cp.length; k++) across = Math.max(across, Math.abs(cp[k] - rest[k]) / l.length);
        along = Math.max(along, Math.abs(l.tailOffset) / l.length);
      }
    }
    console.log(`[layering] forearm wobble on the swing clip: control points up to ${across.toExponential(2)} of the bone length, tail ${along.toExponential(2)}`);
    expect(across).toBeGreaterThan(1e-3);
    expect(along).toBeLessThan(1e-2 * across);
  });
});

describe.skipIf(!HAVE_MODELS)('CesiumMan reaching while it walks (shared/models)', () => {
  it('holds the hand within 1 cm (scaled) of a target at 1.3x its rest reach for >= 1 s; 1.5 s after release every vertex is back on the clip within 1 mm (scaled)', async () => {
    const src = await loadGltfCharacter(modelPath('CesiumMan.glb'), null);
    const clips = clipsOf(src.model, src.document);
    expect(clips.length).toBeGreaterThan(0);
    const m = { ...src.model, clips };
    const mk = () => new Character(m, src.rig, {}, src.vertexLists);
    const ch = mk(), twin = mk();
    const H = height(ch);
    const limb = 0;
    const target = targetBeyond(ch, limb, 1.3);
    for (const c of [ch, twin]) { c.play(0, { crossFade: 0 }); c.update(0); }
    ch.reach(limb, target);
    const fps = 60, hand = new Float64Array(3);
    let worst = 0, held = 0;
    for (let i = 1; i <= 3 * fps; i++) {
      ch.update(1 / fps); twin.update(1 / fps);
      if (i > 1.5 * fps) { // the hold: from 1.5 s to 3 s
        worst = Math.max(worst, vec3.distance(ch.handPosition(hand, limb), target));
        held += 1 / fps;
      }
    }
    const cm = (0.01 * H) / 1.8, mm = (1e-3 * H) / 1.8;
    expect(held).toBeGreaterThanOrEqual(1.5 - 1e-9);
    expect(ch.limbs[limb].stretch).toBeGreaterThan(1.2); // the walk did not make it easy
    ch.reach(limb, null);
    for (let i = 0; i < 1.5 * fps; i++) { ch.update(1 / fps); twin.update(1 / fps); }
    const back = maxDiff(ch.positions, twin.positions);
    console.log(`[layering] CesiumMan walk: hand within ${(worst * 100).toFixed(2)} cm over 1.5 s of hold (limit ${(cm * 100).toFixed(2)}); 1.5 s after release ${back.toExponential(2)} from the clip's pose (limit ${mm.toExponential(2)})`);
    expect(worst).toBeLessThan(cm);
    expect(back).toBeLessThan(mm);
  });
});
