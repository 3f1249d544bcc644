/**
 * The reach / hold / release / settle scenario, headless: the target is set at
 * time 0 and held for `hold` seconds, then released; the run lasts `duration`
 * seconds in all, at `fps` frames per second. Shared by `elastic-ffd simulate`,
 * `elastic-ffd bake` and the web app's download button, so they all play the
 * same motion. With `clip`, the reach is layered on that clip of the model,
 * played from `clipTime` (looping) for the whole run.
 */
import { ElasticFFDError } from '../errors.ts';
import { vec3 } from '../math/index.ts';
import type { Character } from './character.ts';
import { SCENARIO_OPTIONS } from '../options/scenario.ts';
import { checkOptions, defaultsOf, type SameKeys } from '../options/schema.ts';
import { chooseLimb } from './reaching.ts';

export interface ScenarioOptions {
  /** Limb name or index; null lets `chooseLimb` pick (reaching.ts: arms by default, a leg near the floor, the neck at face height). */
  limb: string | number | null;
  /** World-space target (with a carry `path`: where the object is picked up, the path's first point). */
  target: [number, number, number];
  /**
   * Grab and carry: once the hand has reached the target, the object moves
   * along these timed points (seconds from the start, world space; linear in
   * between, held at the last) and the hand carries it until release. Absent:
   * the target stays where it is.
   */
  path?: CarryPoint[];
  /** Seconds the target is held before release. */
  hold: number;
  /** Seconds in all. */
  duration: number;
  /** Frames per second of the run (the springs sub-step at their own fixed step). */
  fps: number;
  /** Most frames (round(duration x fps)) a run may ask for; the CLI's --max-frames (absent: SCENARIO_MAX_FRAMES, the schema's default). */
  maxFrames?: number;
  /** Clip (name or index in the model's clips) the reach is layered on; null: none (the rest pose). */
  clip?: string | number | null;
  /** Clip time at frame 0, seconds. */
  clipTime?: number;
}

/**
 * Default cap on round(duration x fps): 36,000 frames, ten minutes at 60 fps.
 * The run keeps every frame (trace, plot, bake keys), so the work and memory
 * grow with it; a mistyped --duration or --fps is refused at once instead of
 * running for hours.
 */
export const SCENARIO_MAX_FRAMES: number = SCENARIO_OPTIONS.maxFrames.default;

/** Largest |coordinate| of a target, model units (as glTF data: squared distances stay finite in float32). */
export const SCENARIO_MAX_COORDINATE = 1e9;
export interface CarryPoint {
  time: number;
  target: [number, number, number];
}

/** Most points a carry path may have. */
export const MAX_CARRY_POINTS = 10_000;

true satisfies SameKeys<typeof SCENARIO_OPTIONS, Omit<ScenarioOptions, 'path'>>;
/** From the options schema (src/core/options/scenario.ts); the target has no default. */
export const SCENARIO_DEFAULTS: Readonly<Omit<ScenarioOptions, 'target'>> = (() => {
  const { target: _none, ...rest } = defaultsOf<Omit<ScenarioOptions, 'path'>>(SCENARIO_OPTIONS);
  return Object.freeze(rest);
})();

export interface ScenarioFrame {
  time: number;
  hand: [number, number, number];
  target: [number, number, number] | null;
  /** One stretch ratio per elastic segment of the limb (measured: the springs' state). */
  stretch: number[];
  /** The stretch the IK planned this frame (the springs' target; 1 once a release has faded out, reachFadeOut; <= maxStretch). */
  planned: number;
  /** Spring energy of the limb's lattices (unit mass). */
  energy: number;
  /** Largest depth of a reaching limb's deformed vertex inside a collider, world units; 0 without colliders (issue 10). */
  penetration: number;
  distance: number;
}

export interface ScenarioSummary {
  limb: string;
  /** The hand came within `reachedTolerance` of the target while it was held. */
  reached: boolean;
  /** Closest hand-to-target distance while held, world units. */
  closest: number;
  /** Hand-to-target distance at the moment of release, world units. */
  distanceAtRelease: number;
  /** Largest measured stretch ratio of the limb's segments (the springs may swing past the plan). */
  peakStretch: number;
  /** Largest stretch the IK planned (the springs' target), never above maxStretch. */
  plannedStretch: number;
  /** The character's maxStretch option: the bound of the plan, not of the springs' swing. */
  maxStretch: number;
  /** Peak stretch above the stretch held at release (cartoon overshoot), ratio. */
  overshoot: number;
  /** Lowest stretch ratio after release (the spring-back squash; 1 when it never goes below rest, or no release in the run). */
  squash: number;
  /** How far the squash goes below rest length: max(0, 1 - squash). */
  undershoot: number;
  /**
   * With a carry path: the largest hand-to-object distance from the moment
   * the hand first reached the object until release (world units); null
   * without a path or if the hand never reached it.
   */
  carryDistance: number | null;
  /** Seconds after release until every elastic segment stays within 1% of its rest length (stretched or compressed); null if it never settles in the run. */
  settleTime: number | null;
  frames: number;
}

