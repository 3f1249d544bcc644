/**
 * Cyclic Coordinate Descent (Wang & Chen 1991) over one chain of a Skeleton,
 * with hinge and cone joint limits and a per-joint weight (stiffness).
 *
 * Design note
 * - Each iteration visits the chain's joints from the effector end to the
 *   root. At joint j it rotates the joint so that the line joint->effector
 *   points at the target, then clamps the joint to its limit. The two vectors
 *   are taken in the joint's parent space (through the inverse of the parent's
 *   world matrix), where the local rotation acts: aligning them there aligns
 *   them in world space too, even under non-uniform scale above the joint, and
 *   the result is written straight into `localRotations` without converting a
 *   world rotation back. Offsets (Skeleton.offsets, the stretch of an elastic
 *   bone) are part of the joint positions, so a stretched chain is solved as
 *   the longer chain it is.
 * - Limits are relative to the rest rotation: R = R_rest * D, with D in the
 *   joint's rest local frame. A hinge solves the step as a rotation about its
 *   axis only (vectors projected onto the plane of rotation, angle by atan2),
 *   then clamps the hinge angle; it never leaves the hinge. A cone splits D
 *   into swing (about an axis perpendicular to the cone axis) and twist (about
 *   it), clamps the swing angle and, if given, the twist. Each step ends on a
 *   rotation that satisfies the limit, so no iteration count can violate it.
 * - The weight scales the step's angle (slerp from identity): 1 turns the
 *   joint all the way each iteration, 0 locks it.
 * - A sweep reads no world matrix below the chain's root and inverts none:
 *   a step at joint k needs the effector and the target in k's parent space,
 *   and within a sweep (effector -> root) no joint above k has turned yet.
 *   So the sweep first takes the target down the path, from the root joint's
 *   parent space (its world matrix is constant during a solve; one inverse
 *   per solve) through the inverse local matrices S^-1 R^T (p - t) of the
 *   path bones (carryDown), keeping it per joint; then it takes the effector
 *   up from its bone through the local matrices (carryUp), each step moving
 *   it with its turn (moveEffector: in the parent's space the effector is
 *   J + R S x, so a turn R0 -> R1 moves it to J + R1 R0^-1 (E - J)). The
 *   residual is the effector taken to world space through the root joint's
 *   parent matrix, and so is the one a solve starts from (the effector
 *   carried up the whole path, carryPathUp) unless that is within the
 *   tolerance: then the path's world matrices are updated and the effector
 *   read from them, as before, so the residual reported for a solve that
 *   runs no sweep is theirs. Otherwise the path's world matrices are
 *   recomputed once per solve, at the end (solveCCD leaves them to its
 *   subtree update, solveCCDPath with pathWorld false to its caller), and
 *   before the straight-chain check below, which reads them. A bone with a
 *   zero scale stops the target's way down: the joints below it are not
 *   turned (their parent's world matrix is singular), as before.
 *   Before (to dbe9c7d) each step inverted its parent's world matrix and the
 *   path below the turned joint was recomputed after it: 21 bone matrices
 *   and 6 inverses a sweep of the built-in's 6-joint arm, now 0 and 0 (5
 *   carryDown and 6 carryUp, each a quaternion-to-rotation and a point;
 *   counted with a /tmp copy of this file, 1 and 12 sweeps). The
 *   carried points equal the matrices' up to rounding: a test checks the
 *   solver against plain CCD rebuilding the matrices after every step (within
 *   1e-12 in the quaternions; three planted bugs failed). Over 3000 random
 *   5-bone chains (hinges, cones with twist limits, weights, scales; 4
 *   solves each, a /tmp probe) the rotations and world matrices differ from
 *   dbe9c7d's by at most 1.2e-12; with offsets and every other chain
 *   skipping a bone, by at most 2.7e-10 but in 2 chains (2e-8 and 4e-3)
 *   whose solves are that sensitive in dbe9c7d itself: nudging the target by
 *   1e-15 moves its result by 1e-10 at most and in those two by 2e-8 and
 *   2e-2. Paper
 *   workload, 3000 frames: the planned stretch moved by at most 6e-15, the
 *   hand by 1e-15 m, the vertices by at most 2e-9; the golden hashes of
 *   test/core/character/motion.test.ts did not change. (Caching the path
 *   bones' local matrices between steps had measured 6% slower then.)
 * - The cone clamp (clampCone) and the cone step's quaternion products are
 *   written out in locals, the same arithmetic term for term as the
 *   quat.multiply / qnormalize calls they replace (the same bits over the
 *   3000 random chains): with the calls and their scratch arrays the clamp
 *   was a quarter of a solve (a throwaway probe that skipped it). The cone
 *   axes and sin/cos of half maxAngle are computed once per solve
 *   (prepareJoints), and the swing test is sv cos(m/2) > w sin(m/2) instead
 *   of 2 atan2(sv, w) > m (it can differ only where the swing is within
 *   rounding of the limit, where both branches give the same rotation to
 *   rounding). The same for the hinge step (its axis in parent space once
 *   per solve, its products in locals: the same bits) measured no gain in
 *   ik-ab (1.01x, one hinge in six joints) and was left out then (session 6
 *   did it, below).
 * - Session 6 (issue 14: halve the IK's share of the paper workload; its
 *   counts: 5 solves a frame, the plan's 12 sweeps, ~2 + 2 + 0.2 in the
 *   refinements, ~3.6 in correct(), 0 to 9 there, 6 steps a sweep, 118 a
 *   frame; the cone clamp acted in 1 of ~99 cone steps, the hand's):
 *   . the cone step tests the swing first, |D.xyz|^2 - (D.xyz . c)^2 <=
 *     sin^2(maxAngle / 2) (that is sin^2(swing / 2) for a unit D = swing *
 *     twist), written out in the sweep; inside the cone (no twist limit) R1
 *     = q R0 stays as it is instead of being split and put together again
 *     (the same rotation up to rounding), and the effector moves by q
 *     (R1 R0^-1 is q) instead of moveEffector's two rotations;
 *   . q from e = E - J and t = T - J without normalising them: (e x t, |e||t|
 *     + e . t) normalised, one sqrt of |e|^2 |t|^2 instead of two and six
 *     divisions; a weight < 1 takes q = (n sin(w a/2), cos(w a/2)) with a =
 *     atan2(|e x t|, e . t) (one atan2, sin, cos instead of slerpFromIdentity's
 *     acos and three sines), and a weight 2^-m (the Character's shared joints
 *     have 1/4) halves the unnormalised turn m times, (c, cw) -> (c, cw +
 *     |(c, cw)|), no trigonometry;
 *   . the hinge step from a table made once per solve (prepareJoints): the
 *     axis in the parent's space and u = (ew a - a x e, -e . a) for the rest
 *     rotation E = (e, ew), so the current twist is 2 atan2(u . R0, E . R0)
 *     and the new rotation E (a s, c) = s u + c E, in locals;
 *   . carryDown, carryUp and the cone step written out in the sweep's loop,
 *     the hinge step in one function in locals: as calls they were not
 *     inlined (V8's --trace-turbo-inlining: over its bytecode limit);
 *   . prepare: the path and joint tables kept while the skeleton, the joints
 *     and the limits (objects, kinds, axes, maxAngle) are those of the last
 *     solve (the planner solves the same chain 4 times a frame); the start
 *     of a solve carries the effector instead of recomputing the path's
 *     world matrices (above); the planner's solveCCDPath calls pass
 *     pathWorld false (its subtree update follows: 24 bone matrices a frame).
 *   Tried and dropped: E <- J + t |e| / |t| for a whole unclamped turn
 *   instead of rotating by q (1.01, 0.99, 1.01 in the one-solve probe
 *   below); carryDown's rotation matrices kept for the way up (9 floats a
 *   bone in a typed array: 1.02-1.03x slower); the step's scratch arrays
 *   as locals of the function (0.99x). Allocation: reading a cone's
 *   maxAngle after a kind check compiled to a load over the hinge's map
 *   too (undefined there) and boxed the number, 80 B a solve; prepare reads
 *   it in a loop over the cones alone (test/core/character/allocation.test.ts
 *   found it). Results: the same up to rounding: over 3000 random 5-bone
 *   chains (hinges with rest rotations off their axes, cones with and
 *   without twist limits, weights 1, 1/2, 1/4, 0.3, 0.8, scales, offsets,
 *   skipped bones; 4 solves each; a /tmp probe against b35c6d5's src) the
 *   rotations differ by at most 2.8e-13, the world matrices by 7e-13; on
 *   the paper workload (ik-ab, 6,000 frames) the vertices by at most
 *   1.2e-7, the hand's distance to the IK target is the same (mean
 *   1.12e-3, max 1.38e-3 m), and the motion golden hashes did not change.
 *   Measured (AMD EPYC, 2 shared cores, load ~5-6, CPU time; against
 *   b35c6d5's src, `node --import tsx scripts/ik-ab.mjs <old src> src
 *   6000`, both orders): the IK 0.0483 -> 0.0269 and 0.0503 -> 0.0296 ms a
 *   frame (0.56x, 0.59x; ik-ab's process.cpuUsage around each planner call
 *   puts ~2.4 us a frame into both), the whole update 0.91x and 0.83x
 *   there; `scripts/world-ab.ts paper` both orders 0.95x (median of blocks
 *   0.93) and 0.88x (0.89). One plan solve (12 sweeps from the frame's
 *   start pose, a /tmp probe running solveCCDPath alone, both trees in one
 *   process, both orders): 18.5 -> 9.6 us (0.52x, 0.50x). CPU profile of
 *   `scripts/workload-probe.ts paper` (summ.py): the self time in ccd.ts
 *   15.4% of the update (the session's baseline) -> 8.7% and 8.9% (two
 *   profiles). After the merge with main at 14efaa2, against its src (load
 *   ~5): ik-ab the IK 0.0466 -> 0.0256 and 0.0480 -> 0.0280 ms (0.55x,
 *   0.58x), the whole update 0.89x and 0.91x; world-ab 0.90x and 0.92x
 *   (medians of blocks 0.90 and 0.90), 0 output floats differing.
 * - Measured (`node --import tsx scripts/ik-ab.mjs <dbe9c7d src> src 6000`,
 *   one process, interleaved, CPU time, AMD EPYC 2 shared cores, load ~6):
 *   the IK's cost (LimbPlanner run + correct) 0.80x with the carried
 *   effector alone, 0.77x with the target carried too, 0.65x with the
 *   clamp in locals, 0.63-0.64x with the world-free sweep (two runs, load
 *   ~11); the whole update 0.91-0.92x. On main at 27c07a8 against its own
 *   src (the same command): the IK 0.58-0.60x, the whole update 0.91x.
 *   Sweeps a frame are unchanged (19.8: the plan's 12 + 4.2 in the
 *   refinements, 3.6 in correct(); a /tmp probe counting descend's sweeps).
 *   One solve alone (a /tmp probe: the built-in's 6-joint arm from its pose
 *   at rest, 12 sweeps toward a target beyond its reach, separate processes
 *   alternated, load ~5): 23.5-24.3 us against 42.7-44.0 at dbe9c7d.
 * - A stagnation stop (end the sweeps when one improves the residual by less
 *   than a threshold) was measured and left out: on the paper workload the
 *   plan's first solve still removes ~10% of its residual a sweep at sweep 12
 *   (the limb straightening toward an unreachable target converges linearly,
 *   it does not stall), so a threshold tied to the tolerance stops no sweep
 *   (0 of 19.9 a frame), and one at the solve's own tolerance stops only
 *   correct()'s (2.1 a frame) by leaving the hand farther from the target.
 * - Nothing reads skin matrices during the solve; the whole subtree of the chain's root is
 *   updated once at the end (its skin matrices too unless the caller defers
 *   them; `solveCCDPath` leaves that to a caller that solves the chain again
 *   right after, as the Character's planner does per stretch refinement). The
 *   per-bone calls before this skinned every path bone: ~700 skin
 *   matrices a frame for the built-in's 19 bones (see skeleton.ts for what it
 *   saved, measured).
 * - A straight chain pointing through a target nearer than its tip (a rest
 *   pose in line with the target) is a fixed point of plain CCD: every joint
 *   already points at the target. When a sweep makes no progress in that
 *   state, each joint below the root is bent once by UNBEND_ANGLE (a hinge the
 *   way its range allows) and the descent goes on from there.
 * - Convergence, measured on a 1 / 0.8 / 0.2 arm from its straight rest pose
 *   toward 200 random reachable targets (tolerance 1e-5 of the reach): median
 *   11 iterations, 95th percentile ~130; targets within ~2% of full extension
 *   converge linearly and slowly (up to ~1200 iterations), the known weakness
 *   of CCD. solveCCD starts from whatever pose the skeleton holds. The
 *   Character restarts each frame from the rest pose by default (ikFromRest:
 *   the pose is then a function of the target, frame-rate independent) and
 *   runs CCD_DEFAULTS.iterations = 12, about the median above: the elastic
 *   limb covers the residual. With ikFromRest false it starts from the last
 *   frame's pose (a warm start).
 * - Degenerate cases never make NaN: a target or effector on a joint skips
 *   that joint's step; a target straight behind (opposite vectors) gives a
 *   half turn about a fixed perpendicular axis (deterministic).
 * - Cost, measured with a throwaway probe (Node 20, ESM, on the 2 shared
 *   cores under a load average of ~7, so an upper bound): a 3-joint arm with
 *   cone/hinge limits and a 20-bone hand below it, 16 iterations (an
 *   unreachable target, so all of them run): ~21 µs per solve (16 was the
 *   default then; 12 now; before the sweeps above). No object or
 *   array is allocated; V8 still boxes some float arguments and results of
 *   non-inlined calls (~30 bytes per solve, measured with heapUsed).
 */
