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
 * The loop (issue 14, session 5). `integrate` runs particle by particle: the n
 * sub-steps of a frame for its three coordinates in registers, the three
 * independent recurrences interleaved (each step of one coordinate waits on
 * the one before, so one chain alone is latency-bound); the equilibrium and
 * the frame's target change are read once per coordinate, and Verlet's
 * velocity estimate (no sub-step reads it) and the sleep test's energy are
 * made once, after the last sub-step. Each coordinate sees the same operations
 * in the same order as the sub-step-major loop it replaced: the same bits
 * (0 values differing in an interleaved A/B of whole Characters over 7
 * variants: default, exact, gravity + gusty wind, a stiffness profile, mixed
 * frame rates with releases, pokes, colliders). Measured (AMD EPYC, 2 shared
 * cores, load ~7-9, /tmp probe: advance(1/60) of 45 particles, 4 sub-steps,
 * targets written each frame, blocks of 1000 calls alternating with the
 * previous tree 8fd9b6d, both import orders): Verlet 1.67 / 1.77 us against
 * 4.69 / 4.62 (0.36x, 0.38x), exact 3.13 against 4.66 us (0.67x).
 *
 * Forces and stiffness per particle (issue 10). `forces` holds an external
 * acceleration per particle (caller's space and units per s², unit mass:
 * gravity, wind), held constant over a frame. A constant force F on a spring
 * of stiffness k is the same spring pulled toward T + F/k (its static
 * deflection), so both integrators take it as a shift of the target and stay
 * exact (the 'exact' step) or second order (Verlet) with it. `setStiffnessScale`
 * gives each particle a stiffness multiplier s (k_i = s k); its damping is
 * c_i = c sqrt(s), so every particle keeps the configured damping ratio ζ
 * (a poke's wobble decays at ζ wherever it lands). With all multipliers 1 and
 * no force, every coefficient and every target is bitwise what it was before
 * these features, so the motion is exactly the same. `addImpulse` and
 * `setParticle` edit one particle's state (a poke; a collider's projection).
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

/**
 * Throws naming the first non-finite target. The per-frame check (2-3 a frame
 * on a reaching lattice): t·0 summed is 0 for finite values and NaN as soon as
 * one is not. errors.ts's assertFiniteArray takes any ArrayLike and, fed many
 * array types by its callers, reads them through a polymorphic access; measured
 * on 135 numbers (Node 20, /tmp probe, 1e6 calls): 725 ns there, 225 ns for the
 * same loop over a Float64Array, 142 ns this way.
 */
