/**
 * Body colliders: spheres and capsules attached to bones (issue 10).
 *
 * A collider is a capsule: the set of points within `radius` of the segment
 * a..b, with a and b in its bone's space (the frame of the bone's world
 * matrix, model units, as a VRMC_springBone collider's `offset` and `tail`);
 * a sphere is a capsule with a = b. Each frame `update()` takes the ends to
 * world space with the bone's world matrix and the radius with the matrix's
 * largest axis scale (a uniform scale is exact; a non-uniform one is
 * over-estimated, which keeps things outside).
 *
 * Signed distance of p: |p - closest(p, a..b)| - r; the outward normal is the
 * direction from the closest axis point to p. A point exactly on the axis has
 * no normal: the fallback is a fixed direction perpendicular to the axis
 * (deterministic, never NaN).
 *
 * Everything here allocates nothing per call; flat Float64Arrays, offsets in
 * multiples of 3 (gl-matrix style `out` first where there is an output). The
 * per-frame paths use the array forms (closestSegmentParametersAt,
 * distanceAt, nearAt, depthAt): V8 boxes every float argument and result of a
 * call it does not inline (16 B each), and the float forms (kept for callers
 * off the frame) cost ~300 kB a frame with colliders on (issue 14's
 * allocation test, test/core/character/allocation.test.ts).
 */
import { ElasticFFDError } from '../errors.ts';

/** A collider as data: bone name, ends in bone space (model units), radius (model units). */
export interface ColliderDesc {
  bone: string;
  /** Centre (sphere) or first end (capsule), bone space. */
  offset: [number, number, number];
  /** Second end of a capsule, bone space; absent for a sphere. */
  tail?: [number, number, number];
  radius: number;
  /** Where it came from: 'rig', 'auto' or 'vrm' (for messages and the app). */
  source?: 'rig' | 'auto' | 'vrm';
}

/**
 * t in [0, 1] of the point of segment a..b (a at `ao`, b at `bo` in `ab`)
 * closest to p (x, y, z).
 */
export function closestParameter(ab: Float64Array, ao: number, bo: number, x: number, y: number, z: number): number {
  const ax = ab[ao], ay = ab[ao + 1], az = ab[ao + 2];
  const dx = ab[bo] - ax, dy = ab[bo + 1] - ay, dz = ab[bo + 2] - az;
  const dd = dx * dx + dy * dy + dz * dz;
  if (!(dd > 0)) return 0;
  const t = ((x - ax) * dx + (y - ay) * dy + (z - az) * dz) / dd;
  return t < 0 ? 0 : t > 1 ? 1 : t;
}

/**
 * Parameters (s on p0..p1, t on q0..q1) of the closest points of two
 * segments (Ericson, Real-Time Collision Detection 5.1.9), written to out[0], out[1].
 */
export function closestSegmentParameters(
  out: Float64Array,
  p0x: number, p0y: number, p0z: number, p1x: number, p1y: number, p1z: number,
  q0x: number, q0y: number, q0z: number, q1x: number, q1y: number, q1z: number,
): Float64Array {
  const s = segScratch;
  s[0] = p0x; s[1] = p0y; s[2] = p0z; s[3] = p1x; s[4] = p1y; s[5] = p1z;
  s[6] = q0x; s[7] = q0y; s[8] = q0z; s[9] = q1x; s[10] = q1y; s[11] = q1z;
  return closestSegmentParametersAt(out, s, 0, s, 6);
}
const segScratch = new Float64Array(12);

