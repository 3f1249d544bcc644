// The radius profile of a stretched forearm (issue 11's wrist measure): the
// mean distance of each ring of vertices from the forearm's bone axis, along
// the bone, at rest and stretched. Independent of the deformer's own maths:
// it reads only the Character's output positions and the bone's world matrix.
import type { Character } from '../../src/core/character/index.ts';

export interface RingProfile {
  /** Ring centre along the bone, fraction of the rest length (0 = elbow joint, 1 = wrist). */
  tau: number[];
  /** Mean distance from the bone axis of the ring's vertices at rest, world units. */
  rest: number[];
  /** The same, stretched. */
  deformed: number[];
  /** Vertices per ring. */
  count: number[];
  /** Rest radius of the forearm (median over rings with tau in [0, 1]), world units. */
  restRadius: number;
}

/** Sum of a vertex's skin weights on bones [lo, hi). */
function weightOn(ch: Character, v: number, lo: number, hi: number): number {
  let s = 0;
  for (let k = 0; k < 8; k++) { const j = ch.skinJoints[v * 8 + k]; if (j >= lo && j < hi) s += ch.skinWeights[v * 8 + k]; }
  return s;
}

/**
 * Sets the stretch of the limb's first elastic lattice to `lambda` (springs at
 * their targets, rest pose) and measures the ring profile. Rings: the arm's
 * vertices (all weight on the upper arm, the forearm and its descendants)
 * binned by rest position along the bone, `bins` bins over tau in [-0.3, 1.3].
 * The arm's vertices: all their weight on the upper arm (the forearm's parent),
 * the forearm and the next bone of the chain (the hand), so that a ring is one
 * surface around the arm, not a thumb or a finger beside it.
 */
export function wristProfile(ch: Character, limb: number, lambda: number, bins = 32): RingProfile {
  const lat = ch.lattices[ch.limbs[limb].elastic[0]];
  const sk = ch.skeleton, b = lat.bone;
  const parent = sk.parents[b];
  ch.reset();
  const measure = () => {
    const m = sk.world.subarray(b * 16, b * 16 + 16);
    const o = [m[12], m[13], m[14]];
    // bone axis in world space: the joint and the world direction of the bone's tail
    const t = lat.tail;
    const d = [m[0] * t[0] + m[4] * t[1] + m[8] * t[2], m[1] * t[0] + m[5] * t[1] + m[9] * t[2], m[2] * t[0] + m[6] * t[1] + m[10] * t[2]];
    const L = Math.hypot(d[0], d[1], d[2]);
    const u = d.map((x) => x / L);
    const tau = new Float64Array(ch.vertexCount), rad = new Float64Array(ch.vertexCount);
    const p = ch.positions;
    for (let v = 0; v < ch.vertexCount; v++) {
      const x = p[v * 3] - o[0], y = p[v * 3 + 1] - o[1], z = p[v * 3 + 2] - o[2];
      const a = x * u[0] + y * u[1] + z * u[2];
      tau[v] = a / L;
      rad[v] = Math.hypot(x - a * u[0], y - a * u[1], z - a * u[2]);
    }
    return { tau, rad, L };
  };
  const rest = measure();
  lat.setStretchTarget(lambda, ch.options.volumePreservation ? ch.options.volumeExponent : 0);
  lat.snapToTargets();
  ch.refresh();
  const def = measure();
  const lo = -0.3, hi = 1.3, w = (hi - lo) / bins;
  const sumR = new Float64Array(bins), sumD = new Float64Array(bins), n = new Float64Array(bins);
  const joints = ch.limbs[limb].chain.joints;
  const next = joints[joints.indexOf(b) + 1] ?? -1;
  for (let v = 0; v < ch.vertexCount; v++) {
    const onArm = weightOn(ch, v, b, b + 1) + (parent >= 0 ? weightOn(ch, v, parent, parent + 1) : 0) + (next >= 0 ? weightOn(ch, v, next, next + 1) : 0);
    if (onArm < 0.999) continue;
    const k = Math.floor((rest.tau[v] - lo) / w);
    if (k < 0 || k >= bins) continue;
    sumR[k] += rest.rad[v]; sumD[k] += def.rad[v]; n[k]++;
  }
  const out: RingProfile = { tau: [], rest: [], deformed: [], count: [], restRadius: 0 };
  for (let k = 0; k < bins; k++) {
    if (n[k] < 3) continue;
    out.tau.push(lo + (k + 0.5) * w); out.rest.push(sumR[k] / n[k]); out.deformed.push(sumD[k] / n[k]); out.count.push(n[k]);
  }
  const inside = out.rest.filter((_, i) => out.tau[i] >= 0 && out.tau[i] <= 1).sort((x, y) => x - y);
  out.restRadius = inside[Math.floor(inside.length / 2)] ?? 0;
  ch.reset();
  return out;
}
