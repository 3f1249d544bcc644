// The deform tolerance (src/core/deformer/deform.ts, Character option `deformTolerance`): a lattice whose
// control points stay within eps (world space) of their values at its last FFD keeps its result. Checked
// every frame of a long scenario (a reach with a moving target, a clip, a walk by moveBy, a release, the
// lattices settling) against an exact twin (`deformTolerance: 0`) run through the same calls:
// - the physics is untouched: both twins' control points are the same numbers every frame;
// - a vertex no lattice deforms is the same number (plain skinning of the same matrices);
// - a lattice vertex's position is within eps of the exact one (the Bézier volume's displacement is a
//   convex combination of its control points' displacements: Bernstein bases >= 0 summing to 1, blend
//   weights in [0, 1]), plus float32 rounding (16 ulps of the larger of the vertex's distance from the
//   origin and its lattice's size: both twins round their own FFD);
// - its normal within the bound derived in the design note: with e = |J - I|_F (J the exact map's
//   Jacobian, bounded from the control points' forward differences against the rest grid) and
//   d = 2 eps_bone sqrt(sum_a (n_a / size_a)^2) (the Jacobian's change: each column a is a convex
//   combination of n_a (P_i+1 - P_i) / size_a, which moves by at most 2 eps_bone n_a / size_a),
//   |dn| <= 2 (2 sqrt(3) (1 + e) d + d^2) / (1 - e)^2 in bone space (asserted where e <= 1/2: the
//   near-rest lattices the tolerance is for; the others are counted), times 1 through a similarity W_l
//   (2 kappa(W_l) otherwise), plus 64 ulps;
// - the tolerance did skip work (fewer FFDs than the twin) and left a difference (the test is not vacuous);
// - planted once: a snapshot that follows the control points every frame (the drift is never seen)
//   breaks the position bound (kept as a test); a check in bone space instead of world space (no W_l),
//   planted once on the built-in scaled by 3, broke it (2.0x the bound).
// Built-in character (also scaled by 3 through a root matrix) and CesiumMan (skipped with a notice without
// the models).
// The offset bound (src/core/deformer/offset-bound.ts): a lattice is kept through a translation of its relative
// matrices (the hierarchy offset its own control points give its children) while that translation's share plus
// the control points' drift stays within eps:
// - the scenarios above run with it (CesiumMan's arm lattices now skip FFDs too);
// - the paper workload (forearmRings 60, headRings 5): the neck, re-deformed in 45% of the frames by the exact
//   path test, is re-deformed in well under 10% (counted in the run, against the exact twin's count), every
//   frame within the bounds;
// - an offset-only drift (the neck's control points frozen off rest, the head's offset moved by eps/25 a frame):
//   the kept error reaches > 0.9 of eps and never passes it; the bound with its translation term dropped
//   (planted here, kept as a test) lets the error pass eps; planted once in the source: the share 10x too small
//   (its skinning-translation term times 0.1) failed this test (no recompute in 200 frames, worst 7.4 of the bound; the paper-workload test
//   still passed: there the share is tiny), and the margin guard removed failed the test below that sets a
//   zero margin (5 recomputes instead of 10);
// - a rotation of a path bone, an input on a box face (margin 0) and an unmeasured margin are recomputed;
// - a translation that stopped moving still counts (the head's offset alone moved, then held while the control
//   points drift along it): planted once, the drift flag dropped (deform.ts) broke the position bound (1.27);
// - faceMargin against hand-computed distances.
import { describe, expect, it } from 'vitest';
import { BUILTIN_RIG, createBuiltinCharacter } from '../../../src/core/builtin/index.ts';
import { Character } from '../../../src/core/character/index.ts';
import type { BoneLattice } from '../../../src/core/deformer/bone-lattice.ts';
import { withinTolerance } from '../../../src/core/deformer/lattice-space.ts';
import { faceMargin, type OffsetBound } from '../../../src/core/deformer/offset-bound.ts';
import { createVolume } from '../../../src/core/bezier/index.ts';
import type { CharacterModel } from '../../../src/core/model.ts';
import type { RigDesc } from '../../../src/core/rig/types.ts';
import { autoRig } from '../../../src/core/rig/autorig.ts';
import { loadGltf } from '../../../src/io/gltf.ts';
import { HAVE_MODELS, modelPath } from '../../io/models.ts';

