// SpringSystem behaviour: frame-rate independence, the sub-step cap, alpha,
// reset / teleport, sleeping, scale invariance, parameter conversions, validation.
import { describe, expect, it } from 'vitest';
import {
  SPRING_DEFAULTS, SpringSystem, dampingFromRatio, frequencyFromStiffness, ratioFromDamping, stiffnessFromFrequency,
} from '../../../src/core/springs/index.ts';
import { ElasticFFDError } from '../../../src/core/errors.ts';
import { oscillator, omegaOf } from './analytic.ts';

type Integrator = 'verlet' | 'exact';

function whereOf(fn: () => unknown): string {
  try { fn(); } catch (e) {
    expect(e).toBeInstanceOf(ElasticFFDError);
    return (e as ElasticFFDError).where;
  }
  throw new Error('did not throw');
}

describe('frame-rate independence', () => {
  // The caller's input: two particles, a target moving on a sine (0.8 Hz) along x and a
  // released displacement along y. Sampled with interpolate() at every frame.
  function target(t: number): number { return 0.6 * Math.sin(2 * Math.PI * 0.8 * t); }
  /** Interpolated states (6 numbers) at every frame f = 1..seconds·fps, frame-major. */
  function trajectory(integrator: Integrator, fps: number, seconds: number): Float64Array {
    const s = new SpringSystem(2, { integrator, sleepEnergy: 0 });
    s.reset();
    s.positions[1] = 0.5; s.positions[4] = -0.25; s.stateChanged();
    const frames = Math.round(seconds * fps), out = new Float64Array(6 * (frames + 1));
    for (let f = 1; f <= frames; f++) {
      const t = f / fps;
      s.targets[0] = target(t); s.targets[3] = -target(t);
      s.advance(1 / fps);
      s.interpolate(out.subarray(6 * f, 6 * f + 6));
    }
    return out;
  }

  for (const integrator of ['verlet', 'exact'] as const) {
    it(`${integrator}: 30, 60 and 144 fps give the same motion within 1 % of the amplitude`, () => {
      const seconds = 4, refFps = 1440; // 1440 = 2·lcm(30, 60, 144): every frame time of the runs is a reference frame
      const reference = trajectory(integrator, refFps, seconds); // 6 frames per fixed step: ~continuous input
      let amplitude = 0;
      for (const x of reference) amplitude = Math.max(amplitude, Math.abs(x));
      expect(amplitude).toBeGreaterThan(0.3);
      for (const fps of [30, 60, 144]) {
        const run = trajectory(integrator, fps, seconds);
        let worst = 0;
        for (let f = 1; f <= seconds * fps; f++) {
          const r = (f * refFps) / fps;
          for (let j = 0; j < 6; j++) worst = Math.max(worst, Math.abs(run[6 * f + j] - reference[6 * r + j]));
        }
        expect(worst / amplitude, `${fps} fps`).toBeLessThan(0.01);
      }
    });
  }

  for (const integrator of ['verlet', 'exact'] as const) {
    it(`${integrator}: a target step marked with jumpTargets() gives the same motion at 30, 60, 144 fps (a ramp would not)`, () => {
      // release at t = 1/3 s, a frame boundary at all three rates
      const run = (fps: number, jump: boolean) => {
        const s = new SpringSystem(1, { integrator, sleepEnergy: 0 });
        s.targets[0] = 0.5; s.reset();
        const out = new Float64Array(3), samples: number[] = [];
        for (let f = 1; f <= fps * 2; f++) {
          if (f === fps / 3 + 1) { s.targets[0] = 0; if (jump) s.jumpTargets(); else s.targetsChanged(); }
          s.advance(1 / fps);
          s.interpolate(out);
          if ((f * 6) % fps === 0) samples.push(out[0]); // every 1/6 s
        }
        return samples;
      };
      const spread = (jump: boolean) => {
        const [a, b, c] = [30, 60, 144].map((fps) => run(fps, jump));
        let w = 0;
        for (let i = 0; i < a.length; i++) w = Math.max(w, Math.abs(a[i] - b[i]), Math.abs(a[i] - c[i]));
        return w / 0.5;
      };
      expect(spread(true)).toBeLessThan(1e-12);
      expect(spread(false)).toBeGreaterThan(0.01); // ramped over a 33 ms or a 7 ms frame
    });
  }

  it('interpolate() is the state one fixed step behind the caller clock, at any frame rate', () => {
    // constant target: the closed form at t - fixedStep, up to the error of linear interpolation (ω h)²/8
    const frequency = SPRING_DEFAULTS.frequency, ratio = SPRING_DEFAULTS.dampingRatio, omega = omegaOf(frequency), h = SPRING_DEFAULTS.fixedStep;
    for (const fps of [30, 60, 144, 50, 1000]) {
      const s = new SpringSystem(1, { integrator: 'exact', sleepEnergy: 0 });
      s.positions[0] = 1; s.stateChanged();
      const out = new Float64Array(3);
      let worst = 0, worstRaw = 0;
      for (let f = 1; f <= fps * 2; f++) {
        s.advance(1 / fps);
        s.interpolate(out);
        const t = f / fps;
        const [y] = oscillator(omega, ratio, 1, 0, t - h);
        worst = Math.max(worst, Math.abs(out[0] - y));
        const [yNow] = oscillator(omega, ratio, 1, 0, t);
        worstRaw = Math.max(worstRaw, Math.abs(s.positions[0] - yNow));
      }
      expect(worst, `${fps} fps`).toBeLessThan(((omega * h) ** 2 / 8) * 1.01 + 1e-12);
      // (the raw positions lag the caller by a varying 0..1 step: at 144 fps that is visible)
      if (fps === 144) expect(worstRaw).toBeGreaterThan(0.02);
    }
  });

  it('alpha is the leftover of the accumulator as a fraction of the fixed step', () => {
    const s = new SpringSystem(1, { fixedStep: 1 / 240, sleepEnergy: 0 });
    expect(s.advance(1 / 144)).toBe(1); // 240/144 = 1.667 steps
    expect(s.alpha).toBeCloseTo(2 / 3, 12);
    expect(s.advance(1 / 144)).toBe(2); // 2/3 + 5/3 = 7/3
    expect(s.alpha).toBeCloseTo(1 / 3, 12);
    expect(s.advance(1 / 480)).toBe(0); // 1/3 + 1/2
    expect(s.alpha).toBeCloseTo(5 / 6, 12);
    let total = 3;
    for (let f = 0; f < 600; f++) total += s.advance(1 / 60); // exactly 4 steps each, no drift
    expect(total).toBe(3 + 2400);
  });
});