import { CCD_OPTIONS } from '../options/ccd.ts';
import { checkOption, defaultsOf, type SameKeys } from '../options/schema.ts';
import { ElasticFFDError } from '../errors.ts';
import { mat4, quat, vec3 } from '../math/index.ts';
import type { Quat, Vec3 } from '../math/index.ts';
import type { Skeleton } from '../skeleton/skeleton.ts';

export type JointLimit =
  | {
      kind: 'hinge';
      /** Hinge axis in the joint's rest local frame (normalised by createChain). */
      axis: [number, number, number];
      /** Radians, relative to the rest rotation, -pi <= min <= max <= pi. A range of 2 pi is a free hinge. */
      min: number;
      max: number;
    }
  | {
      kind: 'cone';
      /** Cone axis in the joint's rest local frame; default: the bone direction (rest scale * local tail). */
      axis?: [number, number, number];
      /** Radians, 0..pi: largest swing of the axis away from its rest direction. */
      maxAngle: number;
      /** Radians, 0..pi: largest twist about the axis; unlimited when absent. */
      maxTwist?: number;
    };

export interface CCDChain {
  /** Bone indices root..effector; each an ancestor of the next (not necessarily its parent). */
  joints: Int32Array;
  /** The effector point, 3, in the effector bone's local space (model units). */
  effectorOffset: Float64Array;
  /** Per joint, or null for a free ball joint. */
  limits: (JointLimit | null)[];
  /** Per joint, 0..1: fraction of the ideal rotation applied per iteration (stiffness); 0 locks the joint. */
  weights: Float64Array;
}

export interface CCDOptions {
  /** Most iterations (sweeps effector -> root) per solve. */
  iterations: number;
  /** Stop when the effector is this close to the target (model units). */
  tolerance: number;
}
true satisfies SameKeys<typeof CCD_OPTIONS, CCDOptions>;
/** From the options schema (src/core/options/ccd.ts); the Character's ikIterations default is the same. */
export const CCD_DEFAULTS: CCDOptions = defaultsOf<CCDOptions>(CCD_OPTIONS);

export interface CCDResult {
  /** Distance effector -> target after the solve (model units): what an elastic limb has to cover by stretching. */
  residual: number;
  /** Iterations run. */
  iterations: number;
  /** residual <= tolerance. */
  reached: boolean;
}

export interface CreateChainOptions {
  /** Effector point in the effector bone's local space; default: the middle of the effector bone (its joint if it has no tail). */
  effectorOffset?: ArrayLike<number>;
  /** Per joint (same order as the names), or by bone name; missing = free. */
  limits?: (JointLimit | null | undefined)[] | Record<string, JointLimit | null | undefined>;
  /** Per joint (same order as the names), or by bone name; missing = 1. */
  weights?: ArrayLike<number> | Record<string, number>;
}

const EPS = 1e-12;

// Lengths are written out as Math.sqrt of the sum: Math.hypot is several times slower in V8 and
// is never inlined (its arguments and result are boxed, 16 B each), and a helper such as
// len3(x, y, z) boxes them too wherever the inliner's budget has run out (it had, in the step:
// ~7 kB a frame; test/core/character/allocation.test.ts).
/** Normalises q in place; a zero quaternion becomes the identity. */
function qnormalize(q: Quat): Quat {
  const l = Math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  if (!(l > 0)) { q[0] = 0; q[1] = 0; q[2] = 0; q[3] = 1; return q; }
  const k = 1 / l;
  q[0] *= k; q[1] *= k; q[2] *= k; q[3] *= k;
  return q;
}

function tuple(where: string, a: unknown): [number, number, number] {
  const v = a as ArrayLike<number> | undefined;
  if (!v || v.length !== 3 || !Number.isFinite(v[0]) || !Number.isFinite(v[1]) || !Number.isFinite(v[2])) {
    throw new ElasticFFDError(where, `expected 3 finite numbers, got ${v ? Array.from(v as ArrayLike<number>).join(', ') : v}`);
  }
  const l = Math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  if (!(l > EPS)) throw new ElasticFFDError(where, 'expected a non-zero axis');
  return [v[0] / l, v[1] / l, v[2] / l];
}

/** The default cone axis of a bone: its rest direction in the rest local frame (rest scale * local tail), unit. */
function defaultConeAxis(out: Vec3, skeleton: Skeleton, bone: number): Vec3 {
  skeleton.localTail(out, bone);
  const s = skeleton.restScales, o = 3 * bone;
  const x = out[0] * s[o], y = out[1] * s[o + 1], z = out[2] * s[o + 2];
  const l = Math.sqrt(x * x + y * y + z * z);
  if (!(l > EPS)) throw new ElasticFFDError(`${skeleton.where} bone ${bone} "${skeleton.names[bone]}"`, 'the bone direction vanishes under its rest scale');
  out[0] = x / l; out[1] = y / l; out[2] = z / l;
  return out;
}

/**
 * Checks a chain against a skeleton; throws ElasticFFDError naming the field
 * and joint at fault. createChain calls it; call it yourself for a chain you
 * built by hand.
 */