const ULP = 2 ** -24;

/** Singular values of the 3x3 block of a column-major 4x4 matrix, descending (eigenvalues of A^T A, trigonometric form). */
function singularValues(W: ArrayLike<number>): [number, number, number] {
  const a = [[W[0], W[4], W[8]], [W[1], W[5], W[9]], [W[2], W[6], W[10]]];
  const m = [0, 1, 2].map((i) => [0, 1, 2].map((j) => a[0][i] * a[0][j] + a[1][i] * a[1][j] + a[2][i] * a[2][j]));
  const p1 = m[0][1] ** 2 + m[0][2] ** 2 + m[1][2] ** 2, q = (m[0][0] + m[1][1] + m[2][2]) / 3;
  let ev: number[];
  if (p1 === 0) ev = [m[0][0], m[1][1], m[2][2]].sort((x, y) => y - x);
  else {
    const p2 = (m[0][0] - q) ** 2 + (m[1][1] - q) ** 2 + (m[2][2] - q) ** 2 + 2 * p1, p = Math.sqrt(p2 / 6);
    const b = m.map((r, i) => r.map((x, j) => (x - (i === j ? q : 0)) / p));
    const det = b[0][0] * (b[1][1] * b[2][2] - b[1][2] * b[2][1]) - b[0][1] * (b[1][0] * b[2][2] - b[1][2] * b[2][0]) + b[0][2] * (b[1][0] * b[2][1] - b[1][1] * b[2][0]);
    const phi = Math.acos(Math.min(1, Math.max(-1, det / 2))) / 3;
    const e1 = q + 2 * p * Math.cos(phi), e3 = q + 2 * p * Math.cos(phi + (2 * Math.PI) / 3);
    ev = [e1, 3 * q - e1 - e3, e3];
  }
  return ev.map((x) => Math.sqrt(Math.max(0, x))) as [number, number, number];
}

/**
 * Upper bound on |J - I|_F over the lattice's box (any blend weight): column a of the volume map's
 * Jacobian is a convex combination of n_a (P_i+1 - P_i) / size_a along axis a, which is axis_a on the rest
 * grid; so |column a - axis_a| <= n_a / size_a max |dP_i+1 - dP_i| (dP = P - rest).
 */
function jacobianOffset(lat: BoneLattice): number {
  const v = lat.volume, [l, m, n] = v.degree, cp = v.controlPoints, rest = lat.restControlPoints;
  const at = (i: number, j: number, k: number): number => ((i * (m + 1) + j) * (n + 1) + k) * 3;
  const worst = [0, 0, 0];
  for (let i = 0; i <= l; i++) for (let j = 0; j <= m; j++) for (let k = 0; k <= n; k++) {
    const o = at(i, j, k);
    const steps: [number, number][] = [[0, i < l ? at(i + 1, j, k) : -1], [1, j < m ? at(i, j + 1, k) : -1], [2, k < n ? at(i, j, k + 1) : -1]];
    for (const [a, o2] of steps) {
      if (o2 < 0) continue;
      let s = 0;
      for (let c = 0; c < 3; c++) s += ((cp[o2 + c] - rest[o2 + c]) - (cp[o + c] - rest[o + c])) ** 2;
      worst[a] = Math.max(worst[a], Math.sqrt(s));
    }
  }
  const deg = v.degree, size = v.size;
  // + the rest grid's own float32 rounding (its differences are axis_a only to ~1e-7 relative)
  return Math.hypot(...[0, 1, 2].map((a) => (deg[a] / size[a]) * worst[a])) + 1e-6;
}

interface Stats { frames: number; skippedFFDs: number; pos: number; posAbs: number; nrm: number; nrmAbs: number; unchecked: number }

