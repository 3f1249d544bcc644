/**
 * The limb planner: per reaching limb, the IK corrections of one frame,
 * layered on the pose it is given.
 *
 * Input: the pose in the skeleton's local buffers (`localRotations` holds the
 * animated pose, or for a joint another limb solved earlier this frame that
 * limb's result), world matrices up to date for it, the planned-offsets
 * buffer (`skeleton.offsets` points at it while this runs), the limb's goal.
 * Output: the chain joints' local rotations (the corrected pose), the planned
 * offsets of the limb's elastic bones' children, the world matrices of the
 * chain's subtree (world only: the skin matrices are the caller's, the
 * Character computes them once per frame after the IK), and per limb
 * `ikTarget`, `weight`, `stretchTarget`, `residual`, `ikRotations`. Nothing
 * else is touched: the lattices, the measured offsets and every other bone
 * are the caller's.
 *
 * Planning (why): CCD orients the chain with the stretched lengths it will
 * need: a first guess of the stretch from the straight limb's lack of reach,
 * a solve, then up to three refinements turning the residual into extra
 * length of the elastic segments (clamped to maxStretch), each followed by a
 * short solve of ikIterations / 6 (2 of the default 12) from where the last
 * one stopped. Why short: after the first solve most of the residual is
 * length the limb lacks, and CCD near full extension removes the rest slowly
 * (about 13% per sweep, measured on the bench's paper-workload reach), while
 * a refinement removes it at once. Up to two refinements of a full
 * ikIterations solve each ran 29.2 CCD sweeps a frame there (plan and
 * correction); three of 2 run 19.9, the plan still reaches ikTolerance every
 * frame, the hand's distance to the IK target after the correction is the
 * same (mean 1.11e-3, max 1.38e-3 m), the planned stretch moves by at most
 * 0.009 (of ~1.64) and the output by at most 3.4 mm (/tmp probe, 2,000
 * frames, the bench's target path). With `ikFromRest` (the
 * default) each frame's solve starts from the pose given (the animation, or
 * the rest pose), so the result is a function of the target and the clip time
 * alone: measured on the built-in character, hand paths at 30 and 144 fps
 * differ by < 1 mm, against 7 mm when CCD is warm-started from the previous
 * frame (it then converges along a path that depends on the frame rate).
 *
 * Layering: the limb's weight w (0..1, eased from a linear fade of
 * `reachFadeIn` / `reachFadeOut` seconds) blends each chain joint between the
 * pose given and the IK solution, R = slerp(R_given, R_ik, w), and the stretch
 * target is 1 + w (lambda - 1). After a release the last solution is kept and
 * faded out against the pose given (the clip takes the arm back) while the
 * stretch target drops to 1 at once (the lattice springs back). Joints a
 * reaching limb shares are left to that limb.
 *
 * Colliders (issue 10; src/core/collide, motion.ts): with `collision` set,
 * the solve aims at the target moved out of the body (projected where the
 * solve starts from, so the pose is still a function of the target) and ends
 * with the planning pass around the colliders (collide/limb.ts), with the
 * same joints locked; the correction after the spring step does the same.
 */
import { solveCCD, solveCCDPath, type CCDOptions, type CCDResult } from '../ik/index.ts';
import { vec3 } from '../math/index.ts';
import type { Skeleton } from '../skeleton/index.ts';
import type { BoneLattice } from '../deformer/bone-lattice.ts';
import type { Limb } from './limb.ts';
import type { CharacterOptions } from './options.ts';
import type { CollisionState } from './motion.ts';
import type { LimbCollision } from '../collide/index.ts';

/** Most stretch refinements per plan (each: the residual becomes length, then a short solve). */
const REFINEMENTS = 3;
/** Iterations of a refinement's solve, as a fraction of ikIterations (rounded up: 2 of the default 12). */
const REFINE_FRACTION = 1 / 6;

/**
 * The solver options the planner rewrites per limb. A class, not a literal: the
 * literal's tolerance field was tagged in the optimized code, so every store of
 * a new tolerance allocated a 16 B number (test/core/character/allocation.test.ts);
 * a class field initialised with a double stays an unboxed, in-place double.
 */
