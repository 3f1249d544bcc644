/**
 * The deform tolerance for changes of a lattice's relative matrices by a
 * translation only (a hierarchy offset, a local translation on its path):
 * how much of the tolerance eps such a change uses, so that the deform step
 * (deform.ts) and the worker pool (deform-pool.ts) keep the lattice's result
 * while that plus its control points' drift stays within eps. Both call the
 * same code on the same numbers, so their decisions agree bit for bit.
 *
 * Design note (issue 14). Measured on the paper workload: the neck lattice
 * was re-deformed (FFD with normals, 1,585 vertices) in 45% of the frames
 * because its control points move the head's hierarchy offset (by under
 * 2e-7 m a frame), an exact change of a path bone, though the control points
 * themselves stayed within the tolerance. Bone space of lattice l throughout;
 * A is the 3x3 block of this frame's W_l (bone space to world).
 *
 * The kept result of vertex v (computed at the lattice's last FFD, with
 * relative matrices R_b, shift s = childOffset dir and control points P^) is
 *   out_v = p_v + w_v D^(in_v),  p_v = sum_b w_vb R_b x_v,  in_v = p_v - W_v s
 * (p: bone-space skinning, in: the FFD's input after the hierarchy-offset
 * shift, W_v = shiftWeight, w_v the blend weight, D^ the volume's
 * displacement sum_i B_i(u) (P^_i - rest_i), 0 outside the box). The exact
 * result of this frame uses R'_b, s', P. When every R'_b has the same 3x3
 * block as R_b, bit for bit (checked), R'_b = R_b + translation t_b, and
 *   out'_v - out_v = sum_b w_vb t_b                        (1) skinning
 *                  + w_v (D_P(in'_v) - D^(in'_v))           (2) control points
 *                  + w_v (D^(in'_v) - D^(in_v))             (3) the input moved
 *   in'_v - in_v   = sum_{b in Dsc} w_vb (t_b - ds) + sum_{b not in Dsc} w_vb t_b
 *                    + (sum_{b in Dsc} w_vb - W_v) ds        (ds = s' - s)
 * (Dsc: the lattice bone's descendants, whose weights make W_v). So with
 * tau = max_b |t_b - [b in Dsc] ds|, Smax the largest weight sum of a
 * lattice vertex, epsW the largest |sum_Dsc w - W_v| (both measured once):
 *   |in' - in| <= delta = Smax tau + epsW |ds| + r
 * (r: float32 rounding of both frames' skinning and shift, 64 float32 ulps
 * of R, the largest of the box's corner distance, the FFD inputs' distance
 * and the skinning's own magnitudes, |t_b| + |R_b| times the bind radius).
 * For the hierarchy offset the lattice itself measures, t_b = ds exactly
 * (the offset is the first translation on the path to every descendant) and
 * delta is rounding only: the shift takes out what the offset put in.
 * - Box faces: D^ jumps where a point leaves the box (the map is the identity
 *   outside). The inputs' margin m is the smallest distance of an input to a
 *   face plane (extended), over the vertices whose input can move this way
 *   (weighted to a bone whose path holds a hierarchy-offset bone, a child of a
 *   lattice bone; every other vertex's relative matrices must be the same
 *   numbers, checked, so its input is the same number), measured at each FFD
 *   from its inputs (faceMargin; the pool's parts each on their slice, then
 *   the min). With delta + r < m no input crosses a plane: in and in' are
 *   both inside (the segment too: the box is convex) or both outside.
 * - Positions. (1) <= Smax max_b |A t_b|; (2) <= max_i |A (P_i - P^_i)| (the
 *   existing tolerance: a convex combination); (3) <= |A|_F L delta, L the
 *   Lipschitz constant of D^ inside the box: d D^/d u_a is a convex
 *   combination of n_a times the forward differences of P^ - rest along axis
 *   a, so L = sqrt(sum_a (n_a F_a / size_a)^2), F_a the largest of those
 *   differences (the axes are orthonormal). offPos = (1) + (3).
 * - Normals (the skinned normals read only the 3x3 blocks: the same numbers).
 *   The existing bound takes |dJ|_F <= d(eps) = 2 (eps / sigma_min(A)) K,
 *   K = sqrt(sum_a (n_a / size_a)^2), for the control-point part. The input's
 *   move adds |J^(in') - J^(in)|_F <= H delta, H from the second differences
 *   of P^ - rest: H = sqrt(sum_ab (c_ab G_ab / (size_a size_b))^2), c_ab =
 *   n_a n_b (a != b) or n_a (n_a - 1), G_ab the largest second difference
 *   along a and b. The control-point part may use eps - off, so H delta fits
 *   in d(eps) when off >= offNrm = H delta sigma / (2 K), sigma >= sigma_min(A)
 *   (the shortest column of A).
 * - The decision: off = max(offPos, offNrm); keep the result when off <= eps
 *   and every control point is within eps - off of its snapshot (world,
 *   withinTolerance). Then every position is within eps of the exact one and
 *   every normal within the existing normal bound of eps (plus rounding).
 * What it costs: per lattice per frame while such a change is pending, the
 * relative matrices once (LatticeSpace.write into a scratch block, copied into
 * the palette when the lattice is recomputed instead of computed twice) and a
 * few operations per bone; L, H and the margin at each FFD (O(control
 * points), and one pass over the vertices that can move this way: 168 of the
 * 1,488 of a paper-workload forearm, 1,405 of the neck's 1,585; ~7 ns a
 * vertex on the loaded 2-core machine, /tmp probe); since session 7 L and H
 * only at an FFD after a keep() that did not find a 3x3 block changed (the
 * paper reach's forearm turns every frame: no fit there; `fitted`). Measured lazily instead
 * (when a frame first needs them, from the kept results), the two ran
 * unoptimised for thousands of frames (called rarely) and allocated ~700 B a
 * frame there (test/core/character/allocation.test.ts's animated case, frames
 * 8,000-12,000): so at every FFD. Allocation-free after construction.
 */
