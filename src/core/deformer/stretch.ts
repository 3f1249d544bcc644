/**
 * The stretch map of an elastic segment (paper 3.1, plus squash and stretch).
 *
 * Bone space: the bone's joint is the origin, `dir` its unit direction, `L` its
 * rest length (joint to tail). A point p splits into an axial part a = p·dir
 * and a radial part r = p - a dir. Stretching by a factor λ maps
 *
 *     F(p) = λ a dir + s(u) r,        u = (a - a0) / (a1 - a0),
 *     s(u) = 1 - c · b(u),   b(u) = 16 u² (1-u)²     (cross-section scale)
 *
 * where [a0, a1] is the squash range: the axial extent of the vertices the
 * lattice deforms, widened to hold the segment (a0 <= 0, a1 >= L). The segment
 * lengthens along the bone only (the paper: "the stretch is restricted to the
 * direction of the bone") and the tail moves by exactly (λ-1) L along dir.
 *
 * Why this profile (issue 11). The bump b has value AND slope 0 at both ends
 * of the range, so the thinning fades out smoothly into the unstretched upper
 * arm and hand: no crease ring where the deformed vertices end. Where a mesh
 * is bound rigidly (a forearm tube ending exactly at the wrist) the range is
 * the segment itself and s = 1 at the joint and the tail: the forearm meets the
 * translated hand without a gap. Where the wrist band is skinned to both bones
 * the range covers the band and s reaches 1 at its last vertex. The first
 * profile, 1 - 4cτ(1-τ) over the bone (τ = a/L), had slope -4c at both joints
 * (a crease at stretch 2.5) and grew above 1 past the tail, where the wrist
 * band still has forearm weight: the flared bell at CesiumMan's wrist. Here
 * 0 <= b <= 1 on the range, so s stays in [1-c, 1] wherever a vertex is.
 *
 * Cost: b has degree 4, so the map has degree (4, 1, 1) in the box parameters
 * and is reproduced exactly by a lattice of degree >= 4 along the bone (the
 * default, LATTICE_RIG_DEFAULTS). A lattice of degree 2 or 3 along the bone
 * cannot hold it; it gets the quadratic bump b2(u) = 4u(1-u) instead (exact at
 * degree >= 2, value 0 but slope ±4 at the ends: the older crease).
 *
 * Volume: c is chosen so that the segment's volume (τ in [0, 1]) scales by
 * λ^(1+2e) (e = the volume exponent; -1/2 preserves volume, 0 turns squash
 * off): with m1, m2 the means of b and b² over the segment's part of the range,
 *
 *     λ mean(s²) = λ^(1+2e)   ⇔   m2 c² - 2 m1 c + 1 - λ^(2e) = 0.
 */

/**
 * Largest squash coefficient: the middle of the segment keeps >= 15% of its
 * thickness (the smooth bump needs c = 0.82 for volume at stretch 2.5).
 */
export const MAX_SQUASH = 0.85;

/** Means of b(u) and b(u)² over a range of u (the segment's part of the box). */
export interface SquashMoments { m1: number; m2: number }

/** The smooth bump's moments when the range is exactly the segment (u = τ): 8/15 and 128/315. */
export const SEGMENT_MOMENTS: Readonly<SquashMoments> = Object.freeze({ m1: 8 / 15, m2: 128 / 315 });

/**
 * The squash bump: smooth (default) b(u) = 16 u² (1-u)², 0 with slope 0 at
 * u = 0 and 1; or quadratic b2(u) = 4u(1-u) (for lattices of degree < 4 along
 * the bone). Both are 1 at u = 1/2.
 */
export function squashBump(u: number, smooth = true): number {
  const v = u * (1 - u);
  return smooth ? 16 * v * v : 4 * v;
}

/** Means of b and b² over u in [u0, u1] (Simpson's rule, 256 intervals: exact for these polynomials). */
export function squashMoments(u0: number, u1: number, smooth = true): SquashMoments {
  if (!(u1 > u0)) { const b = squashBump(u0, smooth); return { m1: b, m2: b * b }; }
  const N = 256, h = (u1 - u0) / N;
  let s1 = 0, s2 = 0;
  for (let i = 0; i <= N; i++) {
    const w = i === 0 || i === N ? 1 : i % 2 ? 4 : 2, b = squashBump(u0 + i * h, smooth);
    s1 += w * b; s2 += w * b * b;
  }
  return { m1: s1 / (3 * N), m2: s2 / (3 * N) };
}

/**
 * The squash coefficient c for stretch λ (> 0) and volume exponent e (clamped
 * to [-1, 0]), for the segment's moments (default: box = segment). Negative
 * for λ < 1 (the section bulges).
 */
export function squashCoefficient(lambda: number, exponent: number, moments: Readonly<SquashMoments> = SEGMENT_MOMENTS): number {
  const e = Math.min(0, Math.max(-1, exponent));
  if (e === 0 || lambda === 1) return 0;
  const v = Math.pow(lambda, 2 * e); // target mean(s²)
  const { m1, m2 } = moments;
  const disc = m1 * m1 - m2 * (1 - v);
  const c = disc <= 0 ? m1 / m2 : (m1 - Math.sqrt(disc)) / m2;
  return Math.min(MAX_SQUASH, c);
}

/** Cross-section scale at parameter u of the squash range (1 at u = 0 and 1; smooth: with slope 0). */
export function squashProfile(u: number, c: number, smooth = true): number {
  return 1 - c * squashBump(u, smooth);
}

/**
 * out = F(p) for stretch `lambda`, squash coefficient `c`, unit bone direction
 * `dir`, rest length `length`, the squash range [a0, a1] along dir (bone
 * space; default: the segment itself, [0, length]) and the bump (smooth or
 * quadratic). out may alias p.
 */
export function stretchPoint(
  out: Float64Array, p: ArrayLike<number>, dir: ArrayLike<number>, length: number, lambda: number, c: number, a0 = 0, a1 = length, smooth = true,
): Float64Array {
  const a = p[0] * dir[0] + p[1] * dir[1] + p[2] * dir[2];
  const rx = p[0] - a * dir[0], ry = p[1] - a * dir[1], rz = p[2] - a * dir[2];
  const s = c === 0 ? 1 : squashProfile((a - a0) / (a1 - a0), c, smooth);
  const la = lambda * a;
  out[0] = la * dir[0] + s * rx;
  out[1] = la * dir[1] + s * ry;
  out[2] = la * dir[2] + s * rz;
  return out;
}
