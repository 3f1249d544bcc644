import type { NumArray, Vec3 } from './types.ts';

export function create(x = 0, y = 0, z = 0): Float64Array {
  const v = new Float64Array(3);
  v[0] = x; v[1] = y; v[2] = z;
  return v;
}
export function set(out: Vec3, x: number, y: number, z: number): Vec3 {
  out[0] = x; out[1] = y; out[2] = z; return out;
}
export function copy(out: Vec3, a: Vec3): Vec3 {
  out[0] = a[0]; out[1] = a[1]; out[2] = a[2]; return out;
}
export function add(out: Vec3, a: Vec3, b: Vec3): Vec3 {
  out[0] = a[0] + b[0]; out[1] = a[1] + b[1]; out[2] = a[2] + b[2]; return out;
}
export function sub(out: Vec3, a: Vec3, b: Vec3): Vec3 {
  out[0] = a[0] - b[0]; out[1] = a[1] - b[1]; out[2] = a[2] - b[2]; return out;
}
export function scale(out: Vec3, a: Vec3, s: number): Vec3 {
  out[0] = a[0] * s; out[1] = a[1] * s; out[2] = a[2] * s; return out;
}
/** out = a + b * s */
export function scaleAndAdd(out: Vec3, a: Vec3, b: Vec3, s: number): Vec3 {
  out[0] = a[0] + b[0] * s; out[1] = a[1] + b[1] * s; out[2] = a[2] + b[2] * s; return out;
}
export function dot(a: Vec3, b: Vec3): number {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
export function cross(out: Vec3, a: Vec3, b: Vec3): Vec3 {
  const ax = a[0], ay = a[1], az = a[2], bx = b[0], by = b[1], bz = b[2];
  out[0] = ay * bz - az * by; out[1] = az * bx - ax * bz; out[2] = ax * by - ay * bx;
  return out;
}
// Math.sqrt of the sum, not Math.hypot: V8 (Node 20) does not inline Math.hypot and
// boxes its arguments and result (16 B each per call; the allocation test,
// test/core/character/allocation.test.ts, found them). Lengths here are model units,
// far from the 1e154 where the squares overflow.
export function length(a: Vec3): number {
  const x = a[0], y = a[1], z = a[2];
  return Math.sqrt(x * x + y * y + z * z);
}
export function distance(a: Vec3, b: Vec3): number {
  const x = a[0] - b[0], y = a[1] - b[1], z = a[2] - b[2];
  return Math.sqrt(x * x + y * y + z * z);
}
/** Normalises a; a zero vector stays zero (no NaN). */
export function normalize(out: Vec3, a: Vec3): Vec3 {
  const x = a[0], y = a[1], z = a[2];
  const l = Math.sqrt(x * x + y * y + z * z);
  const s = l > 0 ? 1 / l : 0;
  out[0] = a[0] * s; out[1] = a[1] * s; out[2] = a[2] * s;
  return out;
}
export function lerp(out: Vec3, a: Vec3, b: Vec3, t: number): Vec3 {
  out[0] = a[0] + (b[0] - a[0]) * t; out[1] = a[1] + (b[1] - a[1]) * t; out[2] = a[2] + (b[2] - a[2]) * t;
  return out;
}
/** Reads vector `index` of a flat xyz array (structure of arrays, stride 3). */
export function fromFlat(out: Vec3, flat: NumArray, index: number): Vec3 {
  const o = index * 3;
  out[0] = flat[o]; out[1] = flat[o + 1]; out[2] = flat[o + 2];
  return out;
}
/** Writes v as vector `index` of a flat xyz array. */
export function toFlat(flat: NumArray, index: number, v: Vec3): NumArray {
  const o = index * 3;
  flat[o] = v[0]; flat[o + 1] = v[1]; flat[o + 2] = v[2];
  return flat;
}
export function isFinite3(a: Vec3): boolean {
  return Number.isFinite(a[0]) && Number.isFinite(a[1]) && Number.isFinite(a[2]);
}
/** Any unit vector perpendicular to a (a need not be unit; zero gives +x). */
export function anyPerpendicular(out: Vec3, a: Vec3): Vec3 {
  const ax = Math.abs(a[0]), ay = Math.abs(a[1]), az = Math.abs(a[2]);
  // cross with the axis least aligned with a
  if (ax <= ay && ax <= az) set(out, 0, -a[2], a[1]);
  else if (ay <= az) set(out, a[2], 0, -a[0]);
  else set(out, -a[1], a[0], 0);
  if (out[0] === 0 && out[1] === 0 && out[2] === 0) return set(out, 1, 0, 0);
  return normalize(out, out);
}
