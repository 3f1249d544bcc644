// Baking the reach scenario to glTF (src/bake/bake.ts, bake-basis.ts), checked
// against independent truths: the Khronos validator on the written bytes,
// three.js GLTFLoader + AnimationMixer playback (bone world matrices and
// SkinnedMesh.getVertexPosition, which applies morph targets then skinning)
// against a second, independent run of the live simulation, and the textbook
// properties of the reduced basis (exact on low-rank data, the tolerance met,
// the rank minimal).
import { describe, expect, it, beforeAll } from 'vitest';
import * as THREE from 'three';
import { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';
import type { GLTF } from 'three/examples/jsm/loaders/GLTFLoader.js';
import { WebIO } from '@gltf-transform/core';
import { createRequire } from 'node:module';
import { BUILTIN_COLORS, BUILTIN_RIG, createBuiltinCharacter } from '../../src/core/builtin/index.ts';
import { Character } from '../../src/core/character/index.ts';
import { runScenario, type ScenarioOptions } from '../../src/core/character/scenario.ts';
import { ElasticFFDError } from '../../src/core/errors.ts';
import type { CharacterModel } from '../../src/core/model.ts';
import type { RigDesc } from '../../src/core/rig/types.ts';
import { maxVertexError, reducedBasis, symmetricEigen } from '../../src/bake/bake-basis.ts';
import { bakeScenario, bakeToGLB, type BakeResult, type BakeSource } from '../../src/bake/bake.ts';
import { readGltfDocument } from '../../src/io/gltf.ts';
import { loadGltfCharacter } from '../../src/io/load-character.ts';
import { rng as uniform } from '../helpers/random.ts';
import { HAVE_MODELS, glbWithoutTextures, modelPath, skinAtRest } from '../io/models.ts';

// ------------------------------------------------------------------ helpers

/** The Khronos validator (npm gltf-validator ships no type declarations). */
interface ValidatorReport { issues: { numErrors: number; numWarnings: number; messages: { code: string; pointer: string; severity: number }[] } }
const { validateBytes } = createRequire(import.meta.url)('gltf-validator') as { validateBytes(data: Uint8Array, options?: { maxIssues?: number }): Promise<ValidatorReport> };

/** Deterministic pseudo-random numbers in [-1, 1) (mulberry32). */
function rng(seed: number): () => number {
  const r = uniform(seed);
  return () => r() * 2 - 1;
}

/** The test tolerance of the issue: 1 mm on a 1.7 m character, scaled to the model (rest y extent, independent of the bake). */
function tolerance(model: CharacterModel): number {
  const rest = skinAtRest(model);
  let lo = Infinity, hi = -Infinity;
  for (let i = 1; i < rest.length; i += 3) { lo = Math.min(lo, rest[i]); hi = Math.max(hi, rest[i]); }
  return (1e-3 * (hi - lo)) / 1.7;
}

/** A target beyond plain reach: from the limb's own root along its rest arm direction, `factor` x rest reach. */
function targetBeyond(model: CharacterModel, rig: RigDesc, limb: number, factor: number): [number, number, number] {
  const ch = new Character(model, rig);
  const root = ch.chainRoot(new Float64Array(3), limb), hand = ch.handPosition(new Float64Array(3), limb);
  const d = [hand[0] - root[0], hand[1] - root[1], hand[2] - root[2]];
  const l = Math.hypot(d[0], d[1], d[2]);
  const reach = ch.restReach(limb) * factor;
  expect(reach).toBeLessThan(ch.maxReach(limb)); // reachable with the stretch, not without
  return [root[0] + (d[0] / l) * reach, root[1] + (d[1] / l) * reach, root[2] + (d[2] / l) * reach];
}

async function parseGltf(bytes: Uint8Array, stripTextures: boolean): Promise<GLTF> {
  const data = stripTextures ? glbWithoutTextures(bytes) : bytes.slice().buffer;
  return new Promise((resolve, reject) => new GLTFLoader().parse(data, '', resolve, reject));
}

interface Playback {
  gltf: GLTF;
  times: Float32Array;
  /** The SkinnedMesh of each primitive of the baked mesh, in primitive order. */
  meshes: THREE.SkinnedMesh[];
  mixer: THREE.AnimationMixer;
  bones: THREE.Bone[];
  /** World position of model vertex v as three.js draws it now (morphs, then skinning, then the mesh's world matrix). */
  vertex(out: THREE.Vector3, v: number): THREE.Vector3 | null;
  setFrame(f: number): void;
}

async function playback(bytes: Uint8Array, result: BakeResult, stripTextures = false): Promise<Playback> {
  const gltf = await parseGltf(bytes, stripTextures);
  const meshes: THREE.SkinnedMesh[] = [];
  gltf.scene.traverse((o) => {
    const a = gltf.parser.associations.get(o);
    if ((o as THREE.SkinnedMesh).isSkinnedMesh && a && a.primitives !== undefined) meshes[a.primitives] = o as THREE.SkinnedMesh;
  });
  expect(meshes.length).toBe(result.layout.length);
  const mixer = new THREE.AnimationMixer(gltf.scene);
  // the scenario first, then every clip of the model
  expect(gltf.animations.length).toBe(1 + result.character.clips.length);
  const clip = gltf.animations[0];
  expect(clip.name.startsWith('reach')).toBe(true);
  // play once and hold the last key: a looping action wraps the end time back to frame 0
  const action = mixer.clipAction(clip).setLoop(THREE.LoopOnce, 1);
  action.clampWhenFinished = true;
  action.play();
  const times = clip.tracks[0].times as Float32Array;
  // which primitive holds model vertex v
  const owner = new Int32Array(result.character.vertexCount).fill(-1);
  result.layout.forEach((r, p) => { for (let v = r.first; v < r.first + r.count; v++) if (owner[v] < 0) owner[v] = p; });
  return {
    gltf, times, meshes, mixer, bones: meshes[0].skeleton.bones,
    vertex(out, v) {
      const p = owner[v];
      if (p < 0) return null;
      const m = meshes[p];
      m.getVertexPosition(v - result.layout[p].first, out);
      return out.applyMatrix4(m.matrixWorld);
    },
    setFrame(f) { mixer.setTime(times[f]); gltf.scene.updateMatrixWorld(true); },
  };
}

/** An independent run of the live simulation: the Character's output positions at every frame. */
function liveRun(source: BakeSource, scenario: ScenarioOptions): Float32Array[] {
  const ch = new Character(source.model, source.rig, {}, source.vertexLists ?? new Map());
  const out: Float32Array[] = [];
  runScenario(ch, scenario, () => { out.push(Float32Array.from(ch.positions)); });
  return out;
}

function deformedVertices(result: BakeResult): number[] {
  const s = new Set<number>();
  for (const l of result.character.lattices) for (const v of l.selection.indices) s.add(v);
  return [...s].sort((a, b) => a - b);
}

interface Check { hand: number; vertex: number; deformation: number; frames: number }

/**
 * Plays the bake back in three.js and compares, at every baked frame, the
 * hand (the world position of the baked effector node of the limb) with
 * the scenario's frames[i].hand, and every deformed vertex with the live
 * run. Also measures how far the deformation is from plain skinning (the
 * same playback with the morph weights zeroed), so that a bake with no
 * deformation could not pass.
 */
async function checkPlayback(bytes: Uint8Array, result: BakeResult, live: Float32Array[], stripTextures: boolean): Promise<Check> {
  const pb = await playback(bytes, result, stripTextures);
  expect(pb.times.length).toBe(result.frames.length);
  // the hand: the baked effector node of the limb (a child of its effector bone)
  const effector = pb.gltf.scene.getObjectByName(`${result.summary.limb} effector`.replace(/[\s.]/g, (c) => (c === '.' ? '' : '_')))
    ?? pb.gltf.scene.getObjectByName(`${result.summary.limb} effector`);
  expect(effector, 'effector node').toBeTruthy();
  const dv = deformedVertices(result);
  const v = new THREE.Vector3(), h = new THREE.Vector3();
  let hand = 0, vertex = 0, deformation = 0;
  for (let f = 0; f < pb.times.length; f++) {
    pb.setFrame(f);
    effector!.getWorldPosition(h);
    const fh = result.frames[f].hand;
    hand = Math.max(hand, Math.hypot(h.x - fh[0], h.y - fh[1], h.z - fh[2]));
    const ref = live[f];
    for (const i of dv) {
      if (!pb.vertex(v, i)) continue;
      vertex = Math.max(vertex, Math.hypot(v.x - ref[i * 3], v.y - ref[i * 3 + 1], v.z - ref[i * 3 + 2]));
    }
    // the same frame without the morph targets
    const saved = pb.meshes.map((m) => Float32Array.from(m.morphTargetInfluences ?? []));
    for (const m of pb.meshes) m.morphTargetInfluences?.fill(0);
    for (const i of dv) {
      if (!pb.vertex(v, i)) continue;
      deformation = Math.max(deformation, Math.hypot(v.x - ref[i * 3], v.y - ref[i * 3 + 1], v.z - ref[i * 3 + 2]));
    }
    pb.meshes.forEach((m, k) => m.morphTargetInfluences?.splice(0, saved[k].length, ...saved[k]));
  }
  return { hand, vertex, deformation, frames: pb.times.length };
}

async function validate(bytes: Uint8Array): Promise<{ errors: number; warnings: number; codes: string[] }> {
  const r = await validateBytes(bytes, { maxIssues: 50 });
  return { errors: r.issues.numErrors, warnings: r.issues.numWarnings, codes: r.issues.messages.filter((m) => m.severity <= 1).map((m) => `${m.code} ${m.pointer}`) };
}

function writeGlb(result: BakeResult): Promise<Uint8Array> {
  return new WebIO().writeBinary(result.document);
}

const SHORT = { hold: 1, duration: 1.5, fps: 20 } as const;

// ------------------------------------------------------------------ the reduced basis

describe('reduced basis (bake-basis.ts)', () => {
  it('symmetricEigen: A v = lambda v for each pair, and the vectors are orthonormal', () => {
    const n = 7, r = rng(1);
    const S = new Float64Array(n * n);
    for (let i = 0; i < n; i++) for (let j = i; j < n; j++) { const x = r(); S[i * n + j] = x; S[j * n + i] = x; }
    const { values, vectors } = symmetricEigen(S, n);
    for (let c = 0; c < n; c++) {
      for (let i = 0; i < n; i++) {
        let av = 0;
        for (let k = 0; k < n; k++) av += S[i * n + k] * vectors[k * n + c];
        expect(av).toBeCloseTo(values[c] * vectors[i * n + c], 10);
      }
      for (let d = 0; d < n; d++) {
        let dot = 0;
        for (let k = 0; k < n; k++) dot += vectors[k * n + c] * vectors[k * n + d];
        expect(dot).toBeCloseTo(c === d ? 1 : 0, 10);
      }
    }
  });

  it('finds the exact rank of low-rank data and reproduces every frame within the tolerance', () => {
    const R = 3 * 40, F = 25, rank = 3, r = rng(3);
    const U = Float64Array.from({ length: R * rank }, () => r());
    const V = Float64Array.from({ length: rank * F }, () => r());
    const A = new Float64Array(R * F);
    for (let f = 0; f < F; f++) for (let i = 0; i < R; i++) for (let k = 0; k < rank; k++) A[f * R + i] += U[i * rank + k] * V[k * F + f];
    const scale = new Float64Array(R / 3).fill(1);
    const b = reducedBasis(A, R, F, scale, { tolerance: 1e-9 });
    expect(b.rank).toBe(3);
    expect(b.converged).toBe(true);
    // independent reconstruction
    const E = Float64Array.from(A);
    for (let f = 0; f < F; f++) for (let t = 0; t < b.rank; t++) for (let i = 0; i < R; i++) E[f * R + i] -= b.weights[f * b.rank + t] * b.basis[t * R + i];
    expect(maxVertexError(E, R, F, scale).error).toBeLessThanOrEqual(1e-9);
    // weights scaled into [-1, 1], each basis vector reaching 1
    for (let t = 0; t < b.rank; t++) {
      let m = 0;
      for (let f = 0; f < F; f++) m = Math.max(m, Math.abs(b.weights[f * b.rank + t]));
      expect(m).toBeCloseTo(1, 12);
    }
  });

  it('on full-rank data: the measured error is the true one, within the tolerance, and one rank less would not do', () => {
    const R = 3 * 30, F = 40, r = rng(4);
    const A = new Float64Array(R * F);
    // a smooth family (decaying modes) plus a little noise: full rank, fast-decaying spectrum
    for (let f = 0; f < F; f++) for (let i = 0; i < R; i++) {
      let x = 0;
      for (let k = 0; k < 12; k++) x += Math.pow(0.4, k) * Math.sin((k + 1) * (i * 0.37 + 1)) * Math.cos((k + 1) * f * 0.21);
      A[f * R + i] = x + 1e-7 * r();
    }
    const scale = Float64Array.from({ length: R / 3 }, (_, v) => 1 + (v % 3)); // per-vertex error weights
    const tol = 1e-3;
    const b = reducedBasis(A, R, F, scale, { tolerance: tol });
    expect(b.converged).toBe(true);
    const E = Float64Array.from(A);
    for (let f = 0; f < F; f++) for (let t = 0; t < b.rank; t++) for (let i = 0; i < R; i++) E[f * R + i] -= b.weights[f * b.rank + t] * b.basis[t * R + i];
    const measured = maxVertexError(E, R, F, scale).error;
    expect(measured).toBeCloseTo(b.maxError, 12);
    expect(measured).toBeLessThanOrEqual(tol);
    expect(b.rank).toBeGreaterThan(1);
    const less = reducedBasis(A, R, F, scale, { tolerance: tol, maxRank: b.rank - 1 });
    expect(less.converged).toBe(false);
    expect(less.maxError).toBeGreaterThan(tol);
    // singular values decrease
    for (let i = 1; i < b.singularValues.length; i++) expect(b.singularValues[i]).toBeLessThanOrEqual(b.singularValues[i - 1] * (1 + 1e-12));
  });

  it('zero data gives rank 0; bad arguments throw ElasticFFDError naming the field', () => {
    const b = reducedBasis(new Float64Array(9 * 4), 9, 4, new Float64Array(3).fill(1));
    expect(b.rank).toBe(0);
    expect(b.maxError).toBe(0);
    expect(() => reducedBasis(new Float64Array(8), 4, 2, new Float64Array(1))).toThrow(/reducedBasis\.rows/);
    expect(() => reducedBasis(new Float64Array(9), 9, 2, new Float64Array(3))).toThrow(/reducedBasis\.A/);
    expect(() => reducedBasis(new Float64Array(9), 9, 1, new Float64Array(3), { tolerance: -1 })).toThrow(ElasticFFDError);
    expect(() => reducedBasis(new Float64Array(9), 9, 1, new Float64Array(2))).toThrow(/reducedBasis\.rowScale/);
  });
});

// ------------------------------------------------------------------ the built-in character

describe('bake: the built-in character', () => {
  const model = createBuiltinCharacter();
  const source: BakeSource = { model, rig: BUILTIN_RIG };
  let scenario: ScenarioOptions;
  let result: BakeResult;
  let bytes: Uint8Array;
  let live: Float32Array[];
  const tol = tolerance(model);

  beforeAll(async () => {
    scenario = { target: targetBeyond(model, BUILTIN_RIG, 0, 1.3), limb: 'arm.L', ...SHORT };
    result = bakeScenario(source, scenario);
    bytes = await writeGlb(result);
    live = liveRun(source, scenario);
  });

  it('writes a file the Khronos validator accepts with 0 errors and 0 warnings', async () => {
    const v = await validate(bytes);
    expect(v.codes).toEqual([]);
    expect(v.errors).toBe(0);
    expect(v.warnings).toBe(0);
  });

  it('reaches beyond plain reach: the summary says reached, with a peak stretch > 1.05', () => {
    expect(result.summary.reached).toBe(true);
    expect(result.summary.peakStretch).toBeGreaterThan(1.05);
  });

  it('plays back in three.js within 1 mm of the live simulation at every frame (hand and every deformed vertex)', async () => {
    const c = await checkPlayback(bytes, result, live, false);
    expect(c.frames).toBe(Math.round(SHORT.duration * SHORT.fps) + 1);
    expect(c.hand).toBeLessThan(tol);
    expect(c.vertex).toBeLessThan(tol);
    // the morph targets carry a deformation far larger than the tolerance
    expect(c.deformation).toBeGreaterThan(20 * tol);
    // the reported reconstruction error bounds what three.js shows (plus float32 rounding)
    expect(c.vertex).toBeLessThanOrEqual(result.stats.morphError + tol * 0.05);
    expect(result.stats.morphError).toBeLessThanOrEqual(result.stats.morphTolerance);
  });

  it('the mesh is the bind pose with the vertex colours; the animation has 3 LINEAR channels per joint and the morph weights', () => {
    const root = result.document.getRoot();
    const [mesh] = root.listMeshes();
    const prim = mesh.listPrimitives()[0];
    expect(Array.from(prim.getAttribute('POSITION')!.getArray()!)).toEqual(Array.from(model.mesh.positions));
    const colors = prim.getAttribute('COLOR_0')!.getArray()!;
    expect(Array.from(colors)).toEqual(Array.from(model.mesh.colors!));
    // the built-in palette is there (skin colour on some vertex)
    const skin = BUILTIN_COLORS.skin;
    let found = false;
    for (let i = 0; i < colors.length && !found; i += 3) found = Math.abs(colors[i] - skin[0]) < 1e-6 && Math.abs(colors[i + 1] - skin[1]) < 1e-6 && Math.abs(colors[i + 2] - skin[2]) < 1e-6;
    expect(found).toBe(true);
    expect(prim.getMaterial()).not.toBeNull();
    expect(prim.listTargets().length).toBe(result.stats.morphTargets);
    const [anim] = root.listAnimations();
    const joints = root.listSkins()[0].listJoints();
    expect(joints.length).toBe(model.skeleton.names.length);
    for (const j of joints) {
      const paths = anim.listChannels().filter((c) => c.getTargetNode() === j).map((c) => c.getTargetPath()).sort();
      expect(paths).toEqual(['rotation', 'scale', 'translation']);
    }
    const F = result.frames.length;
    for (const s of anim.listSamplers()) {
      expect(s.getInterpolation()).toBe('LINEAR');
      const t = s.getInput()!.getArray()!;
      expect(t.length).toBe(F);
      for (let f = 0; f < F; f++) expect(t[f]).toBe(Math.fround(f / scenario.fps));
    }
    const weights = anim.listChannels().filter((c) => c.getTargetPath() === 'weights');
    expect(weights.length).toBe(1);
    expect(weights[0].getSampler()!.getOutput()!.getCount()).toBe(F * result.stats.morphTargets);
  });

  it('bakeToGLB gives the same bytes as writing bakeScenario\'s document (deterministic)', async () => {
    const again = await bakeToGLB(source, scenario);
    expect(again).toBeInstanceOf(Uint8Array);
    expect(again.length).toBe(bytes.length);
    expect(Buffer.from(again).equals(Buffer.from(bytes))).toBe(true);
  });

  it('the default 4 s at 30 fps: the size and the morph accuracy (numbers for docs/bake.md)', async () => {
    const long = bakeScenario(source, { target: scenario.target, limb: 'arm.L', hold: 1.5, duration: 4, fps: 30 });
    const glb = await writeGlb(long);
    console.log(`[bake] built-in 4 s at 30 fps: ${long.stats.frames} frames, ${long.stats.morphTargets} targets, ${long.stats.deformedVertices} deformed vertices, error ${long.stats.morphError.toExponential(2)} (tolerance ${long.stats.morphTolerance.toExponential(2)}), normals ${long.stats.normalErrorDegrees!.toFixed(2)} deg, ${glb.length} bytes`);
    expect(long.stats.morphConverged).toBe(true);
    // one target per frame, sparse (index + POSITION + NORMAL per moving vertex), would be larger: the reason for the basis
    expect(glb.length).toBeLessThan(long.stats.frames * long.stats.deformedVertices * (2 + 24));
  });

  it('without normals the targets hold positions only; a rank cap is honoured and reported as not converged', async () => {
    const plain = bakeScenario(source, scenario, { normals: false, maxMorphTargets: 2 });
    expect(plain.stats.morphTargets).toBe(2);
    expect(plain.stats.morphConverged).toBe(false);
    expect(plain.stats.morphError).toBeGreaterThan(plain.stats.morphTolerance);
    expect(plain.stats.normalErrorDegrees).toBeNull();
    const target = plain.document.getRoot().listMeshes()[0].listPrimitives()[0].listTargets()[0];
    expect(target.listSemantics()).toEqual(['POSITION']);
    expect((await validate(await writeGlb(plain))).errors).toBe(0);
  });

  it('a run with no deformation (duration 0) has no morph targets and still validates', async () => {
    const still = bakeScenario(source, { target: scenario.target, limb: null, hold: 0, duration: 0, fps: 30 });
    expect(still.stats.frames).toBe(1);
    expect(still.stats.morphTargets).toBe(0);
    expect((await validate(await writeGlb(still))).errors).toBe(0);
  });

  it('bad input throws ElasticFFDError naming what is wrong, before anything is built', () => {
    const t = scenario.target;
    expect(() => bakeScenario(source, { ...scenario, target: [NaN, 1, 0] })).toThrow(/^scenario\.target: expected three finite numbers/);
    expect(() => bakeScenario(source, { ...scenario, target: [Infinity, 1, 0] })).toThrow(/^scenario\.target: expected three finite numbers/);
    expect(() => bakeScenario(source, { ...scenario, hold: -1 })).toThrow(/^scenario\.hold: /);
    expect(() => bakeScenario(source, { ...scenario, duration: -2 })).toThrow(/^scenario\.duration: /);
    expect(() => bakeScenario(source, { ...scenario, fps: 0 })).toThrow(/^scenario\.fps: /);
    expect(() => bakeScenario(source, { ...scenario, target: t, limb: 'tail' })).toThrow(/unknown limb "tail"/);
    expect(() => bakeScenario(source, scenario, { tolerance: 0 })).toThrow(/bake\.tolerance: expected a finite number > 0/);
    expect(() => bakeScenario(source, scenario, { maxMorphTargets: -1 })).toThrow(/bake\.maxMorphTargets: expected an integer in \[0, 256\]/);
    const badRig: RigDesc = { ...BUILTIN_RIG, lattices: [{ ...BUILTIN_RIG.lattices[0], bone: 'no-such-bone' }] };
    expect(() => bakeScenario({ model, rig: badRig }, scenario)).toThrow(/no bone named "no-such-bone"/);
  });
});

// ------------------------------------------------------------------ the real models

interface ModelCase {
  file: string;
  /** Assert reached + peak stretch > 1.05 (the issue's check for the two humanoids). */
  reach: boolean;
  /** Textures in the file: GLTFLoader needs a browser to load images, so they are taken out for the three.js check. */
  textures: boolean;
}

const CASES: ModelCase[] = [
  { file: 'CesiumMan.glb', reach: true, textures: true },
  { file: 'RobotExpressive.glb', reach: true, textures: false },
  { file: 'RiggedFigure.glb', reach: false, textures: false },
  { file: 'RiggedSimple.glb', reach: false, textures: false },
  { file: 'SimpleSkin.glb', reach: false, textures: false },
  { file: 'BrainStem.glb', reach: false, textures: false },
];

describe.skipIf(!HAVE_MODELS)('bake: the real models (shared/models)', () => {
  for (const c of CASES) {
    it(`${c.file}: validates with 0 errors and plays back in three.js within 1 mm (scaled) of the live run at every frame`, async () => {
      const path = modelPath(c.file);
      const src = await loadGltfCharacter(path, null);
      const { document } = await readGltfDocument(path);
      const source: BakeSource = { model: src.model, rig: src.rig, vertexLists: src.vertexLists, document };
      const scenario: ScenarioOptions = { target: targetBeyond(src.model, src.rig, 0, 1.25), limb: 0, ...SHORT };
      const result = bakeScenario(source, scenario);
      const bytes = await writeGlb(result);
      const v = await validate(bytes);
      expect(v.errors, v.codes.join('\n')).toBe(0);
      const tol = tolerance(src.model);
      const check = await checkPlayback(bytes, result, liveRun(source, scenario), c.textures);
      console.log(`[bake] ${c.file}: limb ${result.summary.limb} reached ${result.summary.reached}, peak stretch ${result.summary.peakStretch.toFixed(3)}; ${result.stats.morphTargets} targets, ${result.stats.primitives} primitives, ${bytes.length} bytes; hand ${check.hand.toExponential(1)}, vertices ${check.vertex.toExponential(1)}, deformation ${check.deformation.toExponential(1)} (tolerance ${tol.toExponential(1)})`);
      expect(check.hand).toBeLessThan(tol);
      expect(check.vertex).toBeLessThan(tol);
      expect(check.deformation).toBeGreaterThan(5 * tol);
      if (c.reach) {
        expect(result.summary.reached).toBe(true);
        expect(result.summary.peakStretch).toBeGreaterThan(1.05);
      }
    });
  }

  it('carries the look: CesiumMan keeps its texture (same image bytes) and UVs; RobotExpressive its materials and base colours', async () => {
    for (const file of ['CesiumMan.glb', 'RobotExpressive.glb']) {
      const path = modelPath(file);
      const src = await loadGltfCharacter(path, null);
      const { document } = await readGltfDocument(path);
      const result = bakeScenario({ ...src, document }, { target: [0, 0, 0], limb: 0, hold: 0, duration: 0, fps: 10 });
      const srcMats = document.getRoot().listMaterials();
      const used = [...new Set(src.model.mesh.groups!.map((g) => g.material))].filter((m) => m >= 0);
      const out = result.document.getRoot();
      expect(out.listMaterials().length).toBe(used.length);
      const prims = out.listMeshes()[0].listPrimitives();
      src.model.mesh.groups!.forEach((g, i) => {
        if (g.material < 0) return;
        expect(prims[i].getMaterial()!.getBaseColorFactor()).toEqual(srcMats[g.material].getBaseColorFactor());
        expect(prims[i].getMaterial()!.getName()).toBe(srcMats[g.material].getName());
      });
      if (file === 'CesiumMan.glb') {
        const [tex] = out.listTextures();
        const [srcTex] = document.getRoot().listTextures();
        expect(tex.getMimeType()).toBe(srcTex.getMimeType());
        expect(Buffer.from(tex.getImage()!).equals(Buffer.from(srcTex.getImage()!))).toBe(true);
        expect(prims[0].getAttribute('TEXCOORD_0')).not.toBeNull();
        expect(prims[0].getMaterial()!.getBaseColorTexture()).toBe(tex);
      }
      // the source's animations are carried (as the model's clips), so none is reported dropped
      expect(src.model.clips!.length).toBe(document.getRoot().listAnimations().length);
      expect(result.stats.dropped.some((d) => /animation\(s\) of the source/.test(d))).toBe(false);
    }
  });

  it('the reach layered on a clip: CesiumMan on its walk. Every source animation is in the file by name with the same keys, after the scenario; 0 validator errors; three.js playback within 1 mm (scaled) of the live run at every frame', async () => {
    for (const file of ['CesiumMan.glb', 'RobotExpressive.glb']) {
      const path = modelPath(file);
      const src = await loadGltfCharacter(path, null);
      const { document } = await readGltfDocument(path);
      const source: BakeSource = { model: src.model, rig: src.rig, vertexLists: src.vertexLists, document };
      const walk = file === 'CesiumMan.glb' ? 0 : src.model.clips!.findIndex((c) => c.name === 'Walking');
      expect(walk).toBeGreaterThanOrEqual(0);
      const scenario: ScenarioOptions = { target: targetBeyond(src.model, src.rig, 0, 1.25), limb: 0, ...SHORT, clip: walk, clipTime: 0.3 };
      const result = bakeScenario(source, scenario);
      const bytes = await writeGlb(result);
      const v = await validate(bytes);
      expect(v.errors, v.codes.join('\n')).toBe(0);
      // the animations: the scenario first, then each source animation by name, keys unchanged
      const out = result.document.getRoot().listAnimations();
      expect(out.map((a) => a.getName())).toEqual(['reach', ...src.model.clips!.map((c) => c.name)]);
      let compared = 0;
      for (const [i, a] of document.getRoot().listAnimations().entries()) {
        const name = a.getName() || `clip${i}`; // the loader's name for an unnamed animation
        const baked = out.find((b) => b.getName() === name)!;
        expect(baked, name).toBeTruthy();
        for (const ch of a.listChannels()) {
          const node = ch.getTargetNode()!.getName(), path = ch.getTargetPath();
          if (!src.model.skeleton.names.includes(node) || path === 'weights') continue; // not a joint of the model: folded by the loader
          const bc = baked.listChannels().find((c) => c.getTargetNode()!.getName() === node && c.getTargetPath() === path);
          expect(bc, `${a.getName()} ${node} ${path}`).toBeTruthy();
          const sa = ch.getSampler()!, sb = bc!.getSampler()!;
          expect(sb.getInterpolation()).toBe(sa.getInterpolation());
          expect(Array.from(sb.getInput()!.getArray()!)).toEqual(Array.from(sa.getInput()!.getArray()!));
          expect(Array.from(sb.getOutput()!.getArray()!)).toEqual(Array.from(sa.getOutput()!.getArray()!));
          compared++;
        }
      }
      expect(compared).toBeGreaterThan(10);
      const tol = tolerance(src.model);
      const check = await checkPlayback(bytes, result, liveRun(source, scenario), file === 'CesiumMan.glb');
      console.log(`[bake] ${file} on clip ${src.model.clips![walk].name}: ${compared} source channels identical; hand ${check.hand.toExponential(1)}, vertices ${check.vertex.toExponential(1)} (tolerance ${tol.toExponential(1)})`);
      expect(check.hand).toBeLessThan(tol);
      expect(check.vertex).toBeLessThan(tol);
      expect(result.summary.reached).toBe(true);
    }
  });

  it('models without arms: the auto-rigger\'s limb is what is baked (RiggedSimple: the 2-bone chain; SimpleSkin: its 2 joints)', async () => {
    const simple = await loadGltfCharacter(modelPath('RiggedSimple.glb'), null);
    expect(simple.rig.limbs.map((l) => l.chain)).toEqual([['Bone', 'Bone.001']]);
    expect(simple.notes.some((n) => /no arms found/.test(n))).toBe(true);
    const skin = await loadGltfCharacter(modelPath('SimpleSkin.glb'), null);
    expect(skin.rig.limbs.length).toBe(1);
    expect(skin.rig.limbs[0].chain.length).toBe(2);
    const brain = await loadGltfCharacter(modelPath('BrainStem.glb'), null);
    expect(brain.notes.some((n) => /from the geometry/.test(n))).toBe(true);
  });
});

describe('bake options', () => {
  it('a bake asked for with cpuDeform: false still deforms on the CPU (it reads the positions): same file as the default', async () => {
    const model = createBuiltinCharacter();
    const src: BakeSource = { model, rig: BUILTIN_RIG };
    const sc: ScenarioOptions = { target: [0.9, 1.2, 0.4], limb: null, hold: 0.5, duration: 1, fps: 10 };
    const a = await writeGlb(bakeScenario(src, sc));
    const b = await writeGlb(bakeScenario(src, sc, { character: { cpuDeform: false } }));
    expect(Buffer.from(b).equals(Buffer.from(a))).toBe(true);
  });
});
