// With damping > 0 the energy never grows, over 10^6 frames, at frame times
// from 1e-4 s to 0.5 s behind the fixed internal step, for both integrators.
//
// Which energy. For the exact integrator it is the physical energy
//   E = Σ ½ v² + ½ k (x - T)²,
// since the integrator reproduces the flow of the ODE, along which
// dE/dt = -c v² <= 0; only rounding can make it tick up (allowed: 1e-12 relative).
// Verlet does not conserve or dissipate that E step by step (even undamped, its
// E computed from a finite-difference velocity oscillates at O((ω h)²)): what it
// preserves is the quadratic invariant of its two-step recurrence
//   y_{n+1} = α y_n - λ y_{n-1},  α = (1+λ)(1 - ω²h²/2),  λ = 1 - d = exp(-c h),
// namely Q = y_n² - α y_n y_{n-1} + λ y_{n-1}² (positive definite when α² < 4λ),
// which satisfies Q_{n+1} = λ Q_n: for d = 0 it is the classical conserved
// "shadow energy" of Störmer–Verlet (× 2h², here written with x_prev instead of
// a half-step velocity), with d > 0 it must shrink. It is computed here from
// `positions` and `previous` (y_{n-1} = previous - T), not taken from the library.
import { describe, expect, it } from 'vitest';
import { SpringSystem } from '../../../src/core/springs/springs.ts';

const FRAMES = 1_000_000;
const FRAME_DTS = [1e-4, 1 / 144, 1 / 30, 0.5];
/** [natural frequency Hz, frame dts]: 60 Hz puts Verlet at ω h = 1.57, near its limit of 2. */
const CASES: [number, number[]][] = [[2.5, FRAME_DTS], [60, [1e-4, 1 / 144]]];
const TARGET = [0.3, -0.2, 0.1];

function run(integrator: 'verlet' | 'exact', frequency: number, dt: number) {
  const fixedStep = 1 / 240, maxSubSteps = 16;
  // simulated time of the run; pick the damping so that the energy falls by ~e^-30 over it
  // (small damping is the hard case, and the state must stay clear of subnormal numbers)
  const simulated = FRAMES * Math.min(dt, maxSubSteps * fixedStep);
  const omega = 2 * Math.PI * frequency, c = 30 / simulated, ratio = c / (2 * omega);
  const s = new SpringSystem(1, { integrator, frequency, dampingRatio: ratio, fixedStep, maxSubSteps, sleepEnergy: 0 });
  for (let a = 0; a < 3; a++) s.targets[a] = TARGET[a];
  s.reset();
  s.positions[0] += 1; s.positions[1] -= 0.3; s.velocities[2] = 2 * omega; // three different phases
  s.stateChanged();
  const k = omega * omega, lam = Math.exp(-c * fixedStep), alpha = (1 + lam) * (1 - (k * fixedStep * fixedStep) / 2);
  expect(alpha * alpha).toBeLessThan(4 * lam); // Q is a norm for these parameters
  const x = s.positions, p = s.previous, v = s.velocities;
  const energy = integrator === 'exact'
    ? () => {
      let e = 0;
      for (let a = 0; a < 3; a++) { const y = x[a] - TARGET[a]; e += 0.5 * v[a] * v[a] + 0.5 * k * y * y; }
      return e;
    }
    : () => {
      let q = 0;
      for (let a = 0; a < 3; a++) { const y = x[a] - TARGET[a], yp = p[a] - TARGET[a]; q += y * y - alpha * y * yp + lam * yp * yp; }
      return q;
    };
  const e0 = energy();
  let last = e0, grew = 0, steps = 0;
  for (let f = 0; f < FRAMES; f++) {
    steps += s.advance(dt);
    const e = energy();
    if (e > last * (1 + 1e-12)) grew++;
    last = e;
  }
  return { e0, last, grew, steps, c };
}

describe('energy with damping never grows over 10^6 frames', () => {
  for (const integrator of ['exact', 'verlet'] as const) {
    it(`${integrator}: at frame dt ${FRAME_DTS.map((d) => d.toPrecision(3)).join(', ')} s (fixed step 1/240 s, 2.5 and 60 Hz)`, () => {
      for (const [frequency, dts] of CASES) {
        for (const dt of dts) {
          const r = run(integrator, frequency, dt);
          const label = `${integrator} ${frequency} Hz dt ${dt}`;
          expect(r.grew, label).toBe(0);
          expect(Math.abs(r.steps - FRAMES * Math.min(dt * 240, 16)), label).toBeLessThanOrEqual(1);
          // and it does decay, by the rate the damping sets: e^{-c t} for Q exactly, about that for E
          const want = Math.exp(-r.c * r.steps / 240);
          expect(r.last / r.e0, label).toBeLessThan(want * (integrator === 'verlet' ? 1 + 1e-6 : 10));
          expect(r.last / r.e0, label).toBeGreaterThan(want * (integrator === 'verlet' ? 1 - 1e-6 : 0.1));
        }
      }
    }, 60_000);
  }
});
