/**
 * The 3x3 helper the Bézier module needs (src/core/math has 4x4 only).
 * Column-major like the rest of the library: m[col*3 + row]. Allocation-free;
 * `out` may alias the inputs.
 */

/**
 * out = cof(m), the cofactor matrix (column-major): cof(m) = det(m) m^-T, so
 * it maps normals like m^-T up to the factor det(m), and exists for singular m.
 */
export function cofactor3(out: Float64Array, m: ArrayLike<number>): Float64Array {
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