/** closestSegmentParameters with the segments' ends in arrays: p0 p1 at p[po..po+5], q0 q1 at q[qo..qo+5]. */
export function closestSegmentParametersAt(out: Float64Array, p: Float64Array, po: number, q: Float64Array, qo: number): Float64Array {
  const p0x = p[po], p0y = p[po + 1], p0z = p[po + 2], p1x = p[po + 3], p1y = p[po + 4], p1z = p[po + 5];
  const q0x = q[qo], q0y = q[qo + 1], q0z = q[qo + 2], q1x = q[qo + 3], q1y = q[qo + 4], q1z = q[qo + 5];
  const d1x = p1x - p0x, d1y = p1y - p0y, d1z = p1z - p0z;
  const d2x = q1x - q0x, d2y = q1y - q0y, d2z = q1z - q0z;
  const rx = p0x - q0x, ry = p0y - q0y, rz = p0z - q0z;
  const a = d1x * d1x + d1y * d1y + d1z * d1z, e = d2x * d2x + d2y * d2y + d2z * d2z;
  const f = d2x * rx + d2y * ry + d2z * rz;
  let s = 0, t = 0;
  const EPS = 1e-30;
  if (a <= EPS && e <= EPS) { out[0] = 0; out[1] = 0; return out; }
  if (a <= EPS) { s = 0; t = clamp01(f / e); }
  else {
    const c = d1x * rx + d1y * ry + d1z * rz;
    if (e <= EPS) { t = 0; s = clamp01(-c / a); }
    else {
      const b = d1x * d2x + d1y * d2y + d1z * d2z;
      const den = a * e - b * b;
      s = den > EPS * a * e ? clamp01((b * f - c * e) / den) : 0;
      t = (b * s + f) / e;
      if (t < 0) { t = 0; s = clamp01(-c / a); } else if (t > 1) { t = 1; s = clamp01((b - c) / a); }
    }
  }
  out[0] = s; out[1] = t;
  return out;
}

function clamp01(x: number): number {
  return x < 0 ? 0 : x > 1 ? 1 : x;
}

/**
 * The runtime set of colliders of a character: bone-space ends and radii,
 * world-space ends and radii after `update()`.
 */
export class Colliders {
  readonly count: number;
  readonly descs: readonly ColliderDesc[];
  readonly bones: Int32Array;
  /** Bone space ends, 6 per collider: a then b. */
  readonly local: Float64Array;
  /** Radius in bone-space units. */
  readonly localRadius: Float64Array;
  /** World ends, 6 per collider (output of update()). */
  readonly world: Float64Array;
  /** World radius (output of update()). */
  readonly radius: Float64Array;
  /** Scratch of the float forms: a point; a segment and reach. */
  private readonly point = new Float64Array(3);
  private readonly segment = new Float64Array(7);
  /**
   * Output of distanceAt (normal 0..2, distance 3) for the float forms, and of
   * pushOutAt/depthAt: [4] pushOutAt's margin (in), [5] the depth (out).
   */
  readonly result = new Float64Array(6);

  constructor(descs: readonly ColliderDesc[], boneIndex: (name: string, where: string) => number, where = 'colliders') {
    this.count = descs.length;
    this.descs = descs.map((d) => ({ ...d }));
    this.bones = new Int32Array(this.count);
    this.local = new Float64Array(this.count * 6);
    this.localRadius = new Float64Array(this.count);
    this.world = new Float64Array(this.count * 6);
    this.radius = new Float64Array(this.count);
    descs.forEach((d, i) => {
      const at = `${where}[${i}]`;
      this.bones[i] = boneIndex(d.bone, `${at}.bone`);
      const tail = d.tail ?? d.offset;
      for (let a = 0; a < 3; a++) {
        if (!Number.isFinite(d.offset[a]) || !Number.isFinite(tail[a])) throw new ElasticFFDError(at, 'expected finite collider ends');
        this.local[i * 6 + a] = d.offset[a];
        this.local[i * 6 + 3 + a] = tail[a];
      }
      if (!(d.radius > 0) || !Number.isFinite(d.radius)) throw new ElasticFFDError(`${at}.radius`, `expected a radius > 0, got ${d.radius}`);
      this.localRadius[i] = d.radius;
    });
  }