/** Throws ElasticFFDError naming `scenario.<field>` (the CLI maps fields to its flags: cli/options.ts). */
export function validateScenario(o: ScenarioOptions): void {
  // the carry path is checked by its own function below (a list, not a table option); maxFrames,
  // clip and clipTime may be left out (the default cap, no clip, from 0 s): checked as their defaults
  const max = o.maxFrames ?? SCENARIO_MAX_FRAMES;
  checkOptions<Omit<ScenarioOptions, 'path'>>('scenario', SCENARIO_OPTIONS, { ...o, maxFrames: max, clip: o.clip ?? null, clipTime: o.clipTime ?? 0 }, {});
  if (o.target.some((v) => Math.abs(v) > SCENARIO_MAX_COORDINATE)) {
    throw new ElasticFFDError('scenario.target', `expected coordinates within ±${SCENARIO_MAX_COORDINATE} (model units), got ${o.target.join(',')}`);
  }
  // the work cap, after the ranges: refused at once instead of running for hours
  const frames = Math.round(o.duration * o.fps);
  if (frames > max) {
    throw new ElasticFFDError('scenario.duration', `${o.duration} s at ${o.fps} fps is ${frames} frames, more than the limit of ${max} (shorten --duration, lower --fps, or raise the limit with --max-frames)`);
  }
  if (o.path !== undefined) validateCarryPath(o.path, 'scenario.path');
}

/** Checks a carry path (times ascending, >= 0, finite targets), naming the point at fault. */
export function validateCarryPath(path: unknown, where: string): asserts path is CarryPoint[] {
  if (!Array.isArray(path)) throw new ElasticFFDError(where, `expected an array of {time, target} points, got ${typeof path}`);
  if (path.length === 0) throw new ElasticFFDError(where, 'expected at least one point');
  if (path.length > MAX_CARRY_POINTS) throw new ElasticFFDError(where, `expected at most ${MAX_CARRY_POINTS} points, got ${path.length}`);
  let last = -Infinity;
  path.forEach((p: unknown, i) => {
    const at = `${where}[${i}]`;
    if (p === null || typeof p !== 'object') throw new ElasticFFDError(at, 'expected an object {time, target}');
    const { time, target } = p as { time: unknown; target: unknown };
    if (typeof time !== 'number' || !Number.isFinite(time) || time < 0) throw new ElasticFFDError(`${at}.time`, `expected seconds >= 0, got ${JSON.stringify(time)}`);
    if (time < last) throw new ElasticFFDError(`${at}.time`, `expected times in ascending order, got ${time} after ${last}`);
    last = time;
    if (!Array.isArray(target) || target.length !== 3 || target.some((v) => typeof v !== 'number' || !Number.isFinite(v) || Math.abs(v) > 1e9)) {
      throw new ElasticFFDError(`${at}.target`, `expected three finite numbers [x, y, z], got ${JSON.stringify(target)}`);
    }
  });
}

/** out = the carry path's point at time t (linear between points, clamped at both ends). */
export function carryPointAt(out: [number, number, number], path: readonly CarryPoint[], t: number): [number, number, number] {
  let k = 0;
  while (k + 1 < path.length && path[k + 1].time <= t) k++;
  const a = path[k], b = path[Math.min(k + 1, path.length - 1)];
  const span = b.time - a.time;
  const f = span > 0 ? Math.min(1, Math.max(0, (t - a.time) / span)) : 0;
  for (let i = 0; i < 3; i++) out[i] = a.target[i] + f * (b.target[i] - a.target[i]);
  return out;
}

/**
 * Runs the scenario on `character` (from its current state) and returns every
 * frame (frame 0 is the state before the first update) and a summary.
 * `onFrame` is called after each frame's update, e.g. to record the pose.
 */
