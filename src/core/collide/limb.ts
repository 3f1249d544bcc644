/**
 * Keeping a reaching limb out of the body (issue 10): the planning pass the
 * limb's IK calls, the projection of its target, of lattice control points
 * and of its deformed vertices.
 *
 * Design note
 *
 * The limb, for collisions, is the chain from the bone above its first
 * elastic segment (the upper arm of an arm whose forearm stretches) down to
 * the effector, and every vertex skinned mostly to that bone or below it.
 * Each chain segment (joint -> next joint; the last one joint -> effector
 * point) is a capsule whose radius is the median of its vertices'
 * rest distances from it (the median).
 *
 * Planning (`resolve`), after the limb's CCD solve: find the first segment,
 * root to tip, whose capsule overlaps a collider more than it does at rest; turn the chain above it, with a CCD solve of the sub-chain
 * ending at that segment's far joint, so that the far joint moves out along
 * the contact normal far enough to clear the contact (divided by the
 * contact's place along the segment: a contact near the joint needs a larger
 * turn); lock those joints and solve the rest of the chain toward the target
 * again; repeat (at most 2 · segments times). A target behind the character
 * or across its chest thus brings the upper arm around the torso and the
 * forearm around in front of it, instead of through it. The pose stays a
 * function of the target (no memory of earlier frames: frame-rate
 * independent like the solve itself). A segment-collider pair that overlaps
 * in the rest pose (the upper arm against a rig's chest capsule) is left out,
 * and so is a collider on a bone of the limb itself.
 *
 * A target inside a collider is moved out before the solve (to the surface
 * plus the effector segment's radius): the hand comes as close as the body
 * lets it.
 *
 * What planning misses (springs that wobble into the body, a squash that
 * widens a segment, a contact planning could not clear within its budget)
 * is projected out: lattice control points (`constrainSprings`, the normal
 * velocity removed, so a point pressed against a collider rests on it
 * instead of bouncing: no jitter) and finally the limb's deformed vertices
 * (`projectVertices`), each moved to the nearest surface point plus the
 * margin. A vertex inside a collider in the rest pose is never counted or
 * moved by that collider.
 *
 * Cost: see bench/ (the 'reach with colliders' case); nothing here allocates
 * after construction.
 */
import { createChain, solveCCD, type CCDChain, type CCDOptions, type CCDResult } from '../ik/index.ts';
import { mat4 } from '../math/index.ts';
import type { Skeleton } from '../skeleton/index.ts';
import type { SpringSystem } from '../springs/index.ts';
import { closestParameter, closestSegmentParametersAt, type Colliders } from './shapes.ts';

/** Fraction of the root segment, from its joint, that planning does not test (see segmentEnds). */
const ROOT_TRIM = 0.3;
/** A segment's capsule radius: this percentile of its vertices' rest distances from it (not the largest:
 *  planning should act only where the body really is in the way; the projections catch the rest). */
const PLAN_RADIUS_PERCENTILE = 0.5;
/** Vertices per segment that planning tests (posed rigidly with the segment, stretched along it). */
const SAMPLES = 40;
/**
 * How far past its farthest rest vertex a segment's deformed vertices may be
 * (a wobble, a squash): the culling bound. A collider farther than that from
 * every segment is not looked at, by planning or by the vertex projection.
 */
const REACH_SLACK = 1.5;
/** Projection passes per vertex: out of one capsule may be into its neighbour (the crease between a torso and a head); alternating converges there. */
export const VERTEX_PASSES = 8;

export interface LimbCollisionSetup {
  skeleton: Skeleton;
  chain: CCDChain;
  /** Index in the chain of the first joint that collides (the bone above the first elastic segment). */
  first: number;
  /** Vertices of the limb (skinned mostly to chain[first] or below). */
  vertices: Int32Array;
  /** Skinned rest positions, world, 3 per vertex. */
  restPositions: Float32Array;
  /** Dominant bone per vertex. */
  dominant: Int32Array;
  colliders: Colliders;
  /** World units. */
  margin: number;
}

