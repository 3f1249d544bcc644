// Forces, per-particle stiffness and impulses on the spring system (issue 10).
// Truths: the static deflection of a unit mass on a spring k under a constant
// acceleration g is g/k; a damped oscillator's logarithmic decrement is
// 2πζ / sqrt(1 - ζ²); with no force and all multipliers 1 the motion is
// bitwise the one of a system that never heard of forces.
import { describe, expect, it } from 'vitest';
import { SpringSystem, stiffnessFromFrequency } from '../../../src/core/springs/index.ts';

const INTEGRATORS = ['verlet', 'exact'] as const;

function settle(s: SpringSystem, seconds: number, dt = 1 / 60): void {
  for (let i = 0; i < Math.round(seconds / dt); i++) s.advance(dt);
}

/** Peaks of |y| of a sampled signal (local maxima), as [time, value]. */
function peaks(ys: number[], dt: number): [number, number][] {
  const out: [number, number][] = [];
  for (let i = 1; i < ys.length - 1; i++) if (ys[i] > ys[i - 1] && ys[i] >= ys[i + 1] && ys[i] > 0) out.push([i * dt, ys[i]]);
  return out;
}

describe('forces', () => {
  for (const integrator of INTEGRATORS) {
    it(`${integrator}: a constant force deflects each particle by F/k_i (stiffness multipliers 1, 0.6, 0.3)`, () => {
      const s = new SpringSystem(3, { integrator, frequency: 2.5, dampingRatio: 0.4 });
      for (let j = 0; j < 9; j++) s.targets[j] = j * 0.1;
      s.reset();
      s.setStiffnessScale([1, 0.6, 0.3]);
      const g = [0.3, -9.81, 0.5];
      for (let i = 0; i < 3; i++) for (let a = 0; a < 3; a++) s.forces[i * 3 + a] = g[a];
      s.forcesChanged();
      expect(s.sleeping).toBe(false);
      settle(s, 20);
      const k = stiffnessFromFrequency(2.5);
      [1, 0.6, 0.3].forEach((m, i) => {
        for (let a = 0; a < 3; a++) {
          const want = g[a] / (k * m);
          expect(Math.abs(s.positions[i * 3 + a] - s.targets[i * 3 + a] - want)).toBeLessThan(1e-6 * Math.abs(g[1] / k) + 1e-12);
        }
      });
      // it sleeps on the deflected equilibrium, not on the targets
      expect(s.sleeping).toBe(true);
      expect(s.positions[1] - s.targets[1]).toBeCloseTo(g[1] / k, 9);
      // removing the force wakes it
      s.forces.fill(0); s.forcesChanged();
      expect(s.sleeping).toBe(false);
      settle(s, 20);
      expect(Math.abs(s.positions[1] - s.targets[1])).toBeLessThan(1e-6);
    });

    it(`${integrator}: no force and multipliers 1 is bitwise the plain system`, () => {
      const a = new SpringSystem(4, { integrator }), b = new SpringSystem(4, { integrator });
      for (const s of [a, b]) { for (let j = 0; j < 12; j++) s.targets[j] = Math.sin(j); s.reset(); }
      b.setStiffnessScale([1, 1, 1, 1]); b.forcesChanged();
      for (let f = 0; f < 300; f++) {
        for (const s of [a, b]) { for (let j = 0; j < 12; j++) s.targets[j] = Math.sin(j + f * 0.05); s.targetsChanged(); s.advance(1 / 60); }
        for (let j = 0; j < 12; j++) expect(b.positions[j]).toBe(a.positions[j]);
      }
    });

    it(`${integrator}: a poke's wobble decays at the damping ratio (log decrement within 5%, multiplier 0.3 too)`, () => {
      for (const zeta of [0.1, 0.25, 0.4]) {
        for (const mult of [1, 0.3]) {
          const s = new SpringSystem(1, { integrator, frequency: 2.5, dampingRatio: zeta, sleepEnergy: 0 });
          s.reset();
          s.setStiffnessScale([mult]);
          s.addImpulse(0, 0, 1, 0);
          const ys: number[] = [], dt = 1 / 240;
          for (let i = 0; i < 240 * 4; i++) { s.advance(dt); ys.push(s.positions[1]); }
          const p = peaks(ys, dt);
          expect(p.length).toBeGreaterThanOrEqual(2);
          const measured = Math.log(p[0][1] / p[1][1]);
          const want = (2 * Math.PI * zeta) / Math.sqrt(1 - zeta * zeta);
          expect(Math.abs(measured / want - 1)).toBeLessThan(0.05);
          // and the period is the damped period of k_i = mult k
          const wd = 2 * Math.PI * 2.5 * Math.sqrt(mult) * Math.sqrt(1 - zeta * zeta);
          expect(Math.abs((p[1][0] - p[0][0]) / ((2 * Math.PI) / wd) - 1)).toBeLessThan(0.02);
        }
      }
    });

    it(`${integrator}: setParticle moves one particle and keeps the state consistent`, () => {
      const s = new SpringSystem(2, { integrator, sleepEnergy: 0 });
      s.reset();
      s.advance(1 / 60);
      s.setParticle(1, 0, 0.1, 0, 0, 0, 0);
      expect(s.positions[4]).toBe(0.1);
      // released from rest at 0.1: the first step moves it back by about k y h² / 2
      const k = stiffnessFromFrequency(s.options.frequency), h = s.options.fixedStep;
      s.step(h);
      expect(0.1 - s.positions[4]).toBeGreaterThan(0.3 * k * 0.1 * h * h);
      expect(0.1 - s.positions[4]).toBeLessThan(0.7 * k * 0.1 * h * h);
      expect(s.positions[1]).toBe(0);
    });
  }

  it('rejects bad multipliers and forces, naming them', () => {
    const s = new SpringSystem(2);
    expect(() => s.setStiffnessScale([1, 0])).toThrow(/stiffnessScale\[1\]/);
    expect(() => s.setStiffnessScale([1])).toThrow(/stiffnessScale/);
    expect(() => s.setStiffnessScale([1, 1e6])).toThrow(/unstable/);
    s.forces[4] = Number.NaN;
    expect(() => s.forcesChanged()).toThrow(/forces\[4\]/);
  });
});
