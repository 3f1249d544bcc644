/**
 * Damped springs on the control points of elastic lattices (paper section 4.1).
 *
 * Every particle (a lattice control point, unit mass, in its bone's space and
 * units) follows its target T as a damped harmonic oscillator, each axis
 * independently:  a = -k (x - T) - c v,  k = (2π f)², c = 2 ζ · 2π f.
 *
 * Design note
 *
 * Two integrators, selectable:
 *
 * - 'verlet': the paper's position Verlet (eq. 3 with damping),
 *       x_new = x + (1 - d)(x - x_prev) + (1 - d/2) a h²,   a = -k (x - T),
 *   with the damping folded into d by  1 - d = exp(-c h)  (the exact decay of a
 *   velocity under drag alone over one step). The factor (1 - d/2) on the
 *   force term is ours: with the literal `a h²` the scheme is only first order
 *   in time as soon as d > 0 (its local error has a k·c·h³ term; measured: the
 *   error ratio when halving h tends to 2, not 4, and at the defaults the
 *   damped frequency comes out 0.9 % high). With it the scheme is second
 *   order (measured ratio 4.0), its stability limit is exactly ω h < 2 for any
 *   damping, and its discrete energy (see the tests) shrinks by exactly (1 - d)
 *   per step. With c = 0 it is eq. 3 verbatim. Verlet's state is (positions,
 *   previous); `velocities` is derived after each step as a second-order
 *   estimate at the new position's time, v = ((x_new - x)/h - (h/2) k y_new) /
 *   (1 + c h/2), and `previous` is rebuilt from it (the inverse relation) when
 *   the step size changes or the caller edits the state (`stateChanged()`).
 *
 * - 'exact': the closed-form step of the damped oscillator, a 2x2
 *   state-transition matrix for (x - T, v) computed once per step size
 *   (`dampedOscillatorTransition`, under-, critically and over-damped, with
 *   cancellation-free forms so it holds at any h). Unconditionally stable, and
 *   exact for a target that moves linearly during the step (the particular
 *   solution of a ramp target T0 + s t is x_p = T0 + s t - (c/k) s). Its state
 *   is (positions, velocities); `previous` keeps the positions before the step.
 *
 * Frame-rate independence. `advance(dt)` adds dt to an accumulator and takes
 * floor(acc / fixedStep) fixed sub-steps, at most `maxSubSteps`; time beyond
 * the cap is dropped (`droppedTime`), so after a hidden tab the springs move as
 * if `maxSubSteps · fixedStep` had passed: no explosion, no teleport. The
 * simulated clock lags the caller's by the leftover `alpha · fixedStep`;
 * blending `previous` and `positions` with `alpha` (`interpolate()`) gives the
 * state exactly one fixed step behind the caller's clock at every frame rate.
 * The targets the caller writes are the targets at the caller's time; the
 * sub-steps of a frame see them linearly interpolated from the target at the
 * simulated time (`simTargets`) to the new ones, so a moving target is seen
 * the same at 30 and at 144 frames per second. A target that jumps (a
 * release) is marked with `jumpTargets()`: it then holds from the simulated
 * time on, instead of being ramped over a frame whose length depends on the
 * frame rate.
 *
 * Sleep. When, after a call's sub-steps, the energy (kinetic + spring
 * potential, unit mass, summed over the particles) falls below
 * `sleepEnergy · lengthScale²`, the particles are put exactly on their targets
 * at rest and the system sleeps: `step` and `advance` cost one pass comparing
 * the targets with those it slept on, and the system wakes when the potential
 * energy their change would create exceeds the same threshold, or on `wake()`.
 * Because the threshold is relative to the caller's length scale, a 79-unit
 * fox and a 1.5 m human sleep at the same moment of the same motion.
 *
 * Measured (Node 20.20, 2 shared cores under load, throwaway probe, medians
 * of 7): one sub-step costs ~17-19 ns per particle (3 axes) for either
 * integrator, at 64 and at 1000 particles; a 4x4x4 lattice at 60 fps (4
 * sub-steps a frame) is ~5 us a frame. Asleep, advance() on 64 particles is
 * ~0.4 us (one pass comparing the targets). Error at the default step
 * (1/240 s, 2.5 Hz, ζ 0.25, 2 s): literal eq. 3 1.35e-2 of the amplitude
 * (ratio 2.07 when halving h), this scheme 5.4e-4 (ratio 4.00).
 *
 * Ownership: the system owns its five arrays (3 numbers per particle, x y z);
 * the caller writes `targets` (and may read everything). Nothing allocates
 * after construction except `setOptions` (one frozen options object).
 */
