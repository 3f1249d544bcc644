export * as vec3 from './vec3.ts';
export * as quat from './quat.ts';
export * as mat3 from './mat3.ts';
export * as mat4 from './mat4.ts';
export type { NumArray, Vec3, Quat, Mat3, Mat4 } from './types.ts';