export function validateChain(skeleton: Skeleton, chain: CCDChain, where = 'chain'): void {
  const J = chain.joints;
  if (!(J instanceof Int32Array) || J.length === 0) throw new ElasticFFDError(`${where}.joints`, 'expected an Int32Array of at least one bone index');
  const n = J.length;
  for (let k = 0; k < n; k++) {
    if (!(J[k] >= 0 && J[k] < skeleton.count)) throw new ElasticFFDError(`${where}.joints[${k}]`, `expected a bone index 0..${skeleton.count - 1}, got ${J[k]}`);
  }
  for (let k = 1; k < n; k++) {
    let b = skeleton.parents[J[k]];
    while (b >= 0 && b !== J[k - 1]) b = skeleton.parents[b];
    if (b !== J[k - 1]) {
      throw new ElasticFFDError(`${where}.joints[${k}]`, `bone "${skeleton.names[J[k - 1]]}" (joints[${k - 1}]) is not an ancestor of bone "${skeleton.names[J[k]]}": a chain runs from the root to the effector, each joint an ancestor of the next`);
    }
  }
  const e = chain.effectorOffset;
  if (!e || e.length !== 3 || !Number.isFinite(e[0]) || !Number.isFinite(e[1]) || !Number.isFinite(e[2])) {
    throw new ElasticFFDError(`${where}.effectorOffset`, 'expected 3 finite numbers (effector bone space)');
  }
  if (!chain.weights || chain.weights.length !== n) throw new ElasticFFDError(`${where}.weights`, `expected ${n} weights (one per joint), got ${chain.weights?.length}`);
  for (let k = 0; k < n; k++) {
    const w = chain.weights[k];
    if (!(w >= 0 && w <= 1)) throw new ElasticFFDError(`${where}.weights[${k}]`, `joint "${skeleton.names[J[k]]}": expected a weight in 0..1, got ${w}`);
  }
  if (!Array.isArray(chain.limits) || chain.limits.length !== n) throw new ElasticFFDError(`${where}.limits`, `expected ${n} limits (one per joint, null for none), got ${chain.limits?.length}`);
  const scratch = new Float64Array(3);
  for (let k = 0; k < n; k++) {
    const L = chain.limits[k];
    const at = `${where}.limits[${k}]`;
    const bone = `joint "${skeleton.names[J[k]]}"`;
    if (L === null || L === undefined) continue;
    const angle = (field: string, v: unknown, lo: number): number => {
      if (typeof v !== 'number' || !(v >= lo - 1e-12 && v <= Math.PI + 1e-12)) {
        throw new ElasticFFDError(`${at}.${field}`, `${bone}: expected radians in ${lo === 0 ? '0' : '-pi'}..pi, got ${v}`);
      }
      return v;
    };
    if (L.kind === 'hinge') {
      tuple(`${at}.axis`, L.axis);
      const min = angle('min', L.min, -Math.PI), max = angle('max', L.max, -Math.PI);
      if (!(min <= max)) throw new ElasticFFDError(`${at}`, `${bone}: expected min <= max, got min ${min}, max ${max}`);
    } else if (L.kind === 'cone') {
      if (L.axis !== undefined) tuple(`${at}.axis`, L.axis);
      else {
        try { defaultConeAxis(scratch, skeleton, J[k]); } catch (err) {
          throw new ElasticFFDError(`${at}.axis`, `${bone}: a cone limit without an axis uses the bone direction, but ${(err as Error).message}`);
        }
      }
      angle('maxAngle', L.maxAngle, 0);
      if (L.maxTwist !== undefined) angle('maxTwist', L.maxTwist, 0);
    } else {
      throw new ElasticFFDError(`${at}.kind`, `${bone}: expected "hinge" or "cone", got ${JSON.stringify((L as { kind: unknown }).kind)}`);
    }
  }
}

/**
 * Builds a chain from bone names (root..effector), validating the ancestry,
 * the limits and the weights. Limits are copied with unit axes, and a cone
 * without an axis gets the bone direction.
 */
export function createChain(skeleton: Skeleton, jointNames: string[], options: CreateChainOptions = {}, where = 'chain'): CCDChain {
  if (!Array.isArray(jointNames) || jointNames.length === 0) throw new ElasticFFDError(`${where}.joints`, 'expected at least one bone name (root..effector)');
  const n = jointNames.length;
  const joints = new Int32Array(n);
  for (let k = 0; k < n; k++) joints[k] = skeleton.requireBone(jointNames[k], `${where}.joints[${k}]`);

  const byName = <T>(field: string, given: ArrayLike<T> | Record<string, T> | undefined, fallback: T): T[] => {
    const out: T[] = new Array(n).fill(fallback);
    if (given === undefined) return out;
    if (Array.isArray(given) || Symbol.iterator in (given as object)) { // an array or typed array; a by-name record is a plain object
      const a = given as ArrayLike<T>;
      if (a.length !== n) throw new ElasticFFDError(`${where}.${field}`, `expected ${n} entries (one per joint), got ${a.length}`);
      for (let k = 0; k < n; k++) if (a[k] !== undefined && a[k] !== null) out[k] = a[k];
      return out;
    }
    for (const [name, v] of Object.entries(given as Record<string, T>)) {
      const k = jointNames.indexOf(name);
      if (k < 0) throw new ElasticFFDError(`${where}.${field}.${name}`, `"${name}" is not a joint of this chain (${jointNames.join(', ')})`);
      if (v !== undefined && v !== null) out[k] = v;
    }
    return out;
  };

  const weights = Float64Array.from(byName<number>('weights', options.weights, 1));
  const rawLimits = byName<JointLimit | null>('limits', options.limits as (JointLimit | null)[] | Record<string, JointLimit | null> | undefined, null);

  let effectorOffset: Float64Array;
  if (options.effectorOffset !== undefined) {
    const e = options.effectorOffset;
    if (e.length !== 3) throw new ElasticFFDError(`${where}.effectorOffset`, `expected 3 numbers, got ${e.length}`);
    effectorOffset = Float64Array.from(e);
  } else {
    effectorOffset = new Float64Array(3);
    const eff = joints[n - 1];
    if (skeleton.hasTail(eff)) {
      try { skeleton.localTail(effectorOffset, eff); } catch { effectorOffset.fill(0); }
      for (let c = 0; c < 3; c++) effectorOffset[c] *= 0.5;
    }
  }
  const chain: CCDChain = { joints, effectorOffset, limits: rawLimits, weights };
  validateChain(skeleton, chain, where);

  // copies with unit axes (validated above)
  chain.limits = rawLimits.map((L, k): JointLimit | null => {
    if (!L) return null;
    if (L.kind === 'hinge') return { kind: 'hinge', axis: tuple('', L.axis), min: L.min, max: L.max };
    const axis = L.axis !== undefined ? tuple('', L.axis) : (Array.from(defaultConeAxis(new Float64Array(3), skeleton, joints[k])) as [number, number, number]);
    const c: JointLimit = { kind: 'cone', axis, maxAngle: L.maxAngle };
    if (L.maxTwist !== undefined) c.maxTwist = L.maxTwist;
    return c;
  });
  return chain;
}

/** World position of the chain's effector point (as of the skeleton's last updateWorld). */
export function effectorPosition(out: Vec3, skeleton: Skeleton, chain: CCDChain): Vec3 {
  const e = chain.joints[chain.joints.length - 1];
  const m = skeleton.world, o = 16 * e, p = chain.effectorOffset;
  const x = p[0], y = p[1], z = p[2];
  out[0] = m[o] * x + m[o + 4] * y + m[o + 8] * z + m[o + 12];
  out[1] = m[o + 1] * x + m[o + 5] * y + m[o + 9] * z + m[o + 13];
  out[2] = m[o + 2] * x + m[o + 6] * y + m[o + 10] * z + m[o + 14];
  return out;
}

// ---- module-level scratch (the solver is synchronous and not re-entrant) ----
let pathBuf = new Int32Array(64);   // bones joints[0] .. effector, in depth-first (parent before child) order
let posBuf = new Int32Array(16);    // posBuf[k] = index in pathBuf of chain joint k
// (iterations, tolerance) pairs already checked, round-robin: a caller such as the Character's
// planner alternates a few (per limb, planning and correction); checking each solve passes the
// float to checkOption, which V8 boxes (16 B a solve) where it does not inline it
const CHECKED = 16;
const checkedOptions = new Float64Array(2 * CHECKED).fill(NaN);
let checkedNext = 0;
const sP = new Float64Array(16), sInv = new Float64Array(16);
const sE = new Float64Array(3), sT = new Float64Array(3);
const sAxis = new Float64Array(3), sHp = new Float64Array(3), sC = new Float64Array(3);
// sR0: a joint's rotation before its step (moveEffector)
const sR0 = new Float64Array(4);
// the solve's joint table (prepareJoints): per chain joint with a cone limit, its unit axis (3) and sin, cos of half its maxAngle (2)
let jAxis = new Float64Array(48), jHalf = new Float64Array(32);
// per chain joint with a hinge limit, 16: its axis in the parent's space (3, and a pad), u (4), a pad (4), E (4) (prepareJoints)
let jHinge = new Float64Array(256);
// the inverse of the world matrix above chain joint 0 (constant during a solve), and the target in
// each chain joint's parent space, 3 per joint (descend's downward pass)
const sRootInv = new Float64Array(16);
let tBuf = new Float64Array(48);
const sR = new Float64Array(4), sRest = new Float64Array(4), sQ = new Float64Array(4), sD = new Float64Array(4);