  /** World ends and radii from the bones' world matrices (16 per bone, column-major). */
  update(world: Float64Array): void {
    const L = this.local, W = this.world;
    for (let i = 0; i < this.count; i++) {
      const o = this.bones[i] * 16;
      for (let e = 0; e < 2; e++) {
        const q = i * 6 + e * 3, x = L[q], y = L[q + 1], z = L[q + 2];
        W[q] = world[o] * x + world[o + 4] * y + world[o + 8] * z + world[o + 12];
        W[q + 1] = world[o + 1] * x + world[o + 5] * y + world[o + 9] * z + world[o + 13];
        W[q + 2] = world[o + 2] * x + world[o + 6] * y + world[o + 10] * z + world[o + 14];
      }
      const sx = Math.sqrt(world[o] * world[o] + world[o + 1] * world[o + 1] + world[o + 2] * world[o + 2]);
      const sy = Math.sqrt(world[o + 4] * world[o + 4] + world[o + 5] * world[o + 5] + world[o + 6] * world[o + 6]);
      const sz = Math.sqrt(world[o + 8] * world[o + 8] + world[o + 9] * world[o + 9] + world[o + 10] * world[o + 10]);
      this.radius[i] = this.localRadius[i] * Math.max(sx, sy, sz);
    }
  }

  /**
   * Signed distance of world point (x, y, z) to collider i (negative inside),
   * world units; the outward unit normal goes to n[no..no+2].
   */
  signedDistance(n: Float64Array, no: number, i: number, x: number, y: number, z: number): number {
    const p = this.point, r = this.result;
    p[0] = x; p[1] = y; p[2] = z;
    this.distanceAt(r, 0, i, p, 0);
    n[no] = r[0]; n[no + 1] = r[1]; n[no + 2] = r[2];
    return r[3];
  }

  /**
   * signedDistance of the world point p[po..po+2] to collider i: the outward
   * unit normal to out[oo..oo+2], the signed distance (world units, negative
   * inside) to out[oo + 3].
   */
  distanceAt(out: Float64Array, oo: number, i: number, p: Float64Array, po: number): void {
    const W = this.world, o = i * 6, x = p[po], y = p[po + 1], z = p[po + 2];
    // closestParameter(W, o, o + 3, x, y, z), written out
    const ax0 = W[o], ay0 = W[o + 1], az0 = W[o + 2];
    const ex = W[o + 3] - ax0, ey = W[o + 4] - ay0, ez = W[o + 5] - az0;
    const ee = ex * ex + ey * ey + ez * ez;
    let t = ee > 0 ? ((x - ax0) * ex + (y - ay0) * ey + (z - az0) * ez) / ee : 0;
    t = t < 0 ? 0 : t > 1 ? 1 : t;
    const cx = W[o] + t * (W[o + 3] - W[o]), cy = W[o + 1] + t * (W[o + 4] - W[o + 1]), cz = W[o + 2] + t * (W[o + 5] - W[o + 2]);
    let dx = x - cx, dy = y - cy, dz = z - cz;
    const d = Math.sqrt(dx * dx + dy * dy + dz * dz);
    if (d > 1e-12) { dx /= d; dy /= d; dz /= d; }
    else {
      // on the axis: any direction perpendicular to it (fixed, so repeatable)
      const ax = W[o + 3] - W[o], ay = W[o + 4] - W[o + 1], az = W[o + 5] - W[o + 2];
      if (Math.abs(ax) < 0.9 * Math.sqrt(ax * ax + ay * ay + az * az) || (ax === 0 && ay === 0 && az === 0)) { dx = 0; dy = az; dz = -ay; if (dy === 0 && dz === 0) { dx = 1; dy = 0; dz = 0; } }
      else { dx = -az; dy = 0; dz = ax; }
      const m = Math.sqrt(dx * dx + dy * dy + dz * dz); dx /= m; dy /= m; dz /= m;
    }
    out[oo] = dx; out[oo + 1] = dy; out[oo + 2] = dz; out[oo + 3] = d - this.radius[i];
  }

