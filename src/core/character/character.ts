/**
 * The elastic character: owns the per-frame update and every buffer it needs.
 *
 * One frame, `update(dt)`, in this order:
 *   1. targets   each reaching limb's IK target moves toward its goal;
 *   2. IK        CCD orients the chain, planning with the stretched lengths it
 *                will need: a solve at rest length, then the residual is
 *                turned into a stretch of the elastic segments (clamped to
 *                maxStretch) and the chain is solved again with it. Each
 *                frame's solve starts from the rest pose (`ikFromRest`), so
 *                the pose is a function of the target alone: measured on the
 *                built-in character, hand paths at 30 and 144 fps differ by
 *                < 1 mm, against 7 mm when CCD is warm-started from the
 *                previous frame (it then converges along a path that depends
 *                on the frame rate);
 *   3. springs   the stretched lattice is the springs' target; the control
 *                points move toward it (fixed internal step);
 *   4. hierarchy offsets  each elastic bone's children are translated along
 *                the bone by the current stretch of the lattice's far end
 *                (paper 3.1), read from the same control points that deform
 *                the mesh, so the forearm and the hand meet without a gap;
 *   5. skeleton  one forward loop: world and skin matrices;
 *   6. skinning  linear blend skinning of all vertices (positions, normals);
 *   7. lattices  each bone lattice deforms its selected vertices in bone space;
 *   8. output    `positions` and `normals`, world space.
 * Secondary motion (issue 10, motion.ts and src/core/collide): with colliders
 * on, step 2 aims at the target moved out of the body and ends with the
 * planning pass around it; step 3 starts by writing gravity and wind into the
 * springs (nothing when both are zero); after step 5 the lattices' control
 * points are projected out of the colliders, and after step 7 the reaching
 * limbs' vertices (`penetration` is what is left).
 * (The issue's order puts springs after the offsets; measuring the offsets on
 * the control points after this frame's spring step keeps offsets and
 * deformation consistent in the same frame, one frame less of lag.)
 *
 * Nothing is allocated in `update()` in steady state: every scratch vector is
 * created in the constructor. `test/core/character/allocation.test.ts` bounds
 * heap growth over 10,000 frames (under 512 B per frame: V8 still boxes some
 * float arguments of non-inlined calls).
 */
import { ElasticFFDError } from '../errors.ts';
import { createChain, effectorPosition, solveCCD, type CCDChain, type CCDResult, type JointLimit } from '../ik/index.ts';
import { quat, vec3 } from '../math/index.ts';
import type { CharacterModel, SkinnedMeshDesc } from '../model.ts';
import { LATTICE_RIG_DEFAULTS, type LatticeRigDesc, type RigDesc, type SelectionDesc } from '../rig/types.ts';
import { Skeleton } from '../skeleton/index.ts';
import { SkinningJob, normalizeSkinWeights } from '../skinning/index.ts';
import { BoneLattice } from '../deformer/bone-lattice.ts';
import { selectVertices } from '../deformer/selection.ts';
import { checkRig, type RigWarning, type SeamProbe } from '../rig/check.ts';
import { CHARACTER_DEFAULTS, type CharacterOptions } from './options.ts';
import { constrainSprings } from '../collide/index.ts';
import { MOTION_DEFAULTS, MotionForces, type MotionOptions, REFERENCE_HEIGHT, buildCollision, checkMotionOptions, latticeDynamicsFor, type CollisionState } from './motion.ts';
import { CHARACTER_OPTIONS } from '../options/character.ts';
import { checkOptions } from '../options/schema.ts';
import { checkVerletStability, springOptionsOf } from '../springs/springs.ts';

export type CharacterEvent = 'reached' | 'released' | 'settled';

