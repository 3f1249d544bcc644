/**
 * Secondary motion of a Character (issue 10): gravity, wind, pokes, per-lattice
 * dynamics and body colliders. Kept apart from character.ts, which calls it at
 * a few points of `update()` (see there): options and their checks, the
 * forces written into the lattices' springs, the poke, and the building of
 * the colliders and of each limb's collision state.
 *
 * Units. With `forceUnits: 'model'` (the default), gravity and wind are given
 * in m/s² for a figure REFERENCE_HEIGHT (1.8) metres tall and scaled by the
 * model's rest height / 1.8, so `[0, -9.81, 0]` sags a 1.8 m human and a
 * 180-unit model alike; with 'world' they are world units/s² as given. Forces
 * are accelerations on the unit-mass control points; each lattice takes them
 * into its bone's space and weights them per control point (`BoneLattice.setForce`).
 *
 * Wind: `wind` · (1 + windGust · g(t)), g a seeded smooth noise in [-1, 1]
 * (two octaves of cosine-interpolated value noise at windGustFrequency Hz,
 * each lattice with its own phase), so gusts are repeatable for a seed.
 */
import { Colliders, LimbCollision, dominantBones, fitColliders, type ColliderDesc } from '../collide/index.ts';
import { ElasticFFDError } from '../errors.ts';
import type { BoneLattice } from '../deformer/bone-lattice.ts';
import type { LatticeDynamicsDesc, RigDesc } from '../rig/types.ts';
import { checkStiffnessProfile } from '../rig/rigfile.ts';
import type { Skeleton } from '../skeleton/index.ts';
import type { SkinnedMeshDesc } from '../model.ts';
import type { CCDChain } from '../ik/index.ts';

export const REFERENCE_HEIGHT = 1.8;

export type ColliderMode = 'none' | 'auto' | 'rig';

export interface MotionOptions {
  /** Gravity, a world vector (see forceUnits). [0, 0, 0] (the default) is today's behaviour exactly. */
  gravity: [number, number, number];
  /** Mean wind acceleration, a world vector (see forceUnits). */
  wind: [number, number, number];
  /** Gust strength: the wind varies by ± this fraction of itself (0 = steady). */
  windGust: number;
  /** How fast gusts come and go, Hz. */
  windGustFrequency: number;
  /** Seed of the gust noise (an integer). */
  windSeed: number;
  /** 'model': gravity and wind in m/s² for a 1.8 m figure, scaled to the model's height; 'world': world units/s². */
  forceUnits: 'model' | 'world';
  /** Default stiffness profile of every lattice, root layer to tip layer ([1]: uniform). */
  stiffnessProfile: number[];
  /** Per-lattice dynamics by bone name; wins over the rig file's. */
  latticeDynamics: Record<string, LatticeDynamicsDesc>;
  /** Body colliders: 'none', 'auto' (the file's VRMC_springBone colliders, else fitted to the body), 'rig' (the rig file's, plus the file's). */
  colliders: ColliderMode;
  /** Clearance kept from the colliders, fraction of the model height. */
  collisionMargin: number;
}

export const MOTION_DEFAULTS: Readonly<MotionOptions> = Object.freeze({
  gravity: [0, 0, 0] as [number, number, number],
  wind: [0, 0, 0] as [number, number, number],
  windGust: 0,
  windGustFrequency: 0.5,
  windSeed: 1,
  forceUnits: 'model' as const,
  stiffnessProfile: [1],
  latticeDynamics: {},
  colliders: 'none' as ColliderMode,
  collisionMargin: 0.004,
});

function vec(o: unknown, key: string): void {
  const v = o as number[];
  if (!Array.isArray(v) || v.length !== 3 || v.some((x) => typeof x !== 'number' || !Number.isFinite(x))) {
    throw new ElasticFFDError(`options.${key}`, `expected three finite numbers [x, y, z], got ${JSON.stringify(v)}`);
  }
}