export class LimbCollision {
  readonly colliders: Colliders;
  readonly margin: number;
  /** Chain indices of the segment starts, root to tip. */
  readonly segments: Int32Array;
  /** Segment radii, world units at rest. */
  readonly radii: Float64Array;
  /** Per segment: REACH_SLACK x the farthest rest distance of its vertices (world units): nothing of it is farther. */
  readonly reach: Float64Array;
  /** segments x colliders: 1 = ignore the pair (a collider on the limb itself). */
  readonly segmentSkip: Uint8Array;
  /** segments x colliders: overlap in the rest pose (world units, >= 0), allowed and not counted. */
  readonly restOverlap: Float64Array;
  readonly vertices: Int32Array;
  /** vertices x colliders: 1 = ignore (inside at rest, or a collider on the limb). */
  readonly vertexSkip: Uint8Array;
  /** Largest depth of a limb vertex inside a collider before the last projectVertices(), world units. */
  depthBefore = 0;
  /** Contacts planning pushed in the last resolve() (negative: it could not improve and was undone). */
  pushes = 0;

  private readonly chain: CCDChain;
  private readonly sub: CCDChain[];
  private readonly savedWeights: Float64Array;
  /** Per chain joint, its world matrix (views of skeleton.world made once: no allocation per frame). */
  private readonly jointWorld: Float64Array[];
  private readonly savedRotations: Float64Array;
  private readonly sampleStart: Int32Array;
  private readonly sampleTau: Float64Array;
  private readonly sampleRadial: Float64Array;
  private readonly sampleSkip: Uint8Array;
  private readonly sk: Skeleton;
  private readonly seg = new Float64Array(6);
  private readonly st = new Float64Array(2);
  private readonly n = new Float64Array(4); // a normal, and distanceAt's distance in [3]
  private readonly pt = new Float64Array(3);
  // results written, not returned (V8 boxes a float result where it does not inline the call):
  // [0] sampleDepthInto's depth, [1] totalOverlapInto's sum, [2] projectPass's largest depth
  private readonly depthOut = new Float64Array(3);
  /** How deep the last projectTarget() found its target (world units; 0: outside). */
  targetDepth = 0; // a point for distanceAt (float arguments are boxed where V8 does not inline)
  private readonly way = new Float64Array(3);
  private readonly inv = mat4.create();
  private readonly tmp = new Float64Array(3);
  private readonly subResult: CCDResult = { residual: 0, iterations: 0, reached: false };
  /** The limb's box (lo 0..2, hi 3..5) and the margin [6], for projectVertices. */
  private readonly box = new Float64Array(7);
  /** projectLimbRange's scratch. */
  private readonly scratch = new Float64Array(9);
  private readonly active: Uint8Array;