/** Runtime state of one reaching limb. */
export interface Limb {
  readonly name: string;
  /** IK chain bone indices, root .. effector. */
  readonly chain: CCDChain;
  /** Elastic lattices of this limb (indices into Character.lattices). */
  readonly elastic: number[];
  /** The goal the user set (world space), or null. */
  target: Float64Array | null;
  /** Where the IK aims this frame (moves toward target). */
  readonly ikTarget: Float64Array;
  /**
   * Current stretch ratio of its elastic segments (1 = rest): the ratio of the
   * segment farthest from 1, so the squash after a release reads below 1.
   */
  stretch: number;
  /** Stretch the IK asked for this frame. */
  stretchTarget: number;
  /** Residual distance of the last IK solve (world units). */
  residual: number;
  reached: boolean;
  settling: boolean;
  /** Rest reach: chain root to effector, straight, world units at rest. */
  restReachLength: number;
  /** Sum of the rest lengths of the elastic segments, world units. */
  elasticLength: number;
  /**
   * Index in the chain of the limb's own root: the first joint no other limb
   * shares (the shoulder of an arm whose chain starts at the spine). Reach is
   * measured from there; the shared joints only lean.
   */
  ownRoot: number;
  /** Per chain joint: 1 if another limb's chain has it too. */
  shared: Uint8Array;
  /** Effector point at rest, in the effector bone's space (chain.effectorOffset is this, stretched). */
  baseEffector: Float64Array;
  /** Lattice index when the effector bone itself stretches (a one-bone limb), else -1. */
  effectorLattice: number;
}

export class Character {
  readonly model: CharacterModel;
  readonly rig: RigDesc;
  readonly skeleton: Skeleton;
  /** World-space output, 3 per vertex, model.mesh order. Owned here; a renderer may share it. */
  readonly positions: Float32Array;
  readonly normals: Float32Array;
  readonly limbs: Limb[] = [];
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
  options: CharacterOptions;
  simTime = 0;
  /** Incremented whenever positions/normals are rewritten (a renderer uploads only then). */
  outputVersion = 0;
  private dirty = true;
  private readonly lastSkin: Float64Array;

  private readonly mesh: SkinnedMeshDesc;
  private readonly skinning = new SkinningJob();
  private readonly listeners: Record<CharacterEvent, ((limb: number) => void)[]> = { reached: [], released: [], settled: [] };
  private readonly ccdResult: CCDResult = { residual: 0, iterations: 0, reached: false };
  private readonly ccdOptions = { iterations: 12, tolerance: 1e-4 };
  private readonly v = new Float64Array(3);
  private readonly w = new Float64Array(3);
  private readonly q = new Float64Array(4);
  private readonly restPose: Float64Array;
  private readonly latticeOfBone: Int32Array;
  private readonly solvedThisFrame: Uint8Array;
  private readonly savedWeights: Float64Array; // scratch: one chain's CCD weights while shared joints are locked
  private readonly childrenOf: Int32Array[];
  private readonly vertexLists: Map<string, ArrayLike<number>>;
  // --- secondary motion and colliders (issue 10; motion.ts) ---
  /** Rest height of the model (largest extent of its rest-pose bounding box), world units. */
  readonly modelHeight: number;
  /** Colliders and each limb's collision state; null when options.colliders is 'none' (or none were found). */
  collision: CollisionState | null = null;
  /** Largest depth of a reaching limb's deformed vertex inside a collider in the last output, world units (0 without colliders). */
  penetration = 0;
  private readonly forces = new MotionForces();
  private readonly planTarget = new Float64Array(3);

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

    this.restPose = Float64Array.from(sk.restRotations);
    this.lastSkin = new Float64Array(sk.skinMatrices.length);
    const kids: number[][] = Array.from({ length: sk.count }, () => []);
    for (let b = 0; b < sk.count; b++) if (sk.parents[b] >= 0) kids[sk.parents[b]].push(b);
    this.childrenOf = kids.map((k) => Int32Array.from(k));
    this.latticeOfBone = new Int32Array(sk.count).fill(-1);
    this.solvedThisFrame = new Uint8Array(sk.count);
    this.savedWeights = new Float64Array(sk.count);