import type { BezierVolume } from '../bezier/index.ts';
import type { Skeleton } from '../skeleton/index.ts';
import { withinTolerance } from './lattice-space.ts';

/** 64 float32 ulps: the rounding slack r of the FFD inputs (see the design note), a fraction of R. */
const ROUND = 2 ** -18;

/**
 * The margin of FFD inputs at `at` (3 v, bone-space positions P, as the FFD
 * reads them) against `volume`'s face planes: out[0] = min over them of the
 * distance to the nearest plane (|u_a| or |1 - u_a| times size_a, any a),
 * out[1] = max |p|. Both combine over parts by min / max (the pool:
 * joinMargin).
 * NaN rule: when any distance is NaN (a NaN coordinate, or an infinite one
 * that makes a box coordinate NaN) both outputs are NaN, whatever the order
 * of the inputs: no bound, so OffsetBound.keep re-deforms the lattice (the
 * safe side). A plain chain `if (!(e >= m)) m = e` loses a NaN at the next
 * input, so the single thread (one pass) and the pool (a pass a range, then
 * their min) gave different margins (session 6's review). kernels.c
 * face_margin follows the same rule. Allocation-free.
 */
export function faceMargin(out: Float64Array, P: Float32Array, at: Uint32Array, volume: BezierVolume): void {
  const o = volume.origin, ax = volume.axes, sz = volume.size;
  const ox = o[0], oy = o[1], oz = o[2], s0 = sz[0], s1 = sz[1], s2 = sz[2];
  const a0 = ax[0], a1 = ax[1], a2 = ax[2], a3 = ax[3], a4 = ax[4], a5 = ax[5], a6 = ax[6], a7 = ax[7], a8 = ax[8];
  let m = Infinity, r2 = 0;
  for (let i = 0; i < at.length; i++) {
    const v = at[i], x = P[v], y = P[v + 1], z = P[v + 2];
    const rx = x - ox, ry = y - oy, rz = z - oz;
    const c0 = rx * a0 + ry * a1 + rz * a2, c1 = rx * a3 + ry * a4 + rz * a5, c2 = rx * a6 + ry * a7 + rz * a8;
    // written out (no Math.min of six): the distances to the six face planes, a NaN makes the margin NaN (no bound)
    const e0 = c0 < 0 ? -c0 : c0, f0 = c0 < s0 ? s0 - c0 : c0 - s0, e1 = c1 < 0 ? -c1 : c1, f1 = c1 < s1 ? s1 - c1 : c1 - s1;
    const e2 = c2 < 0 ? -c2 : c2, f2 = c2 < s2 ? s2 - c2 : c2 - s2;
    if (!(e0 >= m)) m = e0;
    if (!(f0 >= m)) m = f0;
    if (!(e1 >= m)) m = e1;
    if (!(f1 >= m)) m = f1;
    if (!(e2 >= m)) m = e2;
    if (!(f2 >= m)) m = f2;
    // every distance is in [0, Infinity] or NaN: their sum is NaN exactly when one is (the NaN rule above)
    const d = e0 + f0 + e1 + f1 + e2 + f2;
    if (d !== d) { out[0] = NaN; out[1] = NaN; return; }
    const q = x * x + y * y + z * z;
    if (q > r2) r2 = q;
  }
  out[0] = m; out[1] = Math.sqrt(r2);
}

