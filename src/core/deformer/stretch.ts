/**
 * The stretch map of an elastic segment (paper 3.1, plus squash and stretch).
 *
 * Bone space: the bone's joint is the origin, `dir` its unit direction, `L` its
 * rest length (joint to tail). A point p splits into an axial part a = p·dir
 * and a radial part r = p - a dir. Stretching by a factor λ maps
 *
 *     F(p) = λ a dir + s(τ) r,        τ = a / L,
 *     s(τ) = 1 - c · 4τ(1-τ)          (cross-section scale profile)
 *
 * so the segment lengthens along the bone only (the paper: "the stretch is
 * restricted to the direction of the bone"), the tail moves by exactly
 * (λ-1) L along dir, and the cross-section is untouched at the joint and the
 * tail (s(0) = s(1) = 1): the deformed forearm meets the translated hand and
 * the upper arm without a gap. In between it thins: c is chosen so that the
 * volume of the segment τ in [0,1] scales by λ^(1+2e) (e = the volume
 * exponent; e = -1/2 preserves volume exactly, e = 0 turns squash off):
 *
 *     λ ∫₀¹ s(τ)² dτ = λ^(1+2e)   ⇔   (8/15) c² - (4/3) c + 1 - λ^(2e) = 0.
 *
 * A uniform λ^e cross-section (the textbook squash) would open a gap at both
 * ends; this profile keeps the ends and puts the thinning in the middle, as
 * hand-drawn stretchy arms do. F is a polynomial of degree (2, 1, 1) in the
 * box parameters (axis 0 along the bone), so a lattice of degree >= 2 along the
 * bone reproduces it exactly (see interpolate.ts).
 */

/** Largest squash coefficient: the middle of the segment keeps >= 20% of its thickness. */
export const MAX_SQUASH = 0.8;

/** The squash coefficient c for stretch λ (> 0) and volume exponent e (clamped to [-1, 0]). */
export function squashCoefficient(lambda: number, exponent: number): number {
  const e = Math.min(0, Math.max(-1, exponent));
  if (e === 0 || lambda === 1) return 0;
  const v = Math.pow(lambda, 2 * e); // target ∫ s² dτ
  const disc = 16 / 9 - (32 / 15) * (1 - v);
  const c = disc <= 0 ? 1.25 : (4 / 3 - Math.sqrt(disc)) / (16 / 15);
  return Math.min(MAX_SQUASH, c);
}

/** Cross-section scale at parameter τ along the bone (1 at both ends). */
export function squashProfile(tau: number, c: number): number {
  return 1 - 4 * c * tau * (1 - tau);
}

/**
 * out = F(p) for stretch `lambda`, squash coefficient `c`, unit bone direction
 * `dir` and rest length `length` (bone space). out may alias p.
 */
export function stretchPoint(out: Float64Array, p: ArrayLike<number>, dir: ArrayLike<number>, length: number, lambda: number, c: number): Float64Array {
  const a = p[0] * dir[0] + p[1] * dir[1] + p[2] * dir[2];
  const rx = p[0] - a * dir[0], ry = p[1] - a * dir[1], rz = p[2] - a * dir[2];
  const s = c === 0 ? 1 : squashProfile(a / length, c);
  const la = lambda * a;
  out[0] = la * dir[0] + s * rx;
  out[1] = la * dir[1] + s * ry;
  out[2] = la * dir[2] + s * rz;
  return out;
}