import { ElasticFFDError, assertFiniteArray, finite } from '../errors.ts';
import { checkOptions, defaultsOf, type SameKeys } from '../options/schema.ts';
import { SPRING_OPTIONS, type Integrator } from '../options/springs.ts';

export type { Integrator };

export interface SpringOptions {
  /** Natural (undamped) frequency f, Hz. k = (2π f)². */
  frequency: number;
  /** Damping ratio ζ (0 = no damping, 1 = critical). c = 2 ζ · 2π f. */
  dampingRatio: number;
  /** 'verlet' (the paper's, stable while 2π f · fixedStep < 2) or 'exact' (stable at any step). */
  integrator: Integrator;
  /** Internal fixed step of `advance`, seconds. */
  fixedStep: number;
  /** Most sub-steps one `advance` call takes; the rest of a long frame is dropped. */
  maxSubSteps: number;
  /** Sleep threshold: total energy / lengthScale², 1/s². 0 disables sleeping. */
  sleepEnergy: number;
}
// the schema has exactly these keys (a compile error otherwise)
true satisfies SameKeys<typeof SPRING_OPTIONS, SpringOptions>;

/** The defaults, from the options schema (src/core/options/springs.ts), as the Character runs them. */
export const SPRING_DEFAULTS: Readonly<SpringOptions> = defaultsOf<SpringOptions>(SPRING_OPTIONS);

const TWO_PI = 2 * Math.PI;

function positive(where: string, v: unknown, what: string): number {
  const x = finite(where, v, what);
  if (!(x > 0)) throw new ElasticFFDError(where, `expected ${what}, got ${x}`);
  return x;
}
function nonNegative(where: string, v: unknown, what: string): number {
  const x = finite(where, v, what);
  if (!(x >= 0)) throw new ElasticFFDError(where, `expected ${what}, got ${x}`);
  return x;
}

/** Stiffness k (1/s², unit mass) of natural frequency `hz`: k = (2π hz)². */
export function stiffnessFromFrequency(hz: number): number {
  const w = TWO_PI * nonNegative('hz', hz, 'a frequency >= 0 in Hz');
  return w * w;
}
/** Damping coefficient c (1/s, unit mass) of damping ratio `ratio` at `hz`: c = 2 ratio · 2π hz. */
export function dampingFromRatio(ratio: number, hz: number): number {
  const r = nonNegative('ratio', ratio, 'a damping ratio >= 0');
  return 2 * r * TWO_PI * nonNegative('hz', hz, 'a frequency >= 0 in Hz');
}
/** Natural frequency (Hz) of stiffness k: f = sqrt(k) / 2π. */
export function frequencyFromStiffness(k: number): number {
  return Math.sqrt(nonNegative('k', k, 'a stiffness >= 0 (1/s², unit mass)')) / TWO_PI;
}
/** Damping ratio of damping c at stiffness k: ζ = c / (2 sqrt(k)). */
export function ratioFromDamping(c: number, k: number): number {
  const cc = nonNegative('c', c, 'a damping coefficient >= 0 (1/s, unit mass)');
  return cc / (2 * Math.sqrt(positive('k', k, 'a stiffness > 0 (1/s², unit mass)')));
}

/**
 * The exact state-transition matrix of y'' = -k y - c y' over h seconds, for
 * the state (y, v): y1 = m[0] y0 + m[1] v0, v1 = m[2] y0 + m[3] v0. Handles
 * under-, critically and over-damped cases (k >= 0, c >= 0, h >= 0) without
 * overflow or cancellation at any h. `out` needs 4 numbers; returns it.
 */
