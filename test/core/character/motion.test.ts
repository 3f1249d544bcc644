// Issue 10 on the built-in character: gravity sags a held, stretched forearm
// by the spring model's static deflection; with gravity 0 the motion is
// exactly what it was before forces existed; a poke's wobble decays at the
// lattice's configured damping ratio; wind keeps the energy bounded.
import { describe, expect, it } from 'vitest';
import { BUILTIN_RIG, createBuiltinCharacter } from '../../../src/core/builtin/index.ts';
import { Character, MotionForces, CHARACTER_DEFAULTS } from '../../../src/core/character/index.ts';
import { mat4, vec3 } from '../../../src/core/math/index.ts';

const model = createBuiltinCharacter();

/**
 * The 'golden' run: recorded with the same script on main, before gravity, wind and colliders
 * existed (the script run on main's tree without this branch's changes): main at 245f68e
 * (the built-in character changed since 4ae22e1, where the JS kernel gave -1768224799, 637700.136847407).
 * Re-recorded for the merge into pose (issue 9): pose's pipeline (the reach fade-in/out weight, the IK
 * layered on the animated pose, the re-aim after the offsets) moves the hands differently from main's,
 * so the values are those of pose at aa3f894, before the forces were merged in (the same script,
 * without the motion options); the merged tree reproduces all four bit for bit with gravity/wind 0.
 * (main at 245f68e gave 1693448010, 639319.679402241 / -1287961025, 639344.2576456395 /
 * 928752642, 639319.6777823294 / 1110118209, 639344.2559477368.)
 * The deform step runs its world-space path here (`deformJob.boneSpace = false`), the arithmetic these
 * were recorded with: the default bone-space path (issue 14, deform.ts) gives the same motion and an
 * output within float32 rounding of it (test/core/deformer/deform.test.ts), which moves some of the
 * hashed 1e-6 roundings.
 * The two WASM lines were re-recorded after issue 14's kernel work (merge 8490e88: power-form bases and
 * Horner on the innermost axis change the kernel's float32 roundings, which moves these hashes; the old
 * kernel gave 1837671536, 638053.2730505422 / -1598483956, 638080.8588330135). The JS kernel's arithmetic
 * did not change, and its two lines still match the recording from before the forces existed.
 * All four re-recorded for issue 14's planner change (branch s4-ccd, planner.ts: the stretch
 * refinements' solves run ikIterations / 6 sweeps, up to 3 of them, instead of 2 of ikIterations): the
 * planned stretch, hence the pose, moves by up to ~0.01 of the stretch; the forces' code is untouched. The
 * tree before it (dbecb84) reproduced the four values above it bit for bit: -1599535418, 638053.2689598722
 * / -1036284655, 638080.8539530298 / -1711052685, 638053.2730238275 / -109826772, 638080.8588260815.
 * The two WASM lines re-recorded for session 7's FFD normals path (branch s7-kern, kernels.c: the middle
 * axis in power form, summed by Horner with its derivative, for middle degrees up to 2, which the
 * built-in 4,2,2 lattices take): a different float32 summation order. Against the tree before it
 * (6c6b681, which gave -1212439002, 637925.6393058975 / 1586635544, 637953.4403612264; so does this tree
 * with only 6c6b681's kernels-wasm.ts) over these 240 frames ~19,500 of the 1.93 M position floats and
 * ~77,000 of the 1.93 M normal floats differ, positions by at most 2.4e-7 m (absolute: 2 float32 ulps of a
 * coordinate of 1-2 m) and normals by 7.8e-7; the JS lines are unchanged.
 */
function goldenRun(o: object): [number, number] {
  const ch = new Character(model, BUILTIN_RIG, o);
  ch.deformJob.boneSpace = false;
  ch.deformJob.validate();
  const root = ch.chainRoot(new Float64Array(3), 0);
  ch.reach(0, [root[0] + 0.9, root[1] + 0.2, root[2] + 0.5]);
  let h = 0, sum = 0;
  for (let i = 0; i < 240; i++) {
    if (i === 120) ch.reach(0, null);
    ch.update(1 / 60);
    for (let k = 0; k < ch.positions.length; k++) { h = (Math.imul(h, 31) + Math.round(ch.positions[k] * 1e6)) | 0; sum += ch.positions[k]; }
  }
  return [h, sum];
}