describe('long frames (a hidden tab)', () => {
  for (const integrator of ['verlet', 'exact'] as const) {
    it(`${integrator}: dt = 10 s takes maxSubSteps, drops the rest, neither explodes nor teleports`, () => {
      const make = () => {
        const s = new SpringSystem(2, { integrator, sleepEnergy: 0 });
        s.reset();
        s.positions[0] = 0.4; s.velocities[4] = -3; s.stateChanged();
        for (let f = 0; f < 10; f++) s.advance(1 / 60);
        // and the target jumps while the tab is hidden
        s.targets[2] = 1; s.targetsChanged();
        return s;
      };
      const a = make(), b = make();
      const before = Float64Array.from(a.positions);
      expect(a.advance(10)).toBe(16);
      expect(a.droppedTime).toBeCloseTo(10 - 16 / 240, 12);
      expect(a.alpha).toBe(0);
      // the same as 16 fixed steps' worth of time
      expect(b.advance(16 / 240)).toBe(16);
      for (let j = 0; j < 6; j++) {
        expect(Number.isFinite(a.positions[j])).toBe(true);
        expect(Math.abs(a.positions[j] - b.positions[j])).toBeLessThan(1e-12);
      }
      // no teleport: in 1/15 s of motion a particle moves less than (max speed) · time
      let moved = 0;
      for (let j = 0; j < 6; j++) moved = Math.max(moved, Math.abs(a.positions[j] - before[j]));
      expect(moved).toBeLessThan(0.5);
      // the next frames continue normally
      for (let f = 0; f < 300; f++) expect(a.advance(1 / 60)).toBe(4);
      expect(Math.abs(a.positions[2] - 1)).toBeLessThan(0.05);
    });
  }

  it('non-finite or negative dt throws, naming dt, and changes nothing', () => {
    const s = new SpringSystem(1, { sleepEnergy: 0 });
    s.positions[0] = 1; s.stateChanged();
    for (const dt of [Number.NaN, Infinity, -1 / 60]) expect(whereOf(() => s.advance(dt))).toBe('dt');
    expect(s.positions[0]).toBe(1);
    s.targets[1] = Number.NaN;
    expect(whereOf(() => s.advance(1 / 60))).toBe('targets[0][1]');
    expect(s.positions[0]).toBe(1);
    // asleep too (the sleeping pass over the targets checks them)
    const asleep = new SpringSystem(2);
    asleep.reset();
    asleep.targets[5] = Infinity;
    expect(whereOf(() => asleep.advance(1 / 60))).toBe('targets[1][2]');
    expect(whereOf(() => asleep.targetsChanged())).toBe('targets[1][2]');
    expect(whereOf(() => asleep.step(1 / 240))).toBe('targets[1][2]');
    expect(asleep.sleeping).toBe(true);
  });
});