  constructor(s: LimbCollisionSetup) {
    const sk = s.skeleton, chain = s.chain, J = chain.joints, C = s.colliders;
    this.sk = sk; this.chain = chain; this.colliders = C; this.margin = s.margin;
    const nSeg = J.length - s.first;
    this.segments = new Int32Array(nSeg);
    for (let i = 0; i < nSeg; i++) this.segments[i] = s.first + i;
    this.radii = new Float64Array(nSeg);
    this.reach = new Float64Array(nSeg);
    this.vertices = s.vertices;
    this.active = new Uint8Array(C.count);
    // a collider on a bone of the limb (from chain[first] down) is not an obstacle for it
    const first = J[s.first], end = sk.subtreeEnd[first];
    const onLimb = (c: number) => C.bones[c] >= first && C.bones[c] < end;
    // rest geometry
    sk.resetPose(); sk.updateWorld();
    C.update(sk.world);
    const seg = this.seg, st = this.st;
    this.segmentSkip = new Uint8Array(nSeg * C.count);
    this.restOverlap = new Float64Array(nSeg * C.count);
    const dists: number[][] = Array.from({ length: nSeg }, () => []);
    const members: number[][] = Array.from({ length: nSeg }, () => []);
    const segOf = new Map<number, number>();
    for (let i = 0; i < nSeg; i++) segOf.set(J[this.segments[i]], i);
    for (let q = 0; q < s.vertices.length; q++) {
      const v = s.vertices[q];
      // the segment of the vertex's bone, or of its nearest chain ancestor
      let b = s.dominant[v];
      while (b >= 0 && !segOf.has(b)) b = sk.parents[b];
      if (b < 0) continue;
      const i = segOf.get(b)!;
      members[i].push(v);
      this.segmentEnds(seg, i, false);
      const x = s.restPositions[v * 3], y = s.restPositions[v * 3 + 1], z = s.restPositions[v * 3 + 2];
      const t = closestParameter(seg, 0, 3, x, y, z);
      dists[i].push(Math.hypot(x - (seg[0] + t * (seg[3] - seg[0])), y - (seg[1] + t * (seg[4] - seg[1])), z - (seg[2] + t * (seg[5] - seg[2]))));
    }
    for (let i = 0; i < nSeg; i++) {
      const d = dists[i].sort((a, b) => a - b);
      this.radii[i] = d.length ? d[Math.floor(PLAN_RADIUS_PERCENTILE * (d.length - 1))] : 0;
      this.reach[i] = d.length ? REACH_SLACK * d[d.length - 1] : 0;
      for (let c = 0; c < C.count; c++) {
        this.segmentSkip[i * C.count + c] = onLimb(c) ? 1 : 0;
        this.restOverlap[i * C.count + c] = Math.max(0, this.segmentPenetration(i, c));
      }
    }
    // planning samples: up to SAMPLES vertices per segment, as (τ along the segment, radial offset in the bone's space)
    this.sampleStart = new Int32Array(nSeg + 1);
    const tau: number[] = [], rad: number[] = [], sskip: number[] = [];
    for (let i = 0; i < nSeg; i++) {
      this.sampleStart[i] = tau.length / 1;
      const m = members[i], step = Math.max(1, Math.floor(m.length / SAMPLES));
      this.segmentEnds(seg, i, false);
      const o = J[this.segments[i]] * 16;
      mat4.invert(this.inv, sk.world.subarray(o, o + 16));
      const I = this.inv;
      const sx = seg[3] - seg[0], sy = seg[4] - seg[1], sz = seg[5] - seg[2], sl2 = sx * sx + sy * sy + sz * sz;
      for (let q = 0; q < m.length; q += step) {
        const v = m[q], x = s.restPositions[v * 3], y = s.restPositions[v * 3 + 1], z = s.restPositions[v * 3 + 2];
        const t = sl2 > 0 ? ((x - seg[0]) * sx + (y - seg[1]) * sy + (z - seg[2]) * sz) / sl2 : 0;
        // radial part, world, then into bone space (a direction)
        const rx = x - seg[0] - t * sx, ry = y - seg[1] - t * sy, rz = z - seg[2] - t * sz;
        tau.push(t);
        rad.push(I[0] * rx + I[4] * ry + I[8] * rz, I[1] * rx + I[5] * ry + I[9] * rz, I[2] * rx + I[6] * ry + I[10] * rz);
        for (let c = 0; c < C.count; c++) sskip.push(onLimb(c) || C.signedDistance(this.n, 0, c, x, y, z) < 0 ? 1 : 0);
      }
    }
    this.sampleStart[nSeg] = tau.length;
    this.sampleTau = Float64Array.from(tau);
    this.sampleRadial = Float64Array.from(rad);
    this.sampleSkip = Uint8Array.from(sskip);
    this.vertexSkip = new Uint8Array(s.vertices.length * C.count);
    for (let q = 0; q < s.vertices.length; q++) {
      const v = s.vertices[q];
      for (let c = 0; c < C.count; c++) {
        const d = C.signedDistance(this.n, 0, c, s.restPositions[v * 3], s.restPositions[v * 3 + 1], s.restPositions[v * 3 + 2]);
        this.vertexSkip[q * C.count + c] = onLimb(c) || d < 0 ? 1 : 0;
      }
    }
    // sub-chains root..segment start, whose effector is the segment's far end (written each use)
    this.sub = [];
    for (let i = 0; i < nSeg; i++) {
      const names = Array.from(J.subarray(0, this.segments[i] + 1), (b) => sk.names[b]);
      this.sub.push(createChain(sk, names, {
        limits: chain.limits.slice(0, this.segments[i] + 1),
        weights: chain.weights.subarray(0, this.segments[i] + 1),
      }, 'collide: sub-chain'));
    }
    this.savedWeights = Float64Array.from(chain.weights);
    this.jointWorld = Array.from(J, (b) => sk.world.subarray(b * 16, b * 16 + 16));
    this.savedRotations = new Float64Array(J.length * 4);
  }

