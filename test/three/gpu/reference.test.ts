/**
 * gpuReferenceVertex (the CPU mirror of the GPU shader, float32) against the
 * core's CPU path (`Character.positions` / `normals` after `update`: float64
 * skinning and FFD, stored as float32), for every vertex.
 *
 * Tolerance. Positions: 1e-5 of the box (its largest extent, in world
 * units) of the largest lattice the vertex is in, or of the smallest box for
 * a vertex in none (0.30 m on the built-in character: 3 microns). The reference
 * rounds every operation to float32 (relative 6e-8): skinning sums up to 8
 * products of a skin matrix and a position of ~1 m (~5e-7 m in the worst
 * case), the FFD sums (l+1)(m+1)(n+1) non-negative Bernstein products of
 * control points of the size of the box (~10 roundings, ~2e-7 of the box),
 * and two affine maps of ~1 m coordinates; measured: at most 1.4e-6 m
 * (RiggedSimple, 9 m tall) and 5e-7 m on the built-in character. Normals
 * (unit): 1e-5; measured at most 1.7e-6 (a product of three 3x3 cofactor
 * matrices and a normalisation in float32).
 *
 * The core runs with `deformTolerance: 0` (EXACT): the shader is the exact
 * deform of this frame's inputs, and the CPU path's tolerance (a lattice's
 * kept result within 1e-5 of the height, 16 um, tested against an exact twin
 * in test/core/deformer/tolerance.test.ts) is above this file's 3 um.
 */
import { describe, expect, it } from 'vitest';
import { BUILTIN_RIG, createBuiltinCharacter } from '../../../src/core/builtin/index.ts';
import { Character } from '../../../src/core/character/character.ts';
import { loadGltfCharacter } from '../../../src/io/load-character.ts';
import { GPUDeformPack } from '../../../src/three/gpu/pack.ts';
import { gpuReferenceBasis, gpuReferenceDeform, gpuReferenceVertex } from '../../../src/three/gpu/reference.ts';
import { bernsteinBasisAndDerivative } from '../../../src/core/bezier/bernstein.ts';
import type { GPUDeformInputs } from '../../../src/three/gpu/layout.ts';
import { HAVE_MODELS, modelPath } from '../../io/models.ts';
import { overlappingRig, spreadWeights } from './rigs.ts';

/** The core's exact deform (no deform tolerance: see above). */
const EXACT = { deformTolerance: 0 } as const;
import { pushPose, stretchPose } from './poses.ts';

/** Largest world-space extent of each lattice's box (its bone's current world matrix applied to the axes). */
function worldBoxSizes(ch: Character): number[] {
  return ch.lattices.map((l) => {
    const W = ch.skeleton.world, o = 16 * l.bone, ax = l.volume.axes;
    let best = 0;
    for (let a = 0; a < 3; a++) {
      const x = W[o] * ax[3 * a] + W[o + 4] * ax[3 * a + 1] + W[o + 8] * ax[3 * a + 2];
      const y = W[o + 1] * ax[3 * a] + W[o + 5] * ax[3 * a + 1] + W[o + 9] * ax[3 * a + 2];
      const z = W[o + 2] * ax[3 * a] + W[o + 6] * ax[3 * a + 1] + W[o + 10] * ax[3 * a + 2];
      best = Math.max(best, Math.hypot(x, y, z) * l.volume.size[a]);
    }
    return best;
  });
}

interface Errors { pos: number; posAt: number; nrm: number; nrmAt: number; tolAt: number; moved: number }

