import type { Mat4, Quat, Vec3 } from './types.ts';

/** Column-major 4x4 matrices: m[col*4 + row], as glTF and WebGL store them. */

export function create(): Float64Array {
  const m = new Float64Array(16); m[0] = m[5] = m[10] = m[15] = 1; return m;
}
export function identity(out: Mat4): Mat4 {
  for (let i = 0; i < 16; i++) out[i] = 0;
  out[0] = out[5] = out[10] = out[15] = 1;
  return out;
}
export function copy(out: Mat4, a: Mat4): Mat4 {
  for (let i = 0; i < 16; i++) out[i] = a[i];
  return out;
}
/** out = a * b (b applied first). out may alias a or b. */
export function multiply(out: Mat4, a: Mat4, b: Mat4): Mat4 {
  const a00 = a[0], a01 = a[1], a02 = a[2], a03 = a[3];
  const a10 = a[4], a11 = a[5], a12 = a[6], a13 = a[7];
  const a20 = a[8], a21 = a[9], a22 = a[10], a23 = a[11];
  const a30 = a[12], a31 = a[13], a32 = a[14], a33 = a[15];
  for (let c = 0; c < 4; c++) {
    const b0 = b[c * 4], b1 = b[c * 4 + 1], b2 = b[c * 4 + 2], b3 = b[c * 4 + 3];
    out[c * 4] = a00 * b0 + a10 * b1 + a20 * b2 + a30 * b3;
    out[c * 4 + 1] = a01 * b0 + a11 * b1 + a21 * b2 + a31 * b3;
    out[c * 4 + 2] = a02 * b0 + a12 * b1 + a22 * b2 + a32 * b3;
    out[c * 4 + 3] = a03 * b0 + a13 * b1 + a23 * b2 + a33 * b3;
  }
  return out;
}
/** General inverse. Returns null (out untouched) when a is singular. */
export function invert(out: Mat4, a: Mat4): Mat4 | null {
  return invertAt(out, a, 0);
}
/**
 * out = inverse of the matrix a[o .. o + 16) (a packed array of matrices, such
 * as Skeleton.world, read in place; alias-safe). Returns null (out untouched)
 * when it is singular.
 */
export function invertAt(out: Mat4, a: Mat4, o: number): Mat4 | null {
  const a00 = a[o], a01 = a[o + 1], a02 = a[o + 2], a03 = a[o + 3];
  const a10 = a[o + 4], a11 = a[o + 5], a12 = a[o + 6], a13 = a[o + 7];
  const a20 = a[o + 8], a21 = a[o + 9], a22 = a[o + 10], a23 = a[o + 11];
  const a30 = a[o + 12], a31 = a[o + 13], a32 = a[o + 14], a33 = a[o + 15];
  const b00 = a00 * a11 - a01 * a10, b01 = a00 * a12 - a02 * a10, b02 = a00 * a13 - a03 * a10;
  const b03 = a01 * a12 - a02 * a11, b04 = a01 * a13 - a03 * a11, b05 = a02 * a13 - a03 * a12;
  const b06 = a20 * a31 - a21 * a30, b07 = a20 * a32 - a22 * a30, b08 = a20 * a33 - a23 * a30;
  const b09 = a21 * a32 - a22 * a31, b10 = a21 * a33 - a23 * a31, b11 = a22 * a33 - a23 * a32;
  let det = b00 * b11 - b01 * b10 + b02 * b09 + b03 * b08 - b04 * b07 + b05 * b06;
  if (!det || !Number.isFinite(det)) return null;
  det = 1 / det;
  out[0] = (a11 * b11 - a12 * b10 + a13 * b09) * det;
  out[1] = (a02 * b10 - a01 * b11 - a03 * b09) * det;
  out[2] = (a31 * b05 - a32 * b04 + a33 * b03) * det;
  out[3] = (a22 * b04 - a21 * b05 - a23 * b03) * det;
  out[4] = (a12 * b08 - a10 * b11 - a13 * b07) * det;
  out[5] = (a00 * b11 - a02 * b08 + a03 * b07) * det;
  out[6] = (a32 * b02 - a30 * b05 - a33 * b01) * det;
  out[7] = (a20 * b05 - a22 * b02 + a23 * b01) * det;
  out[8] = (a10 * b10 - a11 * b08 + a13 * b06) * det;
  out[9] = (a01 * b08 - a00 * b10 - a03 * b06) * det;
  out[10] = (a30 * b04 - a31 * b02 + a33 * b00) * det;
  out[11] = (a21 * b02 - a20 * b04 - a23 * b00) * det;
  out[12] = (a11 * b07 - a10 * b09 - a12 * b06) * det;
  out[13] = (a00 * b09 - a01 * b07 + a02 * b06) * det;
  out[14] = (a31 * b01 - a30 * b03 - a32 * b00) * det;
  out[15] = (a20 * b03 - a21 * b01 + a22 * b00) * det;
  return out;
}
/** out = T(t) * R(q) * S(s), the glTF node transform. */
export function fromRotationTranslationScale(out: Mat4, q: Quat, t: Vec3, s: Vec3): Mat4 {
  const x = q[0], y = q[1], z = q[2], w = q[3];
  const x2 = x + x, y2 = y + y, z2 = z + z;
  const xx = x * x2, xy = x * y2, xz = x * z2, yy = y * y2, yz = y * z2, zz = z * z2;
  const wx = w * x2, wy = w * y2, wz = w * z2;
  const sx = s[0], sy = s[1], sz = s[2];
  out[0] = (1 - (yy + zz)) * sx; out[1] = (xy + wz) * sx; out[2] = (xz - wy) * sx; out[3] = 0;
  out[4] = (xy - wz) * sy; out[5] = (1 - (xx + zz)) * sy; out[6] = (yz + wx) * sy; out[7] = 0;
  out[8] = (xz + wy) * sz; out[9] = (yz - wx) * sz; out[10] = (1 - (xx + yy)) * sz; out[11] = 0;
  out[12] = t[0]; out[13] = t[1]; out[14] = t[2]; out[15] = 1;
  return out;
}
export function fromTranslation(out: Mat4, t: Vec3): Mat4 {
  identity(out); out[12] = t[0]; out[13] = t[1]; out[14] = t[2]; return out;
}
/** out = m * (p, 1): transforms a point. out may alias p. */
export function transformPoint(out: Vec3, m: Mat4, p: Vec3): Vec3 {
  const x = p[0], y = p[1], z = p[2];
  out[0] = m[0] * x + m[4] * y + m[8] * z + m[12];
  out[1] = m[1] * x + m[5] * y + m[9] * z + m[13];
  out[2] = m[2] * x + m[6] * y + m[10] * z + m[14];
  return out;
}
/** out = m * (v, 0): transforms a direction (no translation). out may alias v. */
export function transformDirection(out: Vec3, m: Mat4, v: Vec3): Vec3 {
  const x = v[0], y = v[1], z = v[2];
  out[0] = m[0] * x + m[4] * y + m[8] * z;
  out[1] = m[1] * x + m[5] * y + m[9] * z;
  out[2] = m[2] * x + m[6] * y + m[10] * z;
  return out;
}
export function getTranslation(out: Vec3, m: Mat4): Vec3 {
  out[0] = m[12]; out[1] = m[13]; out[2] = m[14]; return out;
}
/** Column c (0..2) of the upper 3x3 block: the image of a basis axis. */
export function getAxis(out: Vec3, m: Mat4, c: number): Vec3 {
  out[0] = m[c * 4]; out[1] = m[c * 4 + 1]; out[2] = m[c * 4 + 2]; return out;
}
/**
 * Decomposes an affine matrix with positive scale into translation, rotation
 * and scale (out arguments). Shear is not represented.
 */