  /** World ends of segment i (current skeleton.world) into out[0..5]. */
  private segmentEnds(out: Float64Array, i: number, trim = true): void {
    const sk = this.sk, J = this.chain.joints, k = this.segments[i];
    const w = sk.world, o = J[k] * 16;
    out[0] = w[o + 12]; out[1] = w[o + 13]; out[2] = w[o + 14];
    if (k + 1 < J.length) {
      const o2 = J[k + 1] * 16;
      out[3] = w[o2 + 12]; out[4] = w[o2 + 13]; out[5] = w[o2 + 14];
    } else {
      const e = this.chain.effectorOffset, x = e[0], y = e[1], z = e[2];
      out[3] = w[o] * x + w[o + 4] * y + w[o + 8] * z + w[o + 12];
      out[4] = w[o + 1] * x + w[o + 5] * y + w[o + 9] * z + w[o + 13];
      out[5] = w[o + 2] * x + w[o + 6] * y + w[o + 10] * z + w[o + 14];
    }
    if (i === 0 && trim) {
      // the root segment pivots on its joint: the part near it hardly moves and sits against
      // the body at rest; test it from ROOT_TRIM of its length on (its vertices are still projected)
      for (let a = 0; a < 3; a++) out[a] += ROOT_TRIM * (out[3 + a] - out[a]);
    }
  }

  /**
   * Overlap of segment i's capsule with collider c, world units, including
   * the margin (> 0: they overlap); st holds (s on the segment, t on the collider),
   * n the normal from the collider toward the segment.
   */
  private segmentPenetration(i: number, c: number): number {
    const seg = this.seg, W = this.colliders.world, o = c * 6, st = this.st, n = this.n;
    this.segmentEnds(seg, i);
    closestSegmentParametersAt(st, seg, 0, W, o);
    const s = st[0], t = st[1];
    const px = seg[0] + s * (seg[3] - seg[0]), py = seg[1] + s * (seg[4] - seg[1]), pz = seg[2] + s * (seg[5] - seg[2]);
    const qx = W[o] + t * (W[o + 3] - W[o]), qy = W[o + 1] + t * (W[o + 4] - W[o + 1]), qz = W[o + 2] + t * (W[o + 5] - W[o + 2]);
    let dx = px - qx, dy = py - qy, dz = pz - qz;
    const d = Math.sqrt(dx * dx + dy * dy + dz * dz);
    if (d > 1e-12) { dx /= d; dy /= d; dz /= d; }
    else this.colliders.signedDistance(n, 0, c, px, py, pz), dx = n[0], dy = n[1], dz = n[2];
    n[0] = dx; n[1] = dy; n[2] = dz;
    return this.radii[i] + this.colliders.radius[c] - d;
  }

  /**
   * True when collider c comes within the culling bound of segment i
   * (segment-to-axis distance < collider radius + reach[i] + margin).
   */
  private near(i: number, c: number): boolean {
    const seg = this.seg, W = this.colliders.world, o = c * 6, st = this.st;
    this.segmentEnds(seg, i, false);
    closestSegmentParametersAt(st, seg, 0, W, o);
    const s = st[0], t = st[1];
    const dx = seg[0] + s * (seg[3] - seg[0]) - (W[o] + t * (W[o + 3] - W[o]));
    const dy = seg[1] + s * (seg[4] - seg[1]) - (W[o + 1] + t * (W[o + 4] - W[o + 1]));
    const dz = seg[2] + s * (seg[5] - seg[2]) - (W[o + 2] + t * (W[o + 5] - W[o + 2]));
    const r = this.colliders.radius[c] + this.reach[i] + this.margin;
    return dx * dx + dy * dy + dz * dz < r * r;
  }