export function runScenario(
  character: Character,
  options: ScenarioOptions,
  onFrame?: (frame: ScenarioFrame, index: number) => void,
): { frames: ScenarioFrame[]; summary: ScenarioSummary } {
  validateScenario(options);
  if (options.clip !== undefined && options.clip !== null) {
    // the clip's pose at clipTime is frame 0 (update(0) samples it and advances nothing)
    character.play(options.clip, { time: options.clipTime ?? 0, crossFade: 0, loop: true });
    character.update(0);
  }
  const limb = options.limb === null ? chooseLimb(character, options.target) : character.limbIndex(options.limb, 'scenario.limb');
  if (limb < 0) throw new ElasticFFDError('scenario.limb', 'the character has no limb that can reach');
  const L = character.limbs[limb];
  const dt = 1 / options.fps;
  const n = Math.round(options.duration * options.fps);
  const releaseFrame = Math.round(options.hold * options.fps);
  const frames: ScenarioFrame[] = [];
  const hand = new Float64Array(3);
  const path = options.path ?? null;
  // the object: where it stands until the hand has it, then carried along the path
  const tgt: [number, number, number] = [options.target[0], options.target[1], options.target[2]];
  let grabbed = -1; // frame the hand first reached the object, -1 before
  let carryDistance = 0;
  const tolerance = character.options.reachedTolerance * L.restReachLength;

  const record = (time: number, held: boolean): ScenarioFrame => {
    character.handPosition(hand, limb);
    let energy = 0;
    for (const li of L.elastic) energy += character.lattices[li].springs.energy();
    const f: ScenarioFrame = {
      time,
      hand: [hand[0], hand[1], hand[2]],
      target: held ? [tgt[0], tgt[1], tgt[2]] : null,
      stretch: L.elastic.map((li) => character.lattices[li].currentStretch()),
      planned: L.stretchTarget,
      energy,
      distance: vec3.distance(hand, tgt),
      penetration: character.penetration,
    };
    frames.push(f);
    return f;
  };

  if (releaseFrame > 0) character.reach(limb, tgt);
  const f0 = record(0, releaseFrame > 0);
  onFrame?.(f0, 0);
  for (let i = 1; i <= n; i++) {
    if (i === releaseFrame + 1 || (releaseFrame === 0 && i === 1)) character.reach(limb, null);
    if (path && grabbed >= 0 && i <= releaseFrame) {
      carryPointAt(tgt, path, i * dt);
      character.moveTarget(limb, tgt);
    }
    character.update(dt);
    const f = record(i * dt, i <= releaseFrame);
    if (path && i <= releaseFrame) {
      if (grabbed < 0 && f.distance <= tolerance) grabbed = i;
      if (grabbed >= 0) carryDistance = Math.max(carryDistance, f.distance);
    }
    onFrame?.(f, i);
  }

  // summary
  let closest = Infinity, peak = 1, atRelease = NaN, stretchAtRelease = 1, planned = 1, squash = 1;
  for (let i = 0; i < frames.length; i++) {
    const f = frames[i];
    const s = Math.max(1, ...f.stretch);
    if (s > peak) peak = s;
    if (f.planned > planned) planned = f.planned;
    if (i > releaseFrame) squash = Math.min(squash, ...f.stretch);
    if (i <= releaseFrame) closest = Math.min(closest, f.distance);
    if (i === Math.min(releaseFrame, frames.length - 1)) { atRelease = f.distance; stretchAtRelease = s; }
  }
  let settleTime: number | null = null;
  if (releaseFrame < n) {
    let last = -1;
    for (let i = releaseFrame + 1; i < frames.length; i++) {
      // stretched or compressed (the spring-back undershoots below rest length)
      let dev = 0;
      for (const s of frames[i].stretch) dev = Math.max(dev, Math.abs(s - 1));
      if (dev > 0.01) last = i;
    }
    if (last < frames.length - 1) settleTime = Math.max(0, ((last < 0 ? releaseFrame : last) + 1 - releaseFrame) * dt);
  }
  return {
    frames,
    summary: {
      limb: L.name,
      reached: closest <= tolerance,
      closest: closest === Infinity ? NaN : closest,
      distanceAtRelease: atRelease,
      peakStretch: peak,
      plannedStretch: planned,
      maxStretch: character.options.maxStretch,
      overshoot: Math.max(0, peak - stretchAtRelease),
      squash,
      undershoot: Math.max(0, 1 - squash),
      carryDistance: path && grabbed >= 0 ? carryDistance : null,
      settleTime,
      frames: frames.length,
    },
  };
}
