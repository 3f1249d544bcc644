/**
 * The elastic character: owns the pose buffers and runs the per-frame jobs.
 *
 * Poses as data (the layout of ozz-animation's runtime). The skeleton's rest
 * description (model.skeleton, and the rest arrays of `skeleton`) is never
 * written. The Character owns these buffers, each written by one step:
 *   animatedPose     local TRS the clip gives (ClipPlayer: sampling job, and a
 *                    blend job during a cross-fade), or the caller's own pose
 *                    (`setInputPose`, e.g. from three.js AnimationMixer);
 *   pose             the IK-corrected local pose (the skeleton's local
 *                    buffers): a copy of animatedPose that the limb planner
 *                    corrects on the reaching chains;
 *   plannedOffsets   hierarchy offsets the planner assumes for the stretch it
 *                    plans (3 per bone);
 *   measuredOffsets  hierarchy offsets measured on the lattices after the
 *                    spring step (HierarchyOffsetsJob);
 *   skeleton.world / skeleton.skinMatrices   model (world) and skin matrices;
 *   positions / normals, deformJob.skinnedPositions   the deformed output
 *                    (DeformJob: skinning, then the lattices) and plain
 *                    skinning of the lattice vertices (for the bake).
 *
 * One frame, `update(dt)`, in this order:
 *   1. sample      the clip clock advances; animatedPose, then pose = animatedPose;
 *   2. local-to-model  every bone's world matrix, once (with last frame's
 *                  measured offsets); steps 2-6 write world matrices only;
 *   3. IK          LimbPlanner: per limb the fade weight, the IK target, the
 *                  CCD solve with planned stretch, the blend with the
 *                  animation (planner.ts); only the chain's subtree is
 *                  recomputed while it solves;
 *   4. springs     each lattice's targets (stretch map of the planned stretch)
 *                  and its spring step (`stepLattices`, one call);
 *   5. hierarchy offsets  measured from the control points that deform the
 *                  mesh (paper 3.1), so forearm and hand meet without a gap;
 *   6. local-to-model  again only for the subtrees below lattice bones (the
 *                  only bones the offsets move), then every skin matrix once
 *                  (world x inverse bind; the IK's many partial updates skip
 *                  them); jiggle lattices track the bones' acceleration (the
 *                  animation's motion included);
 *   7. deform      skinning, then each lattice in its bone's space (DeformJob:
 *                  only the vertices whose bones moved are skinned again, a
 *                  lattice's bone-space result is kept while its control points
 *                  and its bones' local pose are unchanged; deform.ts);
 *   8. readout     stretch, 'reached' / 'settled' events.
 * Secondary motion (issue 10, motion.ts and src/core/collide): with colliders
 * on, step 3 aims at the target moved out of the body and ends with the
 * planning pass around it (planner.ts); step 4 starts by writing gravity and
 * wind into the springs (nothing when both are zero); after step 6 the
 * lattices' control points are projected out of the colliders, and after
 * step 7 the reaching limbs' vertices (`penetration` is what is left).
 * (Offsets are measured after this frame's spring step, so offsets and
 * deformation agree in the same frame: one frame less of lag than measuring
 * them before.)
 *
 * Nothing is allocated in `update()` in steady state: every scratch vector is
 * created in the constructor; play() prepares a clip once.
 * `test/core/character/allocation.test.ts` measures it with a fixed young
 * generation (no collection inside a window): after warming up, the best of
 * three windows of 1,000 frames must stay under 2 B a frame (one boxed float
 * a frame reads 16), plain reaching, animated and cross-fading, and with
 * gravity, wind and colliders, on both kernels. A float argument or result
 * of a call V8 does not inline is boxed (16 B): per-frame code passes
 * numbers in typed arrays instead (docs/design.md).
 */
import type { AnimationClip } from '../anim/clip.ts';
import { copyLocalPose, createLocalPose, type LocalPose } from '../anim/pose.ts';
import { ElasticFFDError } from '../errors.ts';
import { effectorPosition } from '../ik/index.ts';
import { mat4, vec3 } from '../math/index.ts';
import type { CharacterModel, SkinnedMeshDesc } from '../model.ts';
import type { RigDesc } from '../rig/types.ts';
import { Skeleton } from '../skeleton/index.ts';
import { SkinningJob, normalizeSkinWeights } from '../skinning/index.ts';
import type { BoneLattice } from '../deformer/bone-lattice.ts';
import { DeformJob } from '../deformer/deform.ts';
import { HierarchyOffsetsJob, childrenLists, offsetRanges } from '../deformer/offsets.ts';
import { checkRig, type RigWarning, type SeamProbe } from '../rig/check.ts';
import { buildLattices, latticeSpringOptions } from './lattices.ts';
import { attachLattices, createLimbs, measureLimbs, worldLength, type Limb } from './limb.ts';
import { CHARACTER_DEFAULTS, type CharacterOptions } from './options.ts';
import { ClipPlayer, type PlayOptions } from './player.ts';
import { LimbPlanner } from './planner.ts';
import { constrainSprings } from '../collide/index.ts';
import { MOTION_DEFAULTS, MotionForces, type MotionOptions, REFERENCE_HEIGHT, buildCollision, checkMotionOptions, latticeDynamicsFor, type CollisionState } from './motion.ts';
import { CHARACTER_OPTIONS } from '../options/character.ts';
import { checkOptions } from '../options/schema.ts';
import { checkVerletStability } from '../springs/springs.ts';

export type CharacterEvent = 'reached' | 'released' | 'settled';
export type { Limb } from './limb.ts';
export type { PlayOptions } from './player.ts';