describe('reset and teleport', () => {
  it('reset() puts every particle on its target at rest, asleep', () => {
    const s = new SpringSystem(3);
    for (let j = 0; j < 9; j++) { s.targets[j] = j - 4; s.positions[j] = 7; s.velocities[j] = -2; }
    s.reset();
    for (let j = 0; j < 9; j++) {
      expect(s.positions[j]).toBe(j - 4);
      expect(s.previous[j]).toBe(j - 4);
      expect(s.velocities[j]).toBe(0);
    }
    expect(s.energy()).toBe(0);
    expect(s.sleeping).toBe(true);
    expect(s.advance(1 / 60)).toBe(0);
    expect(s.fellAsleep).toBe(false);
  });

  for (const integrator of ['verlet', 'exact'] as const) {
    it(`${integrator}: translate() moves everything together, no whiplash`, () => {
      const make = () => {
        const s = new SpringSystem(2, { integrator, sleepEnergy: 0 }, 1.5);
        for (let j = 0; j < 6; j++) s.targets[j] = 0.1 * j;
        s.reset();
        s.positions[0] += 0.3; s.velocities[5] = 2; s.stateChanged();
        return s;
      };
      const a = make(), b = make();
      const d = [1000, -500, 250];
      for (let f = 0; f < 200; f++) {
        if (f === 37) a.translate(d[0], d[1], d[2]);
        for (let j = 0; j < 6; j++) { const wave = 0.05 * Math.sin(f * 0.1 + j); a.targets[j] = 0.1 * j + wave + (f >= 37 ? d[j % 3] : 0); b.targets[j] = 0.1 * j + wave; }
        a.advance(1 / 60); b.advance(1 / 60);
        for (let j = 0; j < 6; j++) expect(Math.abs(a.positions[j] - (b.positions[j] + (f >= 37 ? d[j % 3] : 0)))).toBeLessThan(1e-9);
        expect(Math.abs(a.energy() - b.energy())).toBeLessThan(1e-6 * (1 + b.energy()));
      }
      // the naive teleport (moving only the targets) is a whiplash: a huge energy jump
      const c = make();
      for (let j = 0; j < 6; j++) c.targets[j] += d[j % 3];
      c.advance(1 / 60);
      expect(c.energy()).toBeGreaterThan(1e6);
    });
  }

  it('translate() rejects non-finite offsets, naming them', () => {
    const s = new SpringSystem(1);
    expect(whereOf(() => s.translate(0, Number.NaN, 0))).toBe('dy');
    expect(s.positions[1]).toBe(0);
  });
});

