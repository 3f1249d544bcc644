// Section 4 of the paper on the built-in character: reach, stretch the rest of
// the way, spring back; frame-rate independence; huge time steps.
import { describe, expect, it } from 'vitest';
import { BUILTIN_RIG, createBuiltinCharacter } from '../../../src/core/builtin/index.ts';
import { Character } from '../../../src/core/character/index.ts';
import { runScenario } from '../../../src/core/character/scenario.ts';
import { vec3 } from '../../../src/core/math/index.ts';

const model = createBuiltinCharacter();
const make = (o = {}) => new Character(model, BUILTIN_RIG, o);

/**
 * A point sideways and a little forward of the limb's chain root, at a
 * distance given by `reach`: below 1, a fraction of the rest reach (no stretch
 * needed); from 1 up, 1 + f means the fraction f of the way from the rest
 * reach to the reach at full stretch (2 = twice as far as full stretch allows).
 */
function targetAt(ch: Character, limb: number, reach: number): [number, number, number] {
  const root = ch.chainRoot(new Float64Array(3), limb);
  const side = ch.limbs[limb].name.endsWith('R') ? -1 : 1;
  const dir = vec3.normalize(new Float64Array(3), [side * 0.8, 0.25, 0.55]);
  const rest = ch.restReach(limb), full = ch.maxReach(limb);
  const r = reach < 1 ? rest * reach : rest + (reach - 1) * (full - rest);
  return [root[0] + dir[0] * r, root[1] + dir[1] * r, root[2] + dir[2] * r];
}

function run(ch: Character, seconds: number, fps = 60) {
  for (let i = 0; i < Math.round(seconds * fps); i++) ch.update(1 / fps);
}

describe('reach and stretch', () => {
  it('reaches a target within plain reach without stretching', () => {
    const ch = make();
    const t = targetAt(ch, 0, 0.7);
    ch.reach(0, t);
    run(ch, 2);
    const hand = ch.handPosition(new Float64Array(3), 0);
    expect(vec3.distance(hand, t)).toBeLessThan(0.01 * ch.restReach(0));
    expect(ch.limbs[0].stretch).toBeLessThan(1.01);
  });

  it('covers the rest of the way by stretching, and the hand arrives', () => {
    const ch = make();
    const limb = ch.nearestLimb([1, 1.3, 0.3]);
    const t = targetAt(ch, limb, 1.7);
    const events: string[] = [];
    ch.on('reached', () => events.push('reached'));
    ch.reach(limb, t);
    run(ch, 3);
    const hand = ch.handPosition(new Float64Array(3), limb);
    expect(vec3.distance(hand, t)).toBeLessThan(0.02 * ch.restReach(limb));
    expect(ch.limbs[limb].stretch).toBeGreaterThan(1.2);
    expect(events).toEqual(['reached']);
  });

  it('a target beyond the maximum stretch: fully stretched toward it, not reached, no NaN', () => {
    const ch = make({ maxStretch: 2 });
    const t = targetAt(ch, 0, 4);
    ch.reach(0, t);
    run(ch, 4);
    expect(ch.limbs[0].stretch).toBeGreaterThan(1.9);
    expect(ch.limbs[0].stretch).toBeLessThan(2.05);
    const hand = ch.handPosition(new Float64Array(3), 0);
    const root = ch.chainRoot(new Float64Array(3), 0);
    // pointing at it: the hand lies close to the root->target line
    const d = vec3.normalize(new Float64Array(3), vec3.sub(new Float64Array(3), t, root));
    const h = vec3.sub(new Float64Array(3), hand, root);
    const along = vec3.dot(h, d);
    const off = Math.sqrt(Math.max(0, vec3.dot(h, h) - along * along));
    expect(off).toBeLessThan(0.05 * along);
    expect(vec3.distance(hand, t)).toBeGreaterThan(0.3);
    for (const v of ch.positions) expect(Number.isFinite(v)).toBe(true);
  });

  it('targets behind the character, inside the body or on a joint: no NaN', () => {
    const ch = make();
    const root = ch.chainRoot(new Float64Array(3), 0);
    for (const t of [[0, 1.2, -1.5], [0, 1.0, 0], [root[0], root[1], root[2]], [0, -3, 0]]) {
      ch.reach(0, t);
      run(ch, 0.5);
      for (const v of ch.positions) expect(Number.isFinite(v)).toBe(true);
      // the springs may overshoot the stretch target for a moment, never wildly
      expect(ch.limbs[0].stretch).toBeLessThanOrEqual(1 + 1.6 * (ch.options.maxStretch - 1));
    }
  });

  it('released, the arm springs back to rest and settles within 3 s', () => {
    const ch = make();
    const restPositions = Float32Array.from(ch.positions);
    const t = targetAt(ch, 0, 1.7);
    const events: string[] = [];
    ch.on('released', () => events.push('released'));
    ch.on('settled', () => events.push('settled'));
    ch.reach(0, t);
    run(ch, 2);
    expect(ch.limbs[0].stretch).toBeGreaterThan(1.3);
    ch.reach(0, null);
    run(ch, 3);
    expect(ch.limbs[0].stretch).toBeLessThan(1.01);
    expect(events).toEqual(['released', 'settled']);
    let maxDev = 0;
    for (let i = 0; i < restPositions.length; i++) maxDev = Math.max(maxDev, Math.abs(ch.positions[i] - restPositions[i]));
    expect(maxDev).toBeLessThan(0.005);
  });

  it('the limb overshoots and wobbles into place (cartoon), with the paper Verlet and the exact integrator alike', () => {
    for (const integrator of ['verlet', 'exact'] as const) {
      const ch = make({ integrator });
      const { frames, summary } = runScenario(ch, { limb: 0, target: targetAt(ch, 0, 1.7), hold: 2.5, duration: 5, fps: 60 });
      expect(summary.reached).toBe(true);
      expect(summary.overshoot).toBeGreaterThan(0.005);
      expect(summary.settleTime).not.toBeNull();
      expect(frames.length).toBe(301);
    }
  });
});

