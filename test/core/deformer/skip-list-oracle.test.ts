// Review of session 7's full-run skip list (src/core/deformer/deform.ts `segmentSkips`), against the skip list
// before it: a twin whose segment walk runs as if every bone moved and every lattice's inputs were stale
// (`all` passed as true: it then leaves out only the vertices of the lattices kept this frame, session 6's
// keptRuns, and skins every other vertex, the resident lattices' into their input blocks). Leaving a vertex out
// must never change a number, so the two characters' outputs agree bit for bit, every frame, through what could
// leave a left-out vertex stale: a clip playing under a reach (walk-reach), the body colliders pushing the
// reaching arm's vertices (written after the deform step), an input pose turning one bone (a vertex bound to a
// moved and an unmoved bone), a pose edited by hand + refresh(), a hand-edited lattice + refresh(), reset(),
// cpuDeform off and on; with the default deform
// tolerance (its kept results, OffsetBound) and with tolerance 0 (exact); on the built-in character and on it
// with its vertices shuffled (meshSegments' fallback to the owners' runs with the union of their bones). With tolerance 0 also against a twin
// that recomputes everything every frame (`reuse: false`): the pushed vertices of a frame are then redone by the
// next (Character.projectLimbs forces it; colliders follow the bones, so they cannot move while a left-out
// vertex's bones stay; that force dropped was NOT seen here: a push of an unchanged configuration is idempotent).
// Not vacuous: the character really
// skins fewer vertices than its twin on many frames (the skips happen).
// Planted once each (src/core/deformer/deform.ts segmentSkips): the static segment test without the marked-bone
// check (a segment of no lattice always left out) fails at the clip's first frames; the input-block reuse without
// the relative-matrix check (rChanged) fails at the reach; a segment's bones taken from its first vertex alone
// (meshSegments) fails only on the shuffled mesh (frame 140), whose segments are the owners' runs.
import { describe, expect, it } from 'vitest';
import { BUILTIN_RIG, Character, createBuiltinCharacter, wasmKernels } from '../../../src/core/index.ts';
import { CHARACTER_DEFAULTS } from '../../../src/core/character/options.ts';
import { copyLocalPose, createLocalPose } from '../../../src/core/anim/pose.ts';
import type { CharacterModel } from '../../../src/core/model.ts';
import { autoRig } from '../../../src/core/rig/autorig.ts';
import { loadGltf } from '../../../src/io/gltf.ts';
import { HAVE_MODELS, modelPath } from '../../io/models.ts';

/** The built-in character with its vertices in a random (seeded) order: more segments than n/16, so the segments are the owners' runs with the union of their bones (meshSegments' fallback, the million model's case). */
function shuffled(): CharacterModel {
  const m = createBuiltinCharacter(), mesh = m.mesh, n = mesh.positions.length / 3;
  const order = Array.from({ length: n }, (_, i) => i);
  let seed = 12345;
  for (let i = n - 1; i > 0; i--) { seed = (seed * 1103515245 + 12345) >>> 0; const j = seed % (i + 1); [order[i], order[j]] = [order[j], order[i]]; }
  const where = new Uint32Array(n);
  order.forEach((v, i) => { where[v] = i; });
  const pick = <T extends Float32Array | Uint16Array>(a: T, k: number): T => { const o = new (a.constructor as new (n: number) => T)(a.length); order.forEach((v, i) => { for (let c = 0; c < k; c++) o[k * i + c] = a[k * v + c]; }); return o; };
  return { ...m, mesh: { ...mesh, positions: pick(mesh.positions, 3), normals: pick(mesh.normals, 3), joints: pick(mesh.joints, 8), weights: pick(mesh.weights, 8), indices: Uint32Array.from(mesh.indices, (v) => where[v]), uvs: mesh.uvs ? pick(mesh.uvs, 2) : undefined, colors: mesh.colors ? pick(mesh.colors, 3) : undefined } };
}

type Walk = (flags: Uint8Array, redirect: boolean, all: boolean) => number;

/** `ch`'s deform step with the skip list made as if everything moved (session 6's list): the oracle twin. */
function everythingMoves(ch: Character): void {
  const dj = ch.deformJob as unknown as { segmentSkips: Walk };
  const walk = Object.getPrototypeOf(dj).segmentSkips as Walk;
  dj.segmentSkips = function (this: unknown, flags, redirect) { return walk.call(this, flags, redirect, true); };
}