/** Throws `ElasticFFDError('options.<key>')` for a bad motion option. */
export function checkMotionOptions(o: MotionOptions): void {
  vec(o.gravity, 'gravity');
  vec(o.wind, 'wind');
  if (!(o.windGust >= 0) || !Number.isFinite(o.windGust)) throw new ElasticFFDError('options.windGust', `expected a gust strength >= 0, got ${o.windGust}`);
  if (!(o.windGustFrequency > 0) || !Number.isFinite(o.windGustFrequency)) throw new ElasticFFDError('options.windGustFrequency', `expected a frequency > 0 Hz, got ${o.windGustFrequency}`);
  if (!Number.isInteger(o.windSeed)) throw new ElasticFFDError('options.windSeed', `expected an integer, got ${o.windSeed}`);
  if (o.forceUnits !== 'model' && o.forceUnits !== 'world') throw new ElasticFFDError('options.forceUnits', `expected 'model' or 'world', got ${JSON.stringify(o.forceUnits)}`);
  checkStiffnessProfile(o.stiffnessProfile, 'options.stiffnessProfile');
  if (typeof o.latticeDynamics !== 'object' || o.latticeDynamics === null) throw new ElasticFFDError('options.latticeDynamics', 'expected an object of per-lattice dynamics by bone name');
  for (const [bone, d] of Object.entries(o.latticeDynamics)) {
    const at = `options.latticeDynamics.${bone}`;
    for (const k of Object.keys(d)) if (!['frequency', 'dampingRatio', 'stiffnessProfile'].includes(k)) throw new ElasticFFDError(`${at}.${k}`, "unknown field (expected 'frequency', 'dampingRatio', 'stiffnessProfile')");
    if (d.frequency !== undefined && (!(d.frequency > 0) || !Number.isFinite(d.frequency))) throw new ElasticFFDError(`${at}.frequency`, `expected a frequency > 0 Hz, got ${d.frequency}`);
    if (d.dampingRatio !== undefined && (!(d.dampingRatio >= 0) || !Number.isFinite(d.dampingRatio))) throw new ElasticFFDError(`${at}.dampingRatio`, `expected a damping ratio >= 0, got ${d.dampingRatio}`);
    if (d.stiffnessProfile !== undefined) checkStiffnessProfile(d.stiffnessProfile, `${at}.stiffnessProfile`);
  }
  if (!['none', 'auto', 'rig'].includes(o.colliders)) throw new ElasticFFDError('options.colliders', `expected 'none', 'auto' or 'rig', got ${JSON.stringify(o.colliders)}`);
  if (!(o.collisionMargin >= 0) || !(o.collisionMargin < 0.1)) throw new ElasticFFDError('options.collisionMargin', `expected a fraction of the model height in [0, 0.1), got ${o.collisionMargin}`);
}

/** The dynamics a lattice on `bone` gets: options.latticeDynamics, then the rig's lattice entry, then the global options. */
export function latticeDynamicsFor(bone: string, rig: RigDesc, o: MotionOptions & { frequency: number; dampingRatio: number }): { frequency: number; dampingRatio: number; stiffnessProfile: number[] } {
  const fromRig = rig.lattices.find((l) => l.bone === bone)?.dynamics ?? {};
  const fromOpt = o.latticeDynamics[bone] ?? {};
  return {
    frequency: fromOpt.frequency ?? fromRig.frequency ?? o.frequency,
    dampingRatio: fromOpt.dampingRatio ?? fromRig.dampingRatio ?? o.dampingRatio,
    stiffnessProfile: fromOpt.stiffnessProfile ?? fromRig.stiffnessProfile ?? o.stiffnessProfile,
  };
}

// The noise works through a scratch array and returns int32 hashes: a float argument or
// result of a call V8 does not inline is boxed (16 B; the allocation test found ~100 B a
// frame here with wind on), an int32 is not.

/** 32 hash bits of (i, seed), as an int32 (the unit value is ((h >>> 0) / 2^32) * 2 - 1). */
function hashBits(i: number, seed: number): number {
  let h = Math.imul(i ^ Math.imul(seed, 0x9e3779b1), 0x85ebca6b);
  h ^= h >>> 13; h = Math.imul(h, 0xc2b2ae35); h ^= h >>> 16;
  return h | 0;
}

/** s[3] = gust noise at time s[0] (s), frequency s[1] (Hz), seed s[2]: two octaves of value noise. */
function gustInto(s: Float64Array): void {
  const hz = s[1], seed = s[2];
  let n = 0;
  for (let octave = 0; octave < 2; octave++) {
    const t = octave === 0 ? s[0] * hz : s[0] * hz * 2.7 + 17.3, sd = octave === 0 ? seed : seed + 7919;
    const i = Math.floor(t), f = t - i, u = 0.5 - 0.5 * Math.cos(Math.PI * f);
    const h0 = ((hashBits(i, sd) >>> 0) / 4294967296) * 2 - 1, h1 = ((hashBits(i + 1, sd) >>> 0) / 4294967296) * 2 - 1;
    n += (octave === 0 ? 2 / 3 : 1 / 3) * (h0 * (1 - u) + h1 * u);
  }
  s[3] = n;
}