/** Compares the tolerant character `t` with its exact twin `x` (the same calls); accumulates into s. */
function check(t: Character, x: Character, eps: number, s: Stats, f: number): void {
  s.frames++;
  s.skippedFFDs += x.deformJob.deformedLattices - t.deformJob.deformedLattices;
  for (let l = 0; l < x.lattices.length; l++) {
    const a = t.lattices[l].volume.controlPoints, b = x.lattices[l].volume.controlPoints;
    for (let i = 0; i < a.length; i++) if (a[i] !== b[i]) throw new Error(`frame ${f}: lattice ${l}'s control points differ between the twins (the tolerance touched the physics)`);
  }
  const inLattice = new Int32Array(x.vertexCount).fill(-1);
  x.lattices.forEach((lat, l) => { for (const v of lat.selection.indices) inLattice[v] = l; });
  const per = x.lattices.map((lat) => {
    const sv = singularValues(lat.world), e = jacobianOffset(lat), v = lat.volume;
    const epsBone = eps / sv[2];
    const d = 2 * epsBone * Math.hypot(...[0, 1, 2].map((a) => v.degree[a] / v.size[a]));
    const similar = sv[0] - sv[2] <= 1e-9 * sv[0];
    const nb = e <= 0.5 ? ((similar ? 1 : 2 * (sv[0] / sv[2])) * 2 * (2 * Math.sqrt(3) * (1 + e) * d + d * d)) / (1 - e) ** 2 : Infinity;
    return { size: Math.max(...v.size) * sv[0], nb, atRest: lat.atRest };
  });
  const P = t.positions, N = t.normals, Q = x.positions, M = x.normals;
  for (let vtx = 0; vtx < x.vertexCount; vtx++) {
    const o = 3 * vtx, l = inLattice[vtx];
    if (l < 0) {
      for (let c = 0; c < 3; c++) if (P[o + c] !== Q[o + c] || N[o + c] !== M[o + c]) throw new Error(`frame ${f}: vertex ${vtx} (no lattice) differs`);
      continue;
    }
    const dp = Math.hypot(P[o] - Q[o], P[o + 1] - Q[o + 1], P[o + 2] - Q[o + 2]);
    const dn = Math.hypot(N[o] - M[o], N[o + 1] - M[o + 1], N[o + 2] - M[o + 2]);
    const r = Math.hypot(Q[o], Q[o + 1], Q[o + 2]);
    const pb = eps + 16 * ULP * Math.max(r, per[l].size);
    s.pos = Math.max(s.pos, dp / pb); s.posAbs = Math.max(s.posAbs, dp);
    s.nrmAbs = Math.max(s.nrmAbs, dn);
    if (per[l].nb === Infinity) { if (dn > 64 * ULP) s.unchecked++; continue; }
    s.nrm = Math.max(s.nrm, dn / (per[l].nb + 64 * ULP));
  }
}

/** The long scenario on [tolerant, exact] twins, `after` each frame. */
function scenario(chs: Character[], clip: number | null, after: (f: number) => void): void {
  const a = chs[0];
  const all = (fn: (c: Character) => void): void => { for (const c of chs) fn(c); };
  const root = a.chainRoot(new Float64Array(3), 0), far = a.maxReach(0) * 0.9, target = new Float64Array(3);
  for (let f = 0; f < 600; f++) {
    if (f === 10) all((c) => c.reach(0, [root[0] + far * 0.7, root[1] + far * 0.2, root[2] + far * 0.6]));
    if (f > 10 && f < 150) {
      const t = f / 60;
      target[0] = root[0] + far * (0.7 + 0.1 * Math.cos(3 * t)); target[1] = root[1] + far * 0.2 * Math.sin(2 * t); target[2] = root[2] + far * 0.6;
      all((c) => c.moveTarget(0, target));
    }
    if (f === 200 && clip !== null) all((c) => c.play(clip, { crossFade: 0.2 }));
    if (f > 220 && f < 260) all((c) => c.moveBy(0.004, 0, -0.002));
    if (f === 300) all((c) => c.reach(0, null));
    if (f === 420) all((c) => c.stop(0.3));
    all((c) => c.update(1 / 60));
    after(f);
  }
}

