/**
 * The parts of the built-in character, each a closed tube (see tube.ts):
 * body (hips, torso, neck and head as one surface of revolution with
 * elliptical rings), two arms (shoulder ball, upper arm, forearm, mitten
 * hand), two legs, two shoes and two eyes. Parts overlap (an arm's shoulder
 * ball sits in the torso) but share no vertex, so each one stays watertight
 * and has a volume of its own.
 *
 * Skin weights come from a part's axial coordinate (distance along the arm
 * or leg, height on the body): rigid to one bone away from the joints, and a
 * smoothstep blend of the two bones around each joint over a band of +-20 %
 * of the shorter bone, widened where the part is thick (`bandHalfWidth`).
 * At most two influences per vertex. No ring lies exactly on a joint (rings
 * sit at the centres of intervals of each bone: equal ones on the forearm,
 * graded toward the joints on the short-ringed bones), so a forearm ring has
 * forearm weight > 0.5 and every other ring < 0.5: selecting the forearm by
 * weight >= 0.5 gives exactly the forearm's rings.
 *
 * Why tubes of rings rather than, say, a blended implicit surface: the ring
 * structure makes watertightness, outward winding and the forearm's even
 * sampling true by construction, the weights a function of one coordinate,
 * and the whole build cheap (5-30 ms for the default 2,682 vertices, measured
 * with a throwaway probe on the shared 2-core machine).
 *
 * Model space, metres (see skeleton.ts for the axes).
 */
import { BUILTIN_BONE_NAMES, PROPORTIONS as P, boneFrame, type BuiltinBoneName, type BuiltinJoints, type V3 } from './skeleton.ts';
import { MeshBuilder, capRings, type Influence, type RGB, type RingSpec, type TubeSpec } from './tube.ts';

/** Friendly per-vertex colours, linear-ish RGB in 0..1. */
export const BUILTIN_COLORS: Readonly<Record<'skin' | 'hair' | 'shirt' | 'trousers' | 'shoe' | 'sole' | 'eyeWhite' | 'pupil', RGB>> = Object.freeze({
  skin: Object.freeze([1.0, 0.80, 0.64] as RGB),
  hair: Object.freeze([0.42, 0.26, 0.14] as RGB),
  shirt: Object.freeze([0.96, 0.48, 0.26] as RGB),
  trousers: Object.freeze([0.24, 0.42, 0.78] as RGB),
  shoe: Object.freeze([0.86, 0.22, 0.22] as RGB),
  sole: Object.freeze([0.96, 0.95, 0.90] as RGB),
  eyeWhite: Object.freeze([0.98, 0.98, 0.98] as RGB),
  pupil: Object.freeze([0.08, 0.08, 0.12] as RGB),
});

/** Ring counts derived from the options. */
export interface PartCounts {
  /** Vertices around the arm rings. */
  segments: number;
  /** Vertices around the body rings. */
  bodySegments: number;
  /** Vertices around leg and shoe rings (even, so a shoe's sole vertex sits at y = 0). */
  legSegments: number;
  eyeSegments: number;
  upperArmRings: number;
  forearmRings: number;
  handRings: number;
  capRings: number;
  thighRings: number;
  shinRings: number;
  shoeRings: number;
  eyeRings: number;
  /** Target ring spacing on the body's meridian, metres. */
  bodySpacing: number;
  /** The body's meridian from the neck joint up (neck and head) has this many times as many rings (1: the same spacing). */
  headRingDensity: number;
}

export function partCounts(segments: number, forearmRings: number, headRingDensity = 1): PartCounts {
  const sixth = Math.max(3, Math.round(segments / 6));
  return {
    segments,
    bodySegments: Math.max(8, Math.round((segments * 5) / 6)),
    legSegments: 2 * Math.max(4, Math.round((segments * 5) / 24)),
    eyeSegments: Math.max(8, Math.round(segments / 2.4)),
    upperArmRings: Math.max(3, Math.round((segments * 5) / 24)),
    forearmRings,
    handRings: sixth,
    capRings: Math.max(2, Math.round(segments / 12)),
    thighRings: sixth,
    shinRings: sixth,
    shoeRings: sixth,
    eyeRings: Math.max(5, Math.round(segments / 5)),
    bodySpacing: 0.96 / segments,
    headRingDensity,
  };
}