function checkTargets(t: Float64Array): void {
  let z = 0;
  for (let j = 0; j < t.length; j++) z += t[j] * 0;
  if (z !== 0) assertFiniteArray('targets', t, 3);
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
  /**
   * External acceleration per particle, 3 per particle (caller's space,
   * units/s², unit mass), held over each advance(): the caller writes it, then
   * calls forcesChanged(). Zero by default.
   */
  readonly forces: Float64Array;
  /** Stiffness multiplier per particle (1 = the options' stiffness); set with setStiffnessScale(). */
  readonly stiffnessScale: Float64Array;

  private opts: Readonly<SpringOptions>;
  private scale: number;
  private asleep = false;
  private pendingWoke = false;
  /** Particles written in place since the last commitTouched() (touch), and how many. */
  private readonly touched: Int32Array;
  private touchedCount = 0;
  private acc = 0;
  private k = 0;
  private c = 0;
  /** Step size `previous` is consistent with for Verlet (NaN: rebuild before the next Verlet step). */
  private prevH = Number.NaN;
  // cached per-step-size coefficients
  private exH = Number.NaN;
  private readonly mx = new Float64Array(4);
  // integrate()'s step h and pending time (s): passed in this array, not as arguments, because
  // V8 boxes a float argument of a call it does not inline (16 B each; the allocation test)
  private readonly stepTimes = new Float64Array(2);
  private readonly energyOut = new Float64Array(1);
  /** energyOut holds the energy of the state the last integrate() left (its Verlet loop sums it on the way). */
  private energyFresh = false;
  private vH = Number.NaN;
  // per particle: k_i, c_i, 1/k_i and the per-step coefficients (Verlet: lam, bk, halfHK, invDen; exact: m00..m11, c/k)
  private readonly pk: Float64Array;
  private readonly pc: Float64Array;
  private readonly pInvK: Float64Array;
  private readonly pCoef: Float64Array;
  /** Forces in force when the system fell asleep (a change beyond the threshold wakes it). */
  private readonly restForces: Float64Array;
  private uniform = true;
  private hasForces = false;

  constructor(count: number, options: Partial<SpringOptions> = {}, lengthScale = 1) {
    if (!Number.isInteger(count) || count < 0) throw new ElasticFFDError('count', `expected an integer >= 0, got ${String(count)}`);
    this.scale = positive('lengthScale', lengthScale, 'a length scale > 0 (e.g. the bone length, caller units)');
    const o = { ...SPRING_DEFAULTS, ...options };
    validateSpringOptions(o, options);
    this.opts = Object.freeze(o);
    this.count = count;
    this.positions = new Float64Array(count * 3);
    this.previous = new Float64Array(count * 3);
    this.touched = new Int32Array(count);
    this.velocities = new Float64Array(count * 3);
    this.targets = new Float64Array(count * 3);
    this.simTargets = new Float64Array(count * 3);
    this.forces = new Float64Array(count * 3);
    this.restForces = new Float64Array(count * 3);
    this.stiffnessScale = new Float64Array(count).fill(1);
    this.pk = new Float64Array(count);
    this.pc = new Float64Array(count);
    this.pInvK = new Float64Array(count);
    this.pCoef = new Float64Array(count * 5);
    this.updateCoefficients();
  }

  /**
   * Sets each particle's stiffness multiplier (> 0; k_i = s_i k, c_i = c sqrt(s_i):
   * the damping ratio is kept). Throws naming `stiffnessScale[i]` for a bad one,
   * or when Verlet would be unstable at the fixed step.
   */
  setStiffnessScale(scale: ArrayLike<number>): void {
    if (scale.length !== this.count) throw new ElasticFFDError('stiffnessScale', `expected ${this.count} multipliers (one per particle), got ${scale.length}`);
    let max = 0;
    for (let i = 0; i < this.count; i++) {
      positive(`stiffnessScale[${i}]`, scale[i], 'a stiffness multiplier > 0');
      max = Math.max(max, scale[i]);
    }
    if (this.opts.integrator === 'verlet' && !(TWO_PI * this.opts.frequency * Math.sqrt(max) * this.opts.fixedStep < 2)) {
      throw new ElasticFFDError('stiffnessScale', `Verlet is unstable when 2π·frequency·sqrt(multiplier)·fixedStep >= 2 (largest multiplier ${max}); use a smaller fixedStep or the 'exact' integrator`);
    }
    // the equilibrium moves with k when forces act: keep the Verlet state consistent
    this.stiffnessScale.set(scale);
    this.updateCoefficients();
    this.prevH = Number.NaN;
    this.wake();
  }

  /**
   * Call after writing `forces`: checks them (finite) and wakes a sleeping
   * system when the equilibrium they move exceeds the sleep threshold.
   */
  forcesChanged(): void {
    const f = this.forces, r = this.restForces, ik = this.pInvK;
    let any = false, pot = 0;
    for (let i = 0; i < this.count; i++) {
      for (let a = 0; a < 3; a++) {
        const j = i * 3 + a, v = f[j];
        if (!Number.isFinite(v)) throw new ElasticFFDError(`forces[${j}]`, `expected a finite acceleration, got ${v}`);
        if (v !== 0) any = true;
        const d = (v - r[j]) * ik[i];
        pot += this.pk[i] * d * d;
      }
    }
    this.hasForces = any;
    if (this.asleep && 0.5 * pot > this.opts.sleepEnergy * this.scale * this.scale) this.wake();
  }

  /**
   * Adds a velocity change (units/s, caller's space) to particle i: an impulse
   * on a unit mass. Wakes the system.
   */
  addImpulse(i: number, dvx: number, dvy: number, dvz: number): void {
    const v = this.velocities, j = i * 3;
    this.setParticle(i, this.positions[j], this.positions[j + 1], this.positions[j + 2], v[j] + dvx, v[j + 1] + dvy, v[j + 2] + dvz);
  }

  /**
   * Sets particle i's position and velocity (caller's space and units),
   * keeping the integrator's state consistent (Verlet's previous position is
   * rebuilt for that particle only). Wakes the system.
   */
  setParticle(i: number, x: number, y: number, z: number, vx: number, vy: number, vz: number): void {
    if (!(Number.isInteger(i) && i >= 0 && i < this.count)) throw new ElasticFFDError('particle', `expected an index 0..${this.count - 1}, got ${i}`);
    if (!(Number.isFinite(x) && Number.isFinite(y) && Number.isFinite(z) && Number.isFinite(vx) && Number.isFinite(vy) && Number.isFinite(vz))) {
      throw new ElasticFFDError(`particle ${i}`, 'expected a finite position and velocity');
    }
    const j = i * 3, X = this.positions, V = this.velocities;
    X[j] = x; X[j + 1] = y; X[j + 2] = z;
    V[j] = vx; V[j + 1] = vy; V[j + 2] = vz;
    if (this.asleep) { this.asleep = false; this.pendingWoke = true; }
    if (this.prevH === this.prevH) this.rebuildPreviousOf(i);
  }

  /**
   * For a per-frame caller that writes `positions`/`velocities` of a few
   * particles in place (the colliders' projection, collide/limb.ts): touch(i)
   * after writing particle i (at most once per particle between commits), then
   * commitTouched() once, every frame, even when nothing was touched. The
   * commit does what setParticle does after its writes (wake, Verlet's
   * previous position for those particles). Why not setParticle: a call made
   * a few times a frame stays unoptimised in V8, and unoptimised code boxes
   * every float it computes (~20 B a frame measured with colliders,
   * test/core/character/allocation.test.ts); touch() computes no float, and
   * commitTouched(), called every frame, is optimised.
   */
  touch(i: number): void {
    if (this.touchedCount < this.touched.length) this.touched[this.touchedCount++] = i;
  }

  /** Applies the particles touch()ed since the last commit (see touch). */
  commitTouched(): void {
    const n = this.touchedCount;
    if (n === 0) return;
    this.touchedCount = 0;
    if (this.asleep) { this.asleep = false; this.pendingWoke = true; }
    const h = this.prevH;
    if (h !== h) return;
    // rebuildPreviousOf, written out here: a call from this rarely taken loop would not be inlined
    const x = this.positions, v = this.velocities, p = this.previous, t = this.simTargets, f = this.forces;
    for (let q = 0; q < n; q++) {
      const i = this.touched[q];
      const den = 1 + 0.5 * this.pc[i] * h, halfHK = 0.5 * h * this.pk[i], ik = this.pInvK[i];
      for (let j = i * 3; j < i * 3 + 3; j++) p[j] = x[j] - h * (v[j] * den + halfHK * (x[j] - (t[j] + f[j] * ik)));
    }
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

  /**
   * The state of a new system with the current targets: no external force,
   * every particle on its target at rest, no pending impulse or wake-up, no
   * step history (its size, the coefficients made for it, the energy computed
   * with it): the next advance() runs as a new system's first, bit for bit
   * (Character.reset()). reset() keeps the forces and the step history (a
   * teleport's snap: the same motion goes on).
   */
  restart(): void {
    this.forces.fill(0);
    this.restForces.fill(0);
    this.hasForces = false;
    this.touchedCount = 0;
    this.reset();
    this.pendingWoke = false;
    this.wokeUp = false;
    this.droppedTime = 0;
    this.prevH = Number.NaN;
    this.exH = Number.NaN;
    this.vH = Number.NaN;
    this.energyFresh = false;
    this.energyOut[0] = 0;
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
    if (!this.asleep) checkTargets(this.targets);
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
    let kMax = this.k;
    for (let i = 0; i < this.count; i++) if (this.pk[i] > kMax) kMax = this.pk[i];
    if (this.opts.integrator === 'verlet' && !(Math.sqrt(kMax) * h < 2)) {
      throw new ElasticFFDError('h', `Verlet is unstable when ω·h >= 2 (ω = ${Math.sqrt(kMax)} rad/s, h = ${h} s); use the 'exact' integrator`);
    }
    if (!this.asleep) checkTargets(this.targets);
    else if (!this.targetsMoved()) return;
    else this.wake();
    this.simTargets.set(this.targets);
    this.stepTimes[0] = h; this.stepTimes[1] = h;
    this.integrate(1);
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
    if (!this.asleep) checkTargets(this.targets);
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
      this.stepTimes[0] = h; this.stepTimes[1] = pending;
      this.integrate(n);
      // The energy into energyOut (energy()'s float result is boxed where V8 does not inline it):
      // integrate() summed it on the way for uniform springs without forces, else computeEnergy().
      if (o.sleepEnergy > 0) {
        if (!this.energyFresh) this.computeEnergy();
        if (this.energyOut[0] < o.sleepEnergy * this.scale * this.scale) {
          this.rest();
          this.asleep = true;
          this.fellAsleep = true;
        }
      }
    }
    return n;
  }

  /** Kinetic + spring potential energy relative to `targets`, unit mass, summed over particles (units²/s²). */
  energy(): number {
    this.computeEnergy();
    return this.energyOut[0];
  }

  /** energy() into energyOut[0]. */
  private computeEnergy(): void {
    const x = this.positions, v = this.velocities, t = this.targets, k = this.k;
    let kin = 0, pot = 0;
    if (this.uniform && !this.hasForces) {
      for (let j = 0; j < x.length; j++) {
        const y = x[j] - t[j];
        kin += v[j] * v[j];
        pot += y * y;
      }
      this.energyOut[0] = 0.5 * (kin + k * pot);
      return;
    }
    // relative to the equilibrium T + F/k_i, each particle with its own k_i
    const f = this.forces, pk = this.pk, ik = this.pInvK;
    for (let i = 0; i < this.count; i++) {
      let p = 0;
      for (let a = 0; a < 3; a++) {
        const j = i * 3 + a;
        const y = x[j] - (t[j] + f[j] * ik[i]);
        kin += v[j] * v[j];
        p += y * y;
      }
      pot += pk[i] * p;
    }
    this.energyOut[0] = 0.5 * (kin + pot);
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
    let uniform = true;
    for (let i = 0; i < this.count; i++) {
      const s = this.stiffnessScale[i];
      if (s !== 1) uniform = false;
      this.pk[i] = this.k * s;
      this.pc[i] = s === 1 ? this.c : this.c * Math.sqrt(s);
      this.pInvK[i] = 1 / this.pk[i];
    }
    this.uniform = uniform;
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
    if (this.hasForces) {
      const x = this.positions, f = this.forces, ik = this.pInvK;
      for (let i = 0; i < this.count; i++) for (let a = 0; a < 3; a++) x[i * 3 + a] += f[i * 3 + a] * ik[i];
    }
    this.restForces.set(this.forces);
    this.previous.set(this.positions);
    this.simTargets.set(this.targets);
    this.velocities.fill(0);
    this.acc = 0;
    this.alpha = 0;
  }

  /** previous := x - h v_{-1/2}, the Verlet state of (x, v) for step h (inverse of the velocity estimate). */
  private rebuildPrevious(h: number): void {
    if (this.uniform && !this.hasForces) {
      const x = this.positions, v = this.velocities, p = this.previous, t = this.simTargets;
      const den = 1 + 0.5 * this.c * h, halfHK = 0.5 * h * this.k;
      for (let j = 0; j < x.length; j++) p[j] = x[j] - h * (v[j] * den + halfHK * (x[j] - t[j]));
    } else {
      this.prevH = h;
      for (let i = 0; i < this.count; i++) this.rebuildPreviousOf(i);
    }
    this.prevH = h;
  }

  /**
   * rebuildPrevious for particle i, with its own k_i, c_i and equilibrium simTargets + F/k_i, for the
   * step h = prevH (a field, not a float argument: V8 boxes those where it does not inline the call,
   * 16 B each; setParticle calls this per projected particle with colliders).
   */
  private rebuildPreviousOf(i: number): void {
    const h = this.prevH;
    const x = this.positions, v = this.velocities, p = this.previous, t = this.simTargets, f = this.forces;
    const den = 1 + 0.5 * this.pc[i] * h, halfHK = 0.5 * h * this.pk[i], ik = this.pInvK[i];
    for (let a = 0; a < 3; a++) {
      const j = i * 3 + a;
      p[j] = x[j] - h * (v[j] * den + halfHK * (x[j] - (t[j] + f[j] * ik)));
    }
  }

  /**
   * n sub-steps of h; the target of sub-step i moves linearly from
   * simTargets + u(i-1) (targets - simTargets) to u(i), u(i) = i h / pending
   * (h and pending: stepTimes[0] and [1]).
   */
  private integrate(n: number): void {
    const h = this.stepTimes[0], pending = this.stepTimes[1];
    const x = this.positions, p = this.previous, v = this.velocities, t = this.targets, f = this.simTargets;
    const len = x.length;
    const invP = 1 / pending;
    const cf = this.pCoef, fo = this.forces, ikp = this.pInvK, cnt = this.count;
    this.energyFresh = false;
    if (this.opts.integrator === 'verlet') {
      if (this.vH !== h) {
        // per particle: lam = 1 - d = exp(-c_i h), bk = (1 - d/2) k_i h², k_i h / 2, 1 / (1 + c_i h / 2)
        for (let i = 0; i < cnt; i++) {
          const lam = Math.exp(-this.pc[i] * h);
          cf[i * 5] = lam;
          cf[i * 5 + 1] = 0.5 * (1 + lam) * this.pk[i] * h * h;
          cf[i * 5 + 2] = 0.5 * h * this.pk[i];
          cf[i * 5 + 3] = 1 / (1 + 0.5 * this.pc[i] * h);
        }
        this.vH = h;
      }
      if (this.prevH !== h) this.rebuildPrevious(h);
      // Particle by particle, all n sub-steps of its three coordinates in registers (each
      // coordinate's recurrence is independent of the others: the same operations in the same
      // order as sub-step by sub-step over all particles, so the same bits; the three chains
      // interleaved, as each step depends on the one before). The equilibrium f and the frame's
      // target change dT are read once; the velocity estimate, which no sub-step reads, is made
      // once after the last one.
      const invH = 1 / h;
      const uA = (n - 1) * h * invP, uB = Math.min(1, n * h * invP); // the last sub-step's u0, u1
      let kin = 0, pot = 0; // computeEnergy()'s sums, in its order (used when its uniform form applies)
      for (let i = 0; i < cnt; i++) {
        const o = i * 5, lam = cf[o], bk = cf[o + 1], halfHK = cf[o + 2], invDen = cf[o + 3], ik = ikp[i], j = i * 3;
        const f0 = f[j] + fo[j] * ik, f1 = f[j + 1] + fo[j + 1] * ik, f2 = f[j + 2] + fo[j + 2] * ik;
        const T0 = t[j], T1 = t[j + 1], T2 = t[j + 2];
        const d0 = T0 - f[j], d1 = T1 - f[j + 1], d2 = T2 - f[j + 2];
        let x0 = x[j], x1 = x[j + 1], x2 = x[j + 2], p0 = p[j], p1 = p[j + 1], p2 = p[j + 2];
        for (let s = 1; s < n; s++) {
          const u0 = (s - 1) * h * invP;
          const y0 = x0 + lam * (x0 - p0) - bk * (x0 - (f0 + u0 * d0));
          const y1 = x1 + lam * (x1 - p1) - bk * (x1 - (f1 + u0 * d1));
          const y2 = x2 + lam * (x2 - p2) - bk * (x2 - (f2 + u0 * d2));
          p0 = x0; p1 = x1; p2 = x2;
          x0 = y0; x1 = y1; x2 = y2;
        }
        const y0 = x0 + lam * (x0 - p0) - bk * (x0 - (f0 + uA * d0));
        const y1 = x1 + lam * (x1 - p1) - bk * (x1 - (f1 + uA * d1));
        const y2 = x2 + lam * (x2 - p2) - bk * (x2 - (f2 + uA * d2));
        p[j] = x0; p[j + 1] = x1; p[j + 2] = x2;
        x[j] = y0; x[j + 1] = y1; x[j + 2] = y2;
        const v0 = ((y0 - x0) * invH - halfHK * (y0 - (f0 + uB * d0))) * invDen;
        const v1 = ((y1 - x1) * invH - halfHK * (y1 - (f1 + uB * d1))) * invDen;
        const v2 = ((y2 - x2) * invH - halfHK * (y2 - (f2 + uB * d2))) * invDen;
        v[j] = v0; v[j + 1] = v1; v[j + 2] = v2;
        const e0 = y0 - T0, e1 = y1 - T1, e2 = y2 - T2;
        kin += v0 * v0; pot += e0 * e0;
        kin += v1 * v1; pot += e1 * e1;
        kin += v2 * v2; pot += e2 * e2;
      }
      if (this.uniform && !this.hasForces) { this.energyOut[0] = 0.5 * (kin + this.k * pot); this.energyFresh = true; }
    } else {
      if (this.exH !== h) {
        const m = this.mx;
        for (let i = 0; i < cnt; i++) {
          dampedOscillatorTransition(m, this.pk[i], this.pc[i], h);
          cf[i * 5] = m[0]; cf[i * 5 + 1] = m[1]; cf[i * 5 + 2] = m[2]; cf[i * 5 + 3] = m[3];
          cf[i * 5 + 4] = this.pc[i] / this.pk[i];
        }
        this.exH = h;
      }
      // particle by particle, the sub-steps of its three coordinates in registers (as for Verlet: same bits)
      const invH = 1 / h;
      for (let i = 0; i < cnt; i++) {
        const o = i * 5, m00 = cf[o], m01 = cf[o + 1], m10 = cf[o + 2], m11 = cf[o + 3], cOverK = cf[o + 4], ik = ikp[i], j = i * 3;
        const f0 = f[j], f1 = f[j + 1], f2 = f[j + 2];
        const d0 = t[j] - f0, d1 = t[j + 1] - f1, d2 = t[j + 2] - f2;
        const h0 = fo[j] * ik, h1 = fo[j + 1] * ik, h2 = fo[j + 2] * ik;
        let x0 = x[j], x1 = x[j + 1], x2 = x[j + 2], v0 = v[j], v1 = v[j + 1], v2 = v[j + 2], p0 = p[j], p1 = p[j + 1], p2 = p[j + 2];
        for (let s = 1; s <= n; s++) {
          const u0 = (s - 1) * h * invP, u1 = Math.min(1, s * h * invP);
          const a0 = f0 + u0 * d0, b0 = f0 + u1 * d0, sl0 = (b0 - a0) * invH, sh0 = cOverK * sl0;
          const a1 = f1 + u0 * d1, b1 = f1 + u1 * d1, sl1 = (b1 - a1) * invH, sh1 = cOverK * sl1;
          const a2 = f2 + u0 * d2, b2 = f2 + u1 * d2, sl2 = (b2 - a2) * invH, sh2 = cOverK * sl2;
          const e0 = x0 - (a0 + h0) + sh0, w0 = v0 - sl0;
          const e1 = x1 - (a1 + h1) + sh1, w1 = v1 - sl1;
          const e2 = x2 - (a2 + h2) + sh2, w2 = v2 - sl2;
          p0 = x0; p1 = x1; p2 = x2;
          x0 = m00 * e0 + m01 * w0 + (b0 + h0) - sh0;
          x1 = m00 * e1 + m01 * w1 + (b1 + h1) - sh1;
          x2 = m00 * e2 + m01 * w2 + (b2 + h2) - sh2;
          v0 = m10 * e0 + m11 * w0 + sl0;
          v1 = m10 * e1 + m11 * w1 + sl1;
          v2 = m10 * e2 + m11 * w2 + sl2;
        }
        p[j] = p0; p[j + 1] = p1; p[j + 2] = p2;
        x[j] = x0; x[j + 1] = x1; x[j + 2] = x2;
        v[j] = v0; v[j + 1] = v1; v[j + 2] = v2;
      }
      this.prevH = h;
    }
    const uN = Math.min(1, n * h * invP);
    if (uN === 1) f.set(t);
    else for (let j = 0; j < len; j++) f[j] += uN * (t[j] - f[j]);
  }
}