function twins(model: CharacterModel, rig: RigDesc, tol: number): [Character, Character] {
  const t = new Character(model, rig, { deformTolerance: tol }), x = new Character(model, rig, { deformTolerance: 0 });
  expect(t.deformJob.path).toBe('bone');
  expect(t.deformJob.tolerance).toBeCloseTo(tol * t.modelHeight, 15);
  return [t, x];
}

function run(model: CharacterModel, rig: RigDesc, clip: number | null, tol: number): Stats {
  const [t, x] = twins(model, rig, tol);
  const eps = t.deformJob.tolerance;
  const s: Stats = { frames: 0, skippedFFDs: 0, pos: 0, posAbs: 0, nrm: 0, nrmAbs: 0, unchecked: 0 };
  scenario([t, x], clip, (f) => check(t, x, eps, s, f));
  console.log(`${model.name}, deformTolerance ${tol} (${(eps * 1e6).toFixed(1)} um): ${s.skippedFFDs} FFDs skipped in ${s.frames} frames; worst position ${(s.posAbs * 1e6).toFixed(2)} um = ${s.pos.toFixed(3)} of its bound, normal ${s.nrmAbs.toExponential(2)} = ${s.nrm.toFixed(3)} of its bound; normals not bounded (stretched lattice) but different: ${s.unchecked}`);
  return s;
}

/** `saves`: the tolerance must have skipped FFDs and left a difference (not vacuous). */
function expectBounded(s: Stats, saves: boolean): void {
  expect(s.frames).toBe(600);
  if (saves) {
    expect(s.skippedFFDs).toBeGreaterThan(50); // the tolerance did save work
    expect(s.posAbs).toBeGreaterThan(0); // and the kept results did differ from the exact ones
  }
  expect(s.pos).toBeLessThanOrEqual(1);
  expect(s.nrm).toBeLessThanOrEqual(1);
}