/** The stiffness multiplier of layer i of n from a profile (linear interpolation, as documented). */
function layerMultiplier(profile: number[], i: number, n: number): number {
  const u = (i / (n - 1)) * (profile.length - 1), a = Math.floor(u), b = Math.min(profile.length - 1, a + 1);
  return profile[a] + (u - a) * (profile[b] - profile[a]);
}

function farTarget(ch: Character, limb: number): number[] {
  const root = ch.chainRoot(new Float64Array(3), limb);
  const dir = vec3.normalize(new Float64Array(3), [0.8, 0.1, 0.55]);
  const r = ch.restReach(limb) + 0.5 * (ch.maxReach(limb) - ch.restReach(limb));
  return [root[0] + dir[0] * r, root[1] + dir[1] * r, root[2] + dir[2] * r];
}

describe('gravity', () => {
  it('gravity 0 (and wind 0) is exactly the motion before forces existed', () => {
    expect(goldenRun({ integrator: 'verlet', kernel: 'js' })).toEqual([227292629, 637925.632701162]);
    expect(goldenRun({ integrator: 'exact', kernel: 'js', gravity: [0, 0, 0], wind: [0, 0, 0], windGust: 0.5 })).toEqual([-817704602, 637953.4334924752]);
    expect(goldenRun({ integrator: 'verlet', kernel: 'wasm' })).toEqual([805492107, 637925.6393065787]);
    expect(goldenRun({ integrator: 'exact', kernel: 'wasm', gravity: [0, 0, 0] })).toEqual([-670372481, 637953.4403688638]);
  });

  it('a held, stretched forearm sags by the static deflection F/k of each control point (within 5%), stiffness profile [1, 0.6, 0.3]', () => {
    const profile = [1, 0.6, 0.3], g = [0, -9.81, 0];
    const opts = { latticeDynamics: { 'forearm.L': { stiffnessProfile: profile } } };
    const flat = new Character(model, BUILTIN_RIG, opts);
    const sag = new Character(model, BUILTIN_RIG, { ...opts, gravity: g as [number, number, number] });
    const t = farTarget(flat, 0);
    for (const ch of [flat, sag]) { ch.reach(0, t); for (let i = 0; i < 240; i++) ch.update(1 / 60); }
    const li = flat.lattices.findIndex((l) => l.boneName === 'forearm.L');
    const a = flat.lattices[li], b = sag.lattices[li];
    expect(a.stretchTarget).toBeGreaterThan(1.2); // stretched
    expect(b.stretchTarget).toBe(a.stretchTarget); // the same pose and targets
    // prediction: world gravity (scaled by height / 1.8) into bone space, weighted 4τ(1-τ) across the bone, τ along it, over k·multiplier
    const scale = sag.modelHeight / 1.8;
    const inv = mat4.invert(mat4.create(), sag.skeleton.world.subarray(b.bone * 16, b.bone * 16 + 16))!;
    const gb = mat4.transformDirection(new Float64Array(3), inv, new Float64Array(g.map((x) => x * scale)));
    const k = (2 * Math.PI * CHARACTER_DEFAULTS.frequency) ** 2;
    const along = vec3.dot(gb, b.dir);
    const [l, m, n] = b.volume.degree;
    let worstErr = 0, largest = 0;
    for (let i = 0; i <= l; i++) for (let j = 0; j <= m; j++) for (let q = 0; q <= n; q++) {
      const c = (i * (m + 1) + j) * (n + 1) + q;
      const rest = b.restControlPoints.subarray(c * 3, c * 3 + 3);
      const tau = Math.min(1, Math.max(0, vec3.dot(rest, b.dir) / b.length));
      const mult = layerMultiplier(profile, i, l + 1);
      for (let ax = 0; ax < 3; ax++) {
        const want = ((4 * tau * (1 - tau)) * (gb[ax] - along * b.dir[ax]) + tau * along * b.dir[ax]) / (k * mult);
        const got = b.springs.positions[c * 3 + ax] - a.springs.positions[c * 3 + ax];
        worstErr = Math.max(worstErr, Math.abs(got - want));
        largest = Math.max(largest, Math.abs(want));
      }
    }
    expect(largest).toBeGreaterThan(0.005 * sag.modelHeight); // a visible sag
    expect(worstErr).toBeLessThan(0.05 * largest);
    // the deformed forearm's vertices sag downward on average
    let dy = 0;
    for (const v of b.selection.indices) dy += sag.positions[v * 3 + 1] - flat.positions[v * 3 + 1];
    expect(dy / b.selection.indices.length).toBeLessThan(-0.2 * largest);
  });

  it('default gravity units scale with the model: the same relative sag at 1x and 100x size', () => {
    const big = { ...model, skeleton: { ...model.skeleton, rootMatrix: new Float64Array([100, 0, 0, 0, 0, 100, 0, 0, 0, 0, 100, 0, 0, 0, 0, 1]) } };
    const rel: number[] = [];
    for (const m of [model, big]) {
      const flat = new Character(m, BUILTIN_RIG), sag = new Character(m, BUILTIN_RIG, { gravity: [0, -9.81, 0] });
      for (const ch of [flat, sag]) for (let i = 0; i < 240; i++) ch.update(1 / 60);
      let d = 0;
      for (let v = 0; v < flat.vertexCount; v++) d = Math.max(d, Math.abs(sag.positions[v * 3 + 1] - flat.positions[v * 3 + 1]));
      rel.push(d / flat.modelHeight);
    }
    expect(rel[0]).toBeGreaterThan(1e-3);
    expect(Math.abs(rel[1] / rel[0] - 1)).toBeLessThan(1e-3);
  });
});

