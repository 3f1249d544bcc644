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
import { ElasticFFDError } from '../errors.ts';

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

/**
 * Floats per key of a channel: the value width, times 3 for CUBICSPLINE
 * (in-tangent, value, out-tangent).
 */
export function keyStride(channel: Pick<ClipChannel, 'path' | 'interpolation'>): number {
  const w = pathWidth(channel.path);
  return channel.interpolation === 'CUBICSPLINE' ? 3 * w : w;
}

const PATHS: readonly ChannelPath[] = ['translation', 'rotation', 'scale'];
const INTERPOLATIONS: readonly Interpolation[] = ['STEP', 'LINEAR', 'CUBICSPLINE'];

/**
 * Throws ElasticFFDError naming the clip field at fault
 * (`<where>.channels[3].times[5]`) unless the clip follows the layout of this
 * module: a finite duration >= 0, and per channel a bone index 0..boneCount-1,
 * a known path and interpolation, at least one key, key
 * times finite, >= 0 and strictly increasing, `values` holding exactly one
 * key stride per key, all finite, and no (bone, path) pair used twice (glTF
 * 2.0, 3.11: a target is animated at most once per animation). O(keys).
 */
export function validateClip(clip: AnimationClip, boneCount: number, where = 'clip'): void {
  if (!clip || typeof clip !== 'object') throw new ElasticFFDError(where, `expected an AnimationClip, got ${clip === null ? 'null' : typeof clip}`);
  if (typeof clip.name !== 'string') throw new ElasticFFDError(`${where}.name`, `expected a string, got ${typeof clip.name}`);
  if (!(clip.duration >= 0) || clip.duration === Infinity) throw new ElasticFFDError(`${where}.duration`, `expected a finite number of seconds >= 0, got ${clip.duration}`);
  if (!Array.isArray(clip.channels)) throw new ElasticFFDError(`${where}.channels`, 'expected an array of channels');
  const seen = new Set<number>();
  for (let c = 0; c < clip.channels.length; c++) {
    const ch = clip.channels[c], at = `${where}.channels[${c}]`;
    if (!Number.isInteger(ch.bone) || ch.bone < 0 || ch.bone >= boneCount) throw new ElasticFFDError(`${at}.bone`, `expected a bone index 0..${boneCount - 1}, got ${ch.bone}`);
    const p = PATHS.indexOf(ch.path);
    if (p < 0) throw new ElasticFFDError(`${at}.path`, `expected one of ${PATHS.join(', ')}, got ${String(ch.path)}`);
    if (!INTERPOLATIONS.includes(ch.interpolation)) throw new ElasticFFDError(`${at}.interpolation`, `expected one of ${INTERPOLATIONS.join(', ')}, got ${String(ch.interpolation)}`);
    const key = ch.bone * 3 + p;
    if (seen.has(key)) throw new ElasticFFDError(`${at}`, `bone ${ch.bone} ${ch.path} is animated by an earlier channel too (each bone and path at most once per clip)`);
    seen.add(key);
    const T = ch.times, V = ch.values;
    if (!(T instanceof Float32Array)) throw new ElasticFFDError(`${at}.times`, 'expected a Float32Array');
    if (!(V instanceof Float32Array)) throw new ElasticFFDError(`${at}.values`, 'expected a Float32Array');
    if (T.length < 1) throw new ElasticFFDError(`${at}.times`, 'expected at least one key');
    for (let k = 0; k < T.length; k++) {
      if (!Number.isFinite(T[k]) || T[k] < 0) throw new ElasticFFDError(`${at}.times[${k}]`, `expected a finite time in seconds >= 0, got ${T[k]}`);
      if (k > 0 && !(T[k] > T[k - 1])) throw new ElasticFFDError(`${at}.times[${k}]`, `expected key times strictly increasing, got ${T[k]} after ${T[k - 1]}`);
    }
    const stride = keyStride(ch);
    if (V.length !== stride * T.length) throw new ElasticFFDError(`${at}.values`, `expected ${stride * T.length} values (${stride} per key for ${T.length} keys, ${ch.path} ${ch.interpolation}), got ${V.length}`);
    for (let i = 0; i < V.length; i++) {
      if (!Number.isFinite(V[i])) throw new ElasticFFDError(`${at}.values[${Math.floor(i / stride)}][${i % stride}]`, `key ${Math.floor(i / stride)}: expected a finite number, got ${V[i]}`);
    }
  }
}

/** The bones a clip animates (any path), ascending, each once. */
export function clipBones(clip: AnimationClip): number[] {
  return [...new Set(clip.channels.map((c) => c.bone))].sort((a, b) => a - b);
}