export class Character {
  readonly model: CharacterModel;
  readonly rig: RigDesc;
  /** Rest description (read-only) and the working pose buffers the jobs read and write (see the module note). */
  readonly skeleton: Skeleton;
  /** World-space output, 3 per vertex, model.mesh order. Owned here; a renderer may share it. */
  readonly positions: Float32Array;
  readonly normals: Float32Array;
  readonly limbs: Limb[];
  lattices: BoneLattice[] = [];
  readonly vertexCount: number;
  /** Vertices whose skin weights were renormalised on load. */
  readonly renormalizedWeights: number;
  /**
   * The skin influences the Character skins with: its own copies of
   * model.mesh.joints/weights (8 per vertex), normalised on load. Read-only for
   * callers (the bake and the GPU path use them rather than normalising again).
   */
  readonly skinJoints: Uint16Array;
  readonly skinWeights: Float32Array;
  /** The model's clips (model.clips, or none). */
  readonly clips: readonly AnimationClip[];
  /** The animated local pose of this frame (the clip's, the input pose, or rest). */
  readonly animatedPose: LocalPose;
  /** The IK-corrected local pose: views of skeleton.localTranslations / localRotations / localScales. */
  readonly pose: LocalPose;
  /** Hierarchy offsets the IK planned with this frame (3 per bone). */
  readonly plannedOffsets: Float64Array;
  /** Hierarchy offsets measured on the lattices this frame (3 per bone); what skeleton.offsets holds between frames. */
  readonly measuredOffsets: Float64Array;
  /** The CPU deform step (skinning + lattices) writing `positions`/`normals`; `keepSkinned` also keeps plain skinning. */
  readonly deformJob = new DeformJob();
  options: CharacterOptions;
  simTime = 0;
  /** Incremented whenever positions/normals are rewritten (a renderer uploads only then). */
  outputVersion = 0;
  /** Incremented by each forced deform step (the build, refresh(), reset(): every vertex redone; a DeformPool then redoes every vertex too). */
  forcedDeforms = 0;

  private readonly mesh: SkinnedMeshDesc;
  private readonly skinning = new SkinningJob();
  private readonly listeners: Record<CharacterEvent, ((limb: number) => void)[]> = { reached: [], released: [], settled: [] };
  private readonly v = new Float64Array(3);
  // this frame's simulated step h and easing step (s), for the per-frame steps: a typed array, not
  // float arguments, which V8 boxes (16 B each) where it does not inline the call
  private readonly clock = new Float64Array(2);
  private readonly motionClock = new Float64Array(2); // the forces' world time (s) and scale
  private readonly segment = new Float64Array(7); // constrainLattices: a bone segment and a reach
  private readonly w = new Float64Array(3);
  private readonly q4 = new Float64Array(4);
  private readonly m4a = new Float64Array(16);
  private readonly m4b = new Float64Array(16);
  private readonly pathScratch: Int32Array;
  private readonly children: Int32Array[];
  private readonly vertexLists: Map<string, ArrayLike<number>>;
  private readonly player: ClipPlayer;
  private readonly planner: LimbPlanner;
  private readonly offsetsJob = new HierarchyOffsetsJob();
  private ranges: Int32Array = new Int32Array(0);
  private inputPose: LocalPose | null = null;
  private wasAnimating = false;
  /** Bones of any limb's chain (the joints the planner resets to the rest pose when nothing animates). */
  private readonly chainBones: Int32Array;
  // --- secondary motion and colliders (issue 10; motion.ts) ---
  /** Rest height of the model (largest extent of its rest-pose bounding box), world units. */
  readonly modelHeight: number;
  /** Colliders and each limb's collision state; null when options.colliders is 'none' (or none were found). */
  collision: CollisionState | null = null;
  /** Largest depth of a reaching limb's deformed vertex inside a collider in the last output, world units (0 without colliders). */
  penetration = 0;
  private readonly forces = new MotionForces();

