// The deform step's "work only where something moved" (issue 14; src/core/deformer/deform.ts):
// - every frame of a long scenario (reach with a moving target, a clip, an input pose, moveBy,
//   a far move + teleport, a kernel switch, cpuDeform off and on, release, a hand-edited lattice +
//   refresh, reset), the default character's output (deformTolerance 0) equals, bit for bit, that of a twin that
//   recomputes everything every frame (`reuse: false`): keeping last frame's value is recomputing it;
// - and it is within float32 rounding of an independent world-space computation from the same state
//   (plain SkinningJob of every vertex, then BoneLattice.deform of each lattice not at rest: the
//   earlier design): positions within 16 float32 ulps of the larger of the vertex's distance from the
//   origin and its lattice's size, normals within 64 ulps of 1 times the larger of 1 and that distance
//   over the lattice's size (both paths round the same exact algebra, W_l R_b = W_b IBM_b; the world
//   path evaluates the lattice's Jacobian at a bone-space point rounded at world magnitude, so far from
//   the origin, 100 m in the scenario, its normals are the less exact ones: measured 6.4x the plain
//   64-ulp bound there; worst measured: positions 0.55 / 0.43 of their bound, normals 0.05 / 0.04, built-in / CesiumMan);
// - planted bugs (a path bone's change dropped, a bone's skin-matrix change dropped, a control-point
//   change dropped) are seen: the comparison fails;
// - it saves work: an idle character rewrites nothing; a held reach re-skins only what moved.
// Built-in character and a real model (CesiumMan with its clip; skipped with a notice without the models).
import { describe, expect, it } from 'vitest';
import { BUILTIN_RIG, createBuiltinCharacter } from '../../../src/core/builtin/index.ts';
import { Character } from '../../../src/core/character/index.ts';
import { createLocalPose, copyLocalPose } from '../../../src/core/anim/pose.ts';
import { LatticeSpace } from '../../../src/core/deformer/lattice-space.ts';
import type { CharacterModel } from '../../../src/core/model.ts';
import type { RigDesc } from '../../../src/core/rig/types.ts';
import { autoRig } from '../../../src/core/rig/autorig.ts';
import { SkinDirtyTracker, SkinningJob } from '../../../src/core/skinning/index.ts';
import { loadGltf } from '../../../src/io/gltf.ts';
import { HAVE_MODELS, modelPath } from '../../io/models.ts';

const ULP = 2 ** -24;

/** The earlier, independent world-space deform of `ch`'s current state into fresh arrays. */
function worldReference(ch: Character): { positions: Float32Array; normals: Float32Array } {
  const n = ch.vertexCount, mesh = ch.model.mesh;
  const positions = new Float32Array(3 * n), normals = new Float32Array(3 * n);
  const sj = new SkinningJob({ kernel: ch.options.kernel });
  sj.skinMatrices = ch.skeleton.skinMatrices;
  sj.positionsIn = mesh.positions; sj.normalsIn = mesh.normals;
  sj.joints = ch.skinJoints; sj.weights = ch.skinWeights;
  sj.positionsOut = positions; sj.normalsOut = normals; sj.count = n;
  sj.validate();
  sj.run();
  for (const lat of ch.lattices) if (!lat.atRest) lat.deform(positions, normals, n);
  return { positions, normals };
}

interface Worst { bits: number; pos: number; nrm: number }

/** Exact differences (vertices) between a and b; the largest position/normal differences to the reference, in the bound's units (1 = the bound). */
function compare(a: Character, b: Character, w: Worst, sizeOf: Float64Array): void {
  let bits = 0;
  for (let i = 0; i < a.positions.length; i++) if (a.positions[i] !== b.positions[i] || a.normals[i] !== b.normals[i]) bits++;
  w.bits = Math.max(w.bits, bits);
  const ref = worldReference(b);
  for (let v = 0; v < a.vertexCount; v++) {
    const o = 3 * v;
    const r = Math.hypot(ref.positions[o], ref.positions[o + 1], ref.positions[o + 2]);
    const bound = 16 * ULP * Math.max(r, sizeOf[v]);
    const dp = Math.max(Math.abs(a.positions[o] - ref.positions[o]), Math.abs(a.positions[o + 1] - ref.positions[o + 1]), Math.abs(a.positions[o + 2] - ref.positions[o + 2]));
    const dn = Math.max(Math.abs(a.normals[o] - ref.normals[o]), Math.abs(a.normals[o + 1] - ref.normals[o + 1]), Math.abs(a.normals[o + 2] - ref.normals[o + 2]));
    w.pos = Math.max(w.pos, dp / bound);
    w.nrm = Math.max(w.nrm, dn / (64 * ULP * (sizeOf[v] > 0 ? Math.max(1, r / sizeOf[v]) : 1)));
  }
}

