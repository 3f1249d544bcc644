// Body colliders (issue 10): shapes and their math, auto-fitting, keeping a reaching limb out of the body.
export { Colliders, closestParameter, closestSegmentParameters } from './shapes.ts';
export type { ColliderDesc } from './shapes.ts';
export { fitColliders, dominantBones } from './fit.ts';
export { LimbCollision, constrainSprings } from './limb.ts';
export type { LimbCollisionSetup } from './limb.ts';