export function dampedOscillatorTransition<T extends { [i: number]: number }>(out: T, k: number, c: number, h: number): T {
  const g = 0.5 * c;
  const disc = g * g - k;
  let m00: number, m01: number, m10: number, m11: number;
  if (disc < 0) {
    // under-damped: e^{-g h} [cos(wd h), sin(wd h)/wd]
    const wd = Math.sqrt(-disc), E = Math.exp(-g * h);
    const C = E * Math.cos(wd * h), S = (E * Math.sin(wd * h)) / wd;
    m00 = C + g * S; m01 = S; m10 = -k * S; m11 = C - g * S;
  } else if (disc === 0) {
    const E = Math.exp(-g * h);
    m00 = E * (1 + g * h); m01 = E * h; m10 = -k * E * h; m11 = E * (1 - g * h);
  } else {
    const s = Math.sqrt(disc);
    if (s * h < 1) {
      const E = Math.exp(-g * h);
      const C = E * Math.cosh(s * h), S = (E * Math.sinh(s * h)) / s;
      m00 = C + g * S; m01 = S; m10 = -k * S; m11 = C - g * S;
    } else {
      // roots -slow and -fast, slow = g - s written without cancellation
      const fast = g + s, slow = k / fast;
      const e1 = Math.exp(-slow * h), e2 = Math.exp(-fast * h), inv2s = 0.5 / s;
      m00 = (fast * e1 - slow * e2) * inv2s;
      m01 = (e1 - e2) * inv2s;
      m10 = -k * m01;
      m11 = (fast * e2 - slow * e1) * inv2s;
    }
  }
  out[0] = m00; out[1] = m01; out[2] = m10; out[3] = m11;
  return out;
}

function shift3(p: Float64Array, dx: number, dy: number, dz: number): void {
  for (let j = 0; j < p.length; j += 3) { p[j] += dx; p[j + 1] += dy; p[j + 2] += dz; }
}

/** The spring options out of a larger set (a Character's options): the keys of the schema's SPRING_OPTIONS. */
export function springOptionsOf(o: SpringOptions): SpringOptions {
  const out: Record<string, unknown> = {};
  for (const k of Object.keys(SPRING_OPTIONS)) out[k] = o[k as keyof SpringOptions];
  return out as unknown as SpringOptions;
}

/** Throws `ElasticFFDError` naming `options.<key>` unless `o` is a valid, complete set (the schema's checks, then Verlet's stability). */
export function validateSpringOptions(o: SpringOptions, changed: Partial<SpringOptions> = o): void {
  checkOptions('options', SPRING_OPTIONS, o, changed);
  checkVerletStability(o, changed);
}

/**
 * Throws unless the integrator is stable at these options (Verlet: 2π·frequency·fixedStep < 2).
 * Blames `options.frequency` when the caller changed it and not the step, else `options.fixedStep`.
 */
export function checkVerletStability(o: Pick<SpringOptions, 'integrator' | 'frequency' | 'fixedStep'>, changed: object = o): void {
  if (o.integrator === 'verlet') {
    const wh = TWO_PI * o.frequency * o.fixedStep;
    if (!(wh < 2)) {
      const blame = 'frequency' in changed && !('fixedStep' in changed) ? 'options.frequency' : 'options.fixedStep';
      throw new ElasticFFDError(blame, `Verlet is unstable when 2π·frequency·fixedStep >= 2 (got ${wh.toPrecision(4)} ` +
        `with frequency ${o.frequency} Hz, fixedStep ${o.fixedStep} s); use a smaller fixedStep, a lower frequency or the 'exact' integrator`);
    }
  }
}

export class SpringSystem {
  /** Number of particles. */
  readonly count: number;
  /** Current positions, 3 per particle (caller's space, e.g. bone space, caller's units). */
  readonly positions: Float64Array;
  /** Positions one step earlier (Verlet's state; for 'exact', the positions before the last step). */
  readonly previous: Float64Array;
  /** Velocities, units per second, 3 per particle (the exact integrator's state; derived for Verlet). */
  readonly velocities: Float64Array;
  /** Targets at the caller's clock, 3 per particle: the caller writes them, then calls advance(). */
  readonly targets: Float64Array;
  /**
   * Targets at the simulated clock (where the springs were pulled during the
   * last sub-step): owned by the system, read-only for the caller.
   */
  readonly simTargets: Float64Array;
  /** Leftover of the accumulator after advance(), as a fraction of fixedStep, in [0, 1). */
  alpha = 0;
  /** The last advance() put the system to sleep ('settled'). */
  fellAsleep = false;
  /** The system woke (wake(), targetsChanged(), a target move) since the previous advance() returned, or during the last one. */
  wokeUp = false;
  /** Seconds of the last advance()'s dt dropped by the sub-step cap. */
  droppedTime = 0;