class PlannerCCDOptions implements CCDOptions {
  iterations = 12;
  tolerance = 1e-4;
}

export class LimbPlanner {
  skeleton: Skeleton;
  lattices: readonly BoneLattice[] = [];
  children: Int32Array[];
  /** Planned offsets (3 per bone): skeleton.offsets must be this buffer while run() plans. */
  planned: Float64Array;
  /** Colliders and each limb's collision state (issue 10), null without colliders; limb i of run()/correct() is collision.limbs[i]. */
  collision: CollisionState | null = null;
  private readonly planTarget = new Float64Array(3);
  private readonly ccdResult: CCDResult = { residual: 0, iterations: 0, reached: false };
  private readonly ccdOptions = new PlannerCCDOptions();
  private readonly stretch = new Float64Array(1); // setPlannedOffsets' stretch factor, blend's weight
  private readonly solvedThisFrame: Uint8Array;
  private readonly savedWeights: Float64Array; // scratch: one chain's CCD weights while shared joints are locked

  constructor(skeleton: Skeleton, children: Int32Array[], planned: Float64Array) {
    this.skeleton = skeleton;
    this.children = children;
    this.planned = planned;
    this.solvedThisFrame = new Uint8Array(skeleton.count);
    this.savedWeights = new Float64Array(skeleton.count);
  }

  /**
   * One frame for every limb: fades, targets, solves, blends. `clock[0]` is
   * the simulated time step h (s), `clock[1]` the step the target easing uses
   * (capped): in a typed array, not float arguments, which V8 boxes (16 B
   * each) where it does not inline the call.
   */
  run(limbs: readonly Limb[], o: CharacterOptions, clock: Float64Array): void {
    const h = clock[0], ease = clock[1];
    this.solvedThisFrame.fill(0);
    for (let i = 0; i < limbs.length; i++) {
      const limb = limbs[i];
      // the fade: linear phase, eased weight
      if (limb.target) limb.fade = o.reachFadeIn > 0 ? Math.min(1, limb.fade + h / o.reachFadeIn) : 1;
      else limb.fade = o.reachFadeOut > 0 ? Math.max(0, limb.fade - h / o.reachFadeOut) : 0;
      // snap rounding (15 steps of 1/60 s over 0.25 s sum to 1 - 1e-16): the ends are exact
      if (limb.fade > 1 - 1e-9) limb.fade = 1;
      if (limb.fade < 1e-9) limb.fade = 0;
      const u = limb.fade;
      limb.weight = o.reachEasing === 'smoothstep' ? u * u * (3 - 2 * u) : u;
      this.saveStart(limb);
      if (limb.target) {
        vec3.lerp(limb.ikTarget, limb.ikTarget, limb.target, 1 - Math.exp(-o.reachSpeed * ease));
        this.solve(limb, i, o);
        this.readChain(limb, limb.ikRotations);
        limb.hasSolution = true;
        limb.stretchTarget = 1 + limb.weight * (limb.solvedStretch - 1);
        if (limb.weight < 1) this.blend(limb, limb.ikRotations, limbs, false);
      } else {
        limb.stretchTarget = 1;
        if (limb.weight > 0 && limb.hasSolution) this.blend(limb, limb.ikRotations, limbs, true);
      }
    }
  }