describe('the full run skip list against session 6\'s (everything skinned but the kept lattices)', () => {
  const cases: [number, 'session 6' | 'recompute', 'in order' | 'shuffled'][] = [
    [CHARACTER_DEFAULTS.deformTolerance, 'session 6', 'in order'], [0, 'session 6', 'in order'], [0, 'recompute', 'in order'],
    [CHARACTER_DEFAULTS.deformTolerance, 'session 6', 'shuffled'], [0, 'recompute', 'shuffled'],
  ];
  for (const [tol, twin, order] of cases) {
    it.skipIf(wasmKernels() === null)(`walk-reach, colliders pushing, input pose, pose edit + refresh, lattice edit + refresh, reset (deformTolerance ${tol}, twin: ${twin}, vertices ${order}): bit for bit every frame`, () => {
      const model = order === 'shuffled' ? shuffled() : createBuiltinCharacter();
      const opts = { kernel: 'wasm' as const, colliders: 'auto' as const, deformTolerance: tol };
      const a = new Character(model, BUILTIN_RIG, opts), b = new Character(model, BUILTIN_RIG, opts);
      if (twin === 'session 6') everythingMoves(b); else b.deformJob.reuse = false;
      const all = (f: (c: Character) => void): void => { f(a); f(b); };
      const left = a.limbs.findIndex((l) => l.name === 'arm.L');
      const hand = new Float64Array(3);
      a.handPosition(hand, left);
      const input = createLocalPose(a.model.skeleton);
      let fewer = 0, pushed = 0, checked = 0, cpuOff = false;
      for (let f = 0; f < 420; f++) {
        if (f === 5) all((c) => c.play('walk', { crossFade: 0.2 }));
        if (f === 20) all((c) => c.reach(left, [hand[0] - 0.5, hand[1] + 0.1, hand[2] - 0.1])); // into the body
        if (f === 90) all((c) => c.reach(left, [hand[0] - 0.6, hand[1] + 0.2, hand[2] + 0.2]));
        if (f === 150) all((c) => c.stop(0));
        if (f === 160) { copyLocalPose(input, a.animatedPose); all((c) => c.setInputPose(input)); }
        if (f > 160 && f < 190) input.rotations[4 * (a.skeleton.count - 1)] += 0.003; // one bone turns
        if (f === 190) all((c) => c.setInputPose(null));
        if (f === 200) all((c) => c.reach(left, null));
        if (f === 230) { // a pose edited by hand (one bone), then refresh
          all((c) => { c.skeleton.localRotations[4 * 3 + 1] += 0.05; c.refresh(); });
        }
        if (f === 250) all((c) => { const cp = c.lattices[0].volume.controlPoints; cp[cp.length - 2] += 0.01; c.refresh(); });
        if (f === 270) all((c) => c.setOptions({ cpuDeform: false }));
        if (f === 280) { all((c) => c.setOptions({ cpuDeform: true })); }
        cpuOff = f >= 270 && f < 280;
        if (f === 300) all((c) => c.reset());
        if (f === 320) all((c) => c.play('wave', { crossFade: 0.1 }));
        if (f === 340) all((c) => c.reach(left, [hand[0] - 0.3, hand[1] - 0.2, hand[2] - 0.3]));
        all((c) => c.update(1 / 60));
        if (a.penetration > 0 || (a.collision?.limbs[left]?.depthBefore ?? 0) > 0) pushed++;
        if (cpuOff) continue;
        let bits = 0;
        for (let i = 0; i < a.positions.length; i++) if (!Object.is(a.positions[i], b.positions[i]) || !Object.is(a.normals[i], b.normals[i])) bits++;
        expect(bits, `frame ${f}: values that differ from the twin that skins everything`).toBe(0);
        checked++;
        if (a.deformJob.skinnedVertices < b.deformJob.skinnedVertices) fewer++;
      }
      expect(checked).toBeGreaterThan(400);
      expect(fewer).toBeGreaterThan(order === 'shuffled' ? 5 : 50); // the skips happened
      if (order === 'shuffled') { // the segments are the owners' maximal runs (the fallback)
        const own = (a.deformJob as unknown as { segOwner: Int32Array }).segOwner;
        let same = 0;
        for (let q = 1; q < own.length; q++) if (own[q] === own[q - 1]) same++;
        expect(same).toBe(0);
        expect(own.length).toBeGreaterThan(64);
      }
      expect(pushed).toBeGreaterThan(0); // the colliders pushed vertices
    });
  }
});

// The same comparison on a real model with its own walk (CesiumMan, auto-rig, body colliders; skipped with a
// notice without the shared models): its clip, a reach across the body, a release, reset().
describe('the full run skip list on CesiumMan walking', () => {
  for (const [tol, twin] of [[CHARACTER_DEFAULTS.deformTolerance, 'session 6'], [0, 'recompute']] as const) {
    it.skipIf(!HAVE_MODELS || wasmKernels() === null)(`its clip, a reach, a release, reset (deformTolerance ${tol}, twin: ${twin}): bit for bit every frame`, async () => {
      const { model } = await loadGltf(modelPath('CesiumMan.glb'));
      const rig = autoRig(model).rig, opts = { kernel: 'wasm' as const, colliders: 'auto' as const, deformTolerance: tol };
      const a = new Character(model, rig, opts), b = new Character(model, rig, opts);
      if (twin === 'session 6') everythingMoves(b); else b.deformJob.reuse = false;
      const hand = new Float64Array(3), root = new Float64Array(3);
      a.handPosition(hand, 0); a.chainRoot(root, 0);
      let fewer = 0;
      for (let f = 0; f < 240; f++) {
        for (const c of [a, b]) {
          if (f === 5) c.play(0, { crossFade: 0.2 });
          if (f === 20) c.reach(0, [root[0] + 0.5 * (hand[0] - root[0]), hand[1] + 0.3 * (root[1] - hand[1]), root[2] + 0.4 * (hand[2] - root[2])]);
          if (f === 120) c.reach(0, null);
          if (f === 160) c.stop(0);
          if (f === 200) c.reset();
          c.update(1 / 60);
        }
        let bits = 0;
        for (let i = 0; i < a.positions.length; i++) if (!Object.is(a.positions[i], b.positions[i]) || !Object.is(a.normals[i], b.normals[i])) bits++;
        expect(bits, `frame ${f}`).toBe(0);
        if (a.deformJob.skinnedVertices < b.deformJob.skinnedVertices) fewer++;
      }
      // (against session 6's list no frame skins fewer here: the walk moves every bone, and once the clip stops
      // the runs are list runs, the same for both; that case checks only that nothing changed)
      if (twin === 'recompute') expect(fewer).toBeGreaterThan(10);
    });
  }
});