/**
 * Fills the solve's joint table for the chain, what a step needs of each joint's limit that no
 * step changes, once per solve instead of once per step: a cone's unit axis (without one: the
 * bone direction; the same arithmetic as before, so the same bits) and the sine and cosine of
 * half its maxAngle (clampCone).
 */
function prepareJoints(skeleton: Skeleton, chain: CCDChain): void {
  const n = chain.joints.length;
  if (jAxis.length < 3 * n) { jAxis = new Float64Array(6 * n); jHalf = new Float64Array(4 * n); tBuf = new Float64Array(6 * n); jHinge = new Float64Array(32 * n); pCones = new Int32Array(2 * n); pMax = new Float64Array(2 * n); }
  pConeCount = 0;
  const rr = skeleton.restRotations;
  for (let k = 0; k < n; k++) {
    const L = chain.limits[k];
    if (L === null || L === undefined) continue;
    if (L.kind === 'hinge') {
      // the unit hinge axis a, the rest rotation E = (e, ew), a in the parent's space (E a), and one
      // 4-vector u = (ew a - a x e, -e . a) that makes both the twist of D = E^-1 R about a and
      // E * (a sin, cos) linear: D.xyz . a = u . R, D.w = E . R, E (a s, c) = s u + c E
      const h = L.axis, hl = Math.sqrt(h[0] * h[0] + h[1] * h[1] + h[2] * h[2]) || 1;
      const ax = h[0] / hl, ay = h[1] / hl, az = h[2] / hl, o4 = 4 * chain.joints[k], o = 16 * k;
      const ex = rr[o4], ey = rr[o4 + 1], ez = rr[o4 + 2], ew = rr[o4 + 3];
      const cx = ay * ez - az * ey, cy = az * ex - ax * ez, cz = ax * ey - ay * ex; // a x e
      const ea = ex * ax + ey * ay + ez * az;
      quat.set(sRest, ex, ey, ez, ew); sAxis[0] = ax; sAxis[1] = ay; sAxis[2] = az;
      quat.rotateVec3(sHp, sRest, sAxis);
      jHinge[o] = sHp[0]; jHinge[o + 1] = sHp[1]; jHinge[o + 2] = sHp[2];
      jHinge[o + 4] = ew * ax - cx; jHinge[o + 5] = ew * ay - cy; jHinge[o + 6] = ew * az - cz; jHinge[o + 7] = -ea;
      jHinge[o + 12] = ex; jHinge[o + 13] = ey; jHinge[o + 14] = ez; jHinge[o + 15] = ew;
      continue;
    }
    if (L.kind !== 'cone') continue;
    if (L.axis !== undefined) {
      const a = L.axis, al = Math.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]) || 1;
      sC[0] = a[0] / al; sC[1] = a[1] / al; sC[2] = a[2] / al;
    } else defaultConeAxis(sC, skeleton, chain.joints[k]);
    jAxis[3 * k] = sC[0]; jAxis[3 * k + 1] = sC[1]; jAxis[3 * k + 2] = sC[2];
    const m = L.maxAngle;
    jHalf[2 * k] = Math.sin(m / 2); jHalf[2 * k + 1] = Math.cos(m / 2);
    pCones[pConeCount] = k; pMax[pConeCount] = m; pConeCount++; // (prepare's cache key)
  }
}

// What the tables above were last filled for (prepare): the skeleton (its parents and rest data are
// immutable), the joints, and per joint the limit object and the fields prepareJoints read of it
let pSkeleton: Skeleton | null = null, pN = 0, pLen = 0;
let pJoints = new Int32Array(16), pAxisSet = new Uint8Array(16), pVals = new Float64Array(48);
let pCones = new Int32Array(16), pMax = new Float64Array(16), pConeCount = 0; // the cone joints and their maxAngle
const pLimits: (JointLimit | null | undefined)[] = [], pKinds: (string | null)[] = [];

/**
 * buildPath and prepareJoints, unless they were last run for the same skeleton, joints and limit
 * values: the Character's planner solves the same chain again per stretch refinement (4 solves a
 * frame, each rebuilding the same path and tables). Returns the path length.
 */
function prepare(skeleton: Skeleton, chain: CCDChain): number {
  const J = chain.joints, L = chain.limits, n = J.length;
  let same = skeleton === pSkeleton && n === pN;
  for (let k = 0; same && k < n; k++) {
    const l = L[k];
    if (J[k] !== pJoints[k] || l !== pLimits[k]) { same = false; break; }
    if (l === null || l === undefined) continue;
    if (l.kind !== pKinds[k]) { same = false; break; }
    const a = l.axis, v = 3 * k;
    if (a === undefined) { if (pAxisSet[k] !== 0) same = false; } else if (pAxisSet[k] !== 1 || a[0] !== pVals[v] || a[1] !== pVals[v + 1] || a[2] !== pVals[v + 2]) same = false;
  }
  // the cones' maxAngle in a loop of their own (the kinds are the same as above): read where the
  // kind is checked, the load also took the hinge's map, undefined there, and boxed the number
  // (80 B a solve of the built-in's arm; test/core/character/allocation.test.ts)
  for (let i = 0; same && i < pConeCount; i++) {
    const k = pCones[i];
    if ((L[k] as Extract<JointLimit, { kind: 'cone' }>).maxAngle !== pMax[i]) same = false;
  }
  if (same) return pLen;
  pSkeleton = null; // (until the tables are complete: buildPath or prepareJoints may throw)
  const len = buildPath(skeleton, J);
  prepareJoints(skeleton, chain);
  if (pJoints.length < n) { pJoints = new Int32Array(2 * n); pAxisSet = new Uint8Array(2 * n); pVals = new Float64Array(6 * n); }
  for (let k = 0; k < n; k++) {
    const l = L[k], v = 3 * k;
    pJoints[k] = J[k]; pLimits[k] = l; pKinds[k] = l ? l.kind : null; pAxisSet[k] = 0;
    if (l === null || l === undefined) continue;
    const a = l.axis;
    if (a !== undefined) { pAxisSet[k] = 1; pVals[v] = a[0]; pVals[v + 1] = a[1]; pVals[v + 2] = a[2]; }
  }
  pSkeleton = skeleton; pN = n; pLen = len;
  return len;
}

/** Fills pathBuf/posBuf; returns the path length. Throws when a joint is not an ancestor of the next. */
function buildPath(skeleton: Skeleton, joints: Int32Array): number {
  const n = joints.length;
  if (posBuf.length < n) posBuf = new Int32Array(n * 2);
  let len = 0, k = n - 1, b = joints[k];
  for (;;) {
    if (len === pathBuf.length) { const g = new Int32Array(len * 2); g.set(pathBuf); pathBuf = g; }
    pathBuf[len] = b;
    if (b === joints[k]) { posBuf[k] = len; k--; if (k < 0) break; }
    len++;
    b = skeleton.parents[b];
    if (b < 0) throw new ElasticFFDError('solveCCD: chain.joints', `bone ${joints[k]} (joints[${k}]) is not an ancestor of bone ${joints[k + 1]}; build chains with createChain`);
  }
  len++;
  // reverse into root-first order
  for (let i = 0, j = len - 1; i < j; i++, j--) { const t = pathBuf[i]; pathBuf[i] = pathBuf[j]; pathBuf[j] = t; }
  for (let q = 0; q < n; q++) posBuf[q] = len - 1 - posBuf[q];
  return len;
}

// The twist of a rotation q about a unit axis a (radians, -pi..pi) is 2 atan2(q.xyz . a, q.w)
// with q taken with q.w >= 0; written out where it is needed (a float result is boxed where the
// call is not inlined).

/**
 * Clamps the rotation in sR (chain joint k, rest rotation in sRest) into its cone limit, in place:
 * D = rest^-1 R split into twist (about the unit cone axis c, from the solve's joint table) and
 * swing = D twist^-1, the swing angle clamped to maxAngle and the twist to maxTwist when given,
 * then R = rest * swing * twist. The quaternion products are written out in locals (quat.multiply's
 * and qnormalize's arithmetic, term for term, so the same bits as the calls): with the calls and
 * their scratch arrays, this clamp was a quarter of a solve's time (a throwaway probe, /tmp).
 */