const idx = (name: BuiltinBoneName) => BUILTIN_BONE_NAMES.indexOf(name);

function smoothstep(t: number): number {
  const x = t <= 0 ? 0 : t >= 1 ? 1 : t;
  return x * x * (3 - 2 * x);
}

/**
 * Influence at axial coordinate `s` of a chain of bones: bones[i] spans
 * [joints[i-1], joints[i]] (the first and last are open-ended); around
 * joints[i] the weight blends from bones[i] to bones[i+1] over +-half[i].
 */
export function chainInfluence(s: number, bones: number[], joints: number[], half: number[]): Influence {
  for (let i = 0; i < joints.length; i++) {
    const lo = joints[i] - half[i], hi = joints[i] + half[i];
    if (s > lo && s < hi) {
      const w = smoothstep((s - lo) / (hi - lo));
      // no zero-weight influences: a weight within 1e-6 of 0 or 1 is rigid
      if (w < 1e-6) return { bones: [bones[i]], weights: [1] };
      if (w > 1 - 1e-6) return { bones: [bones[i + 1]], weights: [1] };
      return w >= 0.5
        ? { bones: [bones[i + 1], bones[i]], weights: [w, 1 - w] }
        : { bones: [bones[i], bones[i + 1]], weights: [1 - w, w] };
    }
  }
  let seg = 0;
  while (seg < joints.length && s >= joints[seg]) seg++;
  return { bones: [bones[seg]], weights: [1] };
}

/**
 * Half-width of the blend band around a joint, metres: 20 % of the shorter
 * adjacent bone, widened to 0.6 x the part's radius at the joint where the
 * part is thick (the torso: a band much thinner than the body creases when
 * the spine bends), and at most 45 % of the shorter bone so bands never
 * overlap (hence at most two influences per vertex).
 */
export function bandHalfWidth(lengthA: number, lengthB: number, radius: number): number {
  const l = Math.min(lengthA, lengthB);
  return Math.min(0.45 * l, Math.max(0.2 * l, 0.6 * radius));
}
const dist = (a: V3, b: V3) => Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
const boneLength = (j: BuiltinJoints, name: BuiltinBoneName) => dist(j.head[name], j.tail[name]);
const add = (a: V3, d: V3, s: number): V3 => [a[0] + d[0] * s, a[1] + d[1] * s, a[2] + d[2] * s];
const neg = (a: V3): V3 => [-a[0], -a[1], -a[2]];

/** Centres of `n` equal intervals of [a, b] (uniform rings: the forearm, the shoes). */
function centres(a: number, b: number, n: number): number[] {
  const out: number[] = [];
  for (let k = 0; k < n; k++) out.push(a + ((k + 0.5) * (b - a)) / n);
  return out;
}

/**
 * Interval centres of [a, b] mapped through x - 0.7 sin(2 pi x) / (2 pi): rings
 * about 3x denser near both ends, so that the few rings of a short-ringed
 * bone (upper arm, hand, thigh, shin) still sample its joints' blend bands.
 */
function graded(a: number, b: number, n: number): number[] {
  return centres(0, 1, n).map((x) => a + (b - a) * (x - (0.7 * Math.sin(2 * Math.PI * x)) / (2 * Math.PI)));
}

/* ------------------------------------------------------------------ body -- */

/**
 * Meridian of the body, bottom pole to top pole: (height y, half-width x,
 * half-depth z), metres. The head part is the ellipsoid of PROPORTIONS.
 */