const gustScratch = new Float64Array(4);

/** Seeded smooth gust noise in [-1, 1] at time t (s), frequency hz. */
export function gustNoise(t: number, hz: number, seed: number): number {
  gustScratch[0] = t; gustScratch[1] = hz; gustScratch[2] = seed;
  gustInto(gustScratch);
  return gustScratch[3];
}

/** Runtime of the forces: scratch and the last state written (so zero forces are written once, then skipped). */
export class MotionForces {
  private readonly a = new Float64Array(3);
  private readonly inv = new Float64Array(16);
  private readonly gust = new Float64Array(4); // gustInto's time, frequency, seed, result
  private active = false;

  /**
   * Writes each lattice's spring forces for world time `clock[0]` (s): gravity +
   * wind in world units/s² (times the scale `clock[1]`), into bone space. Skips
   * all work while the forces are and were zero. (Times in a typed array, not
   * float arguments: V8 boxes those where it does not inline the call.)
   */
  write(lattices: readonly BoneLattice[], world: Float64Array, o: MotionOptions, clock: Float64Array): void {
    const g = o.gravity, w = o.wind;
    const on = g[0] !== 0 || g[1] !== 0 || g[2] !== 0 || w[0] !== 0 || w[1] !== 0 || w[2] !== 0;
    if (!on && !this.active) return;
    this.active = on;
    const time = clock[0], scale = clock[1], G = this.gust, a = this.a;
    for (let li = 0; li < lattices.length; li++) {
      const lat = lattices[li];
      let gust = 1;
      if (o.windGust > 0) {
        G[0] = time + li * 0.37; G[1] = o.windGustFrequency; G[2] = o.windSeed;
        gustInto(G);
        gust = 1 + o.windGust * G[3];
      }
      const ax = (g[0] + w[0] * gust) * scale, ay = (g[1] + w[1] * gust) * scale, az = (g[2] + w[2] * gust) * scale;
      // world direction -> bone space: the inverse of the world matrix's 3x3
      invert3(this.inv, world, lat.bone * 16);
      const I = this.inv;
      a[0] = I[0] * ax + I[3] * ay + I[6] * az; a[1] = I[1] * ax + I[4] * ay + I[7] * az; a[2] = I[2] * ax + I[5] * ay + I[8] * az;
      lat.setForce(a);
    }
  }

  /**
   * A poke: the lattice nearest to `point` (world; distance to its bone
   * segment) gets the velocity change `impulse` (world units/s, unit mass) on
   * its control points, times (1 - (d/R)²)² with d the control point's world
   * distance from the point and R the bone's world length, times the control
   * point's mobility. Returns the lattice index, -1 when there is none.
   */
  poke(lattices: readonly BoneLattice[], world: Float64Array, point: ArrayLike<number>, impulse: ArrayLike<number>): number {
    let best = -1, bestD = Infinity;
    const px = point[0], py = point[1], pz = point[2];
    for (let li = 0; li < lattices.length; li++) {
      const lat = lattices[li], o = lat.bone * 16, t = lat.tail;
      const ax = world[o + 12], ay = world[o + 13], az = world[o + 14];
      const bx = world[o] * t[0] + world[o + 4] * t[1] + world[o + 8] * t[2] + ax;
      const by = world[o + 1] * t[0] + world[o + 5] * t[1] + world[o + 9] * t[2] + ay;
      const bz = world[o + 2] * t[0] + world[o + 6] * t[1] + world[o + 10] * t[2] + az;
      const dx = bx - ax, dy = by - ay, dz = bz - az, dd = dx * dx + dy * dy + dz * dz;
      const s = dd > 0 ? Math.min(1, Math.max(0, ((px - ax) * dx + (py - ay) * dy + (pz - az) * dz) / dd)) : 0;
      const d = Math.hypot(px - ax - s * dx, py - ay - s * dy, pz - az - s * dz);
      if (d < bestD) { bestD = d; best = li; }
    }
    if (best < 0) return -1;
    const lat = lattices[best], m = lat.world;
    const R = lat.length * Math.hypot(m[0], m[1], m[2]);
    invert3(this.inv, m, 0);
    const I = this.inv;
    const bx = I[0] * impulse[0] + I[3] * impulse[1] + I[6] * impulse[2];
    const by = I[1] * impulse[0] + I[4] * impulse[1] + I[7] * impulse[2];
    const bz = I[2] * impulse[0] + I[5] * impulse[1] + I[8] * impulse[2];
    const d = lat.dir, sa = bx * d[0] + by * d[1] + bz * d[2];
    const cp = lat.springs.positions;
    for (let c = 0; c < lat.springs.count; c++) {
      const x = cp[c * 3], y = cp[c * 3 + 1], z = cp[c * 3 + 2];
      const wx = m[0] * x + m[4] * y + m[8] * z + m[12] - px, wy = m[1] * x + m[5] * y + m[9] * z + m[13] - py, wz = m[2] * x + m[6] * y + m[10] * z + m[14] - pz;
      const q = (wx * wx + wy * wy + wz * wz) / (R * R);
      if (q >= 1) continue;
      const fall = (1 - q) * (1 - q), wl = fall * lat.mobility(c, true), wa = fall * lat.mobility(c, false);
      lat.springs.addImpulse(c, wl * (bx - sa * d[0]) + wa * sa * d[0], wl * (by - sa * d[1]) + wa * sa * d[1], wl * (bz - sa * d[2]) + wa * sa * d[2]);
    }
    return best;
  }
}