  /**
   * Pushes the world point p[po..po+2] out of every collider whose `skip`
   * entry (skip[skipOffset + i], when skip is given) is 0, to `margin` outside
   * its surface. Returns the largest depth it was inside (0 when outside all;
   * the margin does not count as depth). Two passes, so a point pushed from one
   * collider into a neighbour comes out of both where they do not enclose it.
   */
  pushOut(p: Float64Array, po: number, margin: number, skip: Uint8Array | null, skipOffset: number, n: Float64Array): number {
    this.result[4] = margin;
    this.pushOutAt(p, po, skip, skipOffset);
    n[0] = this.result[0]; n[1] = this.result[1]; n[2] = this.result[2];
    return this.result[5];
  }

  /** pushOut with the margin in result[4]; the depth goes to result[5] (the last normal to result[0..2]). */
  pushOutAt(p: Float64Array, po: number, skip: Uint8Array | null, skipOffset: number): void {
    const r = this.result, margin = r[4];
    let worst = 0;
    for (let pass = 0; pass < 2; pass++) {
      let moved = false;
      for (let i = 0; i < this.count; i++) {
        if (skip && skip[skipOffset + i]) continue;
        this.distanceAt(r, 0, i, p, po);
        const s = r[3];
        if (s < margin) {
          if (pass === 0 && -s > worst) worst = -s;
          const m = margin - s;
          p[po] += m * r[0]; p[po + 1] += m * r[1]; p[po + 2] += m * r[2];
          moved = true;
        }
      }
      if (!moved) break;
    }
    r[5] = worst;
  }

  /**
   * True when collider i comes within `reach` of the world segment p..q
   * (axis-to-segment distance < radius + reach).
   */
  near(i: number, px: number, py: number, pz: number, qx: number, qy: number, qz: number, reach: number, st: Float64Array): boolean {
    const pq = this.segment;
    pq[0] = px; pq[1] = py; pq[2] = pz; pq[3] = qx; pq[4] = qy; pq[5] = qz; pq[6] = reach;
    return this.nearAt(i, pq, st);
  }

  /** near() with the segment p..q and the reach in pq[0..6] (p, q, reach). */
  nearAt(i: number, pq: Float64Array, st: Float64Array): boolean {
    const W = this.world, o = i * 6;
    const px = pq[0], py = pq[1], pz = pq[2], qx = pq[3], qy = pq[4], qz = pq[5], reach = pq[6];
    closestSegmentParametersAt(st, pq, 0, W, o);
    const s = st[0], t = st[1];
    const dx = px + s * (qx - px) - (W[o] + t * (W[o + 3] - W[o]));
    const dy = py + s * (qy - py) - (W[o + 1] + t * (W[o + 4] - W[o + 1]));
    const dz = pz + s * (qz - pz) - (W[o + 2] + t * (W[o + 5] - W[o + 2]));
    const r = this.radius[i] + reach;
    return dx * dx + dy * dy + dz * dz < r * r;
  }

  /** Largest depth (world units, >= 0) of world point (x, y, z) inside any collider not skipped. */
  depth(x: number, y: number, z: number, skip: Uint8Array | null, skipOffset: number, n: Float64Array): number {
    const p = this.point;
    p[0] = x; p[1] = y; p[2] = z;
    this.depthAt(p, 0, skip, skipOffset);
    n[0] = this.result[0]; n[1] = this.result[1]; n[2] = this.result[2];
    return this.result[5];
  }

  /** depth() of the point p[po..po+2], into result[5] (the last normal in result[0..2]). */
  depthAt(p: Float64Array, po: number, skip: Uint8Array | null, skipOffset: number): void {
    const r = this.result;
    let worst = 0;
    for (let i = 0; i < this.count; i++) {
      if (skip && skip[skipOffset + i]) continue;
      this.distanceAt(r, 0, i, p, po);
      if (-r[3] > worst) worst = -r[3];
    }
    r[5] = worst;
  }
}