function bodyKeys(): V3[] {
  const keys: V3[] = [
    [0.600, 0.000, 0.000],
    [0.612, 0.080, 0.060],
    [0.640, 0.128, 0.094],
    [0.690, 0.150, 0.108],
    [0.760, 0.150, 0.106],
    [0.840, 0.150, 0.110],
    [0.920, 0.162, 0.120],
    [1.000, 0.166, 0.117],
    [1.070, 0.160, 0.106],
    [1.115, 0.140, 0.094],
    [1.145, 0.105, 0.078],
    [1.165, 0.068, 0.060],
    [1.185, 0.050, 0.048],
    [1.215, 0.045, 0.044],
  ];
  // The head ellipsoid from where it meets the neck (radius 0.07) to its top.
  const a0 = Math.asin(0.07 / P.headRadiusX);
  const steps = 10;
  for (let k = 0; k <= steps; k++) {
    const a = a0 + ((Math.PI - a0) * k) / steps;
    const sa = k === steps ? 0 : Math.sin(a);
    const y = k === steps ? P.headTopY : P.headCentreY - P.headRadiusX * Math.cos(a);
    keys.push([y, P.headRadiusX * sa, P.headRadiusZ * sa]);
  }
  return keys;
}

/** Centripetal Catmull-Rom point between p1 and p2 (t in 0..1). */
function catmullRom(p0: V3, p1: V3, p2: V3, p3: V3, t: number): V3 {
  const knot = (a: V3, b: V3) => Math.sqrt(Math.max(dist(a, b), 1e-12));
  const t0 = 0, t1 = t0 + knot(p0, p1), t2 = t1 + knot(p1, p2), t3 = t2 + knot(p2, p3);
  const u = t1 + (t2 - t1) * t;
  const out: V3 = [0, 0, 0];
  for (let c = 0; c < 3; c++) {
    const a1 = ((t1 - u) * p0[c] + (u - t0) * p1[c]) / (t1 - t0);
    const a2 = ((t2 - u) * p1[c] + (u - t1) * p2[c]) / (t2 - t1);
    const a3 = ((t3 - u) * p2[c] + (u - t2) * p3[c]) / (t3 - t2);
    const b1 = ((t2 - u) * a1 + (u - t0) * a2) / (t2 - t0);
    const b2 = ((t3 - u) * a2 + (u - t1) * a3) / (t3 - t1);
    out[c] = ((t2 - u) * b1 + (u - t1) * b2) / (t2 - t1);
  }
  return out;
}

/**
 * Body rings: every key point except the poles is a ring, and each key
 * interval is subdivided so that rings are about `spacing` apart along the
 * meridian. Phantom keys mirrored through the axis make the poles round.
 * Key intervals that start at or above `denseFromY` (the neck and the head)
 * are subdivided `density` times as finely.
 */
function bodyRings(spacing: number, denseFromY = Infinity, density = 1): V3[] {
  const k = bodyKeys();
  const ext: V3[] = [[k[1][0], -k[1][1], -k[1][2]], ...k, [k[k.length - 2][0], -k[k.length - 2][1], -k[k.length - 2][2]]];
  const out: V3[] = [];
  for (let i = 0; i + 1 < k.length; i++) {
    const p0 = ext[i], p1 = ext[i + 1], p2 = ext[i + 2], p3 = ext[i + 3];
    // meridian length in the (height, radius) plane, radius = the larger half-axis change
    const len = Math.hypot(p2[0] - p1[0], Math.max(Math.abs(p2[1] - p1[1]), Math.abs(p2[2] - p1[2])));
    const n = Math.max(1, Math.round((len * (p1[0] >= denseFromY ? density : 1)) / spacing));
    for (let s = i === 0 ? 1 : 0; s < n; s++) out.push(catmullRom(p0, p1, p2, p3, s / n));
  }
  return out;
}