  /**
   * After the spring step: each limb at full weight re-aims its chain with
   * the lengths the lattices really have now (`skeleton.offsets` must be the
   * measured offsets). The springs lag the planned stretch while the
   * animation moves the shoulder (a walk); re-aiming covers the part of that
   * lag a bend or a lean can, so the hand stays on the target. Rotations only;
   * the stretch target stays as planned.
   */
  correct(limbs: readonly Limb[], o: CharacterOptions): void {
    const ccd = this.ccdOptions;
    for (let i = 0; i < limbs.length; i++) {
      const limb = limbs[i];
      if (!limb.target || limb.weight < 1) continue;
      // up to 4x the planning iterations (a nearly straight arm converges slowly), to a tenth of the 'reached' distance
      ccd.iterations = 4 * o.ikIterations;
      ccd.tolerance = Math.max(o.ikTolerance, 0.1 * o.reachedTolerance) * limb.restReachLength;
      // joints another reaching limb uses stay as they are (its hand is placed)
      const j = limb.chain.joints, jw = limb.chain.weights, saved = this.savedWeights;
      for (let k = 0; k < j.length; k++) { saved[k] = jw[k]; if (limb.shared[k] && usedByOtherReachingLimb(limbs, limb, j[k])) jw[k] = 0; }
      const lc = this.collision?.limbs[i] ?? null, aim = this.aimOf(limb, lc);
      solveCCD(this.skeleton, limb.chain, aim, ccd, this.ccdResult, false);
      if (lc) lc.resolve(aim, ccd, this.ccdResult); // around the body again (issue 10)
      for (let k = 0; k < j.length; k++) jw[k] = saved[k];
      limb.residual = this.ccdResult.residual;
      this.readChain(limb, limb.ikRotations);
    }
  }

  /** Chain rotations of the pose given, before this limb touches it. */
  private saveStart(limb: Limb): void {
    this.readChain(limb, limb.startRotations);
  }

  private readChain(limb: Limb, out: Float64Array): void {
    const j = limb.chain.joints, r = this.skeleton.localRotations;
    for (let i = 0; i < j.length; i++) {
      const s = j[i] * 4, d = i * 4;
      out[d] = r[s]; out[d + 1] = r[s + 1]; out[d + 2] = r[s + 2]; out[d + 3] = r[s + 3];
    }
  }

  /**
   * pose = slerp(start, ik, weight) on the chain, then the chain's subtree world
   * matrices. `release`: joints a reaching limb uses are left to it.
   */
  private blend(limb: Limb, ik: Float64Array, limbs: readonly Limb[], release: boolean): void {
    const sk = this.skeleton, j = limb.chain.joints, r = sk.localRotations, a = limb.startRotations, w = this.stretch;
    w[0] = limb.weight;
    for (let i = 0; i < j.length; i++) {
      if (release && limb.shared[i] && usedByReachingLimb(limbs, j[i])) continue;
      slerpAt(r, j[i] * 4, a, i * 4, ik, i * 4, w);
    }
    const first = j[0];
    sk.updateWorld(first, sk.subtreeEnd[first], false);
  }

  /**
   * Writes the children offsets for stretch factor lambda (this.stretch[0], not
   * an argument: V8 boxes a float argument of a call it does not inline, 16 B)
   * of the limb's elastic bones. writeChildOffsets and stretchEffector written
   * out, for the same reason.
   */
  private setPlannedOffsets(limb: Limb): void {
    const f = this.stretch[0] - 1, out = this.planned, el = limb.elastic;
    for (let e = 0; e < el.length; e++) {
      const lat = this.lattices[el[e]], kids = this.children[lat.bone], dir = lat.dir, d = f * lat.length;
      for (let c = 0; c < kids.length; c++) { const k = kids[c] * 3; out[k] = d * dir[0]; out[k + 1] = d * dir[1]; out[k + 2] = d * dir[2]; }
    }
    if (limb.effectorLattice >= 0) {
      const b = limb.baseEffector, dir = this.lattices[limb.effectorLattice].dir, ef = limb.chain.effectorOffset;
      const a = f * (b[0] * dir[0] + b[1] * dir[1] + b[2] * dir[2]);
      ef[0] = b[0] + a * dir[0]; ef[1] = b[1] + a * dir[1]; ef[2] = b[2] + a * dir[2];
    }
  }

  /**
   * True when the planned offsets setPlannedOffsets writes (the children of the limb's elastic bones)
   * can move bone b: b is one of those children or below one. A few comparisons per elastic bone.
   */
  private offsetMovesBone(limb: Limb, b: number): boolean {
    const el = limb.elastic, end = this.skeleton.subtreeEnd;
    for (let e = 0; e < el.length; e++) {
      const kids = this.children[this.lattices[el[e]].bone];
      for (let c = 0; c < kids.length; c++) if (b >= kids[c] && b < end[kids[c]]) return true;
    }
    return false;
  }