/** Reference vs core for every vertex; `moved`: largest distance the lattices moved a vertex (reference with and without them). */
function compare(ch: Character): Errors {
  const pack = new GPUDeformPack(ch);
  const n = ch.vertexCount;
  const P = new Float32Array(3 * n), N = new Float32Array(3 * n);
  gpuReferenceDeform(P, N, pack);
  const boxes = worldBoxSizes(ch);
  const tol = new Float64Array(n).fill(1e-5 * Math.min(...boxes));
  ch.lattices.forEach((l, q) => { for (const v of l.selection.indices) tol[v] = Math.max(tol[v], 1e-5 * boxes[q]); });
  const e: Errors = { pos: 0, posAt: -1, nrm: 0, nrmAt: -1, tolAt: 0, moved: 0 };
  let worst = -1; // largest error / tolerance
  for (let v = 0; v < n; v++) {
    const dp = Math.hypot(P[3 * v] - ch.positions[3 * v], P[3 * v + 1] - ch.positions[3 * v + 1], P[3 * v + 2] - ch.positions[3 * v + 2]);
    const dn = Math.hypot(N[3 * v] - ch.normals[3 * v], N[3 * v + 1] - ch.normals[3 * v + 1], N[3 * v + 2] - ch.normals[3 * v + 2]);
    if (!(dp / tol[v] <= worst)) { worst = dp / tol[v]; e.pos = dp; e.posAt = v; e.tolAt = tol[v]; }
    if (!(dn <= e.nrm)) { e.nrm = dn; e.nrmAt = v; }
  }
  // The same inputs without lattice membership: skinning only.
  const skinOnly: GPUDeformInputs = {
    bindPositions: pack.bindPositions, bindNormals: pack.bindNormals, joints: pack.joints, weights: pack.weights, influences: pack.influences,
    latticeIds: new Float32Array(pack.latticeIds.length).fill(-1), latticeBlend: pack.latticeBlend, latticeShift: pack.latticeShift, skin: pack.skin, frames: pack.frames, points: pack.points,
  };
  const one = new Float32Array(6);
  for (let v = 0; v < n; v++) {
    gpuReferenceVertex(one, skinOnly, v);
    e.moved = Math.max(e.moved, Math.hypot(one[0] - P[3 * v], one[1] - P[3 * v + 1], one[2] - P[3 * v + 2]));
  }
  pack.dispose();
  return e;
}

function expectAgreement(ch: Character, label: string): Errors {
  const e = compare(ch);
  expect(e.pos, `${label}: positions, vertex ${e.posAt} (tolerance ${e.tolAt})`).toBeLessThan(e.tolAt);
  expect(e.nrm, `${label}: normals, vertex ${e.nrmAt}`).toBeLessThan(1e-5);
  if (process.env.ELASTIC_FFD_VERBOSE) console.log(`[gpu reference] ${label}: positions ${e.pos.toExponential(2)} (tolerance there ${e.tolAt.toExponential(2)}), normals ${e.nrm.toExponential(2)}, lattices moved vertices up to ${e.moved.toFixed(3)}`);
  return e;
}