    // Limbs
    const shared = new Map<number, number>();
    for (const limb of rig.limbs) for (const n of limb.chain) { const b = sk.boneIndex(n); shared.set(b, (shared.get(b) ?? 0) + 1); }
    rig.limbs.forEach((desc, li) => {
      const where = `rig: limbs[${li}]`;
      const limits: (JointLimit | null)[] = desc.chain.map((n) => (rig.limits?.[n] as JointLimit | undefined) ?? null);
      const weights = desc.chain.map((n) => ((shared.get(sk.boneIndex(n)) ?? 0) > 1 ? 0.25 : 1));
      // Joints shared by several limbs (spine, chest) lean only a little unless the rig limits them.
      desc.chain.forEach((n, i) => {
        if (!limits[i] && (shared.get(sk.boneIndex(n)) ?? 0) > 1) limits[i] = { kind: 'cone', maxAngle: 0.3 } as JointLimit;
      });
      const chain = createChain(sk, desc.chain, { limits, weights }, where);
      const eff = chain.joints[chain.joints.length - 1];
      if (desc.effectorOffset) chain.effectorOffset.set(desc.effectorOffset);
      else { sk.localTail(this.v, eff); vec3.scale(chain.effectorOffset, this.v, 0.5); }
      for (const n of desc.elastic) if (!desc.chain.includes(n)) throw new ElasticFFDError(`${where}.elastic`, `bone '${n}' is not in the chain`);
      const sharedMask = Uint8Array.from(desc.chain.map((n) => ((shared.get(sk.boneIndex(n)) ?? 0) > 1 ? 1 : 0)));
      let ownRoot = sharedMask.indexOf(0);
      if (ownRoot < 0 || ownRoot >= desc.chain.length - 1) ownRoot = 0;
      this.limbs.push({
        name: desc.name, chain, elastic: [], target: null, ikTarget: new Float64Array(3), stretch: 1, stretchTarget: 1,
        residual: 0, reached: false, settling: false, restReachLength: 0, elasticLength: 0, ownRoot, shared: sharedMask,
        baseEffector: Float64Array.from(chain.effectorOffset), effectorLattice: -1,
      });
    });
    this.buildLattices();
    this.skeleton.resetPose();
    this.skeleton.updateWorld();
    this.measureLimbs();
    this.runSkinAndLattices();
    this.modelHeight = restHeight(this.restSkinned());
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

  /** (Re)builds the colliders for options.colliders at the rest pose (issue 10; motion.ts). */
  private buildCollision(): void {
    const sk = this.skeleton, restore = savePose(sk);
    const rest = this.options.colliders !== 'none' ? this.restSkinned() : this.positions;
    this.collision = buildCollision({
      mode: this.options.colliders, skeleton: sk, mesh: this.mesh, rig: this.rig, fileColliders: this.model.colliders ?? [],
      restPositions: rest, height: this.modelHeight, marginFraction: this.options.collisionMargin,
      limbs: this.limbs.map((l) => ({ chain: l.chain, elasticBones: l.elastic.map((li) => this.lattices[li].bone) })), lattices: this.lattices,
    });
    restore();
  }

  // ---------------------------------------------------------------- building

  private latticeDescs(): { desc: LatticeRigDesc; elastic: boolean }[] {
    const sk = this.skeleton;
    const elasticBones = new Set<string>();
    for (const l of this.rig.limbs) for (const n of l.elastic) elasticBones.add(n);
    const out: { desc: LatticeRigDesc; elastic: boolean }[] = [];
    const seen = new Set<string>();
    for (const d of this.rig.lattices) {
      sk.requireBone(d.bone, 'rig: lattices');
      if (seen.has(d.bone)) throw new ElasticFFDError('rig: lattices', `two lattices on bone '${d.bone}'`);
      seen.add(d.bone);
      out.push({ desc: { ...LATTICE_RIG_DEFAULTS, ...d }, elastic: elasticBones.has(d.bone) });
    }
    for (const b of elasticBones) if (!seen.has(b)) out.push({ desc: { ...LATTICE_RIG_DEFAULTS, bone: b }, elastic: true });
    return out;
  }