  /** What the chain aims at: the IK target, or with colliders (issue 10) the IK target moved out of them for the current pose. */
  private aimOf(limb: Limb, lc: LimbCollision | null): Float64Array {
    if (!lc) return limb.ikTarget;
    const aim = this.planTarget;
    this.collision!.colliders.update(this.skeleton.world);
    aim.set(limb.ikTarget);
    lc.projectTarget(aim);
    return aim;
  }

  private solve(limb: Limb, index: number, o: CharacterOptions): void {
    const sk = this.skeleton;
    const tol = o.ikTolerance * limb.restReachLength;
    const ccd = this.ccdOptions;
    ccd.iterations = o.ikIterations;
    ccd.tolerance = tol;
    const j = limb.chain.joints;
    const first = j[0];
    const end = sk.subtreeEnd[first];
    const warm = !o.ikFromRest && limb.hasSolution;
    if (warm) {
      // warm start from the last solution (joints another limb solved this frame excepted)
      const r = sk.localRotations, ik = limb.ikRotations, done = this.solvedThisFrame;
      for (let i = 0; i < j.length; i++) {
        if (done[j[i]]) continue;
        const q = j[i] * 4, s = i * 4;
        r[q] = ik[s]; r[q + 1] = ik[s + 1]; r[q + 2] = ik[s + 2]; r[q + 3] = ik[s + 3];
      }
    }
    // First guess of the stretch: what the straight limb lacks to reach (the
    // body's lean may cover some of it; the refinements correct the guess).
    // Starting there instead of at rest length saves one solve for far targets.
    // World matrices (why so few updates): the planned offsets written here move only the children
    // of the limb's elastic bones, all in the chain's subtree. Each solve below recomputes the
    // chain's path first (solveCCDPath) and nothing reads the rest of the subtree until the solves
    // are done, so the subtree is updated once, after them (the same bits as an update after each
    // offset change and each solve: 60 of the ~750 bone matrices a frame of the bench's
    // paper-workload reach). Before the first solve only the colliders and the limb's own root
    // joint are read: the subtree is updated there only when one of them can have moved (a warm
    // start rewrote the chain's rotations, colliders read the body, an offset moves the root joint).
    let lambda = 1;
    this.stretch[0] = 1; this.setPlannedOffsets(limb);
    // colliders (issue 10): aim at the target moved out of the body, where this frame's solve starts from
    const lc = this.collision?.limbs[index] ?? null;
    if (warm || lc || this.offsetMovesBone(limb, j[limb.ownRoot])) sk.updateWorld(first, end, false);
    const aim = this.aimOf(limb, lc);
    if (limb.elasticLength > 0) {
      // the distance from the limb's own root joint to the aim, written out (sk.jointPosition's
      // stores go through a polymorphic store there, and vec3.distance's float result is boxed
      // where it is not inlined)
      const w = sk.world, r = 16 * j[limb.ownRoot], dx = w[r + 12] - aim[0], dy = w[r + 13] - aim[1], dz = w[r + 14] - aim[2];
      const lack = Math.sqrt(dx * dx + dy * dy + dz * dz) - limb.restReachLength;
      if (lack > 0) {
        lambda = Math.min(o.maxStretch, 1 + (0.9 * lack) / limb.elasticLength);
        this.stretch[0] = lambda; this.setPlannedOffsets(limb);
      }
    }
    // Joints another limb solved this frame (the spine under two reaching
    // arms) are locked for this solve: turning them would move that limb's
    // hand off its target after it was placed.
    const jw = limb.chain.weights, saved = this.savedWeights, done = this.solvedThisFrame;
    for (let i = 0; i < j.length; i++) { saved[i] = jw[i]; if (done[j[i]]) jw[i] = 0; }
    solveCCDPath(sk, limb.chain, aim, ccd, this.ccdResult, false);
    // Up to REFINEMENTS refinements: the residual becomes extra length along the elastic bones,
    // each followed by a short solve (REFINE_FRACTION of ikIterations; see the note on top).
    ccd.iterations = Math.max(1, Math.ceil(o.ikIterations * REFINE_FRACTION));
    for (let pass = 0; pass < REFINEMENTS && this.ccdResult.residual > tol && limb.elasticLength > 0 && lambda < o.maxStretch; pass++) {
      lambda = Math.min(o.maxStretch, lambda + this.ccdResult.residual / limb.elasticLength);
      this.stretch[0] = lambda; this.setPlannedOffsets(limb);
      solveCCDPath(sk, limb.chain, aim, ccd, this.ccdResult, false);
    }
    ccd.iterations = o.ikIterations;
    sk.updateWorld(first, end, false); // the chain's subtree, once (see above)
    if (lc) lc.resolve(aim, ccd, this.ccdResult); // plan around the body (collide/limb.ts), with the same joints locked
    for (let i = 0; i < j.length; i++) jw[i] = saved[i];
    limb.residual = this.ccdResult.residual;
    limb.solvedStretch = lambda;
    for (let i = 0; i < j.length; i++) this.solvedThisFrame[j[i]] = 1;
  }
}