describe('sleep', () => {
  for (const integrator of ['verlet', 'exact'] as const) {
    it(`${integrator}: falls asleep when the energy is below sleepEnergy · L², exactly once, on the targets`, () => {
      const L = 1.5;
      const make = (sleepEnergy: number) => {
        const s = new SpringSystem(4, { integrator, sleepEnergy }, L);
        for (let j = 0; j < 12; j++) s.targets[j] = j * 0.1 * L;
        s.reset();
        s.positions[3] += 0.3 * L; s.velocities[7] = L; s.stateChanged();
        return s;
      };
      const s = make(SPRING_DEFAULTS.sleepEnergy), twin = make(0);
      let sleptAt = -1, firstBelow = -1, events = 0;
      for (let f = 0; f < 600; f++) {
        const n = s.advance(1 / 60);
        twin.advance(1 / 60);
        if (firstBelow < 0 && twin.energy() < SPRING_DEFAULTS.sleepEnergy * L * L) firstBelow = f;
        if (s.fellAsleep) { events++; sleptAt = f; expect(n).toBeGreaterThan(0); }
        if (sleptAt >= 0 && f > sleptAt) expect(n).toBe(0);
      }
      expect(events).toBe(1);
      expect(sleptAt).toBe(firstBelow);
      // "settles within ~1.5 s" visibly; sleeps (energy 1e-8 L²) a bit later, within 4 s
      expect(sleptAt / 60).toBeGreaterThan(1);
      expect(sleptAt / 60).toBeLessThan(4);
      expect(s.sleeping).toBe(true);
      for (let j = 0; j < 12; j++) { expect(s.positions[j]).toBe(s.targets[j]); expect(s.velocities[j]).toBe(0); }
      // asleep, step and advance cost nothing and change nothing
      const frozen = Float64Array.from(s.positions);
      s.step(1 / 240);
      expect(s.advance(1 / 30)).toBe(0);
      expect(Array.from(s.positions)).toEqual(Array.from(frozen));
    });
  }

  it('wakes when a target moves beyond the threshold (wokeUp), not for a move below it, and on wake()', () => {
    const L = 2;
    const s = new SpringSystem(2, {}, L);
    s.reset();
    expect(s.sleeping).toBe(true);
    const k = stiffnessFromFrequency(SPRING_DEFAULTS.frequency);
    const threshold = Math.sqrt((2 * SPRING_DEFAULTS.sleepEnergy * L * L) / k); // ½ k δ² = sleepEnergy L²
    s.targets[0] = 0.5 * threshold; s.targetsChanged();
    expect(s.sleeping).toBe(true);
    expect(s.advance(1 / 60)).toBe(0);
    s.targets[0] = 1.5 * threshold; // accumulated drift counts: compared with the targets it slept on
    expect(s.advance(1 / 60)).toBeGreaterThan(0);
    expect(s.wokeUp).toBe(true);
    expect(s.sleeping).toBe(false);
    // a real move: the spring pulls the particle along and it settles again
    s.targets[4] = 0.2 * L;
    let slept = false;
    for (let f = 0; f < 600 && !slept; f++) { s.advance(1 / 60); slept = s.fellAsleep; }
    expect(slept).toBe(true);
    expect(s.positions[4]).toBe(0.2 * L);
    // targetsChanged() wakes at once; wake() too; both are reported by the next advance()
    s.targets[4] = 0.3 * L; s.targetsChanged();
    expect(s.sleeping).toBe(false);
    s.advance(1 / 60);
    expect(s.wokeUp).toBe(true);
    s.advance(1 / 60);
    expect(s.wokeUp).toBe(false);
    s.reset();
    s.wake();
    expect(s.sleeping).toBe(false);
    s.advance(1 / 60);
    expect(s.wokeUp).toBe(true);
  });

  it('sleepEnergy 0 never sleeps', () => {
    const s = new SpringSystem(1, { sleepEnergy: 0 });
    s.positions[0] = 1; s.stateChanged();
    for (let f = 0; f < 60 * 20; f++) { s.advance(1 / 60); expect(s.fellAsleep).toBe(false); }
    expect(s.sleeping).toBe(false);
  });

  it('is scale invariant: a 79-unit fox and a 1.5 m human sleep on the same frame, with the same relative motion', () => {
    const run = (L: number) => {
      const s = new SpringSystem(3, {}, L);
      for (let j = 0; j < 9; j++) s.targets[j] = (j % 4) * 0.25 * L;
      s.reset();
      for (let f = 0; f < 20; f++) { // the limb is stretched, then released
        s.targets[0] = 0.4 * L * Math.min(1, f / 10); s.targets[4] = 0.2 * L;
        s.advance(1 / 60);
      }
      s.targets[0] = 0; s.targets[4] = 0.25 * L;
      const trace: number[] = [];
      let sleptAt = -1;
      for (let f = 0; f < 600 && sleptAt < 0; f++) {
        s.advance(1 / 60);
        trace.push(s.positions[0] / L, s.positions[4] / L);
        if (s.fellAsleep) sleptAt = f;
      }
      return { sleptAt, trace };
    };
    const fox = run(79), human = run(1.5);
    expect(fox.sleptAt).toBeGreaterThan(0);
    expect(fox.sleptAt).toBe(human.sleptAt);
    for (let i = 0; i < fox.trace.length; i++) expect(Math.abs(fox.trace[i] - human.trace[i])).toBeLessThan(1e-12);
  });
});

