/**
 * A bone-attached lattice: the paper's deformer (sections 3, 3.1 and 4).
 *
 * Spaces. The lattice lives in its bone's space (the frame of the bone's world
 * matrix T_i^W, in that frame's units). Each frame a skinned world-space vertex
 * x is taken into bone space, x_zero = (T_i^W)^-1 x (eq. 1), deformed by the
 * Bézier volume, and taken back with T_i^W; `FFDJob` does the three steps in
 * one pass. In the bind pose, bone space = IBM_i * model space, which is where
 * the box is fitted.
 *
 * Box. Axis 0 runs along the bone (joint -> tail; documented choice instead of
 * the paper's bone-frame x, y, z, so the stretch acts along one lattice axis
 * whatever the rig's bone-axis convention), axes 1 and 2 across it. The box is
 * fitted tightly to the selected vertices in the bind pose plus a padding
 * (a fraction of the bone length) on every side.
 *
 * Dynamics. The control points are unit-mass particles on damped springs
 * (`SpringSystem`) in bone space, pulled toward target control points: the
 * rest grid, or the lattice of the stretch map (stretch.ts) for an elastic
 * segment. Because the springs live in bone space, moving or rotating the
 * character carries them along rigidly: no whiplash on a teleport. The
 * secondary motion comes from an inertial shift of the targets instead (the
 * bone's acceleration, in bone space, divided by the spring stiffness: the
 * static deflection a real spring would show), weighted to vanish at the
 * joint: all of it for jiggle lattices (not on a reaching chain), only the
 * part across the bone for elastic ones (it vanishes at the tail too, so the
 * stretch, the hierarchy offsets and the hand are not moved by it).
 *
 * Control points are kept in one packed Float32Array (`volume.controlPoints`),
 * the buffer the CPU kernel reads and a GPU shader can read as it is.
 */
import { createVolume, FFDJob, evaluatePoint, type BezierVolume } from '../bezier/index.ts';
import { restGrid } from '../bezier/volume.ts';
import { ElasticFFDError } from '../errors.ts';
import { mat4, vec3 } from '../math/index.ts';
import type { SkinnedMeshDesc } from '../model.ts';
import type { Degree3 } from '../rig/types.ts';
import type { Skeleton } from '../skeleton/index.ts';
import { SpringSystem, type SpringOptions } from '../springs/index.ts';
import { LatticeInterpolator } from './interpolate.ts';
import type { VertexSelection } from './selection.ts';
import { squashBump, squashCoefficient, squashMoments, type SquashMoments } from './stretch.ts';

export interface BoneLatticeSetup {
  bone: number;
  degree: Degree3;
  /** Padding around the fitted vertices, fraction of the bone length. */
  padding: number;
  selection: VertexSelection;
  /** True for a segment that stretches (on a limb); false for a jiggle lattice. */
  elastic: boolean;
  springs: Partial<SpringOptions>;
  /** How much of the bone's acceleration a jiggle lattice feels, 0..1. */
  inertia: number;
}