function bodyTube(j: BuiltinJoints, c: PartCounts): TubeSpec {
  const chain: BuiltinBoneName[] = ['hips', 'spine', 'chest', 'neck', 'head'];
  const bones = chain.map(idx);
  const joints = chain.slice(1).map((n) => j.head[n][1]);
  const keys = bodyKeys();
  const radiusAt = (y: number) => { // piecewise-linear half-width of the meridian keys
    for (let i = 0; i + 1 < keys.length; i++) {
      if (y <= keys[i + 1][0]) { const t = (y - keys[i][0]) / (keys[i + 1][0] - keys[i][0]); return keys[i][1] + t * (keys[i + 1][1] - keys[i][1]); }
    }
    return 0;
  };
  const half = chain.slice(1).map((n, i) => bandHalfWidth(boneLength(j, chain[i]), boneLength(j, n), radiusAt(j.head[n][1])));
  const inf = (y: number) => chainInfluence(y, bones, joints, half);
  const rings: RingSpec[] = bodyRings(c.bodySpacing, j.head.neck[1], c.headRingDensity).map(([y, rx, rz]) => ({
    centre: [0, y, 0], u: [0, 0, 1], v: [1, 0, 0], ru: rz, rv: rx, exponent: 2, influence: inf(y),
  }));
  const C = BUILTIN_COLORS;
  return {
    name: 'body',
    segments: c.bodySegments,
    rings,
    start: { point: [0, 0.6, 0], influence: inf(0.6) },
    end: { point: [0, P.headTopY, 0], influence: inf(P.headTopY) },
    color: (p) => {
      if (p[1] < 0.845) return C.trousers;
      if (p[1] < 1.17) return C.shirt;
      // hair: above the forehead in front, down to the nape at the back, with a
      // soft edge (a hard one zigzags across the coarse triangles)
      const dx = p[0], dy = p[1] - P.headCentreY, dz = p[2];
      const l = Math.hypot(dx, dy, dz);
      const h = smoothstep((dy / l - (0.42 - 0.85 * Math.max(0, -dz / l))) / 0.3 + 0.5);
      const mix = (k: number) => C.skin[k] + h * (C.hair[k] - C.skin[k]);
      return [mix(0), mix(1), mix(2)];
    },
  };
}

/* ------------------------------------------------------------------ arms -- */

/** Arm radius (round part), metres, at distance s from the shoulder joint. */
function armRadius(s: number): number {
  const U = P.upperArmLength, F = P.forearmLength;
  if (s <= U) return 0.052 - (0.007 * Math.max(s, 0)) / U;
  const f = Math.min((s - U) / F, 1);
  return 0.045 + 0.004 * Math.sin(Math.PI * f) - 0.009 * f;
}