describe('poke', () => {
  it("the wobble decays at the lattice's configured damping ratio (log decrement within 5%)", () => {
    for (const zeta of [0.15, 0.3]) {
      const ch = new Character(model, BUILTIN_RIG, { latticeDynamics: { 'forearm.L': { dampingRatio: zeta } }, sleepEnergy: 0 });
      const li = ch.lattices.findIndex((l) => l.boneName === 'forearm.L');
      const lat = ch.lattices[li];
      // the middle of the forearm, world
      const w = ch.skeleton.world.subarray(lat.bone * 16, lat.bone * 16 + 16);
      const mid = mat4.transformPoint(new Float64Array(3), w, vec3.scale(new Float64Array(3), lat.tail, 0.5));
      expect(ch.poke(mid, [0, 0, 0.5])).toBe(li);
      const inv = mat4.invert(mat4.create(), w)!;
      const dirB = vec3.normalize(new Float64Array(3), mat4.transformDirection(new Float64Array(3), inv, new Float64Array([0, 0, 1])));
      const c = lat.cpIndex(1, 1, 1), ys: number[] = [], dt = 1 / 240;
      for (let f = 0; f < 240 * 3; f++) {
        ch.update(dt);
        const x = lat.springs.positions, t = lat.springs.targets;
        ys.push((x[c * 3] - t[c * 3]) * dirB[0] + (x[c * 3 + 1] - t[c * 3 + 1]) * dirB[1] + (x[c * 3 + 2] - t[c * 3 + 2]) * dirB[2]);
      }
      const peaks: number[] = [];
      for (let i = 1; i < ys.length - 1; i++) if (ys[i] > 0 && ys[i] > ys[i - 1] && ys[i] >= ys[i + 1]) peaks.push(ys[i]);
      expect(peaks.length).toBeGreaterThanOrEqual(3);
      const want = (2 * Math.PI * zeta) / Math.sqrt(1 - zeta * zeta);
      for (let p = 0; p < 2; p++) expect(Math.abs(Math.log(peaks[p] / peaks[p + 1]) / want - 1)).toBeLessThan(0.05);
    }
  });

  it('rejects a non-finite point or impulse, naming it', () => {
    const ch = new Character(model, BUILTIN_RIG);
    expect(() => ch.poke([0, Number.NaN, 0], [0, 0, 1])).toThrow(/poke: point/);
    expect(() => ch.poke([0, 1, 0], [0, 0, Infinity])).toThrow(/poke: impulse/);
  });
});