  constructor(model: CharacterModel, rig: RigDesc, options: Partial<CharacterOptions> = {}, vertexLists: Map<string, ArrayLike<number>> = new Map()) {
    this.model = model;
    this.rig = rig;
    const fromRig = dynamicsOf(rig);
    try {
      this.options = resolveOptions({ ...CHARACTER_DEFAULTS, ...fromRig, ...options }, options);
    } catch (err) {
      // Verlet's stability is a property of frequency and step together: when the rig file set the
      // frequency and the caller gave neither, the rig's field is at fault, not the (default) step.
      if (err instanceof ElasticFFDError && err.where === 'options.fixedStep' && 'frequency' in fromRig && !('frequency' in options) && !('fixedStep' in options)) {
        throw new ElasticFFDError('rig: dynamics.frequency', err.message.slice(err.where.length + 2));
      }
      throw err;
    }
    this.skeleton = new Skeleton(model.skeleton, `${model.name}: skeleton`);
    const sk = this.skeleton;
    const src = model.mesh;
    this.vertexCount = src.positions.length / 3;
    // Own copies of the weights: normalised here, whatever the loader did.
    this.mesh = { ...src, joints: Uint16Array.from(src.joints), weights: Float32Array.from(src.weights) };
    this.renormalizedWeights = normalizeSkinWeights(this.mesh.joints, this.mesh.weights, sk.count, `${model.name}: mesh`).renormalized;
    this.skinJoints = this.mesh.joints;
    this.skinWeights = this.mesh.weights;
    this.positions = Float32Array.from(src.positions);
    this.normals = Float32Array.from(src.normals);
    this.vertexLists = vertexLists;

    const sj = this.skinning;
    sj.skinMatrices = sk.skinMatrices;
    sj.positionsIn = src.positions; sj.normalsIn = src.normals;
    sj.joints = this.mesh.joints; sj.weights = this.mesh.weights;
    sj.positionsOut = this.positions; sj.normalsOut = this.normals;
    sj.count = this.vertexCount;
    sj.kernel = this.options.kernel;
    sj.validate();
    this.deformJob.skinning = sj;
    this.deformJob.skeleton = this.skeleton;
    this.deformJob.positions = this.positions;
    this.deformJob.normals = this.normals;

    this.pose = { translations: sk.localTranslations, rotations: sk.localRotations, scales: sk.localScales };
    this.animatedPose = createLocalPose(model.skeleton);
    copyLocalPose(this.animatedPose, { translations: sk.restTranslations, rotations: sk.restRotations, scales: sk.restScales });
    this.measuredOffsets = sk.offsets;
    this.plannedOffsets = new Float64Array(sk.offsets.length);
    this.clips = model.clips ?? [];
    this.player = new ClipPlayer(model.skeleton, this.clips, this.animatedPose);
    this.children = childrenLists(sk.parents);
    this.planner = new LimbPlanner(sk, this.children, this.plannedOffsets);
    this.offsetsJob.children = this.children;
    this.offsetsJob.offsets = this.measuredOffsets;

    this.pathScratch = new Int32Array(sk.count);
    this.limbs = createLimbs(sk, rig);
    const chainBones = new Set<number>();
    for (const l of this.limbs) for (const b of l.chain.joints) chainBones.add(b);
    this.chainBones = Int32Array.from([...chainBones].sort((a, b) => a - b));
    this.installLattices();
    this.skeleton.resetPose();
    this.skeleton.updateWorld();
    measureLimbs(this.limbs, sk, this.lattices);
    this.deform(true);
    this.modelHeight = restHeight(this.restSkinned());
    this.deformJob.tolerance = this.options.deformTolerance * this.modelHeight; // world units
    this.buildCollision();
  }

  /** The rest pose's skinned world positions (a new array; the pose is restored after). */
  private restSkinned(): Float32Array {
    const sk = this.skeleton, restore = savePose(sk);
    const rest = new Float32Array(this.positions.length);
    sk.resetPose(); sk.offsets.fill(0); sk.updateWorld();
    this.skinning.positionsOut = rest; this.skinning.normalsOut = new Float32Array(rest.length);
    this.skinning.run();
    this.skinning.positionsOut = this.positions; this.skinning.normalsOut = this.normals;
    restore();
    return rest;
  }

  /** (Re)builds the colliders for options.colliders at the rest pose (issue 10; motion.ts); the planner plans with them. */
  private buildCollision(): void {
    const sk = this.skeleton, restore = savePose(sk);
    const rest = this.options.colliders !== 'none' ? this.restSkinned() : this.positions;
    this.collision = buildCollision({
      mode: this.options.colliders, skeleton: sk, mesh: this.mesh, rig: this.rig, fileColliders: this.model.colliders ?? [],
      restPositions: rest, height: this.modelHeight, marginFraction: this.options.collisionMargin,
      limbs: this.limbs.map((l) => ({ chain: l.chain, elasticBones: l.elastic.map((li) => this.lattices[li].bone) })), lattices: this.lattices,
    });
    this.planner.collision = this.collision;
    restore();
  }

  // ---------------------------------------------------------------- building

  private installLattices(): void {
    const sk = this.skeleton;
    const built = buildLattices(sk, this.mesh, this.rig, this.options, this.vertexLists, this.positions, this.normals);
    this.lattices = built.lattices;
    attachLattices(this.limbs, sk, this.rig, built.latticeOfBone);
    this.planner.lattices = this.lattices;
    this.offsetsJob.lattices = this.lattices;
    this.offsetsJob.validate();
    this.ranges = offsetRanges(this.lattices, this.children, sk.subtreeEnd);
    this.deformJob.lattices = this.lattices;
    this.deformJob.validate();
  }

  // ---------------------------------------------------------------- public API

  /**
   * Warnings about the rig as built (src/core/rig/check.ts): the rig runs,
   * but something will look wrong. The seam test deforms a probe copy of this
   * character (same model, rig, options and vertex lists) with each elastic
   * lattice held at the probe stretch in turn; this character is not touched.
   *
   * `inPlace`: deform this character as the probe instead of a new copy, for a
   * caller that built it for the purpose and has run nothing on it yet (no
   * update, pose, option or lattice change since it was built): the same
   * warnings, without building a second character (rigWarnings took 11.8% of
   * the samples of 5 CPU profiles of `elastic-ffd inspect CesiumMan.glb`, 5.1%
   * after). It is left reset(): a new character's state (reset.test.ts,
   * rig-warnings-inplace.test.ts), but for the `forcedDeforms` count, which
   * counts the probe's forced steps too (the deform pool compares it with its
   * own count, never with a new character's). The same because the probe starts as
   * this one stands when built: both ran the same constructor (cpuDeform
   * changes nothing in it) and each step below (refresh()) forces the deform
   * step whatever cpuDeform says. test/cli/inspect.test.ts compares the two on
   * the built-in character and six shared models.
   */
  rigWarnings(probeStretch = Math.min(2, this.options.maxStretch), inPlace = false): RigWarning[] {
    const probes: (SeamProbe | null)[] = this.lattices.map(() => null);
    if (probeStretch > 1) {
      const probe = inPlace ? this : new Character(this.model, this.rig, { ...this.options, cpuDeform: true }, this.vertexLists);
      const rest = Float32Array.from(probe.positions);
      probe.lattices.forEach((lat, i) => {
        if (!lat.elastic) return;
        lat.setStretchTarget(probeStretch, probe.exponent());
        lat.snapToTargets();
        probe.refresh();
        probes[i] = { rest, stretched: Float32Array.from(probe.positions), lambda: probeStretch, extra: (probeStretch - 1) * worldLength(probe.skeleton, lat) };
        lat.setStretchTarget(1, 0);
        lat.snapToTargets();
      });
      if (inPlace) this.reset();
    }
    return checkRig({ mesh: this.mesh, vertexCount: this.vertexCount, lattices: this.lattices, limbs: this.limbs, volumePreservation: this.options.volumePreservation, probes });
  }