function armTube(j: BuiltinJoints, c: PartCounts, side: 'L' | 'R'): TubeSpec {
  const U = P.upperArmLength, F = P.forearmLength, H = P.handLength, W = U + F;
  const handCap = 0.04, handBody = H - handCap;
  const d = j.armDirection[side];
  const frame = boneFrame(d);
  const u = frame.z, v = frame.x; // u x v = frame.y = d: rings advance toward the hand
  const root = j.head[`upperarm.${side}`];
  const chain: BuiltinBoneName[] = [`shoulder.${side}`, `upperarm.${side}`, `forearm.${side}`, `hand.${side}`];
  const bones = chain.map(idx);
  const joints = [0, U, W];
  const half = chain.slice(1).map((n, i) => bandHalfWidth(boneLength(j, chain[i]), boneLength(j, n), armRadius(joints[i])));
  const inf = (s: number) => chainInfluence(s, bones, joints, half);
  const ring = (s: number, ru: number, rv: number): RingSpec => ({
    centre: add(root, d, s), u, v, ru, rv, exponent: 2, influence: inf(s),
  });
  const handRadii = (s: number): [number, number] => {
    const g = smoothstep((s - W) / (0.6 * handBody));
    const r = armRadius(W);
    return [r + 0.016 * g, r - 0.014 * g]; // wide along forward (u), flat across (v): a mitten
  };
  // Shoulder ball: a hemisphere behind s0, pole first.
  const s0 = -0.01, r0 = armRadius(0);
  const axial = (p: V3) => (p[0] - root[0]) * d[0] + (p[1] - root[1]) * d[1] + (p[2] - root[2]) * d[2];
  const sCap = capRings(c.capRings, add(root, d, s0), neg(d), r0, ring(s0, r0, r0));
  const rings: RingSpec[] = sCap.rings.reverse().map((r) => ({ ...r, influence: inf(axial(r.centre)) }));
  for (const s of graded(0, U, c.upperArmRings)) rings.push(ring(s, armRadius(s), armRadius(s)));
  for (const s of centres(U, W, c.forearmRings)) rings.push(ring(s, armRadius(s), armRadius(s)));
  for (const s of graded(W, W + handBody, c.handRings)) { const [a, b] = handRadii(s); rings.push(ring(s, a, b)); }
  const [ha, hb] = handRadii(W + handBody);
  const tCap = capRings(c.capRings, add(root, d, W + handBody), d, handCap, ring(W + handBody, ha, hb));
  for (const r of tCap.rings) rings.push(r);
  const C = BUILTIN_COLORS;
  const sleeve = 0.6 * U;
  return {
    name: `arm.${side}`,
    segments: c.segments,
    rings,
    start: { point: sCap.pole, influence: inf(s0 - r0) },
    end: { point: tCap.pole, influence: inf(W + H) },
    color: (p) => (axial(p) < sleeve ? C.shirt : C.skin),
  };
}

/* ------------------------------------------------------------------ legs -- */

function legTube(j: BuiltinJoints, c: PartCounts, side: 'L' | 'R'): TubeSpec {
  const T = P.thighY - P.kneeY, S = P.kneeY - P.ankleY;
  const d: V3 = [0, -1, 0];
  const frame = boneFrame(d);
  const u = frame.z, v = frame.x;
  const root = j.head[`thigh.${side}`];
  const chain: BuiltinBoneName[] = ['hips', `thigh.${side}`, `shin.${side}`, `foot.${side}`];
  const bones = chain.map(idx);
  const joints = [0, T, T + S];
  const radius = (s: number) => {
    if (s <= T) return 0.068 - (0.018 * smoothstep(s / T));
    const f = Math.min((s - T) / S, 1);
    return 0.05 + 0.004 * Math.sin(Math.PI * Math.min(f * 1.6, 1)) - 0.01 * f;
  };
  const half = chain.slice(1).map((n, i) => bandHalfWidth(boneLength(j, chain[i]), boneLength(j, n), radius(joints[i])));
  const inf = (s: number) => chainInfluence(s, bones, joints, half);
  const ring = (s: number): RingSpec => ({
    centre: add(root, d, s), u, v, ru: radius(s), rv: radius(s), exponent: 2, influence: inf(s),
  });
  const s0 = -0.02, s1 = T + S + 0.005;
  const top = capRings(c.capRings, add(root, d, s0), neg(d), radius(s0), ring(s0));
  const rings: RingSpec[] = top.rings.reverse().map((r) => ({ ...r, influence: inf(root[1] - r.centre[1]) }));
  for (const s of graded(0, T, c.thighRings)) rings.push(ring(s));
  for (const s of graded(T, T + S, c.shinRings)) rings.push(ring(s));
  const bottom = capRings(c.capRings, add(root, d, s1), d, 0.03, ring(s1));
  for (const r of bottom.rings) rings.push({ ...r, influence: inf(root[1] - r.centre[1]) });
  return {
    name: `leg.${side}`,
    segments: c.legSegments,
    rings,
    start: { point: top.pole, influence: inf(root[1] - top.pole[1]) },
    end: { point: bottom.pole, influence: inf(root[1] - bottom.pole[1]) },
    color: () => BUILTIN_COLORS.trousers,
  };
}