  private opts: Readonly<SpringOptions>;
  private scale: number;
  private asleep = false;
  private pendingWoke = false;
  private acc = 0;
  private k = 0;
  private c = 0;
  /** Step size `previous` is consistent with for Verlet (NaN: rebuild before the next Verlet step). */
  private prevH = Number.NaN;
  // cached per-step-size coefficients
  private exH = Number.NaN;
  private readonly mx = new Float64Array(4);
  private vH = Number.NaN;
  private vLam = 0; private vBK = 0; private vHalfHK = 0; private vInvDen = 0;

  constructor(count: number, options: Partial<SpringOptions> = {}, lengthScale = 1) {
    if (!Number.isInteger(count) || count < 0) throw new ElasticFFDError('count', `expected an integer >= 0, got ${String(count)}`);
    this.scale = positive('lengthScale', lengthScale, 'a length scale > 0 (e.g. the bone length, caller units)');
    const o = { ...SPRING_DEFAULTS, ...options };
    validateSpringOptions(o, options);
    this.opts = Object.freeze(o);
    this.count = count;
    this.positions = new Float64Array(count * 3);
    this.previous = new Float64Array(count * 3);
    this.velocities = new Float64Array(count * 3);
    this.targets = new Float64Array(count * 3);
    this.simTargets = new Float64Array(count * 3);
    this.updateCoefficients();
  }

  /** The options in force (frozen; change them with setOptions). */
  get options(): Readonly<SpringOptions> {
    return this.opts;
  }
  set options(o: SpringOptions) {
    this.setOptions(o);
  }

  /** Validates (naming `options.<key>`), then applies; cached coefficients are recomputed. State is kept. */
  setOptions(o: Partial<SpringOptions>): void {
    const merged = { ...this.opts, ...o };
    validateSpringOptions(merged, o);
    this.opts = Object.freeze(merged);
    this.updateCoefficients();
  }

  /** Stiffness k = (2π f)², 1/s² (unit mass). */
  get stiffness(): number {
    return this.k;
  }
  /** Damping coefficient c = 2 ζ 2π f, 1/s (unit mass). */
  get damping(): number {
    return this.c;
  }
  /** Sets the parameters as stiffness k (> 0, 1/s²) and damping c (>= 0, 1/s). */
  setStiffnessDamping(k: number, c: number): void {
    positive('stiffness', k, 'a stiffness > 0 (1/s², unit mass)');
    nonNegative('damping', c, 'a damping coefficient >= 0 (1/s, unit mass)');
    if (this.opts.integrator === 'verlet' && !(Math.sqrt(k) * this.opts.fixedStep < 2)) {
      throw new ElasticFFDError('stiffness', `Verlet is unstable when sqrt(k)·fixedStep >= 2 (k = ${k}, fixedStep ${this.opts.fixedStep} s)`);
    }
    this.setOptions({ frequency: frequencyFromStiffness(k), dampingRatio: ratioFromDamping(c, k) });
  }

  /** Length (caller units) the sleep threshold is relative to, e.g. the bone length. */
  get lengthScale(): number {
    return this.scale;
  }
  set lengthScale(v: number) {
    this.scale = positive('lengthScale', v, 'a length scale > 0 (caller units)');
  }

  get sleeping(): boolean {
    return this.asleep;
  }

  /**
   * Every particle on its target, at rest; the accumulator is emptied. The
   * system then sleeps (unless sleepEnergy is 0); no event flag is raised.
   * Write the initial targets, then call reset().
   */
  reset(): void {
    assertFiniteArray('targets', this.targets, 3);
    this.rest();
    this.asleep = this.opts.sleepEnergy > 0;
  }

  /** Moves positions, previous positions and targets together (a teleport): velocities and energy are unchanged. */
  translate(dx: number, dy: number, dz: number): void {
    finite('dx', dx, 'a finite offset'); finite('dy', dy, 'a finite offset'); finite('dz', dz, 'a finite offset');
    shift3(this.positions, dx, dy, dz);
    shift3(this.previous, dx, dy, dz);
    shift3(this.targets, dx, dy, dz);
    shift3(this.simTargets, dx, dy, dz);
  }

  /** Wakes a sleeping system (sets `wokeUp` for the next advance()). */
  wake(): void {
    if (!this.asleep) return;
    this.asleep = false;
    this.pendingWoke = true;
  }

  /** Call after writing targets: wakes a sleeping system if they moved beyond the sleep threshold. */
  targetsChanged(): void {
    if (!this.asleep) assertFiniteArray('targets', this.targets, 3);
    else if (this.targetsMoved()) this.wake();
  }