  /** Sum over lattices of the vertices each deforms (a vertex in two lattices counts twice). */
  get deformedVertexCount(): number {
    let n = 0;
    for (const l of this.lattices) n += l.vertexCount;
    return n;
  }

  /** Changes options; a new degree or selection mode rebuilds the lattices (their motion restarts at rest). */
  setOptions(partial: Partial<CharacterOptions>): void {
    const before = this.options;
    const next = resolveOptions({ ...before, ...partial }, partial);
    this.options = next;
    if (next.cpuDeform && !before.cpuDeform) this.deformJob.force = true; // the output went stale meanwhile
    this.deformJob.tolerance = next.deformTolerance * this.modelHeight; // world units (a new value recomputes every kept result: deform.ts)
    if (next.kernel !== before.kernel) {
      this.skinning.kernel = next.kernel; this.skinning.validate(); // validate() packs the weights for 'wasm'
      for (const l of this.lattices) l.job.kernel = next.kernel;
    }
    const rebuild = JSON.stringify(before.degree) !== JSON.stringify(next.degree) || before.selection !== next.selection;
    if (rebuild) {
      const stretch = this.lattices.map((l) => l.stretchTarget);
      this.installLattices();
      this.lattices.forEach((l, i) => { l.setStretchTarget(stretch[i] ?? 1, this.exponent()); l.snapToTargets(); });
      this.buildCollision();
      return;
    }
    const profileChanged = JSON.stringify(before.stiffnessProfile) !== JSON.stringify(next.stiffnessProfile) || JSON.stringify(before.latticeDynamics) !== JSON.stringify(next.latticeDynamics);
    for (const l of this.lattices) {
      const dyn = latticeDynamicsFor(l.boneName, this.rig, next); // per-lattice dynamics (issue 10)
      l.springs.setOptions(latticeSpringOptions(next, dyn));
      if (profileChanged) l.setStiffnessProfile(dyn.stiffnessProfile);
      l.inertia = next.inertia;
      l.springs.wake();
    }
    if (before.colliders !== next.colliders || before.collisionMargin !== next.collisionMargin) this.buildCollision();
  }

  /**
   * A poke (issue 10): the lattice nearest to `point` (world) gets the
   * velocity change `impulse` (world units/s) on its control points, with a
   * falloff (motion.ts). Returns the lattice's index, -1 when there is none.
   */
  poke(point: ArrayLike<number>, impulse: ArrayLike<number>): number {
    for (let a = 0; a < 3; a++) {
      if (!Number.isFinite(point[a])) throw new ElasticFFDError('poke: point', `expected three finite numbers, got [${Array.from(point).join(', ')}]`);
      if (!Number.isFinite(impulse[a])) throw new ElasticFFDError('poke: impulse', `expected three finite numbers, got [${Array.from(impulse).join(', ')}]`);
    }
    return this.forces.poke(this.lattices, this.skeleton.world, point, impulse);
  }

  /** World scale of gravity and wind (options.forceUnits). */
  get forceScale(): number {
    return this.options.forceUnits === 'model' ? this.modelHeight / REFERENCE_HEIGHT : 1;
  }

  /** A limb's index from its name or index; throws an ElasticFFDError naming `where` (the field the limb came from). */
  limbIndex(limb: number | string, where = 'limb'): number {
    let i = -1;
    if (typeof limb === 'number') i = limb;
    else for (let k = 0; k < this.limbs.length && i < 0; k++) if (this.limbs[k].name === limb) i = k; // (no closure: reach() calls this each frame)
    if (!(i >= 0 && i < this.limbs.length)) {
      throw new ElasticFFDError(where, `unknown limb ${JSON.stringify(limb)} (limbs: ${this.limbs.map((l) => l.name).join(', ') || 'none'})`);
    }
    return i;
  }

  /** Sets (or with null releases) the goal of a limb, world space. */
  reach(limb: number | string, target: ArrayLike<number> | null): void {
    const i = this.limbIndex(limb);
    const l = this.limbs[i];
    if (target === null) {
      if (l.target) { l.target = null; l.reached = false; l.settling = true; this.emit('released', i); }
      return;
    }
    if (!(Number.isFinite(target[0]) && Number.isFinite(target[1]) && Number.isFinite(target[2]))) {
      throw new ElasticFFDError('target', `expected three finite numbers, got [${Array.from(target as ArrayLike<number>).join(', ')}]`);
    }
    if (!l.target) {
      l.target = l.goal;
      this.handPosition(l.ikTarget, i);
    }
    const g = l.target; // (not vec3.set: its float arguments are boxed where V8 does not inline it)
    g[0] = target[0]; g[1] = target[1]; g[2] = target[2];
    l.reached = false;
    l.settling = false;
  }