describe('parameters', () => {
  it('frequency/ratio <-> stiffness/damping: k = (2πf)², c = 2ζ·2πf, and back', () => {
    for (const f of [0.3, 2.5, 17]) {
      for (const z of [0, 0.25, 1, 4]) {
        const k = stiffnessFromFrequency(f), c = dampingFromRatio(z, f);
        expect(k).toBeCloseTo((2 * Math.PI * f) ** 2, 10);
        expect(c).toBeCloseTo(4 * Math.PI * z * f, 12);
        expect(Math.abs(frequencyFromStiffness(k) - f)).toBeLessThan(1e-14 * f);
        expect(Math.abs(ratioFromDamping(c, k) - z)).toBeLessThan(1e-14 * (1 + z));
      }
    }
    const s = new SpringSystem(1);
    s.setStiffnessDamping(400, 10);
    expect(s.stiffness).toBeCloseTo(400, 10);
    expect(s.damping).toBeCloseTo(10, 12);
    expect(s.options.frequency).toBeCloseTo(20 / (2 * Math.PI), 14);
    expect(s.options.dampingRatio).toBeCloseTo(0.25, 14);
  });

  it('the simulated motion has the textbook damped period 1/(f sqrt(1-ζ²)) and logarithmic decrement 2πζ/sqrt(1-ζ²)', () => {
    for (const integrator of ['exact', 'verlet'] as const) {
      const f = 2.5, z = 0.1;
      const s = new SpringSystem(1, { integrator, frequency: f, dampingRatio: z, sleepEnergy: 0 });
      s.positions[0] = 1; s.stateChanged();
      const h = s.options.fixedStep;
      let prev = 1, prevPrev = 1;
      const peaks: [number, number][] = [];
      for (let i = 1; i < 240 * 4; i++) {
        s.step(h);
        const x = s.positions[0];
        if (prev > prevPrev && prev >= x && prev > 0) {
          // parabola through the three samples for the peak time and value
          const denom = prevPrev - 2 * prev + x, off = (0.5 * (prevPrev - x)) / denom;
          peaks.push([(i - 1 + off) * h, prev - 0.25 * (prevPrev - x) * off]);
        }
        prevPrev = prev; prev = x;
      }
      expect(peaks.length).toBeGreaterThanOrEqual(5);
      const period = (peaks[4][0] - peaks[0][0]) / 4;
      const decrement = Math.log(peaks[0][1] / peaks[4][1]) / 4;
      const tol = integrator === 'exact' ? 1e-4 : 2e-3;
      expect(Math.abs(period * f * Math.sqrt(1 - z * z) - 1), integrator).toBeLessThan(tol);
      expect(Math.abs(decrement / ((2 * Math.PI * z) / Math.sqrt(1 - z * z)) - 1), integrator).toBeLessThan(tol * 10);
    }
  });

  it('defaults: a visible wobble (ζ 0.4: the analytic overshoot exp(-πζ/√(1-ζ²)) = 25%) that settles within ~1.5 s (amplitude below 1 %)', () => {
    const s = new SpringSystem(1, { sleepEnergy: 0 });
    s.positions[0] = 1; s.stateChanged();
    let overshoot = 0, after = 0;
    for (let f = 1; f <= 180; f++) {
      s.advance(1 / 60);
      overshoot = Math.min(overshoot, s.positions[0]);
      if (f >= 90) after = Math.max(after, Math.abs(s.positions[0]), Math.abs(s.velocities[0]) / omegaOf(SPRING_DEFAULTS.frequency));
    }
    const z = SPRING_DEFAULTS.dampingRatio;
    expect(overshoot).toBeCloseTo(-Math.exp((-Math.PI * z) / Math.sqrt(1 - z * z)), 2); // it visibly swings past the target
    expect(overshoot).toBeLessThan(-0.2);
    expect(after).toBeLessThan(0.01);
  });

  it('switching integrators and step sizes mid-motion keeps the motion continuous', () => {
    const frequency = SPRING_DEFAULTS.frequency, ratio = SPRING_DEFAULTS.dampingRatio, omega = omegaOf(frequency);
    const s = new SpringSystem(1, { sleepEnergy: 0 });
    s.positions[0] = 1; s.stateChanged();
    let t = 0;
    for (let i = 0; i < 60; i++) { s.step(1 / 240); t += 1 / 240; }
    s.setOptions({ integrator: 'exact' });
    for (let i = 0; i < 30; i++) { s.step(1 / 100); t += 1 / 100; }
    s.setOptions({ integrator: 'verlet' });
    for (let i = 0; i < 200; i++) { s.step(1 / 500); t += 1 / 500; }
    const [y] = oscillator(omega, ratio, 1, 0, t);
    expect(Math.abs(s.positions[0] - y)).toBeLessThan(2e-3);
  });
});