  /**
   * Depth (> 0: inside, world units) of segment i's deepest planning sample
   * inside collider c, the samples posed rigidly with the segment and
   * stretched along it. Leaves the segment's ends in seg, the sample's place
   * along it in st[0] and the outward normal in n.
   */
  /** sampleDepth's depth into depthOut[0] (not returned: V8 boxes a float result where it does not inline the call). */
  private sampleDepthInto(i: number, c: number): void {
    const seg = this.seg, sk = this.sk, C = this.colliders, nc = C.count;
    if (!this.near(i, c)) { this.st[0] = 0; this.depthOut[0] = 0; return; }
    this.segmentEnds(seg, i, false);
    const o = this.chain.joints[this.segments[i]] * 16, w = sk.world, R = this.sampleRadial, T = this.sampleTau;
    const sx = seg[3] - seg[0], sy = seg[4] - seg[1], sz = seg[5] - seg[2];
    let best = 0, bs = 0, nx = 0, ny = 0, nz = 0;
    for (let q = this.sampleStart[i]; q < this.sampleStart[i + 1]; q++) {
      if (this.sampleSkip[q * nc + c]) continue;
      const t = T[q], rx = R[q * 3], ry = R[q * 3 + 1], rz = R[q * 3 + 2];
      // near the root joint the skin blends with the body: a rigid sample there says nothing
      if (i === 0 && t < ROOT_TRIM) continue;
      const x = seg[0] + t * sx + w[o] * rx + w[o + 4] * ry + w[o + 8] * rz;
      const y = seg[1] + t * sy + w[o + 1] * rx + w[o + 5] * ry + w[o + 9] * rz;
      const z = seg[2] + t * sz + w[o + 2] * rx + w[o + 6] * ry + w[o + 10] * rz;
      const pt = this.pt;
      pt[0] = x; pt[1] = y; pt[2] = z;
      C.distanceAt(this.n, 0, c, pt, 0);
      const d = -this.n[3];
      if (d > best) { best = d; bs = t; nx = this.n[0]; ny = this.n[1]; nz = this.n[2]; }
    }
    this.st[0] = bs < 0 ? 0 : bs > 1 ? 1 : bs;
    this.n[0] = nx; this.n[1] = ny; this.n[2] = nz;
    this.depthOut[0] = best;
  }

  /**
   * Moves a world target that is inside a collider out of the colliders (to
   * the surface plus the effector segment's radius). In place; how deep it
   * was (0: outside, not moved) goes to `targetDepth` (not returned: V8 boxes
   * a float result where it does not inline the call).
   */
  projectTarget(target: Float64Array): void {
    const C = this.colliders, last = this.segments.length - 1, n = this.n, skip = this.segmentSkip;
    // only a target inside a collider moves (one near the surface is left to planning and the projections)
    C.depthAt(target, 0, skip, last * C.count);
    const d = C.result[5];
    if (d > 0) { C.result[4] = this.radii[last]; C.pushOutAt(target, 0, skip, last * C.count); }
    n[0] = C.result[0]; n[1] = C.result[1]; n[2] = C.result[2];
    this.targetDepth = d;
  }