  /**
   * Call after writing targets that jump (a release, a snap): the new targets
   * hold from the current simulated time on, instead of being ramped over the
   * next advance() (the default, right for targets that move continuously), so
   * a step input gives the same motion at any frame rate. Wakes a sleeping
   * system if they moved beyond the sleep threshold.
   */
  jumpTargets(): void {
    this.targetsChanged();
    this.simTargets.set(this.targets);
  }

  /**
   * Call after writing `positions` and/or `velocities` directly (for either
   * integrator): rebuilds `previous` from them, relative to `simTargets`, and
   * wakes the system.
   */
  stateChanged(): void {
    assertFiniteArray('positions', this.positions, 3);
    assertFiniteArray('velocities', this.velocities, 3);
    this.rebuildPrevious(this.opts.fixedStep);
    this.wake();
  }

  /**
   * One integration step of exactly h seconds with the current targets held
   * constant (no accumulator, no sleep test; a sleeping system stays put unless
   * its targets moved). Throws for h <= 0, non-finite h, or (Verlet) ω h >= 2.
   */
  step(h: number): void {
    positive('h', h, 'a step > 0 in seconds');
    if (this.opts.integrator === 'verlet' && !(Math.sqrt(this.k) * h < 2)) {
      throw new ElasticFFDError('h', `Verlet is unstable when ω·h >= 2 (ω = ${Math.sqrt(this.k)} rad/s, h = ${h} s); use the 'exact' integrator`);
    }
    if (!this.asleep) assertFiniteArray('targets', this.targets, 3);
    else if (!this.targetsMoved()) return;
    else this.wake();
    this.simTargets.set(this.targets);
    this.integrate(1, h, h);
  }

  /**
   * Advances by a frame of dt seconds: fixed sub-steps of `fixedStep`, at most
   * `maxSubSteps` (the rest of dt is dropped, see `droppedTime`). Returns the
   * number of sub-steps taken (0 when asleep). Updates alpha, fellAsleep,
   * wokeUp, droppedTime. A call that puts the system to sleep returns > 0.
   */
  advance(dt: number): number {
    if (typeof dt !== 'number' || !Number.isFinite(dt) || dt < 0) {
      throw new ElasticFFDError('dt', `expected a finite frame time >= 0 in seconds, got ${String(dt)}`);
    }
    // asleep, the one pass over the targets both checks them and looks for a move
    if (!this.asleep) assertFiniteArray('targets', this.targets, 3);
    else if (!this.targetsMoved()) {
      this.fellAsleep = false; this.droppedTime = 0; this.alpha = 0;
      this.wokeUp = this.pendingWoke; this.pendingWoke = false;
      return 0;
    } else this.wake();
    this.fellAsleep = false;
    this.droppedTime = 0;
    this.wokeUp = this.pendingWoke;
    this.pendingWoke = false;
    const o = this.opts, h = o.fixedStep;
    let acc = this.acc + dt;
    let n = Math.floor(acc / h + 1e-9);
    let pending = acc;
    if (n > o.maxSubSteps) {
      n = o.maxSubSteps;
      this.droppedTime = acc - n * h;
      pending = n * h;
      acc = 0;
    } else {
      acc = Math.max(0, acc - n * h);
    }
    this.acc = acc;
    this.alpha = Math.min(acc / h, 1);
    if (n > 0) {
      this.integrate(n, h, pending);
      if (o.sleepEnergy > 0 && this.energy() < o.sleepEnergy * this.scale * this.scale) {
        this.rest();
        this.asleep = true;
        this.fellAsleep = true;
      }
    }
    return n;
  }

  /** Kinetic + spring potential energy relative to `targets`, unit mass, summed over particles (units²/s²). */
  energy(): number {
    const x = this.positions, v = this.velocities, t = this.targets, k = this.k;
    let kin = 0, pot = 0;
    for (let j = 0; j < x.length; j++) {
      const y = x[j] - t[j];
      kin += v[j] * v[j];
      pot += y * y;
    }
    return 0.5 * (kin + k * pot);
  }

  /**
   * out := previous + alpha (positions - previous): the state one fixed step
   * behind the caller's clock, the same at any frame rate. `out` may alias
   * positions or previous. Returns out.
   */
  interpolate(out: Float64Array): Float64Array {
    const n = this.positions.length;
    if (out.length < n) throw new ElasticFFDError('out', `expected at least ${n} numbers, got ${out.length}`);
    const x = this.positions, p = this.previous, a = this.alpha;
    for (let j = 0; j < n; j++) out[j] = p[j] + a * (x[j] - p[j]);
    return out;
  }