export function decompose(outT: Vec3, outR: Quat, outS: Vec3, m: Mat4): void {
  outT[0] = m[12]; outT[1] = m[13]; outT[2] = m[14];
  // sqrt of the sums, not Math.hypot (V8 boxes its arguments: allocation per call)
  let sx = Math.sqrt(m[0] * m[0] + m[1] * m[1] + m[2] * m[2]);
  const sy = Math.sqrt(m[4] * m[4] + m[5] * m[5] + m[6] * m[6]);
  const sz = Math.sqrt(m[8] * m[8] + m[9] * m[9] + m[10] * m[10]);
  const det = m[0] * (m[5] * m[10] - m[6] * m[9]) - m[4] * (m[1] * m[10] - m[2] * m[9]) + m[8] * (m[1] * m[6] - m[2] * m[5]);
  if (det < 0) sx = -sx;
  outS[0] = sx; outS[1] = sy; outS[2] = sz;
  const ix = sx ? 1 / sx : 0, iy = sy ? 1 / sy : 0, iz = sz ? 1 / sz : 0;
  const r00 = m[0] * ix, r10 = m[1] * ix, r20 = m[2] * ix;
  const r01 = m[4] * iy, r11 = m[5] * iy, r21 = m[6] * iy;
  const r02 = m[8] * iz, r12 = m[9] * iz, r22 = m[10] * iz;
  const tr = r00 + r11 + r22;
  if (tr > 0) {
    const s = Math.sqrt(tr + 1) * 2;
    outR[3] = 0.25 * s; outR[0] = (r21 - r12) / s; outR[1] = (r02 - r20) / s; outR[2] = (r10 - r01) / s;
  } else if (r00 > r11 && r00 > r22) {
    const s = Math.sqrt(1 + r00 - r11 - r22) * 2;
    outR[3] = (r21 - r12) / s; outR[0] = 0.25 * s; outR[1] = (r01 + r10) / s; outR[2] = (r02 + r20) / s;
  } else if (r11 > r22) {
    const s = Math.sqrt(1 + r11 - r00 - r22) * 2;
    outR[3] = (r02 - r20) / s; outR[0] = (r01 + r10) / s; outR[1] = 0.25 * s; outR[2] = (r12 + r21) / s;
  } else {
    const s = Math.sqrt(1 + r22 - r00 - r11) * 2;
    outR[3] = (r10 - r01) / s; outR[0] = (r02 + r20) / s; outR[1] = (r12 + r21) / s; outR[2] = 0.25 * s;
  }
  const l = Math.sqrt(outR[0] * outR[0] + outR[1] * outR[1] + outR[2] * outR[2] + outR[3] * outR[3]) || 1;
  outR[0] /= l; outR[1] /= l; outR[2] /= l; outR[3] /= l;
}
export function isFiniteMat(m: Mat4): boolean {
  for (let i = 0; i < 16; i++) if (!Number.isFinite(m[i])) return false;
  return true;
}