/**
 * Joins a part's margin (m, r: faceMargin's outputs on its inputs) into
 * `acc` (m, r over the parts so far; start from Infinity, 0): the same
 * numbers as faceMargin over all the parts' inputs in one pass, a NaN
 * included (it stays: faceMargin's NaN rule), up to the sign of a zero
 * margin (the first zero met stays, and the parts' order need not be the
 * inputs' order; `delta + r < m` reads -0 and +0 alike). The pool's join of
 * its ranges' margin slots.
 */
export function joinMargin(acc: Float64Array, m: number, r: number): void {
  const a = acc[0];
  if (a !== a) return;
  if (m !== m) { acc[0] = NaN; acc[1] = NaN; return; }
  if (!(m >= a)) acc[0] = m;
  if (r > acc[1]) acc[1] = r;
}

/** 1 for each bone that can carry a hierarchy offset: a child of a lattice bone (HierarchyOffsetsJob writes only those). */
export function offsetBones(parents: Int32Array, latticeBones: readonly number[]): Uint8Array {
  const isLattice = new Uint8Array(parents.length), out = new Uint8Array(parents.length);
  for (const b of latticeBones) isLattice[b] = 1;
  for (let i = 0; i < parents.length; i++) if (parents[i] >= 0 && isLattice[parents[i]]) out[i] = 1;
  return out;
}

export class OffsetBound {
  /** Position indices (3 v) of the lattice vertices whose FFD input can move by a translation of their relative matrices (faceMargin's set). */
  readonly sensitive: Uint32Array;
  /** The last FFD's inputs' margin to the box faces and their radius (faceMargin, written by the FFD's caller; -1: not measured, no bound). */
  readonly margin = Float64Array.of(-1, 0);
  /** The lattice's influencing bones (LatticeSpace.bones) and per bone: 1 may translate, 2 a descendant of the lattice bone. */
  private readonly bones: Int32Array;
  private readonly kind: Uint8Array;
  private readonly sMax: number;
  private readonly epsW: number;
  private readonly K: number;
  private readonly rBox: number;
  private readonly bindR: number;
  private readonly volume: BezierVolume;
  private readonly rest: Float32Array;
  /** Lipschitz constants of the snapshot's displacement (L) and Jacobian (H), its skinning magnitude; valid while `fitted`. */
  private L = 0;
  private H = 0;
  private rSkin = 0;
  /**
   * fit()'s stencils and its maxima (scratch): first differences (group, two offsets into the control points, and
   * where fit() keeps the difference in `fd`), second differences (group, two offsets into `fd`: a second
   * difference is the difference of two first ones, the same float64 numbers as from the control points).
   */
  private readonly fStencil: Int32Array;
  private readonly gStencil: Int32Array;
  private readonly mx = new Float64Array(9);
  /** fit()'s snapshot minus rest grid, per control-point coordinate, and its first differences, 3 a stencil (scratch: each difference made once). */
  private readonly dif: Float64Array;
  private readonly fd: Float64Array;
  /**
   * keep()'s outputs: the translation's share of the tolerance (world units; Infinity: not bounded), and what was left for the control points (scratch).
   * (`used` has no reader in the library; without its float64 store `off` in keep() became a tagged value, a 16 B number
   * boxed each frame: the allocation test read 16.2 B a frame in every case)
   */
  readonly used = Float64Array.of(0);
  private readonly tolRest = new Float64Array(1);