/** Per vertex: the size (largest box edge) of the lattice that deforms it, 0 for the others. */
function latticeSizes(ch: Character): Float64Array {
  const s = new Float64Array(ch.vertexCount);
  for (const l of ch.lattices) { const m = Math.max(...l.volume.size); for (const v of l.selection.indices) s[v] = m; }
  return s;
}

/**
 * The long scenario, the same calls on every character of `chs`; `check` after each frame (not while
 * cpuDeform is off: then the output is stale by design).
 */
function scenario(chs: Character[], check: (frame: number) => void, clip: number | null): void {
  const a = chs[0];
  const root = a.chainRoot(new Float64Array(3), 0);
  const far = a.maxReach(0) * 0.95;
  const target = new Float64Array(3);
  const input = createLocalPose(a.model.skeleton);
  const all = (f: (c: Character) => void): void => { for (const c of chs) f(c); };
  let cpuOff = false;
  for (let f = 0; f < 420; f++) {
    if (f === 10) all((c) => c.reach(0, [root[0] + far * 0.7, root[1] + far * 0.2, root[2] + far * 0.6]));
    if (f > 10 && f < 120) { // the target moves every frame
      const t = f / 60;
      target[0] = root[0] + far * (0.7 + 0.1 * Math.cos(3 * t)); target[1] = root[1] + far * 0.2 * Math.sin(2 * t); target[2] = root[2] + far * 0.6;
      all((c) => c.moveTarget(0, target));
    }
    if (f === 60 && clip !== null) all((c) => c.play(clip, { crossFade: 0.2 }));
    if (f === 90) all((c) => c.setOptions({ kernel: c.options.kernel === 'wasm' ? 'js' : 'wasm' }));
    if (f === 130) { // an input pose: the animated pose as it is, with one bone turned a little more each frame after
      copyLocalPose(input, a.animatedPose);
      all((c) => c.setInputPose(input));
    }
    if (f > 130 && f < 170) { const b = a.skeleton.count - 1; input.rotations[4 * b] += 0.002; }
    if (f === 170) all((c) => c.setInputPose(null));
    if (f > 175 && f < 200) all((c) => c.moveBy(0.01, 0, -0.005)); // walks the whole character
    if (f === 200) all((c) => { c.moveBy(100, 0, 40); c.teleport(); }); // far from the origin
    if (f === 215) { all((c) => c.setOptions({ cpuDeform: false })); cpuOff = true; }
    if (f === 235) { all((c) => c.setOptions({ cpuDeform: true })); cpuOff = false; }
    if (f === 250) all((c) => c.reach(0, null));
    if (f === 300) all((c) => c.stop(0));
    if (f === 330) { // a lattice edited by hand, then refresh (no time passes)
      all((c) => { const cp = c.lattices[0].volume.controlPoints; cp[cp.length - 1] += 0.01; c.refresh(); });
      check(f);
    }
    if (f === 360) all((c) => c.reset());
    if (f === 380) all((c) => c.setOptions({ kernel: c.options.kernel === 'wasm' ? 'js' : 'wasm' }));
    all((c) => c.update(1 / 60));
    if (!cpuOff) check(f);
  }
}

/**
 * The default character with deformTolerance 0 (exact: the deform tolerance keeps results that differ
 * within it, test/core/deformer/tolerance.test.ts), and one that recomputes everything each frame;
 * `subset`: the first never skins the whole mesh for a long list.
 */
function twins(model: CharacterModel, rig: RigDesc, subset = false): [Character, Character] {
  const a = new Character(model, rig, { deformTolerance: 0 }), b = new Character(model, rig, { deformTolerance: 0 });
  b.deformJob.reuse = false;
  if (subset) a.deformJob.fullFraction = 2;
  expect(a.deformJob.path).toBe('bone');
  return [a, b];
}

function runScenario(model: CharacterModel, rig: RigDesc, clip: number | null): Worst {
  const [a, b] = twins(model, rig);
  const c = twins(model, rig, true)[0]; // the subset path alone
  const sizes = latticeSizes(a);
  const w: Worst = { bits: 0, pos: 0, nrm: 0 };
  let frames = 0;
  scenario([a, b, c], (f) => {
    frames++;
    let bits = 0;
    for (let i = 0; i < a.positions.length; i++) if (a.positions[i] !== b.positions[i] || a.normals[i] !== b.normals[i] || c.positions[i] !== b.positions[i] || c.normals[i] !== b.normals[i]) bits++;
    expect(bits, `frame ${f}: values that differ from the full recompute`).toBe(0);
    compare(a, b, w, sizes);
  }, clip);
  console.log(`${model.name}: worst position difference to the world-space deform ${w.pos.toFixed(3)} of the bound, normal ${w.nrm.toFixed(3)}`);
  expect(frames).toBeGreaterThan(390);
  return w;
}

