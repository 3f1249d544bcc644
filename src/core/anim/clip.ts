/**
 * Animation clips as plain data (the contract between loaders and the
 * runtime): what the glTF reader, the three.js loader path and the built-in
 * character's clip generator produce, and what the sampling job reads.
 *
 * Layout follows glTF 2.0 animation samplers (spec 3.11): one channel per
 * animated (bone, path); `times` strictly increasing, seconds; `values` packed
 * per key, 3 floats for translation/scale, 4 for a rotation quaternion
 * (x, y, z, w); for CUBICSPLINE each key holds in-tangent, value, out-tangent
 * (3 x 3 or 3 x 4 floats), as glTF stores them. Bone indices refer to the
 * model's skeleton (depth-first order, after loaders fold non-joint nodes).
 */
export type ChannelPath = 'translation' | 'rotation' | 'scale';
export type Interpolation = 'STEP' | 'LINEAR' | 'CUBICSPLINE';

export interface ClipChannel {
  /** Bone index in CharacterModel.skeleton. */
  bone: number;
  path: ChannelPath;
  interpolation: Interpolation;
  /** Key times, seconds, strictly increasing. */
  times: Float32Array;
  /** Key values (see the module note for the layout). Translations in model units. */
  values: Float32Array;
}

export interface AnimationClip {
  /** Unique within a model (loaders name unnamed clips `clip0`, `clip1`, ...). */
  name: string;
  /** Seconds: the last key time of any channel (0 for a single-key pose). */
  duration: number;
  channels: ClipChannel[];
}

/** Floats per key value of a path. */
export function pathWidth(path: ChannelPath): 3 | 4 {
  return path === 'rotation' ? 4 : 3;
}