describe('deform tolerance: within eps of the exact deform, every frame', () => {
  it('built-in character: the default (1e-5 of the height) and 1e-4', () => {
    for (const tol of [1e-5, 1e-4]) expectBounded(run(createBuiltinCharacter(), BUILTIN_RIG, 1, tol), true);
  });

  // W_l with a scale (the model's root matrix scales it by 3): the test runs in world units (eps = 1e-5
  // of the 3x height); a check in bone space would allow 3 eps (planted once: the position bound failed).
  it('built-in character scaled by 3 (a root matrix): the tolerance is a world distance', () => {
    const model = createBuiltinCharacter();
    const root = new Float64Array(16);
    root[0] = root[5] = root[10] = 3; root[15] = 1; root[12] = 0.5; // scale 3, moved 0.5 along x
    const scaled: CharacterModel = { ...model, skeleton: { ...model.skeleton, rootMatrix: root } };
    const s = run(scaled, BUILTIN_RIG, 1, 1e-4);
    expectBounded(s, true);
  });

  // CesiumMan's two arm lattices: whenever their control points move, so do the hierarchy offsets of the
  // bones below them (measured from those control points), which are on their LatticeSpace path. Before the
  // offset bound that exact change always recomputed them (no FFD skipped); now 42 (1e-5) and 87 (1e-4) of
  // them are skipped in the 600 frames (measured; the 'saves' threshold of 50 is not asserted here). The
  // bounds hold.
  it.skipIf(!HAVE_MODELS)('CesiumMan (auto-rig, its walk): the default and 1e-4', async () => {
    const { model } = await loadGltf(modelPath('CesiumMan.glb'));
    const rig = autoRig(model).rig;
    for (const tol of [1e-5, 1e-4]) expectBounded(run(model, rig, 0, tol), false);
  });

  it('planted: a snapshot that follows the control points every frame breaks the position bound', () => {
    const [t, x] = twins(createBuiltinCharacter(), BUILTIN_RIG, 1e-4);
    const eps = t.deformJob.tolerance;
    const snaps = (t.deformJob as unknown as { cpSnap: Float32Array[] }).cpSnap;
    let worst = 0;
    scenario([t, x], 1, (f) => {
      const s: Stats = { frames: 0, skippedFFDs: 0, pos: 0, posAbs: 0, nrm: 0, nrmAbs: 0, unchecked: 0 };
      check(t, x, eps, s, f);
      worst = Math.max(worst, s.pos);
      t.lattices.forEach((l, i) => snaps[i].set(l.volume.controlPoints)); // the planted bug
    });
    expect(worst).toBeGreaterThan(1);
  });

  it('tolerance 0 is the exact deform: bit for bit the full recompute (reuse: false)', () => {
    const a = new Character(createBuiltinCharacter(), BUILTIN_RIG, { deformTolerance: 0 }), b = new Character(createBuiltinCharacter(), BUILTIN_RIG, { deformTolerance: 0 });
    b.deformJob.reuse = false;
    let bad = 0;
    scenario([a, b], 1, () => { for (let i = 0; i < a.positions.length; i++) if (a.positions[i] !== b.positions[i] || a.normals[i] !== b.normals[i]) bad++; });
    expect(bad).toBe(0);
  });

  it('a bad value is refused naming the option; setOptions changes the tolerance (world units: ratio times the height)', () => {
    expect(() => new Character(createBuiltinCharacter(), BUILTIN_RIG, { deformTolerance: -1e-6 })).toThrow(/options\.deformTolerance/);
    expect(() => new Character(createBuiltinCharacter(), BUILTIN_RIG, { deformTolerance: Number.NaN })).toThrow(/options\.deformTolerance/);
    expect(() => new Character(createBuiltinCharacter(), BUILTIN_RIG, { deformTolerance: 0.5 })).toThrow(/options\.deformTolerance/);
    const c = new Character(createBuiltinCharacter(), BUILTIN_RIG);
    expect(c.options.deformTolerance).toBe(1e-5);
    expect(c.deformJob.tolerance).toBe(1e-5 * c.modelHeight);
    c.setOptions({ deformTolerance: 0 });
    expect(c.deformJob.tolerance).toBe(0);
    expect(() => c.setOptions({ deformTolerance: -1 })).toThrow(/options\.deformTolerance/);
  });

  it('paper workload (forearmRings 60, headRings 5): the neck is re-deformed in well under 45% of the frames, within the bounds every frame', () => {
    const model = createBuiltinCharacter({ forearmRings: 60, headRings: 5 });
    const [t, x] = twins(model, BUILTIN_RIG, 1e-5);
    const eps = t.deformJob.tolerance, neck = t.lattices.findIndex((l) => l.boneName === 'neck');
    expect(neck).toBeGreaterThanOrEqual(0);
    const root = t.chainRoot(new Float64Array(3), 0), radius = 0.5 * (t.restReach(0) + t.maxReach(0)), target = new Float64Array(3);
    const s: Stats = { frames: 0, skippedFFDs: 0, pos: 0, posAbs: 0, nrm: 0, nrmAbs: 0, unchecked: 0 };
    const flags = (c: Character): Uint8Array => (c.deformJob as unknown as { flags: Uint8Array }).flags;
    let tNeck = 0, xNeck = 0, kept = 0, time = 0;
    const N = 1500;
    for (let f = 0; f < 300 + N; f++) {
      time += 1 / 60;
      target[0] = root[0] + radius * (0.8 + 0.1 * Math.cos(time)); target[1] = root[1] + 0.1 * Math.sin(2 * time); target[2] = root[2] + radius * 0.5;
      for (const c of [t, x]) { c.reach(0, target); c.update(1 / 60); }
      if (f < 300) continue;
      check(t, x, eps, s, f);
      if (flags(t)[neck] & 1) tNeck++;
      if (flags(x)[neck] & 1) xNeck++;
      kept += t.deformJob.keptByOffset;
    }
    console.log(`paper workload, ${N} frames: neck re-deformed in ${(tNeck / N * 100).toFixed(1)}% of the frames (exact twin ${(xNeck / N * 100).toFixed(1)}%), ${kept} lattice-frames kept through an offset change; worst position ${s.pos.toFixed(3)} of its bound, normal ${s.nrm.toFixed(3)}`);
    expect(xNeck / N).toBeGreaterThan(0.3); // the exact path test re-deforms it (measured 45%)
    expect(tNeck / N).toBeLessThan(0.1);
    expect(kept).toBeGreaterThan(0.3 * N);
    expect(s.pos).toBeLessThanOrEqual(1);
    expect(s.nrm).toBeLessThanOrEqual(1);
    expect(s.unchecked).toBe(0);
  });

  /**
   * Offset-only drift on [tolerant, exact] twins: the neck's control points frozen off rest (a bend), the head's
   * hierarchy offset (and the neck's childOffset) moved by `step` along the neck each frame, the deform step run
   * directly. `plant(t)` may patch the tolerant twin. Returns the worst position ratio, the frames kept and recomputed.
   */
  function offsetDrift(steps: number, stepOf: (eps: number) => number, plant?: (t: Character, neck: number) => void, before?: (t: Character, f: number, neck: number) => void): { s: Stats; kept: number; redone: number; eps: number } {
    const [t, x] = twins(createBuiltinCharacter({ headRings: 5 }), BUILTIN_RIG, 1e-5);
    const eps = t.deformJob.tolerance, neck = t.lattices.findIndex((l) => l.boneName === 'neck'), head = t.skeleton.names.indexOf('head');
    expect(t.skeleton.parents[head]).toBe(t.lattices[neck].bone);
    for (const c of [t, x]) c.update(1 / 60);
    plant?.(t, neck);
    const s: Stats = { frames: 0, skippedFFDs: 0, pos: 0, posAbs: 0, nrm: 0, nrmAbs: 0, unchecked: 0 };
    let kept = 0, redone = 0;
    const step = stepOf(eps);
    for (let f = 0; f < steps; f++) {
      for (const c of [t, x]) {
        const lat = c.lattices[neck], cp = lat.volume.controlPoints, rest = lat.restControlPoints, sk = c.skeleton;
        if (f === 0) {
          // a bend across the neck growing along it (0.3 mm at its tail and above): off rest, so the FFD matters
          for (let i = 0; i < cp.length; i += 3) { const tau = Math.min(1, Math.max(0, (rest[i] * lat.dir[0] + rest[i + 1] * lat.dir[1] + rest[i + 2] * lat.dir[2]) / lat.length)); cp[i] = rest[i] + 3e-4 * tau * tau; cp[i + 2] = rest[i + 2] - 2e-4 * tau; }
          lat.atRest = false; lat.changed = true;
        }
        lat.childOffset += step;
        for (let k = 0; k < 3; k++) sk.offsets[3 * head + k] = lat.childOffset * lat.dir[k];
        sk.updateWorld();
      }
      before?.(t, f, neck);
      for (const c of [t, x]) c.deformJob.run();
      if (f > 0) {
        kept += t.deformJob.keptByOffset;
        if (t.deformJob.deformedLattices > 0) redone++;
        check(t, x, eps, s, f);
      }
    }
    return { s, kept, redone, eps };
  }

  it('offset-only drift: the kept error comes close to eps and never passes it; the neck is recomputed when it would', () => {
    const { s, kept, redone, eps } = offsetDrift(200, (e) => e / 25);
    console.log(`offset drift: ${kept} frames kept, ${redone} recomputed; worst position ${(s.posAbs * 1e6).toFixed(2)} um = ${s.pos.toFixed(3)} of its bound, normal ${s.nrm.toFixed(3)}`);
    expect(kept).toBeGreaterThan(150);
    expect(redone).toBeGreaterThan(4); // every ~25 frames
    // the bound is tight here: the head's vertices move with the offset (measured 0.96 eps before a recompute;
    // the share's rounding slack, 64 float32 ulps of the skinning's magnitude through L, takes 0.04 eps)
    expect(s.posAbs).toBeGreaterThan(0.9 * eps);
    expect(s.pos).toBeLessThanOrEqual(1);
    expect(s.nrm).toBeLessThanOrEqual(1);
  });

  it('planted: the bound without its translation term (the control points alone) lets the error pass eps', () => {
    const { s } = offsetDrift(100, (eps) => eps / 25, (t, neck) => {
      const b = (t.deformJob as unknown as { bounds: OffsetBound[] }).bounds[neck];
      b.keep = (W, o, _fresh, _pal, _base, _ds, cp, snap, tol) => withinTolerance(W, o, cp, snap, tol); // the planted bug
    });
    expect(s.pos).toBeGreaterThan(2);
  });

  it('a translation that stops moving still counts: the head\'s offset alone moved, then held while the control points drift', () => {
    const [t, x] = twins(createBuiltinCharacter({ headRings: 5 }), BUILTIN_RIG, 1e-5);
    const eps = t.deformJob.tolerance, neck = t.lattices.findIndex((l) => l.boneName === 'neck'), head = t.skeleton.names.indexOf('head');
    for (const c of [t, x]) c.update(1 / 60);
    const s: Stats = { frames: 0, skippedFFDs: 0, pos: 0, posAbs: 0, nrm: 0, nrmAbs: 0, unchecked: 0 };
    let kept = 0, redoneLate = 0;
    for (let f = 0; f < 60; f++) {
      for (const c of [t, x]) {
        const lat = c.lattices[neck], cp = lat.volume.controlPoints, rest = lat.restControlPoints, sk = c.skeleton;
        if (f === 0) {
          for (let i = 0; i < cp.length; i += 3) { const tau = Math.min(1, Math.max(0, (rest[i] * lat.dir[0] + rest[i + 1] * lat.dir[1] + rest[i + 2] * lat.dir[2]) / lat.length)); cp[i] = rest[i] + 3e-4 * tau * tau; }
          lat.atRest = false; lat.changed = true;
        }
        // frames 1-20: the head's offset alone (not the lattice's childOffset: not taken out by the shift), 0.6 eps in all;
        // then held, and the control points drift by up to 0.8 eps: together past eps, so the neck must be recomputed
        if (f >= 1 && f <= 20) sk.offsets[3 * head] += 0.03 * eps;
        if (f > 20) for (let i = 0; i < cp.length; i += 3) cp[i] += 0.02 * eps; // (along the offset: the two add up)
        sk.updateWorld();
      }
      for (const c of [t, x]) c.deformJob.run();
      if (f === 0) continue;
      kept += t.deformJob.keptByOffset;
      if (f > 20 && t.deformJob.deformedLattices > 0) redoneLate++;
      check(t, x, eps, s, f);
    }
    expect(s.pos).toBeLessThanOrEqual(1); // (the drift flag dropped, planted once: 1.27 of the bound)
    expect(s.nrm).toBeLessThanOrEqual(1);
    expect(kept).toBeGreaterThan(20);
    expect(redoneLate).toBeGreaterThan(0);
  });

  it('recomputed: a rotation of a path bone, an input on a box face (margin 0), an unmeasured margin', () => {
    // margin 0 (an FFD input on a face plane: a crossing cannot be excluded) or -1 (not measured) before every third frame
    let zeroed = 0;
    const face = offsetDrift(30, (eps) => eps / 100, undefined, (t, f, neck) => {
      if (f % 3 !== 1) return;
      (t.deformJob as unknown as { bounds: OffsetBound[] }).bounds[neck].margin[0] = f % 2 === 0 ? 0 : -1;
      zeroed++;
    });
    expect(zeroed).toBe(10);
    expect(face.redone).toBeGreaterThanOrEqual(10);
    expect(face.s.pos).toBeLessThanOrEqual(1);
    // a rotation of the head (its relative matrix's 3x3 block changes): the neck's FFD runs again
    const [t] = twins(createBuiltinCharacter(), BUILTIN_RIG, 1e-5);
    const neck = t.lattices.findIndex((l) => l.boneName === 'neck'), head = t.skeleton.names.indexOf('head'), lat = t.lattices[neck];
    t.update(1 / 60);
    lat.volume.controlPoints[lat.volume.controlPoints.length - 1] += 1e-4; lat.atRest = false;
    t.deformJob.run();
    expect(t.deformJob.deformedLattices).toBe(1);
    t.deformJob.run();
    expect(t.deformJob.deformedLattices).toBe(0);
    const r = t.skeleton.localRotations, q = 4 * head, a = 1e-7; // a tiny turn about x
    const x0 = r[q], w0 = r[q + 3];
    r[q] = x0 * Math.cos(a) + w0 * Math.sin(a); r[q + 3] = w0 * Math.cos(a) - x0 * Math.sin(a);
    t.skeleton.updateWorld();
    t.deformJob.run();
    expect(t.deformJob.deformedLattices).toBe(1);
  });

  // (The job's own rule, a new tolerance recomputes everything, is not isolated here: removed, planted once, this
  // still passed, since the drifted childOffset and the woken control points differ from their snapshots too.)
  it('after setOptions({ deformTolerance: 0 }) the output is the exact twin\'s, bit for bit, though results were kept through offset changes', () => {
    const model = createBuiltinCharacter({ forearmRings: 60, headRings: 5 });
    const [t, x] = twins(model, BUILTIN_RIG, 1e-4);
    const root = t.chainRoot(new Float64Array(3), 0), radius = 0.5 * (t.restReach(0) + t.maxReach(0)), target = new Float64Array(3);
    let kept = 0, time = 0, bad = -1;
    for (let f = 0; f < 400; f++) {
      time += 1 / 60;
      target[0] = root[0] + radius * (0.8 + 0.1 * Math.cos(time)); target[1] = root[1] + 0.1 * Math.sin(2 * time); target[2] = root[2] + radius * 0.5;
      // (both: setOptions also wakes the springs; the twin's tolerance stays 0, its kept results are exact)
      if (f === 300) for (const c of [t, x]) c.setOptions({ deformTolerance: 0 });
      for (const c of [t, x]) { c.reach(0, target); c.update(1 / 60); }
      if (f < 300) { kept += t.deformJob.keptByOffset; continue; }
      if (bad < 0) for (let i = 0; i < x.positions.length; i++) if (t.positions[i] !== x.positions[i] || t.normals[i] !== x.normals[i]) { bad = f; break; }
    }
    expect(kept).toBeGreaterThan(100); // results were kept through offset changes before the switch
    expect(bad).toBe(-1);
  });

  it('faceMargin: the distance to the nearest face plane and the largest radius, against hand-computed values', () => {
    const volume = createVolume({ degree: [2, 2, 2], origin: [1, 0, 0], size: [1, 2, 3], precision: 'f32' }, 'test');
    const out = new Float64Array(2);
    const P = Float32Array.from([1.5, 1, 1.5, 1.125, 1, 1.5, 0.75, 1, 1.5, 1.5, 1, 3.0625]);
    faceMargin(out, P, Uint32Array.of(0), volume);
    expect(out[0]).toBe(0.5); expect(out[1]).toBeCloseTo(Math.hypot(1.5, 1, 1.5), 12);
    faceMargin(out, P, Uint32Array.of(0, 3), volume);
    expect(out[0]).toBe(0.125);
    faceMargin(out, P, Uint32Array.of(0, 6), volume); // outside by 0.25 along the first axis
    expect(out[0]).toBe(0.25);
    faceMargin(out, P, Uint32Array.of(0, 9), volume); // outside by 0.0625 past the far face of the third
    expect(out[0]).toBe(0.0625); expect(out[1]).toBeCloseTo(Math.hypot(1.5, 1, 3.0625), 12);
    faceMargin(out, P, new Uint32Array(0), volume);
    expect(out[0]).toBe(Infinity); expect(out[1]).toBe(0);
  });
});