function clampCone(limit: Extract<JointLimit, { kind: 'cone' }>, k: number): boolean {
  const cx = jAxis[3 * k], cy = jAxis[3 * k + 1], cz = jAxis[3 * k + 2];
  const rx = sR[0], ry = sR[1], rz = sR[2], rw = sR[3];
  const ex = sRest[0], ey = sRest[1], ez = sRest[2], ew = sRest[3];
  // D = conj(rest) * R
  const ax = -ex, ay = -ey, az = -ez, aw = ew;
  let dx = aw * rx + ax * rw + ay * rz - az * ry;
  let dy = aw * ry - ax * rz + ay * rw + az * rx;
  let dz = aw * rz + ax * ry - ay * rx + az * rw;
  const sh = jHalf[2 * k], ch = jHalf[2 * k + 1];
  const maxTwist = limit.maxTwist;
  // Inside the cone (no twist limit): R stays as it is. For a unit D = swing * twist (swing about an
  // axis perpendicular to c), |D.xyz|^2 - (D.xyz . c)^2 = sin^2(swing / 2): the swing is within
  // maxAngle when that is at most sin^2(maxAngle / 2). The test below then says the same up to
  // rounding at the limit itself, where both give the same rotation to rounding.
  if (maxTwist === undefined) {
    const p = dx * cx + dy * cy + dz * cz;
    if (dx * dx + dy * dy + dz * dz - p * p <= sh * sh) return false;
  }
  let dw = aw * rw - ax * rx - ay * ry - az * rz;
  if (dw < 0) { dx = -dx; dy = -dy; dz = -dz; dw = -dw; }
  // twist: (c p, w) normalised (a zero one becomes the identity)
  const p = dx * cx + dy * cy + dz * cz;
  let tx = cx * p, ty = cy * p, tz = cz * p, tw = dw;
  const tl = Math.sqrt(tx * tx + ty * ty + tz * tz + tw * tw);
  if (!(tl > 0)) { tx = 0; ty = 0; tz = 0; tw = 1; } else { const q = 1 / tl; tx *= q; ty *= q; tz *= q; tw *= q; }
  // swing = D * conj(twist)
  const bx = -tx, by = -ty, bz = -tz, bw = tw;
  let sx = dw * bx + dx * bw + dy * bz - dz * by;
  let sy = dw * by - dx * bz + dy * bw + dz * bx;
  let sz = dw * bz + dx * by - dy * bx + dz * bw;
  let sw = dw * bw - dx * bx - dy * by - dz * bz;
  if (sw < 0) { sx = -sx; sy = -sy; sz = -sz; sw = -sw; }
  const sv = Math.sqrt(sx * sx + sy * sy + sz * sz);
  // the swing angle 2 atan2(sv, sw) > maxAngle, as sv cos(maxAngle/2) > sw sin(maxAngle/2) (both
  // halves in 0..pi/2, sv >= 0, sw >= 0), the sine and cosine from the solve's joint table: no atan2
  if (sv * ch > sw * sh) {
    const f = sh / sv;
    sx *= f; sy *= f; sz *= f; sw = ch;
  }
  if (maxTwist !== undefined) {
    let ts = tx * cx + ty * cy + tz * cz, tc = tw;
    if (tc < 0) { ts = -ts; tc = -tc; }
    const t = 2 * Math.atan2(ts, tc);
    if (Math.abs(t) > maxTwist) {
      const h = 0.5 * (t > 0 ? maxTwist : -maxTwist), s = Math.sin(h);
      tx = cx * s; ty = cy * s; tz = cz * s; tw = Math.cos(h);
    }
  }
  // D = swing * twist
  dx = sw * tx + sx * tw + sy * tz - sz * ty;
  dy = sw * ty - sx * tz + sy * tw + sz * tx;
  dz = sw * tz + sx * ty - sy * tx + sz * tw;
  dw = sw * tw - sx * tx - sy * ty - sz * tz;
  // R = rest * D
  sR[0] = ew * dx + ex * dw + ey * dz - ez * dy;
  sR[1] = ew * dy - ex * dz + ey * dw + ez * dx;
  sR[2] = ew * dz + ex * dy - ey * dx + ez * dw;
  sR[3] = ew * dw - ex * dx - ey * dy - ez * dz;
  return true;
}

/**
 * q = slerp(identity, q, w) for a unit quaternion q (quat.slerp with a = identity),
 * in place. Its float argument is boxed where V8 does not inline the call, so
 * the step passes the weight's index instead (chain.weights[k]).
 */
function slerpFromIdentity(q: Float64Array, weights: Float64Array, k: number): void {
  const t = weights[k];
  let x = q[0], y = q[1], z = q[2], c = q[3];
  if (c < 0) { c = -c; x = -x; y = -y; z = -z; }
  let s0 = 1 - t, s1 = t;
  if (c < 1 - 1e-9) {
    const om = Math.acos(c), so = Math.sin(om);
    s0 = Math.sin((1 - t) * om) / so; s1 = Math.sin(t * om) / so;
  }
  x *= s1; y *= s1; z *= s1; c = s0 + s1 * c;
  const l = Math.sqrt(x * x + y * y + z * z + c * c);
  if (!(l > 0)) { q[0] = 0; q[1] = 0; q[2] = 0; q[3] = 1; return; }
  const il = 1 / l;
  q[0] = x * il; q[1] = y * il; q[2] = z * il; q[3] = c * il;
}


/**
 * One CCD step at chain joint k, a hinge of weight > 0 (the sweep does the other joints' steps in
 * its loop): the step as a rotation about the hinge axis (its axis in parent space and the twist
 * and rotation as linear forms of R, from the solve's hinge table, prepareJoints), the angle
 * clamped to the range; writes skeleton.localRotations of that bone and moves sE with it
 * (moveEffector's arithmetic, in locals). sE and sT hold the effector and the target in the
 * joint's parent space (the sweep puts them there).
 */
function stepHingeJoint(skeleton: Skeleton, chain: CCDChain, k: number): void {
  const limit = chain.limits[k] as Extract<JointLimit, { kind: 'hinge' }>, w = chain.weights[k];
  const j = chain.joints[k], lr = skeleton.localRotations, o4 = 4 * j, o = 16 * k;
  // R0 = the rotation before the step, normalised (qnormalize's arithmetic)
  let rx = lr[o4], ry = lr[o4 + 1], rz = lr[o4 + 2], rw = lr[o4 + 3];
  const rl = Math.sqrt(rx * rx + ry * ry + rz * rz + rw * rw);
  if (!(rl > 0)) { rx = 0; ry = 0; rz = 0; rw = 1; } else { const q = 1 / rl; rx *= q; ry *= q; rz *= q; rw *= q; }
  const lt = skeleton.localTranslations, off = skeleton.offsets, o3 = 3 * j;
  const jx = lt[o3] + off[o3], jy = lt[o3 + 1] + off[o3 + 1], jz = lt[o3 + 2] + off[o3 + 2];
  const hx = jHinge[o], hy = jHinge[o + 1], hz = jHinge[o + 2]; // the hinge axis in parent space (prepareJoints)
  // effector and target about the joint, projected onto the plane of rotation
  const ex = sE[0] - jx, ey = sE[1] - jy, ez = sE[2] - jz;
  let ax = ex, ay = ey, az = ez, bx = sT[0] - jx, by = sT[1] - jy, bz = sT[2] - jz;
  const da = ax * hx + ay * hy + az * hz, db = bx * hx + by * hy + bz * hz;
  ax -= da * hx; ay -= da * hy; az -= da * hz; bx -= db * hx; by -= db * hy; bz -= db * hz;
  let phi = 0;
  if (ax * ax + ay * ay + az * az > EPS * EPS && bx * bx + by * by + bz * bz > EPS * EPS) {
    const cx = ay * bz - az * by, cy = az * bx - ax * bz, cz = ax * by - ay * bx;
    phi = Math.atan2(cx * hx + cy * hy + cz * hz, ax * bx + ay * by + az * bz);
  }
  // the current hinge angle: the twist of D = rest^-1 R0 about the axis, 2 atan2(D.xyz . a, D.w), from the table
  let ts = jHinge[o + 4] * rx + jHinge[o + 5] * ry + jHinge[o + 6] * rz + jHinge[o + 7] * rw;
  let tw = jHinge[o + 12] * rx + jHinge[o + 13] * ry + jHinge[o + 14] * rz + jHinge[o + 15] * rw;
  if (tw < 0) { ts = -ts; tw = -tw; }
  let theta = 2 * Math.atan2(ts, tw) + w * phi;
  if (limit.max - limit.min >= 2 * Math.PI - 1e-12) {
    if (theta > Math.PI) theta -= 2 * Math.PI; else if (theta < -Math.PI) theta += 2 * Math.PI;
  } else theta = Math.min(limit.max, Math.max(limit.min, theta));
  // R1 = rest * (a sin(theta / 2), cos(theta / 2)) = sin u + cos E, from the table, normalised into the pose
  const hh = 0.5 * theta, sh = Math.sin(hh), ch = Math.cos(hh);
  let x = sh * jHinge[o + 4] + ch * jHinge[o + 12];
  let y = sh * jHinge[o + 5] + ch * jHinge[o + 13];
  let z = sh * jHinge[o + 6] + ch * jHinge[o + 14];
  let c = sh * jHinge[o + 7] + ch * jHinge[o + 15];
  const l = Math.sqrt(x * x + y * y + z * z + c * c);
  if (!(l > 0)) { x = 0; y = 0; z = 0; c = 1; } else { const q = 1 / l; x *= q; y *= q; z *= q; c *= q; }
  lr[o4] = x; lr[o4 + 1] = y; lr[o4 + 2] = z; lr[o4 + 3] = c;
  // moveEffector in locals: E <- J + R1 R0^-1 (E - J)
  let qx = -rx, qy = -ry, qz = -rz, qw = rw;
  let tx = 2 * (qy * ez - qz * ey), ty = 2 * (qz * ex - qx * ez), tz = 2 * (qx * ey - qy * ex);
  const ux = ex + qw * tx + (qy * tz - qz * ty), uy = ey + qw * ty + (qz * tx - qx * tz), uz = ez + qw * tz + (qx * ty - qy * tx);
  qx = x; qy = y; qz = z; qw = c;
  tx = 2 * (qy * uz - qz * uy); ty = 2 * (qz * ux - qx * uz); tz = 2 * (qx * uy - qy * ux);
  sE[0] = ux + qw * tx + (qy * tz - qz * ty) + jx; sE[1] = uy + qw * ty + (qz * tx - qx * tz) + jy; sE[2] = uz + qw * tz + (qx * ty - qy * tx) + jz;
}

