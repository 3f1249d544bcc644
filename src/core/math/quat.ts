import type { Quat, Vec3 } from './types.ts';

export function create(): Float64Array {
  const q = new Float64Array(4); q[3] = 1; return q;
}
export function identity(out: Quat): Quat {
  out[0] = 0; out[1] = 0; out[2] = 0; out[3] = 1; return out;
}
export function set(out: Quat, x: number, y: number, z: number, w: number): Quat {
  out[0] = x; out[1] = y; out[2] = z; out[3] = w; return out;
}
export function copy(out: Quat, a: Quat): Quat {
  out[0] = a[0]; out[1] = a[1]; out[2] = a[2]; out[3] = a[3]; return out;
}
/** out = a * b (apply b first, then a). */
export function multiply(out: Quat, a: Quat, b: Quat): Quat {
  const ax = a[0], ay = a[1], az = a[2], aw = a[3];
  const bx = b[0], by = b[1], bz = b[2], bw = b[3];
  out[0] = aw * bx + ax * bw + ay * bz - az * by;
  out[1] = aw * by - ax * bz + ay * bw + az * bx;
  out[2] = aw * bz + ax * by - ay * bx + az * bw;
  out[3] = aw * bw - ax * bx - ay * by - az * bz;
  return out;
}
/** Rotation of `rad` radians about a unit axis. */
export function setAxisAngle(out: Quat, axis: Vec3, rad: number): Quat {
  const h = rad * 0.5, s = Math.sin(h);
  out[0] = axis[0] * s; out[1] = axis[1] * s; out[2] = axis[2] * s; out[3] = Math.cos(h);
  return out;
}
export function conjugate(out: Quat, a: Quat): Quat {
  out[0] = -a[0]; out[1] = -a[1]; out[2] = -a[2]; out[3] = a[3]; return out;
}
/** Normalises a; a zero quaternion becomes the identity (no NaN). */
export function normalize(out: Quat, a: Quat): Quat {
  const x = a[0], y = a[1], z = a[2], w = a[3];
  const l = Math.sqrt(x * x + y * y + z * z + w * w); // not Math.hypot: V8 does not inline it and boxes its arguments and result (16 B each)
  if (!(l > 0)) return identity(out);
  const s = 1 / l;
  out[0] = x * s; out[1] = y * s; out[2] = z * s; out[3] = w * s;
  return out;
}
export function dot(a: Quat, b: Quat): number {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3];
}
/** Rotates vector v by unit quaternion q: out = q v q*. out may alias v. */
export function rotateVec3(out: Vec3, q: Quat, v: Vec3): Vec3 {
  const qx = q[0], qy = q[1], qz = q[2], qw = q[3];
  const vx = v[0], vy = v[1], vz = v[2];
  // t = 2 * cross(q.xyz, v)
  const tx = 2 * (qy * vz - qz * vy), ty = 2 * (qz * vx - qx * vz), tz = 2 * (qx * vy - qy * vx);
  out[0] = vx + qw * tx + (qy * tz - qz * ty);
  out[1] = vy + qw * ty + (qz * tx - qx * tz);
  out[2] = vz + qw * tz + (qx * ty - qy * tx);
  return out;
}
/**
 * Shortest rotation taking unit vector a onto unit vector b. Opposite vectors
 * give a half turn about an axis perpendicular to a (no NaN).
 */
export function fromUnitVectors(out: Quat, a: Vec3, b: Vec3): Quat {
  const d = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  if (d < -1 + 1e-12) {
    // half turn about any axis perpendicular to a
    let x = 0, y = -a[2], z = a[1];
    if (Math.abs(a[0]) > Math.abs(a[2])) { x = -a[1]; y = a[0]; z = 0; }
    const l = Math.sqrt(x * x + y * y + z * z) || 1;
    return set(out, x / l, y / l, z / l, 0);
  }
  const cx = a[1] * b[2] - a[2] * b[1], cy = a[2] * b[0] - a[0] * b[2], cz = a[0] * b[1] - a[1] * b[0];
  return normalize(out, set(out, cx, cy, cz, 1 + d));
}
/** Spherical interpolation along the shorter arc. */
export function slerp(out: Quat, a: Quat, b: Quat, t: number): Quat {
  let bx = b[0], by = b[1], bz = b[2], bw = b[3];
  let c = a[0] * bx + a[1] * by + a[2] * bz + a[3] * bw;
  if (c < 0) { c = -c; bx = -bx; by = -by; bz = -bz; bw = -bw; }
  let s0 = 1 - t, s1 = t;
  if (c < 1 - 1e-9) {
    const om = Math.acos(c), so = Math.sin(om);
    s0 = Math.sin((1 - t) * om) / so; s1 = Math.sin(t * om) / so;
  }
  out[0] = s0 * a[0] + s1 * bx; out[1] = s0 * a[1] + s1 * by;
  out[2] = s0 * a[2] + s1 * bz; out[3] = s0 * a[3] + s1 * bw;
  return normalize(out, out);
}
/** Angle of the rotation, in radians, in [0, pi]. */
export function angle(q: Quat): number {
  const s = Math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]);
  return 2 * Math.atan2(s, Math.abs(q[3]));
}