describe('deform step: only what moved, the same output', () => {
  it('built-in character: bit for bit the full recompute every frame of the long scenario, and within float32 rounding of the world-space deform', () => {
    const w = runScenario(createBuiltinCharacter(), BUILTIN_RIG, 1);
    expect(w.bits).toBe(0);
    expect(w.pos).toBeLessThan(1);
    expect(w.nrm).toBeLessThan(1);
  });

  it.skipIf(!HAVE_MODELS)('CesiumMan (auto-rig, its walk): bit for bit the full recompute every frame, and within float32 rounding of the world-space deform', async () => {
    const { model } = await loadGltf(modelPath('CesiumMan.glb'));
    const w = runScenario(model, autoRig(model).rig, 0);
    expect(w.bits).toBe(0);
    expect(w.pos).toBeLessThan(1);
    expect(w.nrm).toBeLessThan(1);
  });

  /** Runs the scenario with a planted bug; returns how many frames differed from the full recompute. */
  function planted(plant: () => () => void): number {
    const [a, b] = twins(createBuiltinCharacter(), BUILTIN_RIG, true);
    let bad = 0;
    const undo = plant();
    try {
      scenario([a, b], () => {
        for (let i = 0; i < a.positions.length; i++) if (a.positions[i] !== b.positions[i] || a.normals[i] !== b.normals[i]) { bad++; return; }
      }, 1);
    } finally { undo(); }
    return bad;
  }

  it('planted bugs are seen: a path bone\'s change dropped, a bone\'s skin-matrix change dropped, a control-point change dropped', () => {
    // the lattice's relative matrices never count as changed after the first frame
    const changed = LatticeSpace.prototype.changed;
    expect(planted(() => {
      let calls = 0;
      LatticeSpace.prototype.changed = function (this: LatticeSpace, sk) { const r = changed.call(this, sk); return calls++ < 3 ? r : false; };
      return () => { LatticeSpace.prototype.changed = changed; };
    })).toBeGreaterThan(0);
    // one bone's moves are never marked (the first spine bone: the reach leans it)
    const mark = SkinDirtyTracker.prototype.markBone;
    expect(planted(() => {
      SkinDirtyTracker.prototype.markBone = function (this: SkinDirtyTracker, bone: number) { if (bone !== 1) mark.call(this, bone); };
      return () => { SkinDirtyTracker.prototype.markBone = mark; };
    })).toBeGreaterThan(0);
    // the control points' snapshot is the live array from frame 20 on: their change is never seen
    expect(planted(() => () => {})).toBe(0); // (the harness itself, unplanted)
    const [a, b] = twins(createBuiltinCharacter(), BUILTIN_RIG, true);
    const job = a.deformJob as unknown as { cpSnap: Float32Array[] };
    let seen = 0;
    scenario([a, b], (f) => {
      if (f === 20) job.cpSnap = a.lattices.map((l) => l.volume.controlPoints as Float32Array);
      for (let i = 0; i < a.positions.length; i++) if (a.positions[i] !== b.positions[i]) { seen++; return; }
    }, 1);
    expect(seen).toBeGreaterThan(0);
  });

  it('saves work: an idle character rewrites nothing; a held reach of one arm re-skins the arm and what the lean moves, not the legs', () => {
    const ch = new Character(createBuiltinCharacter(), BUILTIN_RIG);
    ch.deformJob.fullFraction = 2; // the list itself, never the whole mesh (dirtyVertices counts exactly)
    for (let f = 0; f < 30; f++) ch.update(1 / 60);
    const v0 = ch.outputVersion;
    for (let f = 0; f < 60; f++) { ch.update(1 / 60); expect(ch.deformJob.dirtyVertices).toBe(0); }
    expect(ch.outputVersion).toBe(v0);
    // the legs: vertices weighted only to thigh/shin/foot bones
    const sk = ch.skeleton, J = ch.skinJoints, W = ch.skinWeights;
    const legBones = new Set(sk.names.map((n, i) => (/thigh|shin|foot|toe/.test(n) ? i : -1)).filter((i) => i >= 0));
    expect(legBones.size).toBeGreaterThan(0);
    const legs: number[] = [];
    for (let v = 0; v < ch.vertexCount; v++) {
      let only = true;
      for (let s = 0; s < 8; s++) if (W[8 * v + s] > 0 && !legBones.has(J[8 * v + s])) only = false;
      if (only) legs.push(v);
    }
    expect(legs.length).toBeGreaterThan(100);
    const root = ch.chainRoot(new Float64Array(3), 0);
    ch.reach(0, [root[0] + 0.5, root[1] + 0.1, root[2] + 0.3]);
    const before = legs.map((v) => ch.positions[3 * v]);
    let skinned = 0;
    for (let f = 0; f < 120; f++) { ch.update(1 / 60); skinned += ch.deformJob.dirtyVertices; }
    expect(legs.every((v, k) => ch.positions[3 * v] === before[k])).toBe(true);
    expect(skinned / 120).toBeLessThan(0.75 * ch.vertexCount);
  });
});