/**
 * sE (the effector, in bone j's parent space) after a step turned bone j from sR0 to sR: there
 * the effector is J + R S x (x in bone j's space, J the joint), so it moves to J + R1 R0^-1 (sE - J).
 * Mathematically the point the path's world matrices give after the turn (taken into that space);
 * it differs only by rounding (~1e-16 relative; descend starts each sweep from the matrices). The
 * joint J is read again from the pose, not passed (a float argument is boxed where V8 does not
 * inline the call).
 */
function moveEffector(skeleton: Skeleton, j: number): void {
  const lt = skeleton.localTranslations, off = skeleton.offsets, o3 = 3 * j;
  const jx = lt[o3] + off[o3], jy = lt[o3 + 1] + off[o3 + 1], jz = lt[o3 + 2] + off[o3 + 2];
  // u = R0^-1 (sE - J), v = R1 u (quat.rotateVec3 written out twice: conj(R0), then R1)
  let qx = -sR0[0], qy = -sR0[1], qz = -sR0[2], qw = sR0[3];
  let vx = sE[0] - jx, vy = sE[1] - jy, vz = sE[2] - jz;
  let tx = 2 * (qy * vz - qz * vy), ty = 2 * (qz * vx - qx * vz), tz = 2 * (qx * vy - qy * vx);
  let ux = vx + qw * tx + (qy * tz - qz * ty), uy = vy + qw * ty + (qz * tx - qx * tz), uz = vz + qw * tz + (qx * ty - qy * tx);
  qx = sR[0]; qy = sR[1]; qz = sR[2]; qw = sR[3];
  tx = 2 * (qy * uz - qz * uy); ty = 2 * (qz * ux - qx * uz); tz = 2 * (qx * uy - qy * ux);
  sE[0] = ux + qw * tx + (qy * tz - qz * ty) + jx; sE[1] = uy + qw * ty + (qz * tx - qx * tz) + jy; sE[2] = uz + qw * tz + (qx * ty - qy * tx) + jz;
}

/**
 * sE = the chain's effector point carried from its bone's space up the whole path into the root
 * joint's parent space: p <- L_b p with L_b = T(lt + off) R(q) S for each path bone, the local
 * matrix boneWorld builds (the same `2 / |q|^2` form; written out as there: skeleton.ts
 * localMatrix says what the call cost when measured; the sweep's loop does the same).
 */
function carryPathUp(skeleton: Skeleton, chain: CCDChain, len: number): void {
  const lt = skeleton.localTranslations, lr = skeleton.localRotations, ls = skeleton.localScales, off = skeleton.offsets, path = pathBuf;
  const eo = chain.effectorOffset;
  let fx = eo[0], fy = eo[1], fz = eo[2];
  for (let q = len - 1; q >= 0; q--) {
    const o3 = 3 * path[q], o4 = 4 * path[q];
    const x = lr[o4], y = lr[o4 + 1], z = lr[o4 + 2], w = lr[o4 + 3];
    const nq = x * x + y * y + z * z + w * w;
    const s = nq > 0 ? 2 / nq : 0;
    const xs = x * s, ys = y * s, zs = z * s;
    const xx = x * xs, xy = x * ys, xz = x * zs, yy = y * ys, yz = y * zs, zz = z * zs;
    const wx = w * xs, wy = w * ys, wz = w * zs;
    const px = fx * ls[o3], py = fy * ls[o3 + 1], pz = fz * ls[o3 + 2];
    fx = (1 - (yy + zz)) * px + (xy - wz) * py + (xz + wy) * pz + (lt[o3] + off[o3]);
    fy = (xy + wz) * px + (1 - (xx + zz)) * py + (yz - wx) * pz + (lt[o3 + 1] + off[o3 + 1]);
    fz = (xz - wy) * px + (yz + wx) * py + (1 - (xx + yy)) * pz + (lt[o3 + 2] + off[o3 + 2]);
  }
  sE[0] = fx; sE[1] = fy; sE[2] = fz;
}

/**
 * One sweep, in the joints' parent spaces, with no world matrix (see the note on top); sE ends as
 * the effector in the root joint's parent space. True when a step wrote a rotation. carryDown and
 * carryUp written out in the loops (the same arithmetic: the calls were not inlined, their
 * bytecode is over V8's inlining limit).
 */