describe('validation', () => {
  it('invalid options throw ElasticFFDError naming the option, and leave the system as it was', () => {
    const bad: [Record<string, unknown>, string][] = [
      [{ frequency: -1 }, 'options.frequency'],
      [{ frequency: 0 }, 'options.frequency'],
      [{ frequency: Number.NaN }, 'options.frequency'],
      [{ dampingRatio: -0.1 }, 'options.dampingRatio'],
      [{ dampingRatio: Infinity }, 'options.dampingRatio'],
      [{ integrator: 'rk4' }, 'options.integrator'],
      [{ fixedStep: 0 }, 'options.fixedStep'],
      [{ fixedStep: Number.NaN }, 'options.fixedStep'],
      [{ maxSubSteps: 0 }, 'options.maxSubSteps'],
      [{ maxSubSteps: 2.5 }, 'options.maxSubSteps'],
      [{ sleepEnergy: -1 }, 'options.sleepEnergy'],
      [{ frequency: 100 }, 'options.frequency'], // ω h = 2.6 with the default 1/240 s: Verlet unstable
      [{ fixedStep: 0.2 }, 'options.fixedStep'], // ω h = 3.1
      [{ frequecny: 3 }, 'options.frequecny'], // typo
    ];
    for (const [o, where] of bad) {
      expect(whereOf(() => new SpringSystem(1, o as never)), JSON.stringify(o)).toBe(where);
      const s = new SpringSystem(1);
      expect(whereOf(() => s.setOptions(o as never)), JSON.stringify(o)).toBe(where);
      expect(s.options).toEqual(SPRING_DEFAULTS);
    }
    // the same stiff spring is fine with the exact integrator
    expect(() => new SpringSystem(1, { frequency: 100, integrator: 'exact' })).not.toThrow();
    expect(whereOf(() => new SpringSystem(-1))).toBe('count');
    expect(whereOf(() => new SpringSystem(1.5))).toBe('count');
    expect(whereOf(() => new SpringSystem(1, {}, 0))).toBe('lengthScale');
    expect(whereOf(() => new SpringSystem(1, {}, Number.NaN))).toBe('lengthScale');
    const s = new SpringSystem(1);
    expect(whereOf(() => { s.lengthScale = -2; })).toBe('lengthScale');
    expect(whereOf(() => s.setStiffnessDamping(-4, 1))).toBe('stiffness');
    expect(whereOf(() => s.setStiffnessDamping(4, -1))).toBe('damping');
    expect(whereOf(() => s.setStiffnessDamping(1e6, 1))).toBe('stiffness'); // Verlet unstable
    expect(whereOf(() => s.step(0))).toBe('h');
    expect(whereOf(() => s.step(Number.NaN))).toBe('h');
    expect(whereOf(() => frequencyFromStiffness(-1))).toBe('k');
    expect(whereOf(() => ratioFromDamping(1, 0))).toBe('k');
    expect(whereOf(() => stiffnessFromFrequency(Number.NaN))).toBe('hz');
    expect(whereOf(() => dampingFromRatio(-1, 2))).toBe('ratio');
    expect(whereOf(() => s.interpolate(new Float64Array(2)))).toBe('out');
    s.positions[2] = Infinity;
    expect(whereOf(() => s.stateChanged())).toBe('positions[0][2]');
  });

  it('options are frozen: they change only through setOptions', () => {
    const s = new SpringSystem(1);
    expect(() => { (s.options as { frequency: number }).frequency = 99; }).toThrow(TypeError);
    expect(s.options.frequency).toBe(SPRING_DEFAULTS.frequency);
  });
});