export class BoneLattice {
  readonly bone: number;
  readonly boneName: string;
  readonly elastic: boolean;
  readonly selection: VertexSelection;
  /** Bone space; `controlPoints` is the packed Float32Array the kernels read. */
  readonly volume: BezierVolume;
  readonly restControlPoints: Float32Array;
  /** Spring targets, bone space (a view of `springs.targets`). */
  readonly targetControlPoints: Float64Array;
  readonly springs: SpringSystem;
  /** Unit bone direction and rest tail, bone space. */
  readonly dir = new Float64Array(3);
  readonly tail = new Float64Array(3);
  /** Rest length joint -> tail, bone-space units. */
  readonly length: number;
  readonly job = new FFDJob();
  /** Stretch factor of the current targets (1 = rest) and their squash coefficient. */
  stretchTarget = 1;
  squash = 0;
  inertia: number;
  /**
   * The hierarchy offset this frame's skeleton gives the bone's children
   * (bone-space units along `dir`; set by the Character with the offsets). The
   * skinned position of a vertex includes W_d times that translation, W_d = its
   * skin weight on the bone's descendants: deform() takes it out before
   * evaluating the lattice, so the lattice sees every vertex where it was
   * fitted (see `shiftWeight`).
   */
  childOffset = 0;
  /**
   * Per selected vertex (aligned with selection.indices): W_d, its skin weight
   * on the bone's descendants, bones (bone, subtreeEnd[bone]) (normalised weights).
   */
  readonly shiftWeight: Float32Array;
  /** Descendant bone range [shiftBones[0], shiftBones[1]) whose weights make W_d. */
  readonly shiftBones: Int32Array;
  private readonly shifted: Uint32Array; // indices q into selection of the vertices with W_d > 0
  private readonly shiftKeep: Float64Array; // per shifted vertex: skinned position, then as shifted (scratch)
  /**
   * True when the selected vertices alone did not span the bone segment
   * (joint to tail) and the box was extended to hold it (rig check
   * 'tail-outside-selection' reports it).
   */
  readonly boxExtendedToTail: boolean;
  /** The control points moved in the last stepSprings(). */
  changed = true;
  /** The control points are exactly the rest grid: the map is the identity and deform() can be skipped. */
  atRest = true;

  private readonly interp: LatticeInterpolator;
  private readonly bindPositions: Float32Array; // model.mesh positions (bind space), shared
  private readonly bindToBone: Float64Array; // the bone's inverse bind matrix (a view)
  private readonly worldView: Float64Array; // this bone's 16 entries of skeleton.world (a view made once)
  /** Spring targets of the stretch map alone (bone space), before the inertial shift. */
  private readonly baseTargets: Float64Array;
  /**
   * The stretch map's terms at the fit's nodes (the rest grid, bone space) do not depend on the stretch: per
   * node its axial coordinate a = p·dir, radial part r = p - a dir (3) and squash bump b(u) (stretch.ts).
   * The fit of the stretch map is linear in its samples, F = lambda (a dir) + r - c (b r) at the nodes,
   * so it is fitted once per term (the constructor): per frame the targets are lambda fitAxial + fitRadial
   * - c fitBump, 3 operations a number instead of the three solve passes (writeTargets; the numbers agree
   * with fitting the samples to float64 rounding, test/core/deformer/interpolate.test.ts).
   */
  private readonly fitAxial: Float64Array;
  private readonly fitRadial: Float64Array;
  private readonly fitBump: Float64Array;
  /** Per control point: the inertial shift's weights 4τ(1-τ) across the bone and τ along it (τ clamped to [0, 1]). */
  private readonly wLateral: Float64Array;
  private readonly wAxial: Float64Array;
  /**
   * The squash profile's range along dir, bone space: the axial extent of the
   * selected vertices at rest, widened to hold [0, length] (stretch.ts).
   */
  readonly squashRange = new Float64Array(2);
  /** The smooth (degree-4) squash bump, or the quadratic one on a lattice of degree < 4 along the bone. */
  readonly smoothSquash: boolean;
  private readonly moments: SquashMoments;
  private readonly toBone = mat4.create();
  private readonly tmp = new Float64Array(3);
  private readonly tmp2 = new Float64Array(3);
  // inertia tracking (world space)
  private readonly lastPos = new Float64Array(3);
  private readonly lastVel = new Float64Array(3);
  private readonly shift = new Float64Array(3);
  private history = 0;