/** A rounded-box shoe along +Z, its flat sole on y = 0; rigid to the foot bone. */
function shoeTube(c: PartCounts, side: 'L' | 'R'): TubeSpec {
  const x = (side === 'L' ? 1 : -1) * P.legX;
  const u: V3 = [0, 1, 0], v: V3 = [-1, 0, 0]; // u x v = +Z
  const z0 = -0.03, z1 = 0.15, heel = 0.03, toe = 0.05;
  const height = (z: number) => 0.046 + 0.004 * Math.sin((Math.PI * (z - z0)) / (z1 - z0)) - 0.008 * smoothstep((z - z0) / (z1 - z0));
  const width = (z: number) => 0.048 + 0.014 * smoothstep((z - z0) / (z1 - z0));
  const foot: Influence = { bones: [idx(`foot.${side}`)], weights: [1] };
  const ring = (z: number): RingSpec => ({
    centre: [x, height(z), z], u, v, ru: height(z), rv: width(z), exponent: 3, influence: foot,
  });
  const back = capRings(c.capRings, ring(z0).centre, [0, 0, -1], heel, ring(z0));
  const rings: RingSpec[] = back.rings.reverse();
  for (const z of centres(z0, z1, c.shoeRings)) rings.push(ring(z));
  const front = capRings(c.capRings, ring(z1).centre, [0, 0, 1], toe, ring(z1));
  for (const r of front.rings) rings.push(r);
  return {
    name: `shoe.${side}`,
    segments: c.legSegments,
    rings,
    start: { point: back.pole, influence: foot },
    end: { point: front.pole, influence: foot },
    color: (p) => (p[1] < 0.008 ? BUILTIN_COLORS.sole : BUILTIN_COLORS.shoe),
  };
}

/** A sphere looking out of the head, pupil at its front pole; rigid to the head. */
function eyeTube(c: PartCounts, side: 'L' | 'R'): TubeSpec {
  const sx = side === 'L' ? 1 : -1;
  const r = 0.036;
  const centre: V3 = [sx * 0.066, P.headCentreY + 0.03, 0.142];
  const l = Math.hypot(sx * 0.12, 0.05, 1);
  const t: V3 = [(sx * 0.12) / l, 0.05 / l, 1 / l];
  const f = boneFrame(t); // f.y = t
  const u = f.z, v = f.x; // u x v = t
  const head: Influence = { bones: [idx('head')], weights: [1] };
  const rings: RingSpec[] = [];
  for (let k = 0; k < c.eyeRings; k++) {
    const phi = -Math.PI / 2 + ((k + 1) * Math.PI) / (c.eyeRings + 1);
    const h = r * Math.sin(phi), rr = r * Math.cos(phi);
    rings.push({ centre: add(centre, t, h), u, v, ru: rr, rv: rr, exponent: 2, influence: head });
  }
  return {
    name: `eye.${side}`,
    segments: c.eyeSegments,
    rings,
    start: { point: add(centre, t, -r), influence: head },
    end: { point: add(centre, t, r), influence: head },
    color: (p) => {
      const a = ((p[0] - centre[0]) * t[0] + (p[1] - centre[1]) * t[1] + (p[2] - centre[2]) * t[2]) / r;
      return a > 0.8 ? BUILTIN_COLORS.pupil : BUILTIN_COLORS.eyeWhite;
    },
  };
}

/** All parts in mesh order. */
export function buildParts(j: BuiltinJoints, c: PartCounts): MeshBuilder {
  const m = new MeshBuilder();
  m.addTube(bodyTube(j, c));
  for (const side of ['L', 'R'] as const) m.addTube(armTube(j, c, side));
  for (const side of ['L', 'R'] as const) m.addTube(legTube(j, c, side));
  for (const side of ['L', 'R'] as const) m.addTube(shoeTube(c, side));
  for (const side of ['L', 'R'] as const) m.addTube(eyeTube(c, side));
  return m;
}