/** out (9, column-major 3x3) = inverse of the upper 3x3 of the 4x4 at m[o..o+15]; identity when singular. */
function invert3(out: Float64Array, m: ArrayLike<number>, o: number): void {
  const a00 = m[o], a01 = m[o + 1], a02 = m[o + 2], a10 = m[o + 4], a11 = m[o + 5], a12 = m[o + 6], a20 = m[o + 8], a21 = m[o + 9], a22 = m[o + 10];
  const b01 = a22 * a11 - a12 * a21, b11 = -a22 * a10 + a12 * a20, b21 = a21 * a10 - a11 * a20;
  const det = a00 * b01 + a01 * b11 + a02 * b21;
  if (!det) { out.fill(0); out[0] = 1; out[4] = 1; out[8] = 1; return; }
  const id = 1 / det;
  out[0] = b01 * id; out[1] = (-a22 * a01 + a02 * a21) * id; out[2] = (a12 * a01 - a02 * a11) * id;
  out[3] = b11 * id; out[4] = (a22 * a00 - a02 * a20) * id; out[5] = (-a12 * a00 + a02 * a10) * id;
  out[6] = b21 * id; out[7] = (-a21 * a00 + a01 * a20) * id; out[8] = (a11 * a00 - a01 * a10) * id;
}

/** Everything collision a Character holds (null when colliders are 'none' or none were found). */
export interface CollisionState {
  colliders: Colliders;
  /** Per limb (Character.limbs order), or null for a limb with nothing to collide. */
  limbs: (LimbCollision | null)[];
  /** Per lattice: particles x colliders skip mask (1 = ignore). */
  latticeSkip: Uint8Array[];
  /** Per lattice: 1.5 x the farthest rest control point from its bone segment, bone-space units (the culling bound). */
  latticeReach: Float64Array;
  /** World units. */
  margin: number;
  scratch: Float64Array;
  inv: Float64Array;
}

export interface CollisionBuild {
  mode: ColliderMode;
  skeleton: Skeleton;
  mesh: SkinnedMeshDesc;
  rig: RigDesc;
  /** VRMC_springBone colliders the file carried (CharacterModel.colliders). */
  fileColliders: readonly ColliderDesc[];
  restPositions: Float32Array;
  height: number;
  marginFraction: number;
  limbs: { chain: CCDChain; elasticBones: number[] }[];
  lattices: readonly BoneLattice[];
}

