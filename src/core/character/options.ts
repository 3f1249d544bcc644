import { CHARACTER_OPTIONS } from '../options/character.ts';
import { defaultsOf, type SameKeys } from '../options/schema.ts';
import type { SpringOptions } from '../springs/springs.ts';
import type { Degree3 } from '../rig/types.ts';
import type { KernelChoice } from '../wasm/runtime.ts';
import { MOTION_DEFAULTS, type MotionOptions } from './motion.ts';

/**
 * Options of a `Character`, shared by the library, the web app's panel and the
 * CLI. Times in seconds, frequencies in Hz; lengths are relative (ratios of a
 * bone or limb length), so the same options suit a 1.6 m human and a
 * 79-unit fox.
 */
export interface CharacterOptions extends SpringOptions, MotionOptions {
  // frequency, dampingRatio, integrator, fixedStep, maxSubSteps, sleepEnergy:
  // the springs' options (SpringOptions), the same for every lattice (unless
  // latticeDynamics or the rig's lattices[].dynamics say otherwise). The
  // springs' lengthScale is the lattice's bone length: they sleep when their
  // energy falls below sleepEnergy · (bone length)².
  // gravity, wind, ..., colliders: MotionOptions (motion.ts), checked there (not in the schema table).
  /** Largest stretch of an elastic segment, ratio of its rest length (>= 1). */
  maxStretch: number;
  /** Squash and stretch: thin a stretched segment so its volume is kept. */
  volumePreservation: boolean;
  /** Cross-section scales by stretch^volumeExponent (-0.5 preserves volume), in [-1, 0]. */
  volumeExponent: number;
  /** Lattice degree per axis (axis 0 along the bone); null keeps the rig's. */
  degree: Degree3 | null;
  /** Vertex selection: the rig's, by skin weights, or by vertex lists (the rig's lists, else a hard 0/1 list from weights >= 0.5). */
  selection: 'rig' | 'weights' | 'list';
  /** How fast the IK target travels from the hand to the goal, 1/s (exponential approach). */
  reachSpeed: number;
  /**
   * Layering of the reach on the animation: each limb's IK weight fades from
   * 0 to 1 over `reachFadeIn` seconds after a reach starts, and back to 0 over
   * `reachFadeOut` after a release (the arm goes back to the clip, or to the
   * rest pose when nothing plays, while the lattice springs back). 0 = a cut.
   */
  reachFadeIn: number;
  reachFadeOut: number;
  /** Shape of the fade: 'linear', or 'smoothstep' (3u² - 2u³: no kink at either end). */
  reachEasing: 'linear' | 'smoothstep';
  /** Cross-fade between the previous and the next clip when `play()` gives none, seconds. */
  crossFade: number;
  /** Playback speed of clips when `play()` gives none (1 = authored speed; negative plays backwards). */
  clipSpeed: number;
  /** CCD iterations per solve and tolerance (ratio of the limb's rest reach). */
  ikIterations: number;
  ikTolerance: number;
  /** Start each frame's CCD from the rest pose (frame-rate independent) rather than the last pose. */
  ikFromRest: boolean;
  /** A limb has 'reached' when its hand is this close to the goal (ratio of its rest reach). */
  reachedTolerance: number;
  /** Secondary motion of jiggle lattices: fraction of the bone's acceleration they feel (0..1). */
  inertia: number;
  /**
   * Deform tolerance of the CPU deform step, ratio of the model height
   * (`modelHeight`; 1e-5: 18 um on a 1.8 m character): a lattice's FFD (and
   * the re-skinning of its vertices) is skipped while each of its control
   * points is within this distance, in world space, of where it was at the
   * lattice's last FFD, less the share a translation of its relative matrices
   * since then uses (the hierarchy offsets its control points give its
   * children: src/core/deformer/offset-bound.ts), and nothing else of it
   * changed; every output position is then within this distance of the exact
   * deform (the GPU path and the 'world' path are exact). 0: exactly the
   * deform of this frame's control points. See src/core/deformer/deform.ts.
   */
  deformTolerance: number;
  /**
   * Compute skinning and lattices on the CPU into `positions`/`normals`
   * (default). False when a GPU view (src/three/gpu) deforms the mesh in its
   * vertex shader from the skeleton and the lattices: update() then still runs
   * targets, IK, springs, offsets and the skeleton, but leaves the output arrays
   * as they are (stale) and `outputVersion` unchanged.
   */
  cpuDeform: boolean;
  /** Time scale (slow motion < 1). */
  timeScale: number;
  /**
   * CPU kernels of skinning and the lattices: 'wasm' (WebAssembly SIMD,
   * float32 arithmetic, where the engine has it; else the JS kernels) or 'js'
   * (float64 arithmetic). See src/core/wasm.
   */
  kernel: KernelChoice;
}

// The table of these options (type, default, range, unit, doc) is the schema's
// (src/core/options/character.ts): the defaults, the checks, the CLI flags, the
// panel and the docs table come from it. A key missing there is a compile error.
// The motion options (gravity, wind, colliders, per-lattice dynamics: arrays and
// records the table has no type for) are MOTION_DEFAULTS and checkMotionOptions (motion.ts).
true satisfies SameKeys<typeof CHARACTER_OPTIONS, Omit<CharacterOptions, keyof MotionOptions>>;

export const CHARACTER_DEFAULTS: Readonly<CharacterOptions> = Object.freeze({ ...defaultsOf<Omit<CharacterOptions, keyof MotionOptions>>(CHARACTER_OPTIONS), ...MOTION_DEFAULTS }) as Readonly<CharacterOptions>;