describe('frame-rate independence and time steps', () => {
  it('the same input gives the same hand trajectory at 30, 60 and 144 fps (within 1% of the stretch)', () => {
    const traj = (fps: number) => {
      const ch = make();
      const t = targetAt(ch, 0, 1.7);
      const { frames } = runScenario(ch, { limb: 0, target: t, hold: 1.5, duration: 3, fps });
      return { frames, stretchLength: (Math.max(...frames.map((f) => Math.max(...f.stretch))) - 1) * ch.limbs[0].elasticLength };
    };
    const ref = traj(144);
    for (const fps of [30, 60]) {
      const other = traj(fps);
      // compare at common times: every 1/30 s
      for (let k = 0; k <= 18; k++) {
        const time = k / 6; // common to 30, 60 and 144 fps
        const a = ref.frames[Math.round(time * 144)], b = other.frames[Math.round(time * fps)];
        expect(Math.abs(a.time - b.time)).toBeLessThan(1e-9);
            expect(vec3.distance(a.hand, b.hand)).toBeLessThan(0.01 * ref.stretchLength);
      }
    }
  });

  it('a huge dt (a tab hidden for 10 s) neither explodes nor teleports', () => {
    const ch = make();
    ch.reach(0, targetAt(ch, 0, 1.7));
    run(ch, 0.3);
    const before = ch.handPosition(new Float64Array(3), 0);
    ch.update(10);
    const after = ch.handPosition(new Float64Array(3), 0);
    for (const v of ch.positions) expect(Number.isFinite(v)).toBe(true);
    expect(vec3.distance(before, after)).toBeLessThan(ch.maxReach(0));
    expect(ch.limbs[0].stretch).toBeLessThan(ch.options.maxStretch + 0.3);
    expect(() => ch.update(Number.NaN)).toThrow(/dt/);
    expect(() => ch.update(-1)).toThrow(/dt/);
  });
});