/** A limb whose effector bone stretches: its effector point moves with the stretch (fraction `f` of the bone length). */
export function stretchEffector(limb: Limb, lat: BoneLattice, f: number): void {
  const b = limb.baseEffector, d = lat.dir, e = limb.chain.effectorOffset;
  const a = f * (b[0] * d[0] + b[1] * d[1] + b[2] * d[2]);
  e[0] = b[0] + a * d[0]; e[1] = b[1] + a * d[1]; e[2] = b[2] + a * d[2];
}

export function usedByReachingLimb(limbs: readonly Limb[], bone: number): boolean {
  for (let k = 0; k < limbs.length; k++) {
    const other = limbs[k];
    if (!other.target) continue;
    const j = other.chain.joints;
    for (let i = 0; i < j.length; i++) if (j[i] === bone) return true;
  }
  return false;
}

function usedByOtherReachingLimb(limbs: readonly Limb[], self: Limb, bone: number): boolean {
  for (let k = 0; k < limbs.length; k++) {
    const other = limbs[k];
    if (other === self || !other.target) continue;
    const j = other.chain.joints;
    for (let i = 0; i < j.length; i++) if (j[i] === bone) return true;
  }
  return false;
}

/**
 * out[o..o+4] = slerp(a[ao..], b[bo..], t), shortest arc, normalised; t = 1 copies b exactly, t = 0 copies a.
 * t = `weight[0]`: an array, not a float argument, which V8 boxes (16 B) where it does not inline the call.
 */
export function slerpAt(out: Float64Array, o: number, a: Float64Array, ao: number, b: Float64Array, bo: number, weight: Float64Array): void {
  const t = weight[0];
  const ax = a[ao], ay = a[ao + 1], az = a[ao + 2], aw = a[ao + 3];
  let bx = b[bo], by = b[bo + 1], bz = b[bo + 2], bw = b[bo + 3];
  if (t >= 1) { out[o] = bx; out[o + 1] = by; out[o + 2] = bz; out[o + 3] = bw; return; }
  if (t <= 0) { out[o] = ax; out[o + 1] = ay; out[o + 2] = az; out[o + 3] = aw; return; }
  let c = ax * bx + ay * by + az * bz + aw * bw;
  if (c < 0) { c = -c; bx = -bx; by = -by; bz = -bz; bw = -bw; }
  let s0 = 1 - t, s1 = t;
  const sin2 = 1 - c * c;
  if (sin2 > 1e-12) { const s = Math.sqrt(sin2), om = Math.atan2(s, c); s0 = Math.sin((1 - t) * om) / s; s1 = Math.sin(t * om) / s; }
  let x = s0 * ax + s1 * bx, y = s0 * ay + s1 * by, z = s0 * az + s1 * bz, w = s0 * aw + s1 * bw;
  const l = Math.sqrt(x * x + y * y + z * z + w * w);
  x /= l; y /= l; z /= l; w /= l;
  out[o] = x; out[o + 1] = y; out[o + 2] = z; out[o + 3] = w;
}