  /**
   * The planning pass (see the design note). Call after the chain's solve,
   * with skeleton.world up to date for the chain; leaves it up to date.
   */
  resolve(target: Float64Array, ccd: CCDOptions, result: CCDResult): void {
    const C = this.colliders, sk = this.sk, chain = this.chain, J = chain.joints, nSeg = this.segments.length;
    C.update(sk.world);
    this.pushes = 0;
    const firstBone = J[0], end = sk.subtreeEnd[firstBone];
    this.totalOverlapInto();
    const before = this.depthOut[1];
    if (before === 0) return;
    this.savedWeights.set(chain.weights); // the caller's (it may have locked joints another limb placed)
    const r = sk.localRotations, saved = this.savedRotations;
    for (let j = 0; j < J.length; j++) for (let a = 0; a < 4; a++) saved[j * 4 + a] = r[J[j] * 4 + a];
    const savedResidual = result.residual, savedIterations = result.iterations, savedReached = result.reached;
    for (let iter = 0; iter <= nSeg; iter++) {
      let hit = -1, hc = -1, pen = 0;
      for (let i = 0; i < nSeg && hit < 0; i++) {
        for (let c = 0; c < C.count; c++) {
          if (this.segmentSkip[i * C.count + c]) continue;
          this.sampleDepthInto(i, c);
          const p = this.depthOut[0];
          if (p > pen) { pen = p; hit = i; hc = c; }
        }
      }
      if (hit < 0) break;
      this.pushes++;
      // recompute the contact of the chosen pair (sampleDepth left seg, st, n of the last pair tried)
      this.sampleDepthInto(hit, hc);
      pen = this.depthOut[0] + this.margin;
      const s = Math.max(this.st[0], 0.35);
      const k = this.segments[hit];
      // far end of the segment, and where it should go
      const seg = this.seg;
      const lever = (pen * 1.05) / s;
      this.way[0] = seg[3] + lever * this.n[0]; this.way[1] = seg[4] + lever * this.n[1]; this.way[2] = seg[5] + lever * this.n[2];
      // sub-chain root..k with its effector at the far end, in bone J[k]'s space
      const sub = this.sub[hit];
      mat4.invert(this.inv, this.jointWorld[k]);
      this.tmp[0] = seg[3]; this.tmp[1] = seg[4]; this.tmp[2] = seg[5];
      mat4.transformPoint(sub.effectorOffset, this.inv, this.tmp);
      for (let j = 0; j <= k; j++) sub.weights[j] = chain.weights[j];
      solveCCD(sk, sub, this.way, ccd, this.subResult);
      // lock root..k, re-aim the rest at the target
      for (let j = 0; j <= k; j++) chain.weights[j] = 0;
      solveCCD(sk, chain, target, ccd, result);
      for (let j = 0; j < J.length; j++) chain.weights[j] = this.savedWeights[j];
      sk.updateWorld(firstBone, end);
      C.update(sk.world);
    }
    // planning that made things worse (a contact it could not clear) is undone; the projections remain
    this.totalOverlapInto();
    if (this.depthOut[1] >= before) {
      for (let j = 0; j < J.length; j++) for (let a = 0; a < 4; a++) r[J[j] * 4 + a] = saved[j * 4 + a];
      sk.updateWorld(firstBone, end);
      C.update(sk.world);
      result.residual = savedResidual; result.iterations = savedIterations; result.reached = savedReached;
      this.pushes = -this.pushes;
    }
  }

  /** Sum over segment-collider pairs of the overlap beyond the rest overlap (world units). */
  private totalOverlapInto(): void {
    const C = this.colliders, nc = C.count;
    let sum = 0;
    for (let i = 0; i < this.segments.length; i++) {
      for (let c = 0; c < nc; c++) {
        if (this.segmentSkip[i * nc + c]) continue;
        this.sampleDepthInto(i, c);
        sum += this.depthOut[0];
      }
    }
    this.depthOut[1] = sum;
  }

  /**
   * Pushes the limb's deformed vertices (world, 3 per vertex, in place) out
   * of the colliders; the largest depth found before goes to depthBefore
   * (not returned: V8 boxes a float result where it does not inline the call). Colliders that miss the limb's bounding box, or are farther
   * from every segment than its culling bound, are not looked at.
   * The deform pool (src/core/parallel/pool-collide.ts) does the same on each
   * part's vertices with the same functions (limbBox, colliderHitsBox,
   * nearMask, projectLimbRange) and the same global decisions, so its output
   * is this one bit for bit.
   */
  projectVertices(positions: Float32Array): void {
    const C = this.colliders, V = this.vertices, box = this.box;
    resetBox(box);
    limbBox(box, positions, V, 0, V.length);
    box[6] = this.margin;
    let any = false;
    for (let c = 0; c < C.count; c++) {
      const hitBox = colliderHitsBox(C, c, box);
      let close = false;
      for (let i = 0; hitBox && !close && i < this.segments.length; i++) close = this.near(i, c);
      this.active[c] = hitBox && close ? 1 : 0;
      if (hitBox && close) any = true;
    }
    let worst = 0;
    if (any) {
      this.projectPass(positions, true);
      worst = this.depthOut[2];
      // something was pushed: it may have gone toward a collider the box test left out; once more with all
      if (worst > 0) this.projectPass(positions, false);
    }
    this.depthBefore = worst; // (the result: not returned, V8 boxes a float result where it does not inline the call)
  }

  /**
   * out[c] = 1 when collider c is within the culling bound of some segment of
   * the limb (current skeleton.world and colliders.world), else 0: the
   * vertex-independent half of projectVertices' collider culling.
   */
  nearMask(out: Uint8Array, offset = 0): void {
    const C = this.colliders;
    for (let c = 0; c < C.count; c++) {
      let close = false;
      for (let i = 0; !close && i < this.segments.length; i++) close = this.near(i, c);
      out[offset + c] = close ? 1 : 0;
    }
  }