describe('teleport', () => {
  it('moving the whole character 100 m in one frame while reaching causes no whiplash', () => {
    const a = make(), b = make();
    const t = targetAt(a, 0, 1.7);
    for (const ch of [a, b]) { ch.reach(0, t); run(ch, 0.5); }
    // b jumps 100 m along x (its root transform), its goal with it
    b.moveBy(100, 0, 0);
    expect(Array.from(b.limbs[0].target!)).toEqual([t[0] + 100, t[1], t[2]]);
    // same motion, shifted: the springs live in bone space and the lattices'
    // motion history moves with the character (no acceleration from the jump).
    // Float32 output at 100 m is ~8e-6 an ulp; without the teleport handling
    // the neck would get a kick of ~1.7e-4 m here.
    let worst = 0;
    for (let i = 0; i < 6; i++) {
      a.update(1 / 60); b.update(1 / 60);
      for (let v = 0; v < a.vertexCount; v++) {
        worst = Math.max(worst, Math.abs(b.positions[v * 3] - a.positions[v * 3] - 100), Math.abs(b.positions[v * 3 + 1] - a.positions[v * 3 + 1]), Math.abs(b.positions[v * 3 + 2] - a.positions[v * 3 + 2]));
      }
    }
    // With the WASM kernel (float32 arithmetic, about 4 ulps at 100 m) measured 2.9e-5 m, and 3.2e-5 m
    // since the elastic forearms also feel the bone's acceleration (JS kernel: 1.1e-5 m either way);
    // the degree-4 lattices of the default rig measured 3.3e-5.
    expect(worst).toBeLessThan(4e-5);
  });
});

describe('cpuDeform: false (a GPU view deforms the mesh)', () => {
  it('leaves the output arrays alone but runs IK, springs and the skeleton; turning it back on catches up', () => {
    const gpu = make({ cpuDeform: false }), cpu = make();
    const before = Float32Array.from(gpu.positions), version = gpu.outputVersion;
    const t = targetAt(cpu, 0, 1.7);
    for (const ch of [gpu, cpu]) { ch.reach(0, t); run(ch, 1); }
    expect(Array.from(gpu.positions)).toEqual(Array.from(before));
    expect(gpu.outputVersion).toBe(version);
    // the same motion underneath: skeleton and control points agree with the CPU-deforming twin
    expect(Array.from(gpu.skeleton.world)).toEqual(Array.from(cpu.skeleton.world));
    expect(Array.from(gpu.lattices[0].volume.controlPoints)).toEqual(Array.from(cpu.lattices[0].volume.controlPoints));
    gpu.setOptions({ cpuDeform: true });
    gpu.update(0);
    expect(Array.from(gpu.positions)).toEqual(Array.from(cpu.positions));
  });
});

describe("the planner's world-matrix updates (issue 14: the chain's subtree once per solve sequence)", () => {
  it('skipping the update before the first solve changes no bit (rest or warm start, with colliders, both arms), and nothing is left stale', () => {
    for (const o of [{}, { ikFromRest: false }, { colliders: 'auto' as const }]) {
      const a = make(o), b = make(o);
      // b: the subtree update before each first solve always runs (what the planner did before it was skipped)
      (b as unknown as { planner: { offsetMovesBone: () => boolean } }).planner.offsetMovesBone = () => true;
      const t0 = targetAt(a, 0, 1.6), t1 = targetAt(a, 1, 1.5); // both need stretch: the first guess reads the limb's own root joint
      for (let i = 0; i < 90; i++) {
        for (const ch of [a, b]) {
          if (i === 0) { ch.reach(0, t0); ch.reach(1, t1); }
          if (i === 60) ch.reach(1, null);
          ch.update(1 / 60);
        }
        expect(Array.from(a.skeleton.world)).toEqual(Array.from(b.skeleton.world));
      }
      expect(Array.from(a.positions)).toEqual(Array.from(b.positions));
      const world = Array.from(a.skeleton.world);
      a.skeleton.updateWorld();
      expect(Array.from(a.skeleton.world)).toEqual(world); // every world matrix up to date after update()
    }
  });
});