  /**
   * `bones`: the lattice's influencing bones (ascending); `indices`, joints,
   * weights: its vertices' skin influences (8 a vertex); `offsetBone[i]` 1
   * when bone i can carry a hierarchy offset (a child of a lattice bone);
   * `bind`: bind-space positions.
   */
  constructor(sk: Skeleton, bone: number, bones: Int32Array, indices: Uint32Array, joints: Uint16Array, weights: Float32Array,
    shiftWeight: Float32Array, offsetBone: Uint8Array, volume: BezierVolume, rest: Float32Array, bind: Float32Array) {
    this.bones = bones;
    this.volume = volume;
    this.rest = rest;
    const end = sk.subtreeEnd[bone], parents = sk.parents;
    const kindOf = new Uint8Array(sk.count);
    const lUp = new Set<number>();
    for (let i = bone; i >= 0; i = parents[i]) lUp.add(i);
    for (const b of bones) {
      // the path between the lattice bone and b: b's ancestors below the lowest common ancestor, and l's
      let a = b, moves = false;
      while (a >= 0 && !lUp.has(a)) { if (offsetBone[a]) moves = true; a = parents[a]; }
      for (let i = bone; i !== a && i >= 0; i = parents[i]) if (offsetBone[i]) moves = true;
      kindOf[b] = (moves ? 1 : 0) | (b > bone && b < end ? 2 : 0);
    }
    this.kind = Uint8Array.from(bones, (b) => kindOf[b]);
    const sens: number[] = [];
    let sMax = 0, epsW = 0, bindR = 0;
    for (let q = 0; q < indices.length; q++) {
      const v = indices[q];
      let sum = 0, sumD = 0, moves = false;
      for (let s = 0; s < 8; s++) {
        const w = weights[8 * v + s];
        if (!(w > 0)) continue;
        const j = joints[8 * v + s];
        sum += w;
        if ((kindOf[j] & 2) !== 0) sumD += w;
        if ((kindOf[j] & 1) !== 0) moves = true;
      }
      if (moves) sens.push(3 * v);
      sMax = Math.max(sMax, sum);
      epsW = Math.max(epsW, Math.abs(sumD - shiftWeight[q]));
      bindR = Math.max(bindR, Math.hypot(bind[3 * v], bind[3 * v + 1], bind[3 * v + 2]));
    }
    this.sensitive = Uint32Array.from(sens);
    this.sMax = sMax; this.epsW = epsW; this.bindR = bindR;
    const dg = volume.degree, sz = volume.size, o = volume.origin, ax = volume.axes;
    this.K = Math.hypot(dg[0] / sz[0], dg[1] / sz[1], dg[2] / sz[2]);
    let rBox = 0;
    for (let c = 0; c < 8; c++) {
      let x = o[0], y = o[1], z = o[2];
      for (let a = 0; a < 3; a++) if ((c >> a) & 1) { x += sz[a] * ax[3 * a]; y += sz[a] * ax[3 * a + 1]; z += sz[a] * ax[3 * a + 2]; }
      rBox = Math.max(rBox, Math.hypot(x, y, z));
    }
    this.rBox = rBox;
    // the control-point stencils of fit(): first differences per axis (group a), second differences (groups 3..8: 00, 11, 22, 01, 02, 12)
    const n0 = dg[0], n1 = dg[1], n2 = dg[2], st = [3 * (n1 + 1) * (n2 + 1), 3 * (n2 + 1), 3];
    // The second difference along (a, b) at p, (D[p+sa+sb] - D[p+sa]) - (D[p+sb] - D[p]), is the first difference
    // along b at p+sa minus the one at p: those two first differences' numbers, so fit() subtracts them.
    const f: number[] = [], g: number[] = [];
    const fdAt = new Map<number, number>(); // axis b and control point offset p -> the first difference's place in fd
    const pairs: [number, number, number][] = [[0, 0, 3], [1, 1, 4], [2, 2, 5], [0, 1, 6], [0, 2, 7], [1, 2, 8]];
    for (let i = 0; i <= n0; i++) for (let j = 0; j <= n1; j++) for (let k = 0; k <= n2; k++) {
      const idx = [i, j, k], p = i * st[0] + j * st[1] + k * st[2];
      for (let a = 0; a < 3; a++) if (idx[a] < dg[a]) { fdAt.set(a * rest.length + p, f.length / 4 * 3); f.push(a, p + st[a], p, f.length / 4 * 3); }
    }
    for (let i = 0; i <= n0; i++) for (let j = 0; j <= n1; j++) for (let k = 0; k <= n2; k++) {
      const idx = [i, j, k], p = i * st[0] + j * st[1] + k * st[2];
      for (const [a, b, grp] of pairs) {
        const ea = [0, 0, 0], eb = [0, 0, 0]; ea[a]++; eb[b]++;
        if (idx.every((x, c) => x + ea[c] + eb[c] <= dg[c])) g.push(grp, fdAt.get(b * rest.length + p + st[a])!, fdAt.get(b * rest.length + p)!);
      }
    }
    this.fStencil = Int32Array.from(f);
    this.gStencil = Int32Array.from(g);
    this.dif = new Float64Array(rest.length);
    this.fd = new Float64Array(3 * (f.length / 4));
  }