  private projectPass(positions: Float32Array, cull: boolean): void {
    const s = this.scratch;
    s[7] = this.margin;
    projectLimbRange(positions, this.vertices, 0, this.vertices.length, this.colliders, cull ? this.active : null, this.vertexSkip, s);
    this.depthOut[2] = s[8];
  }

  /** Largest depth of the limb's vertices inside any collider (world units, >= 0), without moving them. */
  penetration(positions: Float32Array): number {
    const s = this.scratch;
    limbPenetrationRange(positions, this.vertices, 0, this.vertices.length, this.colliders, this.vertexSkip, s);
    return s[8];
  }
}

/** A box that holds nothing: box[0..2] (lo) +Infinity, box[3..5] (hi) -Infinity. */
export function resetBox(box: Float64Array): void {
  box[0] = box[1] = box[2] = Infinity;
  box[3] = box[4] = box[5] = -Infinity;
}

/**
 * Grows box (lo [0..2], hi [3..5]) by the world positions of vertices V[q],
 * q in [qlo, qhi). Min and max are exact, so boxes of parts merged give the
 * box of the whole, bit for bit.
 */
export function limbBox(box: Float64Array, positions: Float32Array, V: Int32Array, qlo: number, qhi: number): void {
  for (let q = qlo; q < qhi; q++) {
    const o = V[q] * 3;
    for (let a = 0; a < 3; a++) { const x = positions[o + a]; if (x < box[a]) box[a] = x; if (x > box[3 + a]) box[3 + a] = x; }
  }
}

/** True when collider c's bounding box, grown by its radius and the margin box[6], meets the box box[0..5]. */
export function colliderHitsBox(C: Colliders, c: number, box: Float64Array): boolean {
  const W = C.world, r = C.radius[c] + box[6], o = c * 6;
  let hitBox = true;
  for (let a = 0; a < 3; a++) {
    const cmin = Math.min(W[o + a], W[o + 3 + a]) - r, cmax = Math.max(W[o + a], W[o + 3 + a]) + r;
    if (cmax < box[a] || cmin > box[3 + a]) hitBox = false;
  }
  return hitBox;
}

/**
 * One projection pass of a limb's vertices V[q], q in [qlo, qhi) (world, in
 * place in `positions`): each moved to the margin outside every collider it
 * is inside, up to VERTEX_PASSES times round the colliders. `active` (null:
 * all) leaves out the colliders culled for this frame, `skip` is vertices x
 * colliders (1: ignore). `s`: [0..3] scratch (a normal, a distance), [4..6]
 * scratch (a point), [7] the margin (world units, in), [8] the largest depth a
 * vertex was inside before it moved (out). Each vertex depends only on its
 * own position, so parts of V projected apart give the whole bit for bit.
 */
export function projectLimbRange(
  positions: Float32Array, V: Int32Array, qlo: number, qhi: number, C: Colliders,
  active: Uint8Array | null, skip: Uint8Array, s: Float64Array,
): void {
  const m = s[7], nc = C.count;
  let worst = 0;
  for (let q = qlo; q < qhi; q++) {
    const o = V[q] * 3;
    let x = positions[o], y = positions[o + 1], z = positions[o + 2];
    // up to VERTEX_PASSES passes: out of one capsule may be into its neighbour (a spine's stack of capsules)
    let moved = false;
    for (let pass = 0; pass < VERTEX_PASSES; pass++) {
      let again = false;
      for (let c = 0; c < nc; c++) {
        if ((active !== null && !active[c]) || skip[q * nc + c]) continue;
        s[4] = x; s[5] = y; s[6] = z;
        C.distanceAt(s, 0, c, s, 4);
        const d = s[3];
        if (d < 0) {
          if (pass === 0 && -d > worst) worst = -d;
          x += (m - d) * s[0]; y += (m - d) * s[1]; z += (m - d) * s[2];
          again = true; moved = true;
        }
      }
      if (!again) break;
    }
    if (moved) { positions[o] = x; positions[o + 1] = y; positions[o + 2] = z; }
  }
  s[8] = worst;
}