  constructor(skeleton: Skeleton, mesh: SkinnedMeshDesc, setup: BoneLatticeSetup, where: string) {
    const bone = setup.bone;
    this.bone = bone;
    this.boneName = skeleton.names[bone];
    this.elastic = setup.elastic;
    this.selection = setup.selection;
    this.inertia = setup.inertia;
    const nSel = setup.selection.indices.length;
    if (nSel === 0) throw new ElasticFFDError(where, `the lattice on bone '${this.boneName}' selects no vertex (lower the weight threshold or list vertices)`);

    skeleton.localTail(this.tail, bone);
    this.length = vec3.length(this.tail);
    if (!(this.length > 0)) throw new ElasticFFDError(where, `bone '${this.boneName}' has zero length`);
    vec3.scale(this.dir, this.tail, 1 / this.length);

    // Box axes: along the bone, then two across it.
    const e0 = this.dir, e1 = vec3.anyPerpendicular(new Float64Array(3), e0), e2 = vec3.cross(new Float64Array(3), e0, e1);
    vec3.normalize(e2, e2);
    const ibm = skeleton.inverseBindMatrices.subarray(bone * 16, bone * 16 + 16);
    this.bindToBone = ibm;
    this.bindPositions = mesh.positions;
    const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
    const p = this.tmp;
    const pos = mesh.positions;
    for (let q = 0; q < nSel; q++) {
      const v = setup.selection.indices[q];
      vec3.set(p, pos[v * 3], pos[v * 3 + 1], pos[v * 3 + 2]);
      mat4.transformPoint(p, ibm, p);
      const c = [vec3.dot(p, e0), vec3.dot(p, e1), vec3.dot(p, e2)];
      for (let a = 0; a < 3; a++) { if (c[a] < lo[a]) lo[a] = c[a]; if (c[a] > hi[a]) hi[a] = c[a]; }
    }
    // The box also holds the bone segment, joint (0) to tail (length along e0,
    // 0 across): the tail's displacement is what carries the children (the
    // hand), and a box fitted to a partial selection (a vertex list covering
    // only the elbow half) would leave the tail outside, where the map is the
    // identity: the stretch would then never reach the hand.
    this.boxExtendedToTail = hi[0] < this.length || lo[0] > 0 || lo[1] > 0 || hi[1] < 0 || lo[2] > 0 || hi[2] < 0;
    lo[0] = Math.min(lo[0], 0); hi[0] = Math.max(hi[0], this.length);
    for (let a = 1; a < 3; a++) { lo[a] = Math.min(lo[a], 0); hi[a] = Math.max(hi[a], 0); }
    // the squash profile's range: the selected vertices' axial extent, holding the segment (stretch.ts)
    this.squashRange[0] = lo[0]; this.squashRange[1] = hi[0];
    const pad = Math.max(setup.padding, 0) * this.length;
    const minSize = 1e-3 * this.length;
    const origin = new Float64Array(3), size = new Float64Array(3);
    for (let a = 0; a < 3; a++) {
      let l0 = lo[a] - pad, h0 = hi[a] + pad;
      if (h0 - l0 < minSize) { const mid = (l0 + h0) / 2; l0 = mid - minSize / 2; h0 = mid + minSize / 2; }
      size[a] = h0 - l0;
      lo[a] = l0;
    }
    for (let a = 0; a < 3; a++) origin[a] = lo[0] * e0[a] + lo[1] * e1[a] + lo[2] * e2[a];
    const axes = new Float64Array([...e0, ...e1, ...e2]);
    this.volume = createVolume({ degree: setup.degree, origin, size, axes, precision: 'f32' }, where);
    const cpCount = this.volume.controlPoints.length / 3;
    this.restControlPoints = Float32Array.from(this.volume.controlPoints);
    const restTau = new Float64Array(cpCount); // axial parameter τ of each rest control point (wLateral, wAxial below)
    for (let c = 0; c < cpCount; c++) {
      restTau[c] = (this.restControlPoints[c * 3] * e0[0] + this.restControlPoints[c * 3 + 1] * e0[1] + this.restControlPoints[c * 3 + 2] * e0[2]) / this.length;
    }
    // W_d per selected vertex: the wrist band of a forearm is bound partly to the hand.
    this.shiftBones = Int32Array.of(bone + 1, skeleton.subtreeEnd[bone]);
    this.shiftWeight = new Float32Array(nSel);
    const shifted: number[] = [];
    for (let q = 0; q < nSel; q++) {
      const v = setup.selection.indices[q];
      let wd = 0;
      for (let s = 0; s < 8; s++) { const j = mesh.joints[v * 8 + s]; if (j > bone && j < this.shiftBones[1]) wd += mesh.weights[v * 8 + s]; }
      this.shiftWeight[q] = wd;
      if (wd > 0) shifted.push(q);
    }
    this.shifted = Uint32Array.from(shifted);
    this.shiftKeep = new Float64Array(6 * shifted.length);
    this.interp = new LatticeInterpolator(setup.degree);
    this.worldView = skeleton.world.subarray(bone * 16, bone * 16 + 16);
    const [a0, a1] = this.squashRange;
    this.smoothSquash = setup.degree[0] >= 4;
    this.moments = squashMoments(-a0 / (a1 - a0), (this.length - a0) / (a1 - a0), this.smoothSquash);
    // the stretch map at the fit's nodes, its stretch-independent terms, each fitted once (see fitAxial)
    const nodes = restGrid(new Float64Array(cpCount * 3), this.volume.degree, this.volume.origin, this.volume.axes, this.volume.size);
    const sA = new Float64Array(cpCount * 3), sR = new Float64Array(cpCount * 3), sB = new Float64Array(cpCount * 3);
    for (let c = 0; c < cpCount; c++) {
      const d = this.dir, x = nodes[c * 3], y = nodes[c * 3 + 1], z = nodes[c * 3 + 2];
      const a = x * d[0] + y * d[1] + z * d[2], b = squashBump((a - a0) / (a1 - a0), this.smoothSquash);
      for (let k = 0; k < 3; k++) { const r = nodes[c * 3 + k] - a * d[k]; sA[c * 3 + k] = a * d[k]; sR[c * 3 + k] = r; sB[c * 3 + k] = b * r; }
    }
    this.fitAxial = new Float64Array(cpCount * 3); this.fitRadial = new Float64Array(cpCount * 3); this.fitBump = new Float64Array(cpCount * 3);
    this.interp.fitSamples(this.fitAxial, sA); this.interp.fitSamples(this.fitRadial, sR); this.interp.fitSamples(this.fitBump, sB);
    this.wLateral = new Float64Array(cpCount);
    this.wAxial = new Float64Array(cpCount);
    for (let c = 0; c < cpCount; c++) {
      const t = Math.min(1, Math.max(0, restTau[c]));
      this.wLateral[c] = 4 * t * (1 - t); this.wAxial[c] = t;
    }
    // Settle threshold relative to the bone's length: the same motion sleeps at any model scale.
    this.springs = new SpringSystem(cpCount, setup.springs, this.length);
    this.targetControlPoints = this.springs.targets;
    this.baseTargets = Float64Array.from(this.restControlPoints);
    for (let i = 0; i < cpCount * 3; i++) this.springs.targets[i] = this.restControlPoints[i];
    this.springs.reset();

    const job = this.job;
    job.volume = this.volume;
    job.indices = setup.selection.indices;
    job.blend = setup.selection.blend;
    job.precision = 'f32';
    job.toVolume = this.toBone;
  }