  /**
   * A new FFD runs with control points `snap` and relative matrices
   * pal[base ..]: the constants fitted to them (every FFD, not when first
   * needed: a path first taken late runs unoptimised for a while, and boxes
   * its floats); its caller then measures the margin (faceMargin). O(control points).
   */
  refit(snap: Float32Array | Float64Array, pal: Float64Array, base: number): void {
    this.margin[0] = -1;
    this.fitted = this.wanted;
    if (this.wanted) this.fit(snap, pal, base);
  }

  /**
   * True when the last refit() fitted the constants (the margin is measured at every FFD still: the worker
   * pool's tests compare it with the single thread's): refit() skips them while the lattice's relative matrices turn (`wanted` false: the last keep() found a 3x3 block
   * changed, so no result of this FFD will be kept through a translation either). Session 7: the paper
   * reach's forearm, re-deformed every frame as its bones turn, had them fitted every frame for nothing
   * (3.7 us a frame, ~2% of the update; /tmp probe). A keep() that gets past the 3x3 test without them
   * returns false (the lattice is recomputed, and that FFD fits them: one FFD more where the matrices stop
   * turning, the decision still the bound's). The worker pool makes the same calls, so the same decisions.
   */
  fitted = true;
  private wanted = true;

  /** L, H (the snapshot's) and the skinning magnitude; O(control points). Allocation-free. */
  private fit(snap: Float32Array | Float64Array, pal: Float64Array, base: number): void {
    const R = this.rest, mx = this.mx, fs = this.fStencil, gs = this.gStencil, D = this.dif, E = this.fd;
    mx.fill(0);
    // D = snap - rest once, the first differences of D once (kept in E), the second differences from E (float64:
    // the same numbers each stencil computed from the control points before; a degree 4,2,2 lattice: 135
    // subtractions, then 96 and 125 stencils of 3, instead of ~1,200 subtractions with their loads)
    for (let i = 0; i < D.length; i++) D[i] = snap[i] - R[i];
    for (let q = 0; q < fs.length; q += 4) {
      const a = fs[q + 1], b = fs[q + 2], e = fs[q + 3];
      const x = D[a] - D[b], y = D[a + 1] - D[b + 1], z = D[a + 2] - D[b + 2];
      E[e] = x; E[e + 1] = y; E[e + 2] = z;
      const f = x * x + y * y + z * z, g = fs[q];
      if (f > mx[g]) mx[g] = f;
    }
    for (let q = 0; q < gs.length; q += 3) {
      const a = gs[q + 1], b = gs[q + 2];
      const x = E[a] - E[b], y = E[a + 1] - E[b + 1], z = E[a + 2] - E[b + 2];
      const f = x * x + y * y + z * z, g = gs[q];
      if (f > mx[g]) mx[g] = f;
    }
    // the maxima of the squared lengths, then one square root a group: the same numbers as the maximum
    // of the lengths (the square root is correctly rounded and monotonic), 9 square roots instead of one a stencil
    for (let g = 0; g < 9; g++) mx[g] = Math.sqrt(mx[g]);
    const dg = this.volume.degree, sz = this.volume.size;
    const n0 = dg[0], n1 = dg[1], n2 = dg[2], s0 = sz[0], s1 = sz[1], s2 = sz[2];
    const l0 = n0 * mx[0] / s0, l1 = n1 * mx[1] / s1, l2 = n2 * mx[2] / s2;
    this.L = Math.sqrt(l0 * l0 + l1 * l1 + l2 * l2);
    // mx[3..9): second differences along 00, 11, 22, 01, 02, 12
    const h00 = n0 * (n0 - 1) * mx[3] / (s0 * s0), h11 = n1 * (n1 - 1) * mx[4] / (s1 * s1), h22 = n2 * (n2 - 1) * mx[5] / (s2 * s2);
    const h01 = n0 * n1 * mx[6] / (s0 * s1), h02 = n0 * n2 * mx[7] / (s0 * s2), h12 = n1 * n2 * mx[8] / (s1 * s2);
    // the mixed terms appear twice, (a, b) and (b, a)
    this.H = Math.sqrt(h00 * h00 + h11 * h11 + h22 * h22 + 2 * (h01 * h01 + h02 * h02 + h12 * h12));
    let rs = 0;
    const bones = this.bones;
    for (let k = 0; k < bones.length; k++) {
      const o = base + 16 * bones[k];
      const t = Math.sqrt(pal[o + 12] * pal[o + 12] + pal[o + 13] * pal[o + 13] + pal[o + 14] * pal[o + 14]);
      let f = 0;
      for (let c = 0; c < 12; c++) if ((c & 3) !== 3) f += pal[o + c] * pal[o + c];
      const e = t + Math.sqrt(f) * this.bindR;
      if (e > rs) rs = e;
    }
    this.rSkin = rs;
  }

