export { Skeleton, depthFirstOrder, UNIT_QUATERNION_TOLERANCE, MIN_BONE_LENGTH } from './skeleton.ts';