  /** Lattice degree per axis (axis 0 along the bone). */
  get degree(): Readonly<Degree3> {
    return this.volume.degree;
  }

  /** Rest position of mesh vertex v along the bone: 0 at the joint, 1 at the tail (not clamped). */
  vertexTau(v: number): number {
    const m = this.bindToBone, p = this.bindPositions, x = p[v * 3], y = p[v * 3 + 1], z = p[v * 3 + 2], d = this.dir;
    const bx = m[0] * x + m[4] * y + m[8] * z + m[12];
    const by = m[1] * x + m[5] * y + m[9] * z + m[13];
    const bz = m[2] * x + m[6] * y + m[10] * z + m[14];
    return (bx * d[0] + by * d[1] + bz * d[2]) / this.length;
  }

  /** Number of vertices this lattice deforms. */
  get vertexCount(): number {
    return this.selection.indices.length;
  }

  /**
   * Sets the spring targets to the stretch map with factor `lambda` and volume
   * exponent `exponent` (0 = no squash). Recomputes only when they changed.
   */
  setStretchTarget(lambda: number, exponent: number, step = false): void {
    const c = squashCoefficient(lambda, exponent, this.moments);
    if (lambda === this.stretchTarget && c === this.squash) return;
    this.stretchTarget = lambda;
    this.squash = c;
    this.writeTargets();
    // A step (a release): the springs see the new targets from the start of
    // the frame, not a ramp over it, so the snap-back is the same at any frame rate.
    if (step) this.springs.jumpTargets();
  }