  private buildLattices(): void {
    const sk = this.skeleton, o = this.options;
    this.latticeOfBone.fill(-1);
    for (const limb of this.limbs) limb.elastic.length = 0;
    const lattices: BoneLattice[] = [];
    this.latticeDescs().forEach(({ desc, elastic }, i) => {
      const where = `rig: lattices[${i}] (bone '${desc.bone}')`;
      const bone = sk.requireBone(desc.bone, where);
      let selection: SelectionDesc = desc.selection;
      let list: ArrayLike<number> | null = this.vertexLists.get(desc.bone) ?? null;
      if (o.selection === 'weights' && selection.mode !== 'weights') selection = { ...LATTICE_RIG_DEFAULTS.selection } as SelectionDesc;
      if (o.selection === 'list' && selection.mode !== 'list') {
        if (!list) list = selectVertices(this.mesh, bone, sk.subtreeEnd, { mode: 'weights', threshold: 0.5, includeDescendants: false }, null, where).indices;
        selection = { mode: 'list' };
      }
      const sel = selectVertices(this.mesh, bone, sk.subtreeEnd, selection, list, where);
      const dyn = latticeDynamicsFor(desc.bone, this.rig, o); // per-lattice dynamics (issue 10)
      const lat = new BoneLattice(sk, this.mesh, {
        bone, degree: o.degree ?? desc.degree, padding: desc.padding, selection: sel, elastic,
        springs: { ...springOptionsOf(o), frequency: dyn.frequency, dampingRatio: dyn.dampingRatio },
        inertia: o.inertia,
      }, where);
      if (dyn.stiffnessProfile.some((m) => m !== 1)) lat.setStiffnessProfile(dyn.stiffnessProfile);
      lat.job.count = this.vertexCount;
      lat.job.positionsIn = this.positions; lat.job.positionsOut = this.positions;
      lat.job.normalsIn = this.normals; lat.job.normalsOut = this.normals;
      lat.job.fromVolume = sk.world.subarray(bone * 16, bone * 16 + 16);
      lat.job.kernel = o.kernel;
      lat.job.validate();
      this.latticeOfBone[bone] = lattices.length;
      lattices.push(lat);
    });
    this.lattices = lattices;
    this.dirty = true;
    this.limbs.forEach((limb, li) => {
      for (const n of this.rig.limbs[li].elastic) limb.elastic.push(this.latticeOfBone[sk.boneIndex(n)]);
      const eff = limb.chain.joints[limb.chain.joints.length - 1];
      limb.effectorLattice = limb.elastic.includes(this.latticeOfBone[eff]) ? this.latticeOfBone[eff] : -1;
    });
  }

  /** Rest reach and elastic length of each limb, world units, from the rest pose. */
  private measureLimbs(): void {
    const sk = this.skeleton;
    for (const limb of this.limbs) {
      const j = limb.chain.joints;
      let reach = 0;
      for (let i = limb.ownRoot + 1; i < j.length; i++) reach += vec3.distance(sk.jointPosition(this.v, j[i - 1]), sk.jointPosition(this.w, j[i]));
      sk.jointPosition(this.v, j[j.length - 1]);
      effectorPosition(this.w, sk, limb.chain);
      reach += vec3.distance(this.v, this.w);
      limb.restReachLength = reach;
      let el = 0;
      for (const li of limb.elastic) el += this.worldLength(this.lattices[li]);
      limb.elasticLength = el;
    }
  }

  private worldLength(lat: BoneLattice): number {
    const m = this.skeleton.world, o = lat.bone * 16, t = lat.tail;
    const x = m[o] * t[0] + m[o + 4] * t[1] + m[o + 8] * t[2];
    const y = m[o + 1] * t[0] + m[o + 5] * t[1] + m[o + 9] * t[2];
    const z = m[o + 2] * t[0] + m[o + 6] * t[1] + m[o + 10] * t[2];
    return Math.hypot(x, y, z);
  }

  // ---------------------------------------------------------------- public API