  /**
   * The tolerance's decision for a lattice whose relative matrices or shift
   * may have changed since its last FFD: true when its kept result stands,
   * i.e. the translation's share `used[0]` (world units; see the design note)
   * is bounded and every control point is within tol[0] - used[0] of its
   * snapshot (withinTolerance). False when a 3x3 block changed, a bone that
   * must not move did, an input could cross a box face, or the control points
   * leave no room. `fresh`: this frame's R'_b at fresh[16 b ..];
   * `pal[base + 16 b ..]`: the kept R_b; `ds` (3): this frame's shift minus
   * the kept one, bone space; `snap`: the control
   * points of the last FFD, `cp` this frame's; W[o..o+16): the lattice bone's
   * world matrix; tol[0]: eps, world units. Allocation-free.
   */
  keep(W: Float64Array, o: number, fresh: Float64Array, pal: Float64Array, base: number, ds: Float64Array,
    cp: Float32Array | Float64Array, snap: Float32Array | Float64Array, tol: Float64Array): boolean {
    const used = this.used, rest = this.tolRest, eps = tol[0];
    used[0] = Infinity;
    const m0 = W[o], m1 = W[o + 1], m2 = W[o + 2], m4 = W[o + 4], m5 = W[o + 5], m6 = W[o + 6], m8 = W[o + 8], m9 = W[o + 9], m10 = W[o + 10];
    const dx = ds[0], dy = ds[1], dz = ds[2];
    const bones = this.bones, kind = this.kind;
    let tau2 = 0, at2 = 0, moved = dx !== 0 || dy !== 0 || dz !== 0;
    for (let k = 0; k < bones.length; k++) {
      const f = 16 * bones[k], p = base + f;
      let turned = fresh[f + 15] !== pal[p + 15];
      for (let c = 0; c < 12; c++) if (fresh[f + c] !== pal[p + c]) turned = true;
      if (turned) { this.wanted = false; return false; }
      const tx = fresh[f + 12] - pal[p + 12], ty = fresh[f + 13] - pal[p + 13], tz = fresh[f + 14] - pal[p + 14];
      if (tx !== 0 || ty !== 0 || tz !== 0) {
        if ((kind[k] & 1) === 0) return false; // its vertices are not in the margin's set
        moved = true;
      }
      const wx = m0 * tx + m4 * ty + m8 * tz, wy = m1 * tx + m5 * ty + m9 * tz, wz = m2 * tx + m6 * ty + m10 * tz;
      const a2 = wx * wx + wy * wy + wz * wz;
      if (a2 > at2) at2 = a2;
      const d = (kind[k] & 2) !== 0;
      const ux = d ? tx - dx : tx, uy = d ? ty - dy : ty, uz = d ? tz - dz : tz;
      const u2 = ux * ux + uy * uy + uz * uz;
      if (u2 > tau2) tau2 = u2;
    }
    // the constants were not fitted at the last FFD (refit, while the matrices turned): recompute, fitting them then
    if (!this.fitted) { this.wanted = true; return false; }
    // Every term is computed on every call and the cases are selected at the end: a branch first taken late
    // (thousands of frames in) deoptimises this function for want of type feedback, and it then runs
    // unoptimised, boxing its floats, until V8 optimises it again (measured: ~880 B a frame over 2,000 frames
    // of the allocation test's plain case when the margin's branch came late).
    const t1 = this.sMax * Math.sqrt(at2); // (1), the skinning's translation
    const mg = this.margin, R = Math.max(this.rBox, mg[1], this.rSkin), r = ROUND * R;
    const delta = this.sMax * Math.sqrt(tau2) + this.epsW * Math.sqrt(dx * dx + dy * dy + dz * dz) + r;
    const c0 = m0 * m0 + m1 * m1 + m2 * m2, c1 = m4 * m4 + m5 * m5 + m6 * m6, c2 = m8 * m8 + m9 * m9 + m10 * m10;
    const offPos = t1 + Math.sqrt(c0 + c1 + c2) * this.L * delta;
    const offNrm = (this.H * delta * Math.sqrt(Math.min(c0, c1, c2))) / (2 * this.K);
    // no input crosses a face plane (delta + r: the kernel's own rounding of the box coordinates, both frames;
    // false when the margin was not measured, -1, or is NaN)
    const clear = delta + r < mg[0];
    const off = !moved ? 0 // the same matrices and shift: the same inputs, bit for bit
      : this.sensitive.length === 0 ? t1 // no input can move (nor cross a face)
        : clear ? (offPos > offNrm ? offPos : offNrm) : Infinity;
    used[0] = off;
    const fits = off <= eps;
    rest[0] = fits ? eps - off : 0; // (withinTolerance squares it: never negative)
    const within = withinTolerance(W, o, cp, snap, rest);
    return fits && within;
  }
}