/** Builds the colliders and every limb's collision state at the rest pose (the skeleton is left at rest). */
export function buildCollision(b: CollisionBuild): CollisionState | null {
  if (b.mode === 'none') return null;
  const sk = b.skeleton, margin = b.marginFraction * b.height;
  const dom = dominantBones(b.mesh);
  // the colliding part of each limb: from the bone above its first elastic segment down
  const firsts = b.limbs.map((l) => {
    const J = l.chain.joints;
    let k = J.length - 1;
    for (let i = 0; i < J.length; i++) if (l.elasticBones.includes(J[i])) { k = i; break; }
    return Math.max(0, k - 1);
  });
  const limbVerts = b.limbs.map((l, li) => {
    const root = l.chain.joints[firsts[li]], end = sk.subtreeEnd[root];
    const out: number[] = [];
    for (let v = 0; v < dom.length; v++) if (dom[v] >= root && dom[v] < end) out.push(v);
    return Int32Array.from(out);
  });
  let descs: ColliderDesc[];
  if (b.mode === 'rig') {
    descs = [...(b.rig.colliders ?? []).map((c) => ({ ...c, source: 'rig' as const })), ...b.fileColliders];
    if (descs.length === 0) throw new ElasticFFDError('options.colliders', "'rig' needs colliders in the rig file (\"colliders\": [...]) or VRMC_springBone colliders in the model; use 'auto' to fit them");
  } else {
    const avoid: number[] = [];
    for (const v of limbVerts) for (const x of v) avoid.push(x);
    descs = b.fileColliders.length ? [...b.fileColliders] : fitColliders({ skeleton: sk, mesh: b.mesh, restPositions: b.restPositions, avoid, margin });
  }
  if (descs.length === 0) return null;
  const colliders = new Colliders(descs, (name, where) => sk.requireBone(name, where), 'colliders');
  sk.resetPose(); sk.updateWorld();
  colliders.update(sk.world);
  const limbs = b.limbs.map((l, li) => limbVerts[li].length === 0 ? null : new LimbCollision({
    skeleton: sk, chain: l.chain, first: firsts[li], vertices: limbVerts[li], restPositions: b.restPositions, dominant: dom, colliders, margin,
  }));
  sk.resetPose(); sk.updateWorld();
  colliders.update(sk.world);
  // lattice control points: skip the colliders they start inside of, and those on their own bone's subtree
  const n = new Float64Array(3);
  const latticeSkip = b.lattices.map((lat) => {
    const cnt = lat.springs.count, skip = new Uint8Array(cnt * colliders.count), w = sk.world, o = lat.bone * 16, x = lat.springs.positions;
    let from = lat.bone;
    // a lattice on a limb collides like the limb: nothing on the limb's own bones
    for (let li = 0; li < b.limbs.length; li++) {
      const root = b.limbs[li].chain.joints[firsts[li]];
      if (lat.bone >= root && lat.bone < sk.subtreeEnd[root]) from = root;
    }
    for (let c = 0; c < cnt; c++) {
      const px = w[o] * x[c * 3] + w[o + 4] * x[c * 3 + 1] + w[o + 8] * x[c * 3 + 2] + w[o + 12];
      const py = w[o + 1] * x[c * 3] + w[o + 5] * x[c * 3 + 1] + w[o + 9] * x[c * 3 + 2] + w[o + 13];
      const pz = w[o + 2] * x[c * 3] + w[o + 6] * x[c * 3 + 1] + w[o + 10] * x[c * 3 + 2] + w[o + 14];
      for (let k = 0; k < colliders.count; k++) {
        const own = colliders.bones[k] >= from && colliders.bones[k] < sk.subtreeEnd[from];
        skip[c * colliders.count + k] = own || colliders.signedDistance(n, 0, k, px, py, pz) < margin ? 1 : 0;
      }
    }
    return skip;
  });
  const latticeReach = Float64Array.from(b.lattices, (lat) => {
    const r = lat.restControlPoints, L = lat.length, d = lat.dir; // bone space
    let far = 0;
    for (let c = 0; c < r.length; c += 3) {
      const t = Math.min(L, Math.max(0, r[c] * d[0] + r[c + 1] * d[1] + r[c + 2] * d[2]));
      far = Math.max(far, Math.hypot(r[c] - t * d[0], r[c + 1] - t * d[1], r[c + 2] - t * d[2]), -Math.min(0, r[c] * d[0] + r[c + 1] * d[1] + r[c + 2] * d[2]));
    }
    return 1.5 * far; // along the bone, the (stretched) segment itself covers it
  });
  return { colliders, limbs, latticeSkip, latticeReach, margin, scratch: new Float64Array(32), inv: new Float64Array(16) };
}
