import type { Mat3, Mat4 } from './types.ts';

/**
 * Column-major 3x3 matrices: m[col*3 + row], like mat4. The one home of 3x3
 * math in the project (the Bézier Jacobians and normals, the bake's inverses,
 * the glTF loader's handedness test). Allocation-free; `out` may alias inputs.
 */

export function create(): Float64Array {
  const m = new Float64Array(9); m[0] = m[4] = m[8] = 1; return m;
}

/** out = the upper-left 3x3 of a column-major 4x4. */
export function fromMat4(out: Mat3, m: Mat4): Mat3 {
  const a0 = m[0], a1 = m[1], a2 = m[2], a4 = m[4], a5 = m[5], a6 = m[6], a8 = m[8], a9 = m[9], a10 = m[10];
  out[0] = a0; out[1] = a1; out[2] = a2;
  out[3] = a4; out[4] = a5; out[5] = a6;
  out[6] = a8; out[7] = a9; out[8] = a10;
  return out;
}

export function determinant(m: Mat3): number {
  return m[0] * (m[4] * m[8] - m[5] * m[7]) - m[3] * (m[1] * m[8] - m[2] * m[7]) + m[6] * (m[1] * m[5] - m[2] * m[4]);
}

/**
 * out = cof(m), the cofactor matrix (column-major): cof(m) = det(m) m^-T, so
 * it maps normals like m^-T up to the factor det(m), and exists for singular m.
 */
export function cofactor(out: Mat3, m: Mat3): Mat3 {
  const m00 = m[0], m10 = m[1], m20 = m[2];
  const m01 = m[3], m11 = m[4], m21 = m[5];
  const m02 = m[6], m12 = m[7], m22 = m[8];
  out[0] = m11 * m22 - m12 * m21; // (0,0)
  out[1] = m02 * m21 - m01 * m22; // (1,0)
  out[2] = m01 * m12 - m02 * m11; // (2,0)
  out[3] = m12 * m20 - m10 * m22; // (0,1)
  out[4] = m00 * m22 - m02 * m20; // (1,1)
  out[5] = m02 * m10 - m00 * m12; // (2,1)
  out[6] = m10 * m21 - m11 * m20; // (0,2)
  out[7] = m01 * m20 - m00 * m21; // (1,2)
  out[8] = m00 * m11 - m01 * m10; // (2,2)
  return out;
}

/**
 * out = m^-1; null (out untouched) when m is singular relative to its scale:
 * |det| <= 1e-9 * max|m_ij|^3.
 */
export function invert(out: Mat3, m: Mat3): Mat3 | null {
  const a = m[0], b = m[1], c = m[2], d = m[3], e = m[4], f = m[5], g = m[6], h = m[7], i = m[8];
  // m = [a d g; b e h; c f i]; cofactors of the first column
  const A = e * i - f * h, Bc = -(d * i - f * g), C = d * h - e * g;
  const det = a * A + b * Bc + c * C;
  let scale = 0;
  for (let k = 0; k < 9; k++) scale = Math.max(scale, Math.abs(m[k]));
  if (!(Math.abs(det) > 1e-9 * scale * scale * scale)) return null;
  const r = 1 / det;
  // inverse(row, col) = cofactor(col, row) / det
  out[0] = A * r; out[1] = -(b * i - c * h) * r; out[2] = (b * f - c * e) * r;
  out[3] = Bc * r; out[4] = (a * i - c * g) * r; out[5] = -(a * f - c * d) * r;
  out[6] = C * r; out[7] = -(a * h - b * g) * r; out[8] = (a * e - b * d) * r;
  return out;
}

/** Largest singular value: sqrt of the largest eigenvalue of m^T m (closed form for a symmetric 3x3). */
export function largestSingularValue(m: Mat3): number {
  const a00 = m[0] * m[0] + m[1] * m[1] + m[2] * m[2];
  const a11 = m[3] * m[3] + m[4] * m[4] + m[5] * m[5];
  const a22 = m[6] * m[6] + m[7] * m[7] + m[8] * m[8];
  const a01 = m[0] * m[3] + m[1] * m[4] + m[2] * m[5];
  const a02 = m[0] * m[6] + m[1] * m[7] + m[2] * m[8];
  const a12 = m[3] * m[6] + m[4] * m[7] + m[5] * m[8];
  const p1 = a01 * a01 + a02 * a02 + a12 * a12;
  if (p1 <= 1e-30 * (a00 * a00 + a11 * a11 + a22 * a22)) return Math.sqrt(Math.max(a00, a11, a22));
  const q = (a00 + a11 + a22) / 3;
  const p = Math.sqrt(((a00 - q) ** 2 + (a11 - q) ** 2 + (a22 - q) ** 2 + 2 * p1) / 6);
  const b00 = (a00 - q) / p, b11 = (a11 - q) / p, b22 = (a22 - q) / p, b01 = a01 / p, b02 = a02 / p, b12 = a12 / p;
  const detB = b00 * (b11 * b22 - b12 * b12) - b01 * (b01 * b22 - b12 * b02) + b02 * (b01 * b12 - b11 * b02);
  const phi = Math.acos(Math.min(1, Math.max(-1, detB / 2))) / 3;
  return Math.sqrt(Math.max(0, q + 2 * p * Math.cos(phi)));
}