  /**
   * Moves the goal of a limb that is reaching, without starting the reach
   * over: `reached` stays as it is (a carried object, a dragged target), and
   * once reached the IK aims at the new goal at once.
   * A limb that is not reaching starts to, as with reach().
   */
  moveTarget(limb: number | string, target: ArrayLike<number>): void {
    const i = this.limbIndex(limb);
    const l = this.limbs[i];
    if (!l.target) { this.reach(i, target); return; }
    if (!(Number.isFinite(target[0]) && Number.isFinite(target[1]) && Number.isFinite(target[2]))) {
      throw new ElasticFFDError('target', `expected three finite numbers, got [${Array.from(target as ArrayLike<number>).join(', ')}]`);
    }
    vec3.set(l.target, target[0], target[1], target[2]);
    // The hand holds what it reached: its IK target follows the object
    // directly instead of easing toward it (only the springs may lag).
    if (l.reached) vec3.copy(l.ikTarget, l.target);
  }

  /** The limb whose chain root is nearest to `target` (ties: the first). */
  nearestLimb(target: ArrayLike<number>): number {
    let best = -1, bestD = Infinity;
    const p = vec3.set(this.w, target[0], target[1], target[2]);
    this.limbs.forEach((_, i) => {
      const d = vec3.distance(this.chainRoot(this.v, i), p);
      if (d < bestD) { bestD = d; best = i; }
    });
    return best;
  }

  /** World position of the limb's effector (the hand). */
  handPosition<T extends Float64Array | number[]>(out: T, limb: number): T {
    effectorPosition(out, this.skeleton, this.limbs[limb].chain);
    return out;
  }

  /**
   * Where the animation alone has the limb's hand this frame (world space):
   * the effector of the animated pose, without the IK corrections and the
   * stretch: where a released arm goes back to. With no animation, the rest
   * pose's. Allocates nothing.
   */
  animatedHandPosition<T extends Float64Array | number[]>(out: T, limb: number): T {
    const sk = this.skeleton, l = this.limbs[limb], j = l.chain.joints;
    const first = j[0], eff = j[j.length - 1];
    const path = this.pathScratch;
    let n = 0;
    for (let b = eff; ; b = sk.parents[b]) { path[n++] = b; if (b === first) break; }
    const m = this.m4a, tmp = this.m4b, pose = this.animating() ? this.animatedPose : null;
    const p = sk.parents[first];
    if (p >= 0) m.set(sk.world.subarray(16 * p, 16 * p + 16)); else m.set(sk.rootMatrix);
    for (let k = n - 1; k >= 0; k--) {
      const b = path[k];
      const T = pose ? pose.translations : sk.restTranslations, R = pose ? pose.rotations : sk.restRotations, S = pose ? pose.scales : sk.restScales;
      const t = this.v, q = this.q4, sc = this.w;
      t[0] = T[3 * b]; t[1] = T[3 * b + 1]; t[2] = T[3 * b + 2];
      q[0] = R[4 * b]; q[1] = R[4 * b + 1]; q[2] = R[4 * b + 2]; q[3] = R[4 * b + 3];
      sc[0] = S[3 * b]; sc[1] = S[3 * b + 1]; sc[2] = S[3 * b + 2];
      mat4.fromRotationTranslationScale(tmp, q, t, sc);
      mat4.multiply(m, m, tmp);
    }
    const e = l.baseEffector;
    out[0] = m[0] * e[0] + m[4] * e[1] + m[8] * e[2] + m[12];
    out[1] = m[1] * e[0] + m[5] * e[1] + m[9] * e[2] + m[13];
    out[2] = m[2] * e[0] + m[6] * e[1] + m[10] * e[2] + m[14];
    return out;
  }

  /** World position of the limb's own root joint (the shoulder of an arm): where its reach is measured from. */
  chainRoot<T extends Float64Array | number[]>(out: T, limb: number): T {
    const l = this.limbs[limb];
    this.skeleton.jointPosition(out, l.chain.joints[l.ownRoot]);
    return out;
  }

  /** Reach from chainRoot at rest length (straight, not counting the lean of shared joints), world units. */
  restReach(limb: number): number {
    return this.limbs[limb].restReachLength;
  }

  /** Reach with every elastic segment at maxStretch, world units. */
  maxReach(limb: number): number {
    const l = this.limbs[limb];
    return l.restReachLength + (this.options.maxStretch - 1) * l.elasticLength;
  }

  on(event: CharacterEvent, cb: (limb: number) => void): () => void {
    this.listeners[event].push(cb);
    return () => { const a = this.listeners[event]; const k = a.indexOf(cb); if (k >= 0) a.splice(k, 1); };
  }

  /**
   * Moves the whole character by (dx, dy, dz), world units, in one frame: the
   * root transform, and the goals and IK targets of reaching limbs with it.
   * The springs live in bone space and the lattices' motion history (their
   * inertia) moves with the character, so nothing whips and no velocity is lost.
   */
  moveBy(dx: number, dy: number, dz: number): void {
    if (!(Number.isFinite(dx) && Number.isFinite(dy) && Number.isFinite(dz))) throw new ElasticFFDError('moveBy', `expected three finite numbers, got ${dx}, ${dy}, ${dz}`);
    const r = this.skeleton.rootMatrix;
    r[12] += dx; r[13] += dy; r[14] += dz;
    for (const l of this.limbs) {
      l.ikTarget[0] += dx; l.ikTarget[1] += dy; l.ikTarget[2] += dz;
      if (l.target) { l.target[0] += dx; l.target[1] += dy; l.target[2] += dz; }
    }
    for (const lat of this.lattices) lat.moveHistory(dx, dy, dz);
    this.skeleton.updateWorld();
  }

  /** Puts every lattice on its targets at rest and forgets motion history (after moving the character far). */
  teleport(): void {
    for (const l of this.lattices) { l.snapToTargets(); l.resetInertia(); }
  }