  /** The stretch map's targets (rest grid or fit) into `baseTargets`, then the targets. */
  private writeTargets(): void {
    const base = this.baseTargets;
    if (this.stretchTarget === 1 && this.squash === 0) {
      for (let i = 0; i < base.length; i++) base[i] = this.restControlPoints[i];
    } else {
      // the fit of stretchPoint at every node (stretch.ts), from the fits of its terms (fitAxial)
      const lambda = this.stretchTarget, c = this.squash, A = this.fitAxial, R = this.fitRadial, B = this.fitBump;
      if (c === 0) for (let i = 0; i < base.length; i++) base[i] = lambda * A[i] + R[i];
      else for (let i = 0; i < base.length; i++) base[i] = lambda * A[i] + R[i] - c * B[i];
    }
    this.applyTargets();
  }

  /** targets = baseTargets + the inertial shift (cheap: no refit when only the shift changed). */
  private applyTargets(): void {
    if (this.inertia > 0) this.applyInertialShift();
    else this.springs.targets.set(this.baseTargets);
    this.springs.targetsChanged();
  }

  /**
   * Tracks the bone's world acceleration (finite differences over frames)
   * and shifts the targets by -a/k in bone space, weighted by the control
   * point's place along the bone (0 at the joint): the static deflection a
   * real spring would show. Jiggle lattices take all of it; elastic lattices
   * (on a reaching limb) only its part across the bone, whose weight
   * 4 tau (1 - tau) vanishes at both ends, so a swinging arm gives the forearm
   * a little wobble while its tail, the hierarchy offsets and the hand stay
   * where the stretch puts them. Called once per frame; `clock[0]` is the
   * frame's step dt (s), in a typed array because V8 boxes a float argument
   * of a call it does not inline (16 B).
   */
  trackInertia(clock: Float64Array): void {
    const dt = clock[0];
    if (this.inertia <= 0 || !(dt > 1e-4)) return;
    // Written out without Math.hypot or vec3 helpers taking or returning floats: V8 does not
    // inline Math.hypot and, past its inlining budget, boxes every float argument and result
    // (16 B each; ~600 B a frame here, found by test/core/character/allocation.test.ts).
    const w = this.worldView, lp = this.lastPos, lv = this.lastVel, t2 = this.tmp2;
    const px = w[12], py = w[13], pz = w[14];
    // A jump of more than twice the bone's length in one frame is a teleport,
    // not a motion: forget the history instead of kicking the springs.
    if (this.history > 0) {
      const jx = px - lp[0], jy = py - lp[1], jz = pz - lp[2];
      const jump = Math.sqrt(jx * jx + jy * jy + jz * jz);
      const len = this.length * Math.sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]); // bone length in world units (scale of axis 0)
      if (jump > 2 * len) this.history = 0;
    }
    const vx = (px - lp[0]) / dt, vy = (py - lp[1]) / dt, vz = (pz - lp[2]) / dt;
    let ax = 0, ay = 0, az = 0;
    if (this.history >= 2) {
      ax = (vx - lv[0]) / dt; ay = (vy - lv[1]) / dt; az = (vz - lv[2]) / dt;
    }
    this.history = Math.min(this.history + 1, 2);
    lp[0] = px; lp[1] = py; lp[2] = pz;
    lv[0] = vx; lv[1] = vy; lv[2] = vz;
    // world acceleration -> bone space direction (inverse of the rotation-scale block)
    const inv = this.toBone;
    mat4.invert(inv, w);
    t2[0] = ax; t2[1] = ay; t2[2] = az;
    mat4.transformDirection(t2, inv, t2);
    const k = (2 * Math.PI * this.springs.options.frequency) ** 2;
    let f = -this.inertia / k;
    // never more than a quarter of the bone length (a teleport or a hitch is not a force)
    const m = Math.sqrt(t2[0] * t2[0] + t2[1] * t2[1] + t2[2] * t2[2]) * Math.abs(f), cap = 0.25 * this.length;
    if (m > cap) f *= cap / m;
    t2[0] *= f; t2[1] *= f; t2[2] *= f;
    const d = this.dir;
    if (this.elastic) { const a = t2[0] * d[0] + t2[1] * d[1] + t2[2] * d[2]; for (let c = 0; c < 3; c++) t2[c] -= a * d[c]; }
    const s = this.shift, dx = t2[0] - s[0], dy = t2[1] - s[1], dz = t2[2] - s[2];
    if (Math.sqrt(dx * dx + dy * dy + dz * dz) > 1e-6 * this.length) {
      s[0] = t2[0]; s[1] = t2[1]; s[2] = t2[2];
      this.applyTargets();
    }
  }

  /** The character was moved by (dx, dy, dz) world units in one step: the motion history moves with it (no kick, no lost velocity). */
  moveHistory(dx: number, dy: number, dz: number): void {
    this.lastPos[0] += dx; this.lastPos[1] += dy; this.lastPos[2] += dz;
  }

  /** Forget the motion history (after a teleport). */
  resetInertia(): void {
    this.history = 0;
    this.shift.fill(0);
  }

  /** targets = baseTargets + the inertial shift, weighted per control point (wLateral, wAxial). */
  private applyInertialShift(): void {
    const targets = this.springs.targets, base = this.baseTargets, wl = this.wLateral, wa = this.wAxial, s = this.shift, d = this.dir;
    const d0 = d[0], d1 = d[1], d2 = d[2];
    const sa = s[0] * d0 + s[1] * d1 + s[2] * d2;
    const l0 = s[0] - sa * d0, l1 = s[1] - sa * d1, l2 = s[2] - sa * d2; // the shift across the bone
    for (let c = 0; c < wl.length; c++) {
      const lateral = wl[c], as = wa[c] * sa, o = c * 3;
      targets[o] = base[o] + (lateral * l0 + as * d0);
      targets[o + 1] = base[o + 1] + (lateral * l1 + as * d1);
      targets[o + 2] = base[o + 2] + (lateral * l2 + as * d2);
    }
  }

  /**
   * Advances the springs by dt = `clock[0]` seconds and copies their state into
   * the packed control points: the state interpolated to the caller's clock
   * (previous + alpha (positions - previous)), so the motion is the same at any
   * frame rate. (dt in a typed array, not a float argument: V8 boxes those, 16 B,
   * where it does not inline the call.)
   */
  stepSprings(clock: Float64Array): number {
    const sp = this.springs, steps = sp.advance(clock[0]);
    // springs.interpolate() written into the packed control points in the same pass (same bits),
    // comparing with the values before and the rest grid only until each answer is known
    // (a moving lattice knows both at its first numbers; /tmp probe, 135 numbers: 0.33 us against 0.48-0.57)
    const cp = this.volume.controlPoints, x = sp.positions, p = sp.previous, alpha = sp.alpha, rest = this.restControlPoints, n = cp.length;
    let changed = false, atRest = true, i = 0;
    for (; i < n && !changed; i++) {
      const y = Math.fround(p[i] + alpha * (x[i] - p[i])); // as stored in the Float32Array
      if (y !== cp[i]) changed = true;
      cp[i] = y;
      if (y !== rest[i]) atRest = false;
    }
    for (; i < n && atRest; i++) {
      const y = Math.fround(p[i] + alpha * (x[i] - p[i]));
      cp[i] = y;
      if (y !== rest[i]) atRest = false;
    }
    for (; i < n; i++) cp[i] = p[i] + alpha * (x[i] - p[i]);
    this.changed = changed;
    this.atRest = atRest;
    return steps;
  }

  /** This bone's world matrix (a view of skeleton.world, made once): bone space to world. */
  get world(): Float64Array {
    return this.worldView;
  }

  /** Number of control-point layers along the bone (degree along it + 1). */
  get layers(): number {
    return this.volume.degree[0] + 1;
  }

  /**
   * Per-layer stiffness multipliers (issue 10): `profile` runs from the root
   * layer of control points (at the joint) to the tip layer, linearly
   * interpolated over the lattice's layers ([1] or null: uniform, today's).
   */
  setStiffnessProfile(profile: readonly number[] | null): void {
    const n = this.layers, cpCount = this.wAxial.length, scale = new Float64Array(cpCount);
    const [l, m, k] = this.volume.degree;
    for (let i = 0; i <= l; i++) {
      let s = 1;
      if (profile && profile.length > 0) {
        const u = n > 1 ? (i / (n - 1)) * (profile.length - 1) : 0, a = Math.floor(u), b = Math.min(profile.length - 1, a + 1);
        s = profile[a] + (u - a) * (profile[b] - profile[a]);
      }
      for (let j = 0; j <= m; j++) for (let q = 0; q <= k; q++) scale[this.cpIndex(i, j, q)] = s;
    }
    this.springs.setStiffnessScale(scale);
  }

  /** Index of control point (i along the bone, j, k across) in the packed arrays. */
  cpIndex(i: number, j: number, k: number): number {
    const [, m, n] = this.volume.degree;
    return (i * (m + 1) + j) * (n + 1) + k;
  }

  /**
   * How much a control point follows an external force or a poke: 4τ(1-τ)
   * across the bone and τ along it (τ its rest place along the bone, 0 at the
   * joint, 1 at the tail, clamped), the weighting of the inertial shift, so the
   * joints stay put and the limb bows between them.
   */
  mobility(c: number, lateral: boolean): number {
    return lateral ? this.wLateral[c] : this.wAxial[c];
  }

  /**
   * Sets the springs' external acceleration from a bone-space acceleration
   * `a` (3: bone-space units/s²; an array, not three float arguments, which
   * V8 boxes where it does not inline the call), weighted per control point
   * by its mobility. Wakes the springs when it matters.
   */
  setForce(a: Float64Array): void {
    const ax = a[0], ay = a[1], az = a[2];
    const f = this.springs.forces, d = this.dir, wL = this.wLateral, wA = this.wAxial;
    const sa = ax * d[0] + ay * d[1] + az * d[2];
    const lx = ax - sa * d[0], ly = ay - sa * d[1], lz = az - sa * d[2];
    for (let c = 0; c < wL.length; c++) {
      const wl = wL[c], was = wA[c] * sa; // the mobility weights (mobility())
      f[c * 3] = wl * lx + was * d[0];
      f[c * 3 + 1] = wl * ly + was * d[1];
      f[c * 3 + 2] = wl * lz + was * d[2];
    }
    this.springs.forcesChanged();
  }

  /**
   * Back to the state the lattice was built in: no motion history, stretch 1
   * and no squash (the targets rewritten from the rest grid, with no inertial
   * shift left in them), the control points on them at rest, the springs with
   * no force and no step history (SpringSystem.restart()), no child offset (Character.reset(): a scenario after it
   * runs as on a new character, bit for bit).
   */
  resetToRest(): void {
    this.resetInertia();
    this.lastPos.fill(0); this.lastVel.fill(0);
    this.stretchTarget = 1;
    this.squash = 0;
    this.writeTargets();
    this.springs.restart();
    this.takeSpringPositions();
    this.childOffset = 0;
    this.tailOffset = 0;
  }

  /** Puts the control points on their targets at rest (no motion). */
  snapToTargets(): void {
    this.springs.reset();
    this.takeSpringPositions();
  }

  /** The control points := the springs' positions (at rest). */
  private takeSpringPositions(): void {
    const cp = this.volume.controlPoints, x = this.springs.positions, rest = this.restControlPoints;
    let atRest = true;
    for (let i = 0; i < cp.length; i++) { cp[i] = x[i]; if (cp[i] !== rest[i]) atRest = false; }
    this.changed = true;
    this.atRest = atRest;
  }

  /**
   * Displacement of the bone's tail along the bone under the current lattice
   * (bone-space units): how far the hierarchy of deformations moves the
   * children (paper 3.1, restricted to the bone's direction).
   */
  tailDisplacement(): number {
    const q = evaluatePoint(this.tmp, this.volume, this.tail);
    return (q[0] - this.tail[0]) * this.dir[0] + (q[1] - this.tail[1]) * this.dir[1] + (q[2] - this.tail[2]) * this.dir[2];
  }

  /** The last measureTail() result (bone-space units). */
  tailOffset = 0;

  /**
   * tailDisplacement() into `tailOffset`, for the rest of the frame (per frame: HierarchyOffsetsJob).
   * It returns nothing and calls nothing that returns a float: V8 passes a float across a call
   * that it does not inline as a new heap number. Through tsx the call was inlined, but in the
   * esbuild bundle it was not, and the bundle allocated 16 B per lattice per frame here
   * (test/core/character/allocation.test.ts, its cases through an esbuild bundle of the core).
   */
  measureTail(): void {
    const q = evaluatePoint(this.tmp, this.volume, this.tail), t = this.tail, d = this.dir;
    this.tailOffset = (q[0] - t[0]) * d[0] + (q[1] - t[1]) * d[1] + (q[2] - t[2]) * d[2];
  }

  /** Current stretch ratio of the segment: deformed length / rest length. */
  currentStretch(): number {
    return (this.length + this.tailDisplacement()) / this.length;
  }

  /**
   * Deforms the selected vertices of `positions`/`normals` (world space, in
   * place) through this lattice, with the bone's current world matrix.
   */
  deform(positions: Float32Array, normals: Float32Array | null, count: number): number {
    const world = this.worldView;
    const job = this.job;
    if (!mat4.invert(this.toBone, world)) throw new ElasticFFDError(`bone '${this.boneName}'`, 'world matrix is singular');
    job.fromVolume = world;
    job.positionsIn = positions; job.positionsOut = positions;
    job.normalsIn = normals; job.normalsOut = normals;
    job.count = count;
    // The hierarchy offset (world space): every descendant skin matrix carries
    // the translation world3x3 * (childOffset dir). A vertex bound partly to
    // the hand was moved by W_d of it before the lattice: evaluated there, the
    // wrist band was stretched a second time (overshoot), thickened by the
    // squash profile past the tail (the bell), or pushed out of the box and
    // left unthinned (the step ring). Taken out here, put back after: the
    // lattice maps each vertex from where it was fitted, and the translation
    // the skeleton gives it is added unchanged. (Measured on the built-in
    // character at stretch 2.5: the largest ring-to-ring radius jump at the
    // wrist went from 27% of the forearm radius to the smooth profile's own;
    // test/core/character/wrist-profile.test.ts.)
    const d = this.childOffset, shifted = this.shifted;
    if (d === 0 || shifted.length === 0) return job.run();
    const sx = d * (world[0] * this.dir[0] + world[4] * this.dir[1] + world[8] * this.dir[2]);
    const sy = d * (world[1] * this.dir[0] + world[5] * this.dir[1] + world[9] * this.dir[2]);
    const sz = d * (world[2] * this.dir[0] + world[6] * this.dir[1] + world[10] * this.dir[2]);
    // The skinned positions are kept in float64 and the lattice's displacement
    // is added to them: one float32 rounding, as without the shift (a shift
    // out and back in float32 would round twice: 3e-5 at 100 m from the origin).
    const idx = this.selection.indices, wd = this.shiftWeight, keep = this.shiftKeep;
    for (let i = 0; i < shifted.length; i++) {
      const q = shifted[i], v = idx[q] * 3, k = wd[q], o = i * 6;
      keep[o] = positions[v]; keep[o + 1] = positions[v + 1]; keep[o + 2] = positions[v + 2];
      positions[v] = keep[o] - k * sx; positions[v + 1] = keep[o + 1] - k * sy; positions[v + 2] = keep[o + 2] - k * sz;
      keep[o + 3] = positions[v]; keep[o + 4] = positions[v + 1]; keep[o + 5] = positions[v + 2]; // as stored (float32)
    }
    const inside = job.run();
    for (let i = 0; i < shifted.length; i++) {
      const q = shifted[i], v = idx[q] * 3, o = i * 6;
      positions[v] = keep[o] + (positions[v] - keep[o + 3]);
      positions[v + 1] = keep[o + 1] + (positions[v + 1] - keep[o + 4]);
      positions[v + 2] = keep[o + 2] + (positions[v + 2] - keep[o + 5]);
    }
    return inside;
  }
}