/** Largest depth (world units, >= 0) of vertices V[q], q in [qlo, qhi), inside a collider not skipped, into s[8] (s as projectLimbRange's). */
export function limbPenetrationRange(positions: Float32Array, V: Int32Array, qlo: number, qhi: number, C: Colliders, skip: Uint8Array, s: Float64Array): void {
  const nc = C.count;
  let worst = 0;
  for (let q = qlo; q < qhi; q++) {
    const o = V[q] * 3;
    s[4] = positions[o]; s[5] = positions[o + 1]; s[6] = positions[o + 2];
    for (let c = 0; c < nc; c++) {
      if (skip[q * nc + c]) continue;
      C.distanceAt(s, 0, c, s, 4);
      const d = s[3];
      if (-d > worst) worst = -d;
    }
  }
  s[8] = worst;
}

/**
 * Projects a lattice's spring particles (bone space of the bone whose world
 * matrix is `world`, 16 numbers) and its packed control points out of the
 * colliders, with the margin `scratch[7]` (world units; in an array, not a float
 * argument, which V8 boxes where it does not inline the call); `skip` is particles x colliders
 * (1 = ignore: inside at rest, or on the limb). The inward normal velocity of
 * a projected particle is removed. `scratch` needs 16 + 9 numbers ([0..2] a
 * point, [3..6] a normal and distance, [7] the margin); the largest depth
 * found (world units) goes to scratch[8] (not returned: V8 boxes a float
 * result where it does not inline the call).
 */
export function constrainSprings(
  springs: SpringSystem, cp: Float32Array | Float64Array, world: Float64Array, inv: Float64Array,
  colliders: Colliders, skip: Uint8Array, scratch: Float64Array,
): void {
  const margin = scratch[7];
  const nc = colliders.count, X = springs.positions, V = springs.velocities;
  if (!mat4.invert(inv, world)) { scratch[8] = 0; return; }
  const w = world, p = scratch, n = scratch; // n: scratch[3..5]
  let worst = 0;
  for (let i = 0; i < springs.count; i++) {
    for (let pass = 0; pass < 2; pass++) {
      const src = pass === 0 ? X : cp;
      const j = i * 3, x = src[j], y = src[j + 1], z = src[j + 2];
      p[0] = w[0] * x + w[4] * y + w[8] * z + w[12];
      p[1] = w[1] * x + w[5] * y + w[9] * z + w[13];
      p[2] = w[2] * x + w[6] * y + w[10] * z + w[14];
      let moved = false;
      for (let c = 0; c < nc; c++) {
        if (skip[i * nc + c]) continue;
        colliders.distanceAt(n, 3, c, p, 0);
        const d = n[6];
        if (d < margin) {
          if (-d > worst) worst = -d;
          p[0] += (margin - d) * n[3]; p[1] += (margin - d) * n[4]; p[2] += (margin - d) * n[5];
          moved = true;
        }
      }
      if (!moved) continue;
      const bx = inv[0] * p[0] + inv[4] * p[1] + inv[8] * p[2] + inv[12];
      const by = inv[1] * p[0] + inv[5] * p[1] + inv[9] * p[2] + inv[13];
      const bz = inv[2] * p[0] + inv[6] * p[1] + inv[10] * p[2] + inv[14];
      if (pass === 1) { cp[j] = bx; cp[j + 1] = by; cp[j + 2] = bz; continue; }
      // normal in bone space (direction through the inverse, renormalised); remove the inward velocity
      let nx = inv[0] * n[3] + inv[4] * n[4] + inv[8] * n[5];
      let ny = inv[1] * n[3] + inv[5] * n[4] + inv[9] * n[5];
      let nz = inv[2] * n[3] + inv[6] * n[4] + inv[10] * n[5];
      const l = Math.sqrt(nx * nx + ny * ny + nz * nz) || 1;
      nx /= l; ny /= l; nz /= l;
      let vx = V[j], vy = V[j + 1], vz = V[j + 2];
      const vn = vx * nx + vy * ny + vz * nz;
      if (vn < 0) { vx -= vn * nx; vy -= vn * ny; vz -= vn * nz; }
      X[j] = bx; X[j + 1] = by; X[j + 2] = bz;
      V[j] = vx; V[j + 1] = vy; V[j + 2] = vz;
      springs.touch(i); // (not setParticle: see SpringSystem.touch)
    }
  }
  springs.commitTouched();
  scratch[8] = worst;
}