function sweep(skeleton: Skeleton, chain: CCDChain, len: number, rootOk: boolean, target: Vec3): boolean {
  const J = chain.joints, n = J.length, wts = chain.weights, lims = chain.limits, path = pathBuf, pos = posBuf, tb = tBuf;
  const rr = skeleton.restRotations;
  const lt = skeleton.localTranslations, lr = skeleton.localRotations, ls = skeleton.localScales, off = skeleton.offsets;
  // Down: the target into each joint's parent space, from the root's through the inverse local
  // matrices of the path bones (none turned yet this sweep); top = the last joint it reached.
  let top = -1;
  if (rootOk) {
    const m = sRootInv, gx = target[0], gy = target[1], gz = target[2];
    let tx = m[0] * gx + m[4] * gy + m[8] * gz + m[12];
    let ty = m[1] * gx + m[5] * gy + m[9] * gz + m[13];
    let tz = m[2] * gx + m[6] * gy + m[10] * gz + m[14];
    tb[0] = tx; tb[1] = ty; tb[2] = tz; top = 0;
    down: for (let k = 1; k < n; k++) {
      for (let q = pos[k - 1]; q < pos[k]; q++) {
        // carryDown: p <- S^-1 R^T (p - (lt + off)); a zero scale stops the way down (the joints
        // below it have nothing to aim with)
        const o3 = 3 * path[q], o4 = 4 * path[q];
        const sx = ls[o3], sy = ls[o3 + 1], sz = ls[o3 + 2];
        if (!(sx !== 0 && sy !== 0 && sz !== 0)) break down;
        const x = lr[o4], y = lr[o4 + 1], z = lr[o4 + 2], w = lr[o4 + 3];
        const nq = x * x + y * y + z * z + w * w;
        const s = nq > 0 ? 2 / nq : 0;
        const xs = x * s, ys = y * s, zs = z * s;
        const xx = x * xs, xy = x * ys, xz = x * zs, yy = y * ys, yz = y * zs, zz = z * zs;
        const wx = w * xs, wy = w * ys, wz = w * zs;
        const px = tx - (lt[o3] + off[o3]), py = ty - (lt[o3 + 1] + off[o3 + 1]), pz = tz - (lt[o3 + 2] + off[o3 + 2]);
        tx = ((1 - (yy + zz)) * px + (xy + wz) * py + (xz - wy) * pz) / sx;
        ty = ((xy - wz) * px + (1 - (xx + zz)) * py + (yz + wx) * pz) / sy;
        tz = ((xz + wy) * px + (yz - wx) * py + (1 - (xx + yy)) * pz) / sz;
      }
      tb[3 * k] = tx; tb[3 * k + 1] = ty; tb[3 * k + 2] = tz; top = k;
    }
  }
  // Up: the effector from its bone through the local matrices of the path bones (carryUp: not
  // turned yet this sweep), and at each joint (once it is in the joint's parent space) the step,
  // turning the joint and moving the effector with it.
  const eo = chain.effectorOffset;
  let fx = eo[0], fy = eo[1], fz = eo[2], k = n - 1, wrote = false;
  for (let q = len - 1; q >= 0; q--) {
    // carryUp: p <- T(lt + off) R S p
    const o3 = 3 * path[q], o4 = 4 * path[q];
    const x = lr[o4], y = lr[o4 + 1], z = lr[o4 + 2], w = lr[o4 + 3];
    const nq = x * x + y * y + z * z + w * w;
    const s = nq > 0 ? 2 / nq : 0;
    const xs = x * s, ys = y * s, zs = z * s;
    const xx = x * xs, xy = x * ys, xz = x * zs, yy = y * ys, yz = y * zs, zz = z * zs;
    const wx = w * xs, wy = w * ys, wz = w * zs;
    const px = fx * ls[o3], py = fy * ls[o3 + 1], pz = fz * ls[o3 + 2];
    fx = (1 - (yy + zz)) * px + (xy - wz) * py + (xz + wy) * pz + (lt[o3] + off[o3]);
    fy = (xy + wz) * px + (1 - (xx + zz)) * py + (yz - wx) * pz + (lt[o3 + 1] + off[o3 + 1]);
    fz = (xz - wy) * px + (yz + wx) * py + (1 - (xx + yy)) * pz + (lt[o3 + 2] + off[o3 + 2]);
    if (q === pos[k]) {
      const lim = lims[k];
      if (k <= top && wts[k] > 0 && lim !== null && lim !== undefined && lim.kind === 'hinge') {
        sE[0] = fx; sE[1] = fy; sE[2] = fz;
        sT[0] = tb[3 * k]; sT[1] = tb[3 * k + 1]; sT[2] = tb[3 * k + 2];
        stepHingeJoint(skeleton, chain, k);
        fx = sE[0]; fy = sE[1]; fz = sE[2];
        wrote = true;
      } else if (k <= top && wts[k] > 0) {
        // The step at a cone or free joint, in locals: R1 = q R0 with q the turn taking e = E - J
        // toward t = T - J (slerped by the weight), the cone clamp where R1 is outside the cone
        // (clampCone; its swing test written out here first, the same test), the effector moved by
        // q (R1 R0^-1 is q, up to rounding) or, after a clamp, by R1 R0^-1 (moveEffector).
        const w = wts[k], j = J[k], limit = lim as Extract<JointLimit, { kind: 'cone' }> | null | undefined; // (o3, o4: this bone's)
        // R0 = the rotation before the step, normalised (qnormalize's arithmetic)
        let rx = lr[o4], ry = lr[o4 + 1], rz = lr[o4 + 2], rw = lr[o4 + 3];
        const rl = Math.sqrt(rx * rx + ry * ry + rz * rz + rw * rw);
        if (!(rl > 0)) { rx = 0; ry = 0; rz = 0; rw = 1; } else { const q = 1 / rl; rx *= q; ry *= q; rz *= q; rw *= q; }
        const jx = lt[o3] + off[o3], jy = lt[o3 + 1] + off[o3 + 1], jz = lt[o3 + 2] + off[o3 + 2];
        const ex = fx - jx, ey = fy - jy, ez = fz - jz, tx = tb[3 * k] - jx, ty = tb[3 * k + 1] - jy, tz = tb[3 * k + 2] - jz;
        const na = ex * ex + ey * ey + ez * ez, nb = tx * tx + ty * ty + tz * tz;
        let x = rx, y = ry, z = rz, c = rw; // R1
        let qx = 0, qy = 0, qz = 0, qw = 1, turned = false;
        if (na > EPS * EPS && nb > EPS * EPS) {
          // q = the shortest turn from e to t: (e x t, |e||t| + e.t) normalised, without normalising
          // e and t first (quat.fromUnitVectors' result for e / |e| and t / |t|, up to rounding)
          const lab = Math.sqrt(na * nb), dd = ex * tx + ey * ty + ez * tz;
          if (dd < (-1 + 1e-12) * lab) {
            // half turn about an axis perpendicular to e
            let hx = 0, hy = -ez, hz = ey;
            if (Math.abs(ex) > Math.abs(ez)) { hx = -ey; hy = ex; hz = 0; }
            const l = Math.sqrt(hx * hx + hy * hy + hz * hz) || 1;
            qx = hx / l; qy = hy / l; qz = hz / l; qw = 0;
            if (w < 1) {
              sQ[0] = qx; sQ[1] = qy; sQ[2] = qz; sQ[3] = qw;
              slerpFromIdentity(sQ, wts, k);
              qx = sQ[0]; qy = sQ[1]; qz = sQ[2]; qw = sQ[3];
            }
          } else {
            const cx = ey * tz - ez * ty, cy = ez * tx - ex * tz, cz = ex * ty - ey * tx;
            // a weight 2^-m (m <= 4; the Character's shared joints have 1/4): m halvings of the turn
            let w2 = w, m = 0;
            while (w2 < 1 && m < 4) { w2 *= 2; m++; } // (exact: w2 is 1 for w = 2^-m)
            if (w < 1 && w2 === 1) {
              // slerp(identity, q, 1/2) = (q + 1) / |q + 1| for q.w >= 0: with q unnormalised, (c, cw) of
              // length L, the half turn is (c, cw + L), m times, then normalised (the same rotation as
              // slerp's, up to rounding)
              const c2 = cx * cx + cy * cy + cz * cz;
              let cw = lab + dd;
              for (let i = 0; i < m; i++) cw += Math.sqrt(c2 + cw * cw);
              const q = 1 / Math.sqrt(c2 + cw * cw);
              qx = cx * q; qy = cy * q; qz = cz * q; qw = cw * q;
            } else if (w < 1) {
              // slerp(identity, q, w) in one: the turn's angle a = atan2(|e x t|, e . t), q = (n sin(w a / 2), cos(w a / 2))
              const lc = Math.sqrt(cx * cx + cy * cy + cz * cz);
              if (lc > 0) {
                const h = 0.5 * w * Math.atan2(lc, dd), f = Math.sin(h) / lc;
                qx = cx * f; qy = cy * f; qz = cz * f; qw = Math.cos(h);
              }
            } else {
              const cw = lab + dd, l = Math.sqrt(cx * cx + cy * cy + cz * cz + cw * cw);
              if (l > 0) { const q = 1 / l; qx = cx * q; qy = cy * q; qz = cz * q; qw = cw * q; }
            }
          }
          // R1 = q * R0 (quat.multiply written out)
          x = qw * rx + qx * rw + qy * rz - qz * ry;
          y = qw * ry - qx * rz + qy * rw + qz * rx;
          z = qw * rz + qx * ry - qy * rx + qz * rw;
          c = qw * rw - qx * rx - qy * ry - qz * rz;
          turned = true;
        }
        let clamped = false;
        if (limit !== null && limit !== undefined) {
          // clampCone's swing test (see there): D = rest^-1 R1, inside when |D.xyz|^2 - (D.xyz . axis)^2 <= sin^2(maxAngle / 2)
          const ax = -rr[o4], ay = -rr[o4 + 1], az = -rr[o4 + 2], aw = rr[o4 + 3];
          const dx = aw * x + ax * c + ay * z - az * y, dy = aw * y - ax * z + ay * c + az * x, dz = aw * z + ax * y - ay * x + az * c;
          const p = dx * jAxis[3 * k] + dy * jAxis[3 * k + 1] + dz * jAxis[3 * k + 2], sh = jHalf[2 * k];
          if (limit.maxTwist !== undefined || dx * dx + dy * dy + dz * dz - p * p > sh * sh) {
            sR[0] = x; sR[1] = y; sR[2] = z; sR[3] = c;
            sRest[0] = -ax; sRest[1] = -ay; sRest[2] = -az; sRest[3] = aw;
            if (clampCone(limit, k)) { clamped = true; x = sR[0]; y = sR[1]; z = sR[2]; c = sR[3]; }
          }
        }
        // qnormalize(R1), written out, into the pose
        const l = Math.sqrt(x * x + y * y + z * z + c * c);
        if (!(l > 0)) { x = 0; y = 0; z = 0; c = 1; } else { const q = 1 / l; x *= q; y *= q; z *= q; c *= q; }
        lr[o4] = x; lr[o4 + 1] = y; lr[o4 + 2] = z; lr[o4 + 3] = c;
        if (clamped) {
          sR0[0] = rx; sR0[1] = ry; sR0[2] = rz; sR0[3] = rw; sR[0] = x; sR[1] = y; sR[2] = z; sR[3] = c;
          sE[0] = fx; sE[1] = fy; sE[2] = fz;
          moveEffector(skeleton, j);
          fx = sE[0]; fy = sE[1]; fz = sE[2];
        } else if (turned) {
          // E <- J + q (E - J) (quat.rotateVec3 written out)
          const vtx = 2 * (qy * ez - qz * ey), vty = 2 * (qz * ex - qx * ez), vtz = 2 * (qx * ey - qy * ex);
          fx = ex + qw * vtx + (qy * vtz - qz * vty) + jx;
          fy = ey + qw * vty + (qz * vtx - qx * vtz) + jy;
          fz = ez + qw * vtz + (qx * vty - qy * vtx) + jz;
        }
        // else: R is R0 normalised again, the effector stays (up to rounding)
        wrote = true;
      }
      k--;
    }
  }
  sE[0] = fx; sE[1] = fy; sE[2] = fz;
  return wrote;
}

/** Angle (radians) of the bend applied to each joint below the root when the chain is stuck straight. */
const UNBEND_ANGLE = 0.1;

/**
 * True when every joint of the chain lies on the segment root joint -> effector
 * (within 1e-7 of its length) and the target is nearer the root than the effector.
 */
function straightOvershoot(skeleton: Skeleton, chain: CCDChain, target: Vec3): boolean {
  const w = skeleton.world, J = chain.joints, r = 16 * J[0];
  const rx = w[r + 12], ry = w[r + 13], rz = w[r + 14];
  effectorPosition(sE, skeleton, chain);
  const ux = sE[0] - rx, uy = sE[1] - ry, uz = sE[2] - rz;
  const l = Math.sqrt(ux * ux + uy * uy + uz * uz);
  const tx = target[0] - rx, ty = target[1] - ry, tz = target[2] - rz;
  if (!(l > EPS) || !(Math.sqrt(tx * tx + ty * ty + tz * tz) < l)) return false;
  for (let k = 1; k < J.length; k++) {
    const o = 16 * J[k];
    const px = w[o + 12] - rx, py = w[o + 13] - ry, pz = w[o + 14] - rz;
    const cx = py * uz - pz * uy, cy = pz * ux - px * uz, cz = px * uy - py * ux;
    if (Math.sqrt(cx * cx + cy * cy + cz * cz) / l > 1e-7 * l) return false;
  }
  sAxis[0] = ux; sAxis[1] = uy; sAxis[2] = uz; // the chain's direction, for bendJoint
  return true;
}

/**
 * Bends chain joint k by UNBEND_ANGLE: a hinge about its own axis (the way its
 * range allows), any other joint about one fixed axis perpendicular to the chain
 * (sAxis holds the chain direction), then its limit. Returns false when nothing was written.
 */
