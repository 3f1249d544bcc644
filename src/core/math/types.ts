/**
 * Array types accepted by the math functions. Every function writes into an
 * `out` argument and returns it (gl-matrix style): nothing is allocated, and
 * `out` may alias any input unless a function says otherwise.
 */
export type NumArray = Float64Array | Float32Array | number[];
/** x, y, z */
export type Vec3 = NumArray;
/** x, y, z, w (unit quaternions for rotations; glTF order) */
export type Quat = NumArray;
/** 3x3 matrix, column-major: m[col*3 + row]. */
export type Mat3 = NumArray;
/** 4x4 matrix, column-major (glTF and WebGL order): m[col*4 + row]. */
export type Mat4 = NumArray;
