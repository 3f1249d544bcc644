// The two integrators against the closed-form damped oscillator (analytic.ts).
import { describe, expect, it } from 'vitest';
import { SpringSystem, dampedOscillatorTransition } from '../../../src/core/springs/springs.ts';
import { ElasticFFDError } from '../../../src/core/errors.ts';
import { oscillator, omegaOf } from './analytic.ts';

/** Three particles, one axis each displaced, different initial velocities (caller units, per second). */
const Y0 = [1, -0.4, 0.25];
const V0 = [0, 3, -7];
const TARGET = [0.5, -2, 10];

function system(integrator: 'verlet' | 'exact', frequency: number, dampingRatio: number): SpringSystem {
  const s = new SpringSystem(3, { integrator, frequency, dampingRatio, sleepEnergy: 0 });
  for (let j = 0; j < 9; j++) s.targets[j] = TARGET[j % 3];
  s.reset(); // on the targets at rest (simTargets too)
  for (let p = 0; p < 3; p++) {
    for (let a = 0; a < 3; a++) {
      const j = p * 3 + a;
      s.positions[j] = TARGET[a] + (a === p ? Y0[p] : 0.1 * Y0[(p + 1) % 3]);
      s.velocities[j] = a === p ? V0[p] : 0.5 * V0[(p + 2) % 3];
    }
  }
  s.stateChanged();
  return s;
}

/** Max over particles/axes of |x - analytic| at time t, and the amplitude scale used to normalise it. */
function errorAt(s: SpringSystem, init: { y: Float64Array; v: Float64Array }, omega: number, ratio: number, t: number) {
  let err = 0;
  for (let j = 0; j < 9; j++) {
    const [y] = oscillator(omega, ratio, init.y[j], init.v[j], t);
    err = Math.max(err, Math.abs(s.positions[j] - TARGET[j % 3] - y));
  }
  return err;
}

function initialState(s: SpringSystem) {
  const y = new Float64Array(9), v = new Float64Array(9);
  for (let j = 0; j < 9; j++) { y[j] = s.positions[j] - s.targets[j]; v[j] = s.velocities[j]; }
  return { y, v };
}

function amplitude(init: { y: Float64Array; v: Float64Array }, omega: number): number {
  let a = 0;
  for (let j = 0; j < 9; j++) a = Math.max(a, Math.hypot(init.y[j], init.v[j] / omega));
  return a;
}

describe('exact integrator', () => {
  const ratios = [0, 0.25, 1 - 1e-7, 1, 1 + 1e-7, 3];
  const steps = [1e-4, 1e-3, 1 / 60, 0.1, 1, 3, 20];
  for (const frequency of [2.5, 40]) {
    for (const ratio of ratios) {
      it(`matches the closed form to 1e-9 of the amplitude at any step (f = ${frequency} Hz, ζ = ${ratio})`, () => {
        const omega = omegaOf(frequency);
        for (const h of steps) {
          const s = system('exact', frequency, ratio);
          const init = initialState(s);
          const amp = amplitude(init, omega);
          const n = Math.max(3, Math.min(20000, Math.round(2 / h)));
          let worst = 0;
          for (let i = 1; i <= n; i++) {
            s.step(h);
            if (i % Math.max(1, Math.floor(n / 50)) === 0 || i === n) worst = Math.max(worst, errorAt(s, init, omega, ratio, i * h));
          }
          expect(worst / amp, `h = ${h}`).toBeLessThan(1e-9);
          // velocities too (the exact integrator's state)
          let verr = 0;
          for (let j = 0; j < 9; j++) {
            const [, v] = oscillator(omega, ratio, init.y[j], init.v[j], n * h);
            verr = Math.max(verr, Math.abs(s.velocities[j] - v));
          }
          expect(verr / (amp * omega), `velocity, h = ${h}`).toBeLessThan(1e-9);
        }
      });
    }
  }

  it('the transition matrix has the determinant of the flow, exp(-c h) (Liouville), in every regime', () => {
    const m = new Float64Array(4);
    for (const [k, c] of [[100, 0], [100, 5], [100, 20], [100, 200], [1e4, 1e3], [0, 3]]) {
      for (const h of [1e-4, 0.01, 1, 30]) {
        dampedOscillatorTransition(m, k, c, h);
        const det = m[0] * m[3] - m[1] * m[2];
        const want = Math.exp(-c * h);
        expect(Math.abs(det - want)).toBeLessThanOrEqual(1e-12 * Math.max(1, Math.abs(m[0] * m[3])) + 1e-300);
        for (let i = 0; i < 4; i++) expect(Number.isFinite(m[i])).toBe(true);
      }
    }
  });

  it('follows a target moving at constant speed exactly, under advance() at frame rates that do not divide the step', () => {
    // x_T(t) = T0 + s t; particular solution x_p = x_T - (c/k) s, the rest is the free oscillator.
    for (const fps of [60, 144, 37]) {
      const frequency = 2.5, ratio = 0.25, omega = omegaOf(frequency), k = omega * omega, c = 2 * ratio * omega;
      const s = new SpringSystem(1, { integrator: 'exact', frequency, dampingRatio: ratio, sleepEnergy: 0 });
      s.reset(); // at rest on the origin at t = 0
      const speed = [1.5, -0.5, 0.25];
      let simSteps = 0, worst = 0;
      for (let frame = 1; frame <= fps * 3; frame++) {
        const t = frame / fps;
        for (let a = 0; a < 3; a++) s.targets[a] = speed[a] * t;
        simSteps += s.advance(1 / fps);
        const ts = simSteps * s.options.fixedStep; // time of the state
        for (let a = 0; a < 3; a++) {
          const shift = (c / k) * speed[a];
          const [y] = oscillator(omega, ratio, shift, -speed[a], ts);
          worst = Math.max(worst, Math.abs(s.positions[a] - (speed[a] * ts - shift + y)));
        }
      }
      expect(worst, `${fps} fps`).toBeLessThan(1e-9);
    }
  });
});