describe('wind', () => {
  it('the energy stays bounded over 1e5 frames at frame steps 1e-4 .. 0.5 s, no NaN (the lattice as the Character drives it)', () => {
    const opts = { ...CHARACTER_DEFAULTS, wind: [3, 0, 1.5] as [number, number, number], windGust: 0.8 };
    const zeta = CHARACTER_DEFAULTS.dampingRatio, w0 = 2 * Math.PI * CHARACTER_DEFAULTS.frequency, k = w0 * w0;
    for (const dt of [1e-4, 1 / 144, 1 / 30, 0.5]) {
      const ch = new Character(model, BUILTIN_RIG, opts);
      const lat = ch.lattices[0], forces = new MotionForces();
      const fmax = Math.hypot(...opts.wind) * (1 + opts.windGust) * ch.forceScale;
      // |y| <= Fmax ∫|h| <= Fmax / (ζ ω ω_d), |v| <= Fmax / (ζ ω sqrt(1-ζ²)) per axis (impulse response bounds); x2 for the discrete scheme
      const wd = w0 * Math.sqrt(1 - zeta * zeta);
      const ymax = (2 * fmax) / (zeta * w0 * wd), vmax = (2 * fmax) / (zeta * w0 * Math.sqrt(1 - zeta * zeta));
      const bound = 0.5 * lat.springs.count * 3 * (vmax * vmax + k * ymax * ymax);
      let worst = 0;
      const clock = Float64Array.of(0, ch.forceScale), step = Float64Array.of(dt); // world time (s) and force scale; the step (s)
      const x = lat.springs.positions, v = lat.springs.velocities, t = lat.springs.targets;
      for (let f = 0; f < 100_000; f++) {
        clock[0] += dt;
        forces.write([lat], ch.skeleton.world, opts, clock);
        lat.stepSprings(step);
        if (f % 16 === 0) {
          let e = 0;
          for (let j = 0; j < x.length; j++) { const y = x[j] - t[j]; e += 0.5 * (v[j] * v[j] + k * y * y); }
          if (!(e <= bound)) { worst = e; break; }
          worst = Math.max(worst, e);
        }
      }
      expect(Number.isFinite(worst)).toBe(true);
      expect(worst).toBeLessThanOrEqual(bound);
      expect(worst).toBeGreaterThan(0); // the wind does move it
    }
  }, 120_000);

  it('the whole character in gusty wind with gravity and colliders: finite output at 1e-4 .. 0.5 s frames', () => {
    for (const dt of [1e-4, 1 / 60, 0.5]) {
      const ch = new Character(model, BUILTIN_RIG, { wind: [4, 0, 2], windGust: 1, gravity: [0, -9.81, 0], colliders: 'auto' });
      ch.reach(0, farTarget(ch, 0));
      for (let f = 0; f < 400; f++) ch.update(dt);
      for (let i = 0; i < ch.positions.length; i++) if (!Number.isFinite(ch.positions[i])) throw new Error(`position ${i} is ${ch.positions[i]}`);
      expect(ch.penetration).toBeLessThanOrEqual(0.01 * ch.modelHeight);
    }
  });

  it('gusts are repeatable for a seed and differ between seeds', () => {
    const run = (seed: number) => {
      const ch = new Character(model, BUILTIN_RIG, { wind: [3, 0, 0], windGust: 1, windSeed: seed });
      for (let f = 0; f < 120; f++) ch.update(1 / 60);
      return Array.from(ch.positions.subarray(0, 3000));
    };
    expect(run(3)).toEqual(run(3));
    expect(run(3)).not.toEqual(run(4));
  });
});

describe('options', () => {
  it('bad motion options are named', () => {
    const bad: [object, RegExp][] = [
      [{ gravity: [0, 'x', 0] }, /options\.gravity/],
      [{ wind: [0, 0] }, /options\.wind/],
      [{ windGust: -1 }, /options\.windGust/],
      [{ stiffnessProfile: [1, 0] }, /options\.stiffnessProfile\[1\]/],
      [{ latticeDynamics: { 'forearm.L': { dampingRatio: -1 } } }, /options\.latticeDynamics\.forearm\.L\.dampingRatio/],
      [{ colliders: 'all' }, /options\.colliders/],
      [{ forceUnits: 'feet' }, /options\.forceUnits/],
    ];
    for (const [o, re] of bad) expect(() => new Character(model, BUILTIN_RIG, o)).toThrow(re);
  });

  it("colliders 'rig' without colliders in the rig says so", () => {
    expect(() => new Character(model, BUILTIN_RIG, { colliders: 'rig' })).toThrow(/rig file/);
  });

  it('rig colliders and per-lattice dynamics are used', () => {
    const rig = { ...BUILTIN_RIG, colliders: [{ bone: 'chest', offset: [0, 0, 0] as [number, number, number], radius: 0.12 }],
      lattices: BUILTIN_RIG.lattices.map((l) => (l.bone === 'forearm.L' ? { ...l, dynamics: { frequency: 4, stiffnessProfile: [1, 0.5] } } : l)) };
    const ch = new Character(model, rig, { colliders: 'rig' });
    expect(ch.collision!.colliders.count).toBe(1);
    const lat = ch.lattices.find((l) => l.boneName === 'forearm.L')!;
    expect(lat.springs.options.frequency).toBe(4);
    expect(lat.springs.stiffnessScale[0]).toBe(1);
    expect(lat.springs.stiffnessScale[lat.springs.count - 1]).toBe(0.5);
  });
});