  /**
   * Warnings about the rig as built (src/core/rig/check.ts): the rig runs,
   * but something will look wrong. The seam test deforms a probe copy of this
   * character (same model, rig, options and vertex lists) with each elastic
   * lattice held at the probe stretch in turn; this character is not touched.
   */
  rigWarnings(probeStretch = Math.min(2, this.options.maxStretch)): RigWarning[] {
    const probes: (SeamProbe | null)[] = this.lattices.map(() => null);
    if (probeStretch > 1) {
      const probe = new Character(this.model, this.rig, { ...this.options, cpuDeform: true }, this.vertexLists);
      const rest = Float32Array.from(probe.positions);
      probe.lattices.forEach((lat, i) => {
        if (!lat.elastic) return;
        lat.setStretchTarget(probeStretch, probe.exponent());
        lat.snapToTargets();
        probe.refresh();
        probes[i] = { rest, stretched: Float32Array.from(probe.positions), lambda: probeStretch, extra: (probeStretch - 1) * probe.worldLength(lat) };
        lat.setStretchTarget(1, 0);
        lat.snapToTargets();
      });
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
    if (next.cpuDeform && !before.cpuDeform) this.dirty = true; // the output went stale meanwhile
    if (next.kernel !== before.kernel) {
      this.skinning.kernel = next.kernel; this.skinning.validate(); // validate() packs the weights for 'wasm'
      for (const l of this.lattices) l.job.kernel = next.kernel;
    }
    const rebuild = JSON.stringify(before.degree) !== JSON.stringify(next.degree) || before.selection !== next.selection;
    if (rebuild) {
      const stretch = this.lattices.map((l) => l.stretchTarget);
      this.buildLattices();
      this.lattices.forEach((l, i) => { l.setStretchTarget(stretch[i] ?? 1, this.exponent()); l.snapToTargets(); });
      this.buildCollision();
      return;
    }
    for (const l of this.lattices) {
      const dyn = latticeDynamicsFor(l.boneName, this.rig, next);
      l.springs.setOptions({ ...springOptionsOf(next), frequency: dyn.frequency, dampingRatio: dyn.dampingRatio });
      if (JSON.stringify(before.stiffnessProfile) !== JSON.stringify(next.stiffnessProfile) || JSON.stringify(before.latticeDynamics) !== JSON.stringify(next.latticeDynamics)) {
        l.setStiffnessProfile(dyn.stiffnessProfile);
      }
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

  limbIndex(limb: number | string): number {
    const i = typeof limb === 'number' ? limb : this.limbs.findIndex((l) => l.name === limb);
    if (!(i >= 0 && i < this.limbs.length)) {
      throw new ElasticFFDError('limb', `unknown limb ${JSON.stringify(limb)} (limbs: ${this.limbs.map((l) => l.name).join(', ') || 'none'})`);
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
      l.target = new Float64Array(3);
      this.handPosition(l.ikTarget, i);
    }
    vec3.set(l.target, target[0], target[1], target[2]);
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
   * The springs live in bone space and the jiggle lattices take the jump for a
   * teleport, so nothing whips.
   */
  moveBy(dx: number, dy: number, dz: number): void {
    if (!(Number.isFinite(dx) && Number.isFinite(dy) && Number.isFinite(dz))) throw new ElasticFFDError('moveBy', `expected three finite numbers, got ${dx}, ${dy}, ${dz}`);
    const r = this.skeleton.rootMatrix;
    r[12] += dx; r[13] += dy; r[14] += dz;
    for (const l of this.limbs) {
      l.ikTarget[0] += dx; l.ikTarget[1] += dy; l.ikTarget[2] += dz;
      if (l.target) { l.target[0] += dx; l.target[1] += dy; l.target[2] += dz; }
    }
    this.skeleton.updateWorld();
  }

  /** Puts every lattice on its targets at rest and forgets motion history (after moving the character far). */
  teleport(): void {
    for (const l of this.lattices) { l.snapToTargets(); l.resetInertia(); }
  }

  /**
   * Recomputes the output (offsets, skeleton, skinning, lattices) from the
   * current pose and control points without advancing time: after editing the
   * pose or a lattice by hand, or while paused.
   */
  refresh(): void {
    this.applyOffsets();
    this.skeleton.updateWorld();
    this.runSkinAndLattices(true);
  }

  /** Back to the rest pose, goals cleared, springs at rest. */
  reset(): void {
    for (const l of this.limbs) { l.target = null; l.reached = false; l.settling = false; l.stretch = 1; l.stretchTarget = 1; }
    this.skeleton.resetPose();
    for (const l of this.lattices) { l.setStretchTarget(1, 0); l.snapToTargets(); l.resetInertia(); l.childOffset = 0; }
    this.skeleton.updateWorld();
    this.runSkinAndLattices();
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
    const exponent = this.exponent();

    // The caller may have moved the root (rootMatrix) or posed bones since the
    // last frame: bring every world matrix up to date before planning (1-2 µs).
    sk.updateWorld();

    // 1-2. targets and IK
    this.solvedThisFrame.fill(0);
    for (let i = 0; i < this.limbs.length; i++) {
      const limb = this.limbs[i];
      if (limb.target) {
        vec3.lerp(limb.ikTarget, limb.ikTarget, limb.target, 1 - Math.exp(-o.reachSpeed * ease));
        this.solveLimb(limb);
      } else {
        this.relax(limb, 1 - Math.exp(-o.releaseSpeed * ease));
        limb.stretchTarget = 1;
      }
      for (const li of limb.elastic) this.lattices[li].setStretchTarget(limb.stretchTarget, exponent, !limb.target);
    }

    // 3. springs (gravity and wind first: issue 10, motion.ts)
    this.forces.write(this.lattices, sk.world, this.simTime, o, this.forceScale);
    for (const lat of this.lattices) lat.stepSprings(h);

    // 4-5. hierarchy offsets from the lattices' far ends, then the skeleton
    this.applyOffsets();
    sk.updateWorld();
    for (const lat of this.lattices) lat.trackInertia(h);
    this.constrainLattices();

    // 6-8. skinning and lattices
    this.runSkinAndLattices();
    this.projectLimbs();

    // stretch readout and events
    for (let i = 0; i < this.limbs.length; i++) {
      const limb = this.limbs[i];
      let s = 1;
      for (const li of limb.elastic) { // measured by applyOffsets this frame
        const lat = this.lattices[li], r = (lat.length + lat.tailOffset) / lat.length;
        if (Math.abs(r - 1) > Math.abs(s - 1)) s = r;
      }
      limb.stretch = s;
      if (limb.target && !limb.reached) {
        this.handPosition(this.v, i);
        if (vec3.distance(this.v, limb.target) <= o.reachedTolerance * limb.restReachLength) { limb.reached = true; this.emit('reached', i); }
      }
      if (limb.settling && this.limbAtRest(limb)) { limb.settling = false; this.emit('settled', i); }
    }
  }

  // ---------------------------------------------------------------- internals

  private exponent(): number {
    return this.options.volumePreservation ? Math.min(0, Math.max(-1, this.options.volumeExponent)) : 0;
  }

  /** Writes the children offsets for stretch factor lambda of the limb's elastic bones (planning). */
  private setPlannedOffsets(limb: Limb, lambda: number): void {
    for (const li of limb.elastic) this.setChildOffsets(this.lattices[li], (lambda - 1) * this.lattices[li].length);
    if (limb.effectorLattice >= 0) this.stretchEffector(limb, lambda - 1);
  }

  /** A limb whose effector bone stretches: its effector point moves with the stretch (fraction `f` of the bone length). */
  private stretchEffector(limb: Limb, f: number): void {
    const lat = this.lattices[limb.effectorLattice], b = limb.baseEffector, d = lat.dir, e = limb.chain.effectorOffset;
    const a = f * (b[0] * d[0] + b[1] * d[1] + b[2] * d[2]);
    e[0] = b[0] + a * d[0]; e[1] = b[1] + a * d[1]; e[2] = b[2] + a * d[2];
  }

  private setChildOffsets(lat: BoneLattice, d: number): void {
    lat.childOffset = d;
    const off = this.skeleton.offsets, kids = this.childrenOf[lat.bone];
    for (let c = 0; c < kids.length; c++) {
      const k = kids[c] * 3;
      off[k] = d * lat.dir[0]; off[k + 1] = d * lat.dir[1]; off[k + 2] = d * lat.dir[2];
    }
  }

  private applyOffsets(): void {
    for (const lat of this.lattices) this.setChildOffsets(lat, lat.measureTail());
    for (const limb of this.limbs) {
      if (limb.effectorLattice >= 0) { const lat = this.lattices[limb.effectorLattice]; this.stretchEffector(limb, lat.tailOffset / lat.length); }
    }
  }

  private solveLimb(limb: Limb): void {
    const sk = this.skeleton, o = this.options;
    const tol = o.ikTolerance * limb.restReachLength;
    const ccd = this.ccdOptions;
    ccd.iterations = o.ikIterations;
    ccd.tolerance = tol;
    const first = limb.chain.joints[0];
    const end = sk.subtreeEnd[first];
    let lambda = 1;
    // colliders (issue 10): aim at the target moved out of the body
    const lc = this.collision?.limbs[this.limbs.indexOf(limb)] ?? null;
    const aim = lc ? this.planTarget : limb.ikTarget;

    if (o.ikFromRest) {
      // Restart from the rest pose (joints another limb solved this frame excepted):
      // the pose is then a function of the target alone, the same at any frame rate.
      const j = limb.chain.joints, r = sk.localRotations, rest = this.restPose, done = this.solvedThisFrame;
      for (let i = 0; i < j.length; i++) {
        const b = j[i];
        if (done[b]) continue;
        const q = b * 4;
        r[q] = rest[q]; r[q + 1] = rest[q + 1]; r[q + 2] = rest[q + 2]; r[q + 3] = rest[q + 3];
      }
    }
    // First guess of the stretch: what the straight limb lacks to reach (the
    // body's lean may cover some of it; the refinements correct the guess).
    // Starting there instead of at rest length saves one solve for far targets.
    this.setPlannedOffsets(limb, 1);
    sk.updateWorld(first, end);
    // (the colliders where this frame's solve starts from: the pose is still a function of the target)
    if (lc) { this.collision!.colliders.update(sk.world); aim.set(limb.ikTarget); lc.projectTarget(aim); }
    if (limb.elasticLength > 0) {
      sk.jointPosition(this.v, limb.chain.joints[limb.ownRoot]);
      const lack = vec3.distance(this.v, aim) - limb.restReachLength;
      if (lack > 0) {
        lambda = Math.min(o.maxStretch, 1 + (0.9 * lack) / limb.elasticLength);
        this.setPlannedOffsets(limb, lambda);
        sk.updateWorld(first, end);
      }
    }
    // Joints another limb solved this frame (the spine under two reaching
    // arms) are locked for this solve: turning them would move that limb's
    // hand off its target after it was placed.
    const jw = limb.chain.weights, saved = this.savedWeights, done = this.solvedThisFrame, jj = limb.chain.joints;
    for (let i = 0; i < jj.length; i++) { saved[i] = jw[i]; if (done[jj[i]]) jw[i] = 0; }
    solveCCD(sk, limb.chain, aim, ccd, this.ccdResult);
    // Up to two refinements: the residual becomes extra length along the elastic bones.
    for (let pass = 0; pass < 2 && this.ccdResult.residual > tol && limb.elasticLength > 0 && lambda < o.maxStretch; pass++) {
      lambda = Math.min(o.maxStretch, lambda + this.ccdResult.residual / limb.elasticLength);
      this.setPlannedOffsets(limb, lambda);
      sk.updateWorld(first, end);
      solveCCD(sk, limb.chain, aim, ccd, this.ccdResult);
    }
    if (lc) lc.resolve(aim, ccd, this.ccdResult); // plan around the body (collide/limb.ts), with the same joints locked
    for (let i = 0; i < jj.length; i++) jw[i] = saved[i];
    limb.residual = this.ccdResult.residual;
    limb.stretchTarget = lambda;
    const j = limb.chain.joints;
    for (let i = 0; i < j.length; i++) this.solvedThisFrame[j[i]] = 1;
  }

  /** Turns a released chain back toward its rest rotations by fraction t (not the joints a reaching limb shares). */
  private relax(limb: Limb, t: number): void {
    const sk = this.skeleton, j = limb.chain.joints, r = sk.localRotations, q = this.q;
    for (let i = 0; i < j.length; i++) {
      if (limb.shared[i] && this.usedByReachingLimb(j[i])) continue;
      const o = j[i] * 4;
      q[0] = r[o]; q[1] = r[o + 1]; q[2] = r[o + 2]; q[3] = r[o + 3];
      slerpInto(q, q, this.restPose, o, t);
      r[o] = q[0]; r[o + 1] = q[1]; r[o + 2] = q[2]; r[o + 3] = q[3];
    }
  }

  private usedByReachingLimb(bone: number): boolean {
    for (let k = 0; k < this.limbs.length; k++) {
      const other = this.limbs[k];
      if (!other.target) continue;
      const j = other.chain.joints;
      for (let i = 0; i < j.length; i++) if (j[i] === bone) return true;
    }
    return false;
  }

  private limbAtRest(limb: Limb): boolean {
    const r = this.skeleton.localRotations, j = limb.chain.joints;
    for (let i = 0; i < j.length; i++) {
      if (limb.shared[i] && this.usedByReachingLimb(j[i])) continue;
      const o = j[i] * 4;
      const d = Math.abs(r[o] * this.restPose[o] + r[o + 1] * this.restPose[o + 1] + r[o + 2] * this.restPose[o + 2] + r[o + 3] * this.restPose[o + 3]);
      if (d < 1 - 1e-8) return false;
    }
    for (const li of limb.elastic) if (!this.lattices[li].springs.sleeping) return false;
    return true;
  }

  /**
   * Skinning, then each lattice that is not at rest. Updates only what
   * changed: when no skin matrix and no control point moved since the last
   * call (an idle character), the output is already right and nothing runs;
   * a lattice exactly at rest is the identity and is skipped.
   */
  private runSkinAndLattices(force = false): void {
    if (!this.options.cpuDeform && !force) return;
    const m = this.skeleton.skinMatrices, last = this.lastSkin;
    let changed = force || this.dirty;
    for (let i = 0; i < m.length; i++) if (m[i] !== last[i]) { changed = true; last[i] = m[i]; }
    for (const lat of this.lattices) if (lat.changed) changed = true;
    if (!changed) return;
    this.dirty = false;
    this.skinning.run();
    for (const lat of this.lattices) if (!lat.atRest) lat.deform(this.positions, this.normals, this.vertexCount);
    this.outputVersion++;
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
      const o = lat.bone * 16, t = lat.tail, s = 1 + Math.max(0, lat.tailOffset) / lat.length, scale = Math.hypot(w[o], w[o + 1], w[o + 2]);
      const qx = w[o] * t[0] * s + w[o + 4] * t[1] * s + w[o + 8] * t[2] * s + w[o + 12];
      const qy = w[o + 1] * t[0] * s + w[o + 5] * t[1] * s + w[o + 9] * t[2] * s + w[o + 13];
      const qz = w[o + 2] * t[0] * s + w[o + 6] * t[1] * s + w[o + 10] * t[2] * s + w[o + 14];
      let near = false;
      for (let k = 0; k < c.colliders.count && !near; k++) near = c.colliders.near(k, w[o + 12], w[o + 13], w[o + 14], qx, qy, qz, c.latticeReach[i] * scale + c.margin, st);
      if (!near) continue;
      const before = lat.changed;
      constrainSprings(lat.springs, lat.volume.controlPoints, lat.world, c.inv, c.colliders, c.latticeSkip[i], c.margin, c.scratch);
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
      if (lc && (l.target || l.settling)) worst = Math.max(worst, lc.projectVertices(this.positions));
    }
    // what is left after the projection (0 unless two colliders enclose a vertex)
    let left = 0;
    if (worst > 0) {
      for (let i = 0; i < c.limbs.length; i++) { const lc = c.limbs[i]; if (lc && (this.limbs[i].target || this.limbs[i].settling)) left = Math.max(left, lc.penetration(this.positions)); }
      this.outputVersion++;
    }
    this.penetration = left;
  }

  private emit(event: CharacterEvent, limb: number): void {
    for (const cb of this.listeners[event]) cb(limb);
  }
}

/** out = slerp(a, rest[o..o+4], t) without allocating. */
function slerpInto(out: Float64Array, a: Float64Array, rest: Float64Array, o: number, t: number): void {
  let bx = rest[o], by = rest[o + 1], bz = rest[o + 2], bw = rest[o + 3];
  let c = a[0] * bx + a[1] * by + a[2] * bz + a[3] * bw;
  if (c < 0) { c = -c; bx = -bx; by = -by; bz = -bz; bw = -bw; }
  let s0 = 1 - t, s1 = t;
  if (c < 1 - 1e-9) { const om = Math.acos(Math.min(1, c)), so = Math.sin(om); s0 = Math.sin((1 - t) * om) / so; s1 = Math.sin(t * om) / so; }
  out[0] = s0 * a[0] + s1 * bx; out[1] = s0 * a[1] + s1 * by; out[2] = s0 * a[2] + s1 * bz; out[3] = s0 * a[3] + s1 * bw;
  quat.normalize(out, out);
  // Close enough: snap, so that a released limb reaches its rest pose exactly and can settle.
  if (c > 1 - 1e-10) { out[0] = rest[o]; out[1] = rest[o + 1]; out[2] = rest[o + 2]; out[3] = rest[o + 3]; }
}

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