  // ---------------------------------------------------------------- animation

  /**
   * Plays one of the model's clips (by name or index) from `options.time`
   * (default 0), cross-fading from what played before (or from the rest pose)
   * over `options.crossFade` seconds (default: the crossFade option). Throws,
   * listing the valid clips, for an unknown one. The reach layers on top.
   */
  play(clip: string | number, options: PlayOptions = NO_PLAY_OPTIONS): void {
    this.player.play(clip, options, this.options); // (no object made per call: play() runs during playback)
  }

  /** Stops the clip: the pose returns to rest over `crossFade` seconds (default: the crossFade option). */
  stop(crossFade = this.options.crossFade): void {
    this.player.stop(crossFade);
  }

  /** Freezes the clip's clock (the reach, springs and events go on). */
  pause(): void { this.player.paused = true; }
  resume(): void { this.player.paused = false; }
  get paused(): boolean { return this.player.paused; }

  /** Moves the clip's clock to `time` seconds (looping clips wrap). Applied by the next update() or refresh(). */
  seek(time: number): void { this.player.seek(time); }

  /** Clip playback speed (1 = authored; 0 holds; negative plays backwards). */
  setClipSpeed(speed: number): void {
    if (!Number.isFinite(speed)) throw new ElasticFFDError('clipSpeed', `expected a finite number, got ${speed}`);
    this.player.speed = speed;
  }
  get clipSpeed(): number { return this.player.speed; }

  /** Name of the playing clip, or null. */
  get clip(): string | null { return this.player.currentName; }
  /** Index of the playing clip in `clips`, -1 for none. */
  get clipIndex(): number { return this.player.current; }
  /** Clock of the playing clip, seconds (not wrapped). */
  get clipTime(): number { return this.player.time; }

  /** Index of a clip by name or index; throws listing the valid ones. */
  findClip(clip: string | number, where = 'clip'): number { return this.player.clipIndex(clip, where); }

  /**
   * Drives the animation from the caller's pose instead of a clip (three.js
   * AnimationMixer, a network feed...): each update() copies `pose` (local
   * TRS, 3/4/3 per bone in this skeleton's order) as the animated pose. null
   * goes back to the clip player. The caller writes the pose before update().
   */
  setInputPose(pose: LocalPose | null): void {
    if (pose) {
      const n = this.skeleton.count;
      const check = (f: keyof LocalPose, per: number): void => {
        const a = pose[f];
        if (!(a instanceof Float64Array) || a.length !== per * n) throw new ElasticFFDError(`setInputPose: pose.${f}`, `expected a Float64Array of ${per * n} values (${per} per bone for ${n} bones), got ${a instanceof Float64Array ? `a length of ${a.length}` : String(a)}`);
      };
      check('translations', 3); check('rotations', 4); check('scales', 3);
    }
    this.inputPose = pose;
  }

  /**
   * Recomputes the output (offsets, skeleton, skinning, lattices) from the
   * current pose and control points without advancing time: after editing the
   * pose or a lattice by hand, or while paused.
   */
  refresh(): void {
    this.measureOffsets();
    this.skeleton.updateWorld();
    this.deform(true);
  }

  /**
   * Goals cleared, springs at rest, the pose back to the animation's (the rest
   * pose when nothing plays). The limbs, lattices and springs are then in the
   * state a new character starts in (their motion and step history
   * forgotten, no hierarchy offset, the effector points at rest): a
   * scenario after reset() gives a new character's frames, bit for bit
   * (test/core/character/reset.test.ts). The clip's clock and simTime go on.
   */
  reset(): void {
    for (const l of this.limbs) {
      l.target = null; l.reached = false; l.settling = false; l.stretch = 1; l.stretchTarget = 1; l.solvedStretch = 1;
      l.weight = 0; l.fade = 0; l.hasSolution = false;
    }
    this.skeleton.resetPose();
    if (this.animating()) { this.sampleAnimation(); copyLocalPose(this.pose, this.animatedPose); }
    for (const l of this.lattices) l.resetToRest();
    // the hierarchy offsets and the effector points as a new character has them (no lattice displaced)
    this.measuredOffsets.fill(0);
    this.plannedOffsets.fill(0);
    this.skeleton.offsets = this.measuredOffsets;
    for (const l of this.limbs) l.chain.effectorOffset.set(l.baseEffector);
    this.skeleton.updateWorld();
    this.deform(true);
  }