  // ---------------------------------------------------------------------------

  private updateCoefficients(): void {
    this.k = stiffnessFromFrequency(this.opts.frequency);
    this.c = dampingFromRatio(this.opts.dampingRatio, this.opts.frequency);
    this.exH = Number.NaN;
    this.vH = Number.NaN;
  }

  private targetsMoved(): boolean {
    const t = this.targets, s = this.simTargets;
    let d2 = 0;
    for (let j = 0; j < t.length; j++) { const d = t[j] - s[j]; d2 += d * d; }
    if (!Number.isFinite(d2)) { assertFiniteArray('targets', t, 3); return true; } // names a bad target
    return 0.5 * this.k * d2 > this.opts.sleepEnergy * this.scale * this.scale;
  }

  private rest(): void {
    this.positions.set(this.targets);
    this.previous.set(this.targets);
    this.simTargets.set(this.targets);
    this.velocities.fill(0);
    this.acc = 0;
    this.alpha = 0;
  }

  /** previous := x - h v_{-1/2}, the Verlet state of (x, v) for step h (inverse of the velocity estimate). */
  private rebuildPrevious(h: number): void {
    const x = this.positions, v = this.velocities, p = this.previous, t = this.simTargets;
    const den = 1 + 0.5 * this.c * h, halfHK = 0.5 * h * this.k;
    for (let j = 0; j < x.length; j++) p[j] = x[j] - h * (v[j] * den + halfHK * (x[j] - t[j]));
    this.prevH = h;
  }

  /**
   * n sub-steps of h; the target of sub-step i moves linearly from
   * simTargets + u(i-1) (targets - simTargets) to u(i), u(i) = i h / pending.
   */
  private integrate(n: number, h: number, pending: number): void {
    const x = this.positions, p = this.previous, v = this.velocities, t = this.targets, f = this.simTargets;
    const len = x.length;
    const invP = 1 / pending;
    if (this.opts.integrator === 'verlet') {
      if (this.vH !== h) {
        const lam = Math.exp(-this.c * h); // 1 - d
        this.vLam = lam;
        this.vBK = 0.5 * (1 + lam) * this.k * h * h; // (1 - d/2) k h²
        this.vHalfHK = 0.5 * h * this.k;
        this.vInvDen = 1 / (1 + 0.5 * this.c * h);
        this.vH = h;
      }
      if (this.prevH !== h) this.rebuildPrevious(h);
      const lam = this.vLam, bk = this.vBK, halfHK = this.vHalfHK, invDen = this.vInvDen, invH = 1 / h;
      for (let s = 1; s <= n; s++) {
        const u0 = (s - 1) * h * invP, u1 = Math.min(1, s * h * invP);
        for (let j = 0; j < len; j++) {
          const fj = f[j], dT = t[j] - fj;
          const xj = x[j];
          const xn = xj + lam * (xj - p[j]) - bk * (xj - (fj + u0 * dT));
          p[j] = xj;
          x[j] = xn;
          v[j] = ((xn - xj) * invH - halfHK * (xn - (fj + u1 * dT))) * invDen;
        }
      }
    } else {
      const m = this.mx;
      if (this.exH !== h) { dampedOscillatorTransition(m, this.k, this.c, h); this.exH = h; }
      const m00 = m[0], m01 = m[1], m10 = m[2], m11 = m[3];
      const cOverK = this.c / this.k, invH = 1 / h;
      for (let s = 1; s <= n; s++) {
        const u0 = (s - 1) * h * invP, u1 = Math.min(1, s * h * invP);
        for (let j = 0; j < len; j++) {
          const fj = f[j], dT = t[j] - fj;
          const t0 = fj + u0 * dT, t1 = fj + u1 * dT;
          const slope = (t1 - t0) * invH, shift = cOverK * slope;
          const xj = x[j];
          const e = xj - t0 + shift, ev = v[j] - slope;
          p[j] = xj;
          x[j] = m00 * e + m01 * ev + t1 - shift;
          v[j] = m10 * e + m11 * ev + slope;
        }
      }
      this.prevH = h;
    }
    const uN = Math.min(1, n * h * invP);
    if (uN === 1) f.set(t);
    else for (let j = 0; j < len; j++) f[j] += uN * (t[j] - f[j]);
  }
}
