// The deform step's scattered static vertices (session 7, src/core/deformer/deform.ts, "Scattered static
// vertices"): where the mesh's vertex order follows no part (the bench's `million` model: random copies of the
// built-in character's vertices), the segments are the owners' runs, and a full run on 'wasm' skins the vertices
// of no lattice class by class (a class: one set of bones; SkinningJob.mask, kernels.c skin_f32_masked), those of
// the classes whose bones did not move keeping last frame's outputs. Checked on a small model made as the million
// one is (three lattices of copies of their own vertices, then copies of the rest, in random order): through a
// reach with a moving target (the IK chain is spine..hand: the legs' classes do not move), a kernel switch and
// back, one frame skinned by the list (subset mode) while a thigh turns, a clip, the release and a reset, the
// output equals, bit for bit, a twin's that recomputes everything every frame (`reuse: false`), masked runs
// happened and skinned fewer vertices than the mesh (not vacuous), and the legs' vertices were left as they were.
// Planted once, the comparison fails: a bone's moves never seen by the class test (the first spine bone, which
// the reach leans: its classes' moved vertices are skipped).
import { describe, expect, it } from 'vitest';
import { BUILTIN_RIG, createBuiltinCharacter } from '../../../src/core/builtin/index.ts';
import { Character } from '../../../src/core/character/index.ts';
import { copyLocalPose, createLocalPose } from '../../../src/core/anim/pose.ts';
import { SkinDirtyTracker } from '../../../src/core/skinning/index.ts';
import { wasmKernels } from '../../../src/core/wasm/runtime.ts';
import { scatteredModel } from '../../helpers/scattered-model.ts';

describe('scattered static vertices', () => {
  const model = { ...scatteredModel(1500, 12000), clips: createBuiltinCharacter().clips }; // (the built-in's clips: the scenario plays one)
  const make = (reuse: boolean): Character => {
    const ch = new Character(model, BUILTIN_RIG, { kernel: 'wasm', deformTolerance: 0 });
    ch.deformJob.reuse = reuse;
    return ch;
  };
  /** The scenario on a (reuse) and b (recomputes everything); returns the frames whose outputs differed, and counters. */
  function run(a: Character, b: Character): { bad: number; masked: number; skinned: number; frames: number; legsKept: boolean } {
    const root = a.chainRoot(new Float64Array(3), 0), far = a.maxReach(0) * 0.95, target = new Float64Array(3);
    // the legs: vertices weighted only to thigh/shin/foot/toe bones
    const sk = a.skeleton, J = a.skinJoints, W = a.skinWeights;
    const legBones = new Set(sk.names.map((n, i) => (/thigh|shin|foot|toe/.test(n) ? i : -1)).filter((i) => i >= 0));
    const legs: number[] = [];
    for (let v = 4500; v < a.vertexCount; v++) {
      let only = true;
      for (let s = 0; s < 8; s++) if (W[8 * v + s] > 0 && !legBones.has(J[8 * v + s])) only = false;
      if (only) legs.push(v);
    }
    expect(legs.length).toBeGreaterThan(500);
    const thigh = sk.names.findIndex((n) => /thigh/.test(n)), input = createLocalPose(a.model.skeleton);
    expect(thigh).toBeGreaterThan(0);
    let bad = 0, masked = 0, skinned = 0, frames = 0, legsKept = true, before: number[] = [];
    const sj = (a.deformJob as unknown as { job: { lastMasked: boolean } }).job;
    for (let f = 0; f < 160; f++) {
      if (f === 70) { copyLocalPose(input, a.animatedPose); input.rotations[4 * thigh] += 0.05; }
      for (const c of [a, b]) {
        if (f === 5) c.reach(0, [root[0] + far * 0.7, root[1] + far * 0.2, root[2] + far * 0.6]);
        if (f > 5 && f < 100) {
          const t = f / 60;
          target[0] = root[0] + far * (0.7 + 0.1 * Math.cos(3 * t)); target[1] = root[1] + far * 0.2 * Math.sin(2 * t); target[2] = root[2] + far * 0.6;
          c.moveTarget(0, target);
        }
        if (f === 60) c.setOptions({ kernel: 'js' });
        if (f === 64) c.setOptions({ kernel: 'wasm' });
        // one frame skinned by the list (not the masked run) while a thigh turns; held after: the thigh's
        // classes must not come from the kept block next frame (the list wrote them elsewhere)
        if (f === 70) {
          c.setInputPose(input);
          if (c === a) a.deformJob.fullFraction = 2;
        }
        if (f === 71 && c === a) a.deformJob.fullFraction = null;
        if (f === 105) c.setInputPose(null);
        if (f === 110) c.play(1, { crossFade: 0.2 });
        if (f === 130) c.reach(0, null);
        if (f === 150) c.reset();
        c.update(1 / 60);
      }
      frames++;
      for (let i = 0; i < a.positions.length; i++) if (a.positions[i] !== b.positions[i] || a.normals[i] !== b.normals[i]) { bad++; break; }
      if (sj.lastMasked) masked++;
      if (f >= 20 && f < 60) {
        skinned += a.deformJob.skinnedVertices;
        if (f === 20) before = legs.map((v) => a.positions[3 * v]);
        else if (!legs.every((v, k) => a.positions[3 * v] === before[k])) legsKept = false;
      }
    }
    return { bad, masked, skinned: skinned / 40, frames, legsKept };
  }

  it.skipIf(wasmKernels() === null)('bit for bit the full recompute every frame; the legs\' classes kept while reaching', () => {
    const a = make(true), b = make(false);
    const r = run(a, b);
    expect(r.bad, 'frames whose output differs from the full recompute').toBe(0);
    expect(r.masked).toBeGreaterThan(100);
    expect(r.legsKept).toBe(true);
    // fewer than the mesh a frame while reaching (the legs' classes, the kept lattices left out)
    expect(r.skinned).toBeLessThan(0.9 * a.vertexCount);
    console.log(`scattered (${a.vertexCount} vertices): ${r.skinned.toFixed(0)} skinned a frame while reaching, ${r.masked} masked runs in ${r.frames} frames`);
  });

  it.skipIf(wasmKernels() === null)('planted: a bone\'s moves unseen by the class test (the spine bone the reach leans) are caught', () => {
    const isMarked = SkinDirtyTracker.prototype.isMarked;
    let r: ReturnType<typeof run>;
    const a = make(true), b = make(false);
    try {
      SkinDirtyTracker.prototype.isMarked = function (this: SkinDirtyTracker, bone: number) { return bone === 1 ? false : isMarked.call(this, bone); };
      r = run(a, b);
    } finally { SkinDirtyTracker.prototype.isMarked = isMarked; }
    expect(r.bad).toBeGreaterThan(0);
  });
});