  /**
   * Advances the character by `dt` seconds of frame time (scaled by
   * options.timeScale). A huge dt (a tab hidden for a while) is absorbed: IK
   * easing uses at most 0.1 s, and the springs cap their sub-steps.
   */
  update(dt: number): void {
    if (!(dt >= 0) || !Number.isFinite(dt)) throw new ElasticFFDError('dt', `expected a finite time step >= 0 s, got ${dt}`);
    const o = this.options;
    const h = dt * o.timeScale;
    const ease = Math.min(h, 0.1);
    this.simTime += h;
    const sk = this.skeleton;
    // this.exponent(), written out: a float returned by a call V8 does not inline is boxed (16 B)
    const exponent = o.volumePreservation ? Math.min(0, Math.max(-1, o.volumeExponent)) : 0;

    const clock = this.clock;
    clock[0] = h; clock[1] = ease;

    // 1. sample: the IK-corrected pose starts from the animated one
    this.player.advance(clock);
    const animating = this.animating();
    if (animating || this.wasAnimating) { // (once more after a fade to rest ends: the pose lands on rest)
      this.sampleAnimation();
      copyLocalPose(this.pose, this.animatedPose);
      this.wasAnimating = animating;
    } else {
      // Nothing animates: the chains start from rest (other bones keep what the caller posed).
      const r = sk.localRotations, rest = sk.restRotations, cb = this.chainBones;
      for (let i = 0; i < cb.length; i++) { const q = cb[i] * 4; r[q] = rest[q]; r[q + 1] = rest[q + 1]; r[q + 2] = rest[q + 2]; r[q + 3] = rest[q + 3]; }
    }

    // 2. local-to-model, once for every bone (the caller may also have moved rootMatrix);
    // world matrices only until step 6: nothing reads a skin matrix before the deform
    sk.offsets = this.measuredOffsets;
    sk.updateWorld(0, sk.count, false);

    // 3. IK corrections, planned with the planned offsets
    this.plannedOffsets.set(this.measuredOffsets);
    sk.offsets = this.plannedOffsets;
    this.planner.run(this.limbs, o, clock);
    sk.offsets = this.measuredOffsets;

    // 4. springs
    for (let i = 0; i < this.limbs.length; i++) {
      const limb = this.limbs[i], el = limb.elastic;
      for (let e = 0; e < el.length; e++) this.lattices[el[e]].setStretchTarget(limb.stretchTarget, exponent, !limb.target);
    }
    this.stepLattices();

    // 5-6. measured hierarchy offsets, then the subtrees they move
    this.measureOffsets();
    this.planner.correct(this.limbs, o);
    const R = this.ranges;
    for (let k = 0; k < R.length; k += 2) sk.updateWorld(R[k], R[k + 1], false);
    sk.updateSkinMatrices(); // once per frame, every bone (steps 2-6 wrote world matrices only)
    for (let i = 0; i < this.lattices.length; i++) this.lattices[i].trackInertia(clock);
    this.constrainLattices(); // control points out of the colliders (issue 10)

    // 7. skinning and lattices, then the reaching limbs' vertices out of the colliders (issue 10)
    this.deform(false);
    this.projectLimbs();

    // 8. stretch readout and events
    for (let i = 0; i < this.limbs.length; i++) {
      const limb = this.limbs[i];
      let s = 1;
      for (let e = 0; e < limb.elastic.length; e++) { // measured this frame; the ratio farthest from 1 (a squash reads below 1)
        const lat = this.lattices[limb.elastic[e]], r = (lat.length + lat.tailOffset) / lat.length;
        if (Math.abs(r - 1) > Math.abs(s - 1)) s = r;
      }
      limb.stretch = s;
      if (limb.target && !limb.reached) {
        const v = this.handPosition(this.v, i), g = limb.target, dx = v[0] - g[0], dy = v[1] - g[1], dz = v[2] - g[2];
        // vec3.distance written out: its float result is boxed (16 B) where V8 does not inline it
        if (Math.sqrt(dx * dx + dy * dy + dz * dz) <= o.reachedTolerance * limb.restReachLength) { limb.reached = true; this.emit('reached', i); }
      }
      if (limb.settling && this.limbAtRest(limb)) { limb.settling = false; this.emit('settled', i); }
    }
  }

  // ---------------------------------------------------------------- internals

  /**
   * The lattices' spring step: every lattice's control points advance by h
   * seconds toward their targets. Gravity and wind are written into the
   * springs first (issue 10, motion.ts; nothing when both are zero).
   */
  private stepLattices(): void {
    const mc = this.motionClock;
    mc[0] = this.simTime; mc[1] = this.options.forceUnits === 'model' ? this.modelHeight / REFERENCE_HEIGHT : 1; // this.forceScale
    this.forces.write(this.lattices, this.skeleton.world, this.options, mc);
    for (let i = 0; i < this.lattices.length; i++) this.lattices[i].stepSprings(this.clock);
  }

  /** Lattice control points out of the colliders (issue 10; collide/limb.ts). */
  private constrainLattices(): void {
    const c = this.collision;
    if (!c) return;
    c.colliders.update(this.skeleton.world);
    const w = this.skeleton.world, st = c.scratch;
    for (let i = 0; i < this.lattices.length; i++) {
      const lat = this.lattices[i];
      // cull: no collider within reach of the (stretched) bone segment, world units
      const o = lat.bone * 16, t = lat.tail, s = 1 + Math.max(0, lat.tailOffset) / lat.length, scale = Math.sqrt(w[o] * w[o] + w[o + 1] * w[o + 1] + w[o + 2] * w[o + 2]);
      const qx = w[o] * t[0] * s + w[o + 4] * t[1] * s + w[o + 8] * t[2] * s + w[o + 12];
      const qy = w[o + 1] * t[0] * s + w[o + 5] * t[1] * s + w[o + 9] * t[2] * s + w[o + 13];
      const qz = w[o + 2] * t[0] * s + w[o + 6] * t[1] * s + w[o + 10] * t[2] * s + w[o + 14];
      let near = false;
      const pq = this.segment; // the bone segment and the reach: nearAt takes arrays (float arguments are boxed where V8 does not inline)
      pq[0] = w[o + 12]; pq[1] = w[o + 13]; pq[2] = w[o + 14]; pq[3] = qx; pq[4] = qy; pq[5] = qz; pq[6] = c.latticeReach[i] * scale + c.margin;
      for (let k = 0; k < c.colliders.count && !near; k++) near = c.colliders.nearAt(k, pq, st);
      if (!near) continue;
      const before = lat.changed;
      c.scratch[7] = c.margin;
      constrainSprings(lat.springs, lat.volume.controlPoints, lat.world, c.inv, c.colliders, c.latticeSkip[i], c.scratch);
      lat.changed = before || lat.changed;
    }
  }