describe('Verlet integrator', () => {
  for (const ratio of [0, 0.25, 0.7, 2]) {
    it(`converges with second order as the step halves (ζ = ${ratio}): error ratio ~4`, () => {
      const frequency = 2.5, omega = omegaOf(frequency);
      const errors: number[] = [];
      for (const h of [1 / 120, 1 / 240, 1 / 480, 1 / 960]) {
        const s = system('verlet', frequency, ratio);
        const init = initialState(s);
        const n = Math.round(2 / h);
        let worst = 0;
        for (let i = 1; i <= n; i++) {
          s.step(h);
          worst = Math.max(worst, errorAt(s, init, omega, ratio, i * h));
        }
        errors.push(worst / amplitude(init, omega));
      }
      for (let i = 1; i < errors.length; i++) {
        const r = errors[i - 1] / errors[i];
        expect(r, `ratio ${i}: ${errors.join(', ')}`).toBeGreaterThan(3.6);
        expect(r).toBeLessThan(4.4);
      }
      // at the default step (1/240 s) the error stays within Störmer–Verlet's textbook phase
      // error ω T (ω h)² / 24 over T = 2 s (plus 20 %): a scheme of the right order but wrong constant fails here
      const wh = omega / 240;
      expect(errors[1]).toBeLessThan(1.2 * omega * 2 * (wh * wh) / 24);
    });
  }
});

describe('stability', () => {
  it('the exact integrator alone is stable at any step: Verlet blows up (and is refused) at a step the exact one handles', () => {
    const frequency = 2.5, ratio = 0.1, omega = omegaOf(frequency), k = omega * omega, c = 2 * ratio * omega;
    const h = 0.2; // ω h = 3.14 > 2
    // The Verlet recurrence of springs.ts, x_new = x + (1-d)(x - x_prev) - (1 - d/2) k x h², 1-d = exp(-c h),
    // written out here without the library's guard:
    const lam = Math.exp(-c * h);
    let x = 1, xp = 1, grewTo = 0;
    for (let i = 0; i < 60; i++) { const xn = x + lam * (x - xp) - 0.5 * (1 + lam) * k * x * h * h; xp = x; x = xn; grewTo = Math.max(grewTo, Math.abs(x)); }
    expect(grewTo).toBeGreaterThan(1e10);

    // the library refuses that step for Verlet, naming it
    const v = new SpringSystem(1, { frequency, dampingRatio: ratio, sleepEnergy: 0 });
    v.positions[0] = 1; v.stateChanged();
    expect(() => v.step(h)).toThrow(ElasticFFDError);
    try { v.step(h); } catch (e) { expect((e as ElasticFFDError).where).toBe('h'); }
    expect(() => v.setOptions({ fixedStep: h })).toThrow(/fixedStep/);

    // the exact integrator takes it and stays on the closed form
    const ex = new SpringSystem(1, { integrator: 'exact', frequency, dampingRatio: ratio, sleepEnergy: 0, fixedStep: h });
    ex.positions[0] = 1; ex.stateChanged();
    for (let i = 1; i <= 60; i++) {
      ex.step(h);
      const [y] = oscillator(omega, ratio, 1, 0, i * h);
      expect(Math.abs(ex.positions[0] - y)).toBeLessThan(1e-12);
    }
  });

  it('Verlet just below its limit (ω h = 1.99) stays bounded by its initial amplitude', () => {
    const frequency = 2.5, omega = omegaOf(frequency), h = 1.99 / omega;
    for (const ratio of [0, 0.25]) {
      const s = new SpringSystem(1, { frequency, dampingRatio: ratio, sleepEnergy: 0, fixedStep: h });
      s.positions[0] = 1; s.stateChanged();
      let worst = 0;
      for (let i = 0; i < 10000; i++) { s.step(h); worst = Math.max(worst, Math.abs(s.positions[0])); }
      expect(worst).toBeLessThan(1.2);
    }
  });
});