function bendJoint(skeleton: Skeleton, chain: CCDChain, k: number): boolean {
  if (!(chain.weights[k] > 0)) return false;
  const j = chain.joints[k], lr = skeleton.localRotations, o4 = 4 * j, rr = skeleton.restRotations;
  qnormalize(quat.set(sR, lr[o4], lr[o4 + 1], lr[o4 + 2], lr[o4 + 3]));
  quat.set(sRest, rr[o4], rr[o4 + 1], rr[o4 + 2], rr[o4 + 3]);
  const limit = chain.limits[k];
  if (limit !== null && limit !== undefined && limit.kind === 'hinge') {
    const h = limit.axis, hl = Math.sqrt(h[0] * h[0] + h[1] * h[1] + h[2] * h[2]) || 1;
    sHp[0] = h[0] / hl; sHp[1] = h[1] / hl; sHp[2] = h[2] / hl;
    quat.multiply(sD, quat.conjugate(sD, sRest), sR);
    let ts = sD[0] * sHp[0] + sD[1] * sHp[1] + sD[2] * sHp[2], tw = sD[3];
    if (tw < 0) { ts = -ts; tw = -tw; }
    const t = 2 * Math.atan2(ts, tw); // the twist of sD about sHp
    const theta = t + UNBEND_ANGLE <= limit.max ? t + UNBEND_ANGLE : Math.max(limit.min, t - UNBEND_ANGLE);
    quat.multiply(sR, sRest, quat.setAxisAngle(sD, sHp, theta));
  } else {
    // the fixed world axis, taken into the parent's space
    const p = skeleton.parents[j];
    const P = p < 0 ? skeleton.rootMatrix : skeleton.world, po = p < 0 ? 0 : 16 * p;
    for (let i = 0; i < 16; i++) sP[i] = P[po + i];
    if (mat4.invert(sInv, sP) === null) return false;
    vec3.anyPerpendicular(sHp, sAxis);
    mat4.transformDirection(sHp, sInv, sHp);
    vec3.normalize(sHp, sHp); // (once per solve at most)
    quat.multiply(sR, quat.setAxisAngle(sQ, sHp, UNBEND_ANGLE), sR);
    if (limit !== null && limit !== undefined) clampCone(limit, k);
  }
  qnormalize(sR);
  lr[o4] = sR[0]; lr[o4 + 1] = sR[1]; lr[o4 + 2] = sR[2]; lr[o4 + 3] = sR[3];
  return true;
}

/**
 * Rotates the chain's joints (skeleton.localRotations) so that the effector
 * approaches `target` (world space, model units). Expects skeleton.world to be
 * up to date for the ancestors of the chain's root; leaves world and
 * skinMatrices up to date for the whole subtree of the chain's root
 * (`skinMatrices` false: world only, the subtree's skin matrices left for the
 * caller's Skeleton.updateSkinMatrices: the Character skins once per frame
 * after several solves). The sweeps work in the joints' parent spaces and
 * recompute no world matrix (see the design note on top). Stops
 * when the effector is within `tolerance` or after `iterations` sweeps; an
 * effector already within tolerance changes nothing. Allocates nothing when
 * `result` is given (the scratch is module-level). Never writes NaN.
 */
export function solveCCD(skeleton: Skeleton, chain: CCDChain, target: Vec3, options: CCDOptions = CCD_DEFAULTS, result?: CCDResult, skinMatrices = true): CCDResult {
  const r = descend(skeleton, chain, target, options, result ?? { residual: 0, iterations: 0, reached: false }, false);
  const root = chain.joints[0];
  skeleton.updateWorld(root, skeleton.subtreeEnd[root], skinMatrices);
  return r;
}

/**
 * solveCCD without its last step: on return only the world matrices of the
 * path joints[0] .. effector (the bones between included) are up to date for
 * the new pose; the rest of the root joint's subtree, and every skin matrix
 * of it, is stale until the caller updates it (Skeleton.updateWorld(root,
 * subtreeEnd[root])). For a caller that solves the same chain several times
 * in a row, changing only offsets of path bones or of their descendants in
 * between (the Character's planner: a solve per stretch refinement): it
 * updates the subtree once, after the last solve, with the same bits.
 * `pathWorld` false leaves the path's world matrices stale too (only the
 * local rotations are written), for a caller that reads no world matrix of
 * the subtree before its own update of it: each solve recomputes the path it
 * reads at its start (the planner: 24 of the ~750 bone matrices a frame of
 * the bench's paper-workload reach).
 */
export function solveCCDPath(skeleton: Skeleton, chain: CCDChain, target: Vec3, options: CCDOptions = CCD_DEFAULTS, result?: CCDResult, pathWorld = true): CCDResult {
  return descend(skeleton, chain, target, options, result ?? { residual: 0, iterations: 0, reached: false }, pathWorld);
}

/** The descent of solveCCD into r: leaves the world matrices of the path up to date (see solveCCDPath). */
function descend(skeleton: Skeleton, chain: CCDChain, target: Vec3, options: CCDOptions, r: CCDResult, pathWorld: boolean): CCDResult {
  if (!(Number.isFinite(target[0]) && Number.isFinite(target[1]) && Number.isFinite(target[2]))) {
    throw new ElasticFFDError('solveCCD: target', `expected 3 finite numbers (world space), got ${target[0]}, ${target[1]}, ${target[2]}`);
  }
  const { iterations, tolerance } = options;
  let checked = false;
  for (let i = 0; i < 2 * CHECKED && !checked; i += 2) checked = checkedOptions[i] === iterations && checkedOptions[i + 1] === tolerance;
  if (!checked) {
    checkOption('solveCCD: options.iterations', CCD_OPTIONS.iterations, iterations);
    checkOption('solveCCD: options.tolerance', CCD_OPTIONS.tolerance, tolerance);
    checkedOptions[checkedNext] = iterations; checkedOptions[checkedNext + 1] = tolerance;
    checkedNext = (checkedNext + 2) % (2 * CHECKED);
  }
  const J = chain.joints, n = J.length;
  if (n === 0 || chain.weights.length !== n || chain.limits.length !== n) throw new ElasticFFDError('solveCCD: chain', 'joints, weights and limits must have one entry per joint (build chains with createChain)');
  const len = prepare(skeleton, chain);
  if (skeleton.offsets.length !== 3 * skeleton.count) throw new ElasticFFDError(`${skeleton.where}.offsets`, `expected ${3 * skeleton.count} values (3 per bone), got ${skeleton.offsets.length}`);
  // the world matrix above the chain's root joint (no step moves it) and its inverse
  const p0 = skeleton.parents[J[0]];
  const P = p0 < 0 ? skeleton.rootMatrix : skeleton.world, po = p0 < 0 ? 0 : 16 * p0;
  const rootOk = mat4.invertAt(sRootInv, P, po) !== null;
  // The effector as the pose stands (the caller may have posed the chain or changed offsets since
  // the last update), without the path's world matrices: carried up the path's local matrices into
  // the root joint's parent space, then through P, as after a sweep. Only when that is within the
  // tolerance (no sweep would run) are the matrices updated and the effector read from them, as
  // before: the residual reported then is theirs (0 for a target on the effector's world point).
  carryPathUp(skeleton, chain, len);
  let ex = P[po] * sE[0] + P[po + 4] * sE[1] + P[po + 8] * sE[2] + P[po + 12] - target[0];
  let ey = P[po + 1] * sE[0] + P[po + 5] * sE[1] + P[po + 9] * sE[2] + P[po + 13] - target[1];
  let ez = P[po + 2] * sE[0] + P[po + 6] * sE[1] + P[po + 10] * sE[2] + P[po + 14] - target[2];
  let residual = Math.sqrt(ex * ex + ey * ey + ez * ez);
  let stale = true; // the path's world matrices are not known to be this pose's
  if (residual <= tolerance || iterations === 0) {
    skeleton.updateWorldPath(pathBuf, 0, len); stale = false;
    effectorPosition(sE, skeleton, chain);
    ex = sE[0] - target[0]; ey = sE[1] - target[1]; ez = sE[2] - target[2];
    residual = Math.sqrt(ex * ex + ey * ey + ez * ez);
  }
  let it = 0, bent = false;
  while (it < iterations && !(residual <= tolerance)) {
    if (sweep(skeleton, chain, len, rootOk, target)) stale = true;
    it++;
    // the effector in world space, through the world matrix above the root joint
    const x = sE[0], y = sE[1], z = sE[2];
    ex = P[po] * x + P[po + 4] * y + P[po + 8] * z + P[po + 12] - target[0];
    ey = P[po + 1] * x + P[po + 5] * y + P[po + 9] * z + P[po + 13] - target[1];
    ez = P[po + 2] * x + P[po + 6] * y + P[po + 10] * z + P[po + 14] - target[2];
    const prev = residual;
    residual = Math.sqrt(ex * ex + ey * ey + ez * ez);
    // A straight chain pointing through a target nearer than its tip is a fixed point of CCD
    // (every joint already points at it): bend it once, then descend from there (if a sweep is left).
    if (!bent && it < iterations && !(residual < prev * (1 - 1e-9)) && residual > tolerance) {
      if (stale) { skeleton.updateWorldPath(pathBuf, 0, len); stale = false; } // straightOvershoot and bendJoint read them
      if (straightOvershoot(skeleton, chain, target)) {
        bent = true;
        for (let k = 1; k < n; k++) {
          if (!bendJoint(skeleton, chain, k)) continue;
          skeleton.updateWorldPath(pathBuf, posBuf[k], len);
        }
        effectorPosition(sE, skeleton, chain);
        ex = sE[0] - target[0]; ey = sE[1] - target[1]; ez = sE[2] - target[2];
        residual = Math.sqrt(ex * ex + ey * ey + ez * ez);
      }
    }
  }
  // the path's world matrices, once (unless the caller updates the subtree right after: solveCCD)
  if (stale && pathWorld) skeleton.updateWorldPath(pathBuf, 0, len);
  r.residual = residual; r.iterations = it; r.reached = residual <= tolerance;
  return r;
}