  /** The reaching limbs' deformed vertices out of the colliders; sets `penetration` (issue 10). */
  private projectLimbs(): void {
    const c = this.collision;
    this.penetration = 0;
    if (!c || !this.options.cpuDeform) return;
    let worst = 0;
    // reaching limbs, and released ones on their way back (a limb at rest starts outside)
    for (let i = 0; i < c.limbs.length; i++) {
      const lc = c.limbs[i], l = this.limbs[i];
      if (lc && (l.target || l.settling)) { lc.projectVertices(this.positions); worst = Math.max(worst, lc.depthBefore); }
    }
    // what is left after the projection (0 unless two colliders enclose a vertex)
    let left = 0;
    if (worst > 0) {
      for (let i = 0; i < c.limbs.length; i++) { const lc = c.limbs[i]; if (lc && (this.limbs[i].target || this.limbs[i].settling)) left = Math.max(left, lc.penetration(this.positions)); }
      this.outputVersion++;
      // the output was written after the deform step: it is no longer what its inputs give (the step keeps unmoved vertices)
      this.deformJob.force = true;
    }
    this.penetration = left;
  }

  /** A clip plays (or fades out) or an input pose drives the animation. */
  private animating(): boolean {
    return this.inputPose !== null || this.player.current >= 0 || this.player.fading;
  }

  private sampleAnimation(): void {
    if (this.inputPose) copyLocalPose(this.animatedPose, this.inputPose);
    else this.player.sample();
  }

  private exponent(): number {
    return this.options.volumePreservation ? Math.min(0, Math.max(-1, this.options.volumeExponent)) : 0;
  }

  /** The hierarchy offsets job (into measuredOffsets), and the effector point of limbs whose effector bone stretches. */
  private measureOffsets(): void {
    this.offsetsJob.run();
    for (let i = 0; i < this.limbs.length; i++) {
      const limb = this.limbs[i];
      if (limb.effectorLattice < 0) continue;
      // stretchEffector(limb, lat, lat.tailOffset / lat.length), written out: its float argument is
      // boxed (16 B) where V8 does not inline the call
      const lat = this.lattices[limb.effectorLattice], b = limb.baseEffector, d = lat.dir, e = limb.chain.effectorOffset;
      const a = (lat.tailOffset / lat.length) * (b[0] * d[0] + b[1] * d[1] + b[2] * d[2]);
      e[0] = b[0] + a * d[0]; e[1] = b[1] + a * d[1]; e[2] = b[2] + a * d[2];
    }
  }

  private limbAtRest(limb: Limb): boolean {
    if (limb.weight > 0) return false;
    for (let e = 0; e < limb.elastic.length; e++) if (!this.lattices[limb.elastic[e]].springs.sleeping) return false;
    return true;
  }

  private deform(force: boolean): void {
    if (!this.options.cpuDeform && !force) return;
    if (force) { this.deformJob.force = true; this.forcedDeforms++; }
    if (this.deformJob.run()) this.outputVersion++;
  }

  private emit(event: CharacterEvent, limb: number): void {
    const cbs = this.listeners[event];
    for (let k = 0; k < cbs.length; k++) cbs[k](limb);
  }
}

const NO_PLAY_OPTIONS: PlayOptions = Object.freeze({});

function dynamicsOf(rig: RigDesc): Partial<CharacterOptions> {
  const d = rig.dynamics ?? {};
  const out: Partial<CharacterOptions> = {};
  if (d.frequency !== undefined) out.frequency = d.frequency;
  if (d.dampingRatio !== undefined) out.dampingRatio = d.dampingRatio;
  if (d.integrator !== undefined) out.integrator = d.integrator;
  if (d.maxStretch !== undefined) out.maxStretch = d.maxStretch;
  if (d.volumeExponent !== undefined) { out.volumeExponent = d.volumeExponent; out.volumePreservation = d.volumeExponent !== 0; }
  return out;
}

/** Saves the skeleton's pose (local TRS and offsets); the returned function puts it back and updates the world. */
function savePose(sk: Skeleton): () => void {
  const t = Float64Array.from(sk.localTranslations), r = Float64Array.from(sk.localRotations), sc = Float64Array.from(sk.localScales), off = Float64Array.from(sk.offsets);
  return () => { sk.localTranslations.set(t); sk.localRotations.set(r); sk.localScales.set(sc); sk.offsets.set(off); sk.updateWorld(); };
}

/** Largest extent of the bounding box of world positions (3 per vertex). */
function restHeight(p: Float32Array): number {
  const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
  for (let i = 0; i < p.length; i += 3) for (let a = 0; a < 3; a++) { if (p[i + a] < lo[a]) lo[a] = p[i + a]; if (p[i + a] > hi[a]) hi[a] = p[i + a]; }
  const h = Math.max(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]);
  return h > 0 ? h : 1;
}

/** Validates options against the schema (src/core/options/character.ts), naming the one at fault (`options.<name>`); `changed`: the keys the caller gave (an unknown one is refused). The motion options are checked by checkMotionOptions (motion.ts). */
export function resolveOptions(o: CharacterOptions, changed: object = o): CharacterOptions {
  checkMotionOptions(o); // gravity, wind, per-lattice dynamics, colliders (motion.ts)
  const rest: Record<string, unknown> = {};
  for (const [k, v] of Object.entries(changed)) if (!(k in MOTION_DEFAULTS)) rest[k] = v;
  checkOptions<Omit<CharacterOptions, keyof MotionOptions>>('options', CHARACTER_OPTIONS, o, rest);
  checkVerletStability(o, changed);
  return o;
}
