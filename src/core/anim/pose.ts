/**
 * A local pose: the buffers a sampling job writes and the IK and the
 * local-to-model step read (ozz-animation's "local-space transforms").
 * Structure of arrays, one entry per bone of a skeleton, owned by the caller.
 */
import type { SkeletonDesc } from '../model.ts';

export interface LocalPose {
  /** Local translation relative to the parent, model units: 3 per bone. */
  translations: Float64Array;
  /** Local rotation, unit quaternion x, y, z, w: 4 per bone. */
  rotations: Float64Array;
  /** Local scale: 3 per bone. */
  scales: Float64Array;
}

/** A new pose holding the skeleton's rest pose. */
export function createLocalPose(skeleton: SkeletonDesc): LocalPose {
  return {
    translations: Float64Array.from(skeleton.restTranslations),
    rotations: Float64Array.from(skeleton.restRotations),
    scales: Float64Array.from(skeleton.restScales),
  };
}

/** out = src, element by element (same bone count). Returns out. */
export function copyLocalPose(out: LocalPose, src: LocalPose): LocalPose {
  out.translations.set(src.translations);
  out.rotations.set(src.rotations);
  out.scales.set(src.scales);
  return out;
}