describe('gpuReferenceVertex against the core CPU path', () => {
  it('its basis (the shader\'s, in float32) is the core\'s Bernstein basis to float32 rounding, every degree 1..8', () => {
    const b = new Float32Array(9), d = new Float32Array(9), B = new Float64Array(9), D = new Float64Array(9);
    let worst = 0;
    for (let n = 1; n <= 8; n++) {
      for (let q = 0; q <= 20; q++) {
        const x = Math.fround(q / 20);
        gpuReferenceBasis(n, x, b, d);
        bernsteinBasisAndDerivative(B, D, n, x);
        // relative to the size of the derivative row (up to n * C(n-1, .) ~ 280)
        for (let i = 0; i <= n; i++) worst = Math.max(worst, Math.abs(b[i] - B[i]), Math.abs(d[i] - D[i]) / n);
      }
    }
    expect(worst).toBeLessThan(1e-5);
  });

  it('at rest: the lattices are skipped, positions are exact', () => {
    const ch = new Character(createBuiltinCharacter(), BUILTIN_RIG, EXACT);
    const e = expectAgreement(ch, 'rest');
    expect(ch.lattices.every((l) => l.atRest)).toBe(true);
    expect(e.moved).toBe(0);
    expect(e.pos).toBe(0);
  });

  it('built-in character, both arms stretching (springs moving), then held', () => {
    const ch = new Character(createBuiltinCharacter(), BUILTIN_RIG, EXACT);
    stretchPose(ch);
    const arm = ch.lattices[0].length; // forearm, metres
    const e = expectAgreement(ch, 'stretching');
    expect(Math.max(...ch.limbs.map((l) => l.stretch))).toBeGreaterThan(2);
    expect(e.moved).toBeGreaterThan(0.3 * arm); // the lattices did deform the mesh
    for (let i = 0; i < 90; i++) ch.update(1 / 60);
    expectAgreement(ch, 'held');
  });

  it('body colliders (issue 10): the reaching arm pressed into the body is pushed out as the core pushes it (a reference without the push is off by about the depth)', () => {
    const ch = new Character(createBuiltinCharacter(), BUILTIN_RIG, { ...EXACT, colliders: 'auto' });
    const limb = pushPose(ch);
    const depth = ch.collision!.limbs[limb]!.depthBefore;
    expect(depth).toBeGreaterThan(0.005); // the core's push really moved vertices (metres)
    expectAgreement(ch, 'pushed out of the colliders');
    // the same inputs with no limb pushed: the reference is then off the core by more than the depth
    const pack = new GPUDeformPack(ch);
    expect(pack.colliderCount).toBe(ch.collision!.colliders.count);
    expect(pack.limbsOn).toBe(1 << limb);
    const n = ch.vertexCount, P = new Float32Array(3 * n), N = new Float32Array(3 * n);
    const noPush: GPUDeformInputs = {
      bindPositions: pack.bindPositions, bindNormals: pack.bindNormals, joints: pack.joints, weights: pack.weights, influences: pack.influences,
      latticeIds: pack.latticeIds, latticeBlend: pack.latticeBlend, latticeShift: pack.latticeShift, skin: pack.skin, frames: pack.frames, points: pack.points,
      collide: pack.collide, colliderA: pack.colliderA, colliderB: pack.colliderB, colliderCount: pack.colliderCount, collideMargin: pack.collideMargin, limbsOn: 0,
    };
    gpuReferenceDeform(P, N, noPush);
    let off = 0;
    for (let v = 0; v < n; v++) off = Math.max(off, Math.hypot(P[3 * v] - ch.positions[3 * v], P[3 * v + 1] - ch.positions[3 * v + 1], P[3 * v + 2] - ch.positions[3 * v + 2]));
    expect(off).toBeGreaterThan(depth);
    pack.dispose();
  });

  it('body colliders: more than the GPU path handles is refused in the project\'s words', () => {
    const ch = new Character(createBuiltinCharacter(), BUILTIN_RIG, { ...EXACT, colliders: 'auto' });
    const fake = { ...ch, model: ch.model, skeleton: ch.skeleton, lattices: ch.lattices, skinJoints: ch.skinJoints, skinWeights: ch.skinWeights, limbs: ch.limbs,
      collision: { ...ch.collision!, colliders: { count: 17, world: new Float64Array(6 * 17), radius: new Float64Array(17) } } };
    expect(() => new GPUDeformPack(fake)).toThrow(/collision\.colliders: 17 body colliders, more than the 16 the GPU path pushes vertices out of/);
  });

  it('after setOptions: degree [4, 4, 4] and list selection (w = 1), rebuilt lattices', () => {
    const ch = new Character(createBuiltinCharacter(), BUILTIN_RIG, EXACT);
    ch.setOptions({ degree: [4, 4, 4], selection: 'list' });
    stretchPose(ch, 60);
    const e = expectAgreement(ch, 'degree 4,4,4 list');
    expect(e.moved).toBeGreaterThan(0.1);
  });

  it('up to three lattices per vertex, degree 8 along the bone, applied in the core order', () => {
    const ch = new Character(createBuiltinCharacter(), overlappingRig(), { ...EXACT, degree: [8, 2, 3] });
    stretchPose(ch);
    const pack = new GPUDeformPack(ch);
    expect(pack.maxLatticesPerVertex).toBe(3);
    pack.dispose();
    expectAgreement(ch, 'overlapping');
  });

  it('eight influences per vertex (slots 4..7 used)', () => {
    const ch = new Character(spreadWeights(createBuiltinCharacter()), BUILTIN_RIG, EXACT);
    stretchPose(ch);
    const pack = new GPUDeformPack(ch);
    expect(pack.influences).toBe(8);
    pack.dispose();
    expectAgreement(ch, '8 influences');
  });

  it.skipIf(!HAVE_MODELS)('the shared glTF characters, auto-rigged, both arms stretched', async () => {
    for (const file of ['CesiumMan.glb', 'RiggedFigure.glb', 'RiggedSimple.glb', 'SimpleSkin.glb', 'RobotExpressive.glb', 'BrainStem.glb']) {
      const src = await loadGltfCharacter(modelPath(file), null);
      const ch = new Character(src.model, src.rig, EXACT, src.vertexLists);
      stretchPose(ch);
      const e = expectAgreement(ch, file);
      expect(e.moved, file).toBeGreaterThan(100 * e.tolAt);
    }
  });
});
