/**
 * Sampling a clip into a local pose, and cross-fading two poses (the jobs of
 * ozz-animation's runtime: SamplingJob, BlendingJob).
 *
 * Design note
 * - glTF 2.0 rules (spec 3.11 and Appendix C): STEP holds a key's value until
 *   the next key; LINEAR lerps translation/scale and slerps rotations along
 *   the shorter arc (the second key's sign is flipped when the dot product is
 *   negative, as three.js's `Quaternion.slerpFlat` does); CUBICSPLINE is the
 *   cubic Hermite spline with the stored tangents multiplied by the key
 *   interval t_{k+1} - t_k, rotations normalised afterwards. Before the first
 *   key a channel holds its first value, after the last its last value.
 *   Looping wraps the clip time into [0, duration) the way three.js's
 *   `AnimationAction` (LoopRepeat) does, so time = duration samples as time 0.
 * - Per clip, once (`prepareClip`, cached by clip object in a WeakMap, so
 *   several jobs and re-selecting a clip share it): the clip is validated
 *   against the skeleton's bone count and the per-channel constants (key
 *   count, value width, key stride, value offset inside a key, output array
 *   and offset) are laid out in one Int32Array. run() then reads no strings
 *   and builds nothing.
 * - Key search: each job keeps a cursor per channel (the key k with
 *   t_k <= t < t_{k+1} of the previous run). Playing forward, the next frame
 *   finds its key at the cursor or the one after it: O(1) amortised. Any other
 *   jump (a loop wrap, a seek) falls back to a binary search, O(log keys).
 * - run() first copies the rest pose into the output, then writes the
 *   animated channels: bones or paths the clip does not animate keep rest.
 *   The copy is ~10 floats per bone; it keeps run() free of per-bone tables.
 * - Output rotations are normalised for every interpolation (glTF requires
 *   unit keys; a float32 key rounds to ~1e-7 off unit, and BrainStem's keys
 *   are up to 1e-5 off).
 * - Cost, measured with `npm run bench -- --quick` (bench/suites/anim.ts; AMD
 *   EPYC, 2 shared cores under a load average of ~20, so upper bounds): the
 *   built-in `walk` (19 bones, 14 channels) 14 us per frame against 185 us
 *   for the built-in character's `pose-update` in the same run (~8%); 100
 *   bones x 3 CUBICSPLINE channels of 2,000 keys 59 us (~0.2 us per channel).
 *   BlendJob on 19 bones with slerp: 4.8 us.
 *
 * Units: times in seconds; translations in model units; rotations unit
 * quaternions x, y, z, w; all local (parent bone space), as LocalPose.
 */
import { ElasticFFDError } from '../errors.ts';
import type { SkeletonDesc } from '../model.ts';
import { type AnimationClip, keyStride, pathWidth, validateClip } from './clip.ts';
import type { LocalPose } from './pose.ts';

/** Per-channel constants in PreparedClip.table, this many Int32 per channel. */
const F = 6;
const F_BONE = 0, F_KEYS = 1, F_WIDTH = 2, F_STRIDE = 3, F_VALUE = 4, F_KIND = 5;
/** F_KIND: interpolation. */
const STEP = 0, LINEAR = 1, CUBIC = 2;

/** A clip checked once and laid out for run(): what `prepareClip` returns. */
export interface PreparedClip {
  readonly clip: AnimationClip;
  /** The bone count it was validated against. */
  readonly boneCount: number;
  /** Per channel: bone, key count, width (3 or 4), key stride, value offset in a key, interpolation kind. */
  readonly table: Int32Array;
  /** The largest key count of any channel. */
  readonly maxKeys: number;
}

const prepared = new WeakMap<AnimationClip, PreparedClip>();

/**
 * Validates `clip` for a skeleton of `boneCount` bones (throws
 * ElasticFFDError naming `where` and the field) and returns its lookup table,
 * cached per clip object. A clip is treated as immutable once prepared: if
 * its channels are changed in place, call with `refresh = true`.
 */
export function prepareClip(clip: AnimationClip, boneCount: number, where = 'clip', refresh = false): PreparedClip {
  const hit = prepared.get(clip);
  if (hit && hit.boneCount === boneCount && !refresh) return hit;
  validateClip(clip, boneCount, where);
  const n = clip.channels.length;
  const table = new Int32Array(n * F);
  let maxKeys = 0;
  for (let c = 0; c < n; c++) {
    const ch = clip.channels[c];
    const w = pathWidth(ch.path), stride = keyStride(ch);
    table[c * F + F_BONE] = ch.bone;
    table[c * F + F_KEYS] = ch.times.length;
    table[c * F + F_WIDTH] = w;
    table[c * F + F_STRIDE] = stride;
    table[c * F + F_VALUE] = ch.interpolation === 'CUBICSPLINE' ? w : 0;
    table[c * F + F_KIND] = ch.interpolation === 'STEP' ? STEP : ch.interpolation === 'LINEAR' ? LINEAR : CUBIC;
    if (ch.times.length > maxKeys) maxKeys = ch.times.length;
  }
  const p: PreparedClip = { clip, boneCount, table, maxKeys };
  prepared.set(clip, p);
  return p;
}

/**
 * Key index k of `times` with times[k] <= t < times[k+1]; 0 when t is before
 * the second key, the last index when t is at or after the last key. `hint`
 * is tried first, then the key after it, then a binary search.
 */
export function findKey(times: Float32Array, t: number, hint = 0): number {
  const n = times.length;
  if (n < 2 || t < times[1]) return 0;
  if (t >= times[n - 1]) return n - 1;
  let k = hint;
  if (k >= 0 && k < n - 1 && times[k] <= t) {
    if (t < times[k + 1]) return k;
    if (k + 2 < n && t < times[k + 2]) return k + 1;
  }
  // binary search: times[lo] <= t < times[hi]
  let lo = 1, hi = n - 1;
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if (times[mid] <= t) lo = mid; else hi = mid;
  }
  return lo;
}

function isSkeletonDesc(r: SkeletonDesc | LocalPose): r is SkeletonDesc {
  return (r as SkeletonDesc).restTranslations !== undefined;
}

const POSE_FIELDS: readonly (keyof LocalPose)[] = ['translations', 'rotations', 'scales'];
const POSE_FIELD_SIZES: readonly number[] = [3, 4, 3];

/**
 * Writes every bone's local TRS at `time` of `clip` into `output`: sampled
 * for the animated (bone, path) pairs, the rest pose for the others. Fill the
 * fields, call validate() (or let run() do it when the clip, rest or output
 * object changed: that one run prepares the clip and may allocate; steady
 * playback allocates nothing), then set `time` and run() per frame.
 */
export class SamplingJob {
  /** The clip to sample. */
  clip: AnimationClip | null = null;
  /** Clip time, seconds. */
  time = 0;
  /** Wrap time into [0, clip.duration) (three.js LoopRepeat); otherwise each channel clamps at its first/last key. */
  loop = true;
  /** The pose of bones and paths the clip does not animate: the skeleton's rest pose, or any LocalPose. */
  rest: SkeletonDesc | LocalPose | null = null;
  /** Written by run(): one entry per bone of `rest`. */
  output: LocalPose | null = null;

  private prep: PreparedClip | null = null;
  private restT: Float64Array = new Float64Array(0);
  private restR: Float64Array = new Float64Array(0);
  private restS: Float64Array = new Float64Array(0);
  private checkedClip: AnimationClip | null = null;
  private checkedRest: SkeletonDesc | LocalPose | null = null;
  private checkedOut: LocalPose | null = null;
  /** Per channel: the key found by the previous run (see the design note). */
  private cursors = new Int32Array(0);

  /**
   * Throws ElasticFFDError naming the field at fault: clip missing or
   * malformed (`SamplingJob.clip.channels[2].times[4]`), a channel's bone
   * outside the rest pose, rest or output buffers missing or of the wrong
   * length, output sharing a buffer with rest, time not finite.
   */
  validate(): void {
    const W = 'SamplingJob';
    const { clip, rest, output } = this;
    if (!rest) throw new ElasticFFDError(`${W}.rest`, 'expected a SkeletonDesc or a LocalPose, got null');
    const desc = isSkeletonDesc(rest);
    const rt = desc ? rest.restTranslations : rest.translations;
    const rr = desc ? rest.restRotations : rest.rotations;
    const rs = desc ? rest.restScales : rest.scales;
    const rn = desc ? 'rest.restTranslations' : 'rest.translations';
    if (!rt || rt.length % 3 !== 0) throw new ElasticFFDError(`${W}.${rn}`, `expected 3 values per bone, got ${rt ? `a length of ${rt.length}` : 'none'}`);
    const bones = rt.length / 3;
    if (!rr || rr.length !== 4 * bones) throw new ElasticFFDError(`${W}.rest.${desc ? 'restRotations' : 'rotations'}`, `expected ${4 * bones} values (4 per bone for ${bones} bones), got ${rr ? rr.length : 'none'}`);
    if (!rs || rs.length !== 3 * bones) throw new ElasticFFDError(`${W}.rest.${desc ? 'restScales' : 'scales'}`, `expected ${3 * bones} values (3 per bone for ${bones} bones), got ${rs ? rs.length : 'none'}`);
    if (!output) throw new ElasticFFDError(`${W}.output`, 'expected a LocalPose, got null');
    for (let k = 0; k < POSE_FIELDS.length; k++) {
      const f = POSE_FIELDS[k], per = POSE_FIELD_SIZES[k];
      const a = output[f];
      if (!(a instanceof Float64Array) || a.length !== per * bones) throw new ElasticFFDError(`${W}.output.${f}`, `expected a Float64Array of ${per * bones} values (${per} per bone for ${bones} bones), got ${a instanceof Float64Array ? `a length of ${a.length}` : String(a)}`);
    }
    if (output.translations.buffer === rt.buffer || output.rotations.buffer === rr.buffer || output.scales.buffer === rs.buffer) {
      throw new ElasticFFDError(`${W}.output`, 'shares a buffer with rest: give the sampler a separate output pose');
    }
    if (!clip) throw new ElasticFFDError(`${W}.clip`, 'expected an AnimationClip, got null');
    if (!Number.isFinite(this.time)) throw new ElasticFFDError(`${W}.time`, `expected a finite number of seconds, got ${this.time}`);
    // The clip is prepared again only when the clip or the rest pose changed (a new output, as
    // when ClipPlayer swaps its samplers on play(), needs only the checks above): play() of a
    // clip prepared before allocates nothing.
    const p = clip === this.checkedClip && rest === this.checkedRest && this.prep !== null ? this.prep : prepareClip(clip, bones, `${W}.clip`);
    this.prep = p;
    this.restT = rt; this.restR = rr; this.restS = rs;
    if (this.cursors.length < clip.channels.length) this.cursors = new Int32Array(clip.channels.length);
    else this.cursors.fill(0);
    this.checkedClip = clip; this.checkedRest = rest; this.checkedOut = output;
  }

  /** Samples `clip` at `time` into `output`. Allocates nothing once validated for this clip, rest and output. */
  run(): void {
    if (this.clip !== this.checkedClip || this.rest !== this.checkedRest || this.output !== this.checkedOut || this.prep === null) this.validate();
    const out = this.output!, clip = this.clip!, prep = this.prep!;
    const time = this.time;
    if (!Number.isFinite(time)) throw new ElasticFFDError('SamplingJob.time', `expected a finite number of seconds, got ${time}`);
    const OT = out.translations, OR = out.rotations, OS = out.scales;
    OT.set(this.restT); OR.set(this.restR); OS.set(this.restS);
    const d = clip.duration;
    let t = time;
    if (this.loop && d > 0) {
      t = time - d * Math.floor(time / d);
      if (t >= d) t = 0; // floating-point rounding of a time just below a multiple of d
    }
    const table = prep.table, cursors = this.cursors, channels = clip.channels;
    for (let c = 0; c < channels.length; c++) {
      const o = c * F;
      const bone = table[o + F_BONE], n = table[o + F_KEYS], w = table[o + F_WIDTH], stride = table[o + F_STRIDE];
      const vo = table[o + F_VALUE], kind = table[o + F_KIND];
      const ch = channels[c];
      const T = ch.times, V = ch.values;
      const dst = w === 4 ? OR : ch.path === 'translation' ? OT : OS;
      const at = bone * w;
      const k = findKey(T, t, cursors[c]);
      cursors[c] = k;
      const a = k * stride + vo;
      if (kind === STEP || k === n - 1 || t <= T[0]) {
        // a held value: STEP, before the first key, at or after the last key
        for (let i = 0; i < w; i++) dst[at + i] = V[a + i];
      } else {
        const t0 = T[k], t1 = T[k + 1], td = t1 - t0;
        const u = (t - t0) / td;
        const b = a + stride;
        if (kind === LINEAR) {
          if (w === 4) {
            slerpInto(dst, at, V[a], V[a + 1], V[a + 2], V[a + 3], V[b], V[b + 1], V[b + 2], V[b + 3], u);
            continue;
          }
          for (let i = 0; i < w; i++) dst[at + i] = V[a + i] + (V[b + i] - V[a + i]) * u;
        } else {
          // glTF Appendix C: p(u) = (2u^3 - 3u^2 + 1) v_k + td (u^3 - 2u^2 + u) b_k + (-2u^3 + 3u^2) v_k+1 + td (u^3 - u^2) a_k+1,
          // b_k the out-tangent of key k (after its value), a_k+1 the in-tangent of key k+1 (before its value)
          const u2 = u * u, u3 = u2 * u;
          const h00 = 2 * u3 - 3 * u2 + 1, h10 = (u3 - 2 * u2 + u) * td, h01 = -2 * u3 + 3 * u2, h11 = (u3 - u2) * td;
          for (let i = 0; i < w; i++) dst[at + i] = h00 * V[a + i] + h10 * V[a + w + i] + h01 * V[b + i] + h11 * V[b - w + i];
        }
      }
      if (w === 4) normalizeAt(dst, at);
    }
  }
}

/** Normalises the quaternion at q[o..o+3]; a zero one becomes the identity. */
function normalizeAt(q: Float64Array, o: number): void {
  const x = q[o], y = q[o + 1], z = q[o + 2], w = q[o + 3];
  const l = Math.sqrt(x * x + y * y + z * z + w * w);
  if (!(l > 0)) { q[o] = 0; q[o + 1] = 0; q[o + 2] = 0; q[o + 3] = 1; return; }
  const s = 1 / l;
  q[o] = x * s; q[o + 1] = y * s; q[o + 2] = z * s; q[o + 3] = w * s;
}

/**
 * out[o..o+3] = slerp(a, b, u) along the shorter arc, normalised. Written as
 * three.js's Quaternion.slerpFlat (atan2 of sin and cos, nlerp where the
 * angle is below float precision), so both routes agree to rounding.
 */
function slerpInto(out: Float64Array, o: number, ax: number, ay: number, az: number, aw: number, bx: number, by: number, bz: number, bw: number, u: number): void {
  let cos = ax * bx + ay * by + az * bz + aw * bw;
  if (cos < 0) { cos = -cos; bx = -bx; by = -by; bz = -bz; bw = -bw; }
  let s0 = 1 - u, s1 = u;
  const sqrSin = 1 - cos * cos;
  if (sqrSin > Number.EPSILON) {
    const sin = Math.sqrt(sqrSin), len = Math.atan2(sin, cos);
    s0 = Math.sin(s0 * len) / sin; s1 = Math.sin(s1 * len) / sin;
  }
  out[o] = s0 * ax + s1 * bx; out[o + 1] = s0 * ay + s1 * by;
  out[o + 2] = s0 * az + s1 * bz; out[o + 3] = s0 * aw + s1 * bw;
  normalizeAt(out, o);
}

/**
 * Cross-fade of two local poses: output = a at weight 0, b at weight 1.
 * Translations and scales are lerped; rotations are slerped (or nlerped, the
 * cheaper normalised lerp, with `rotation: 'nlerp'`) along the shorter arc.
 * `output` may be `a` or `b` itself (each bone is read before it is written);
 * no other overlap is allowed.
 */
export class BlendJob {
  a: LocalPose | null = null;
  b: LocalPose | null = null;
  /** 0 = a, 1 = b; validate() requires 0..1. */
  weight = 0;
  /** How rotations are blended. */
  rotation: 'slerp' | 'nlerp' = 'slerp';
  output: LocalPose | null = null;

  /**
   * Throws ElasticFFDError naming the field at fault: a pose missing, arrays
   * of different lengths or not 3/4/3 per bone, weight outside 0..1 or not
   * finite, an unknown rotation mode, output arrays partly overlapping an input.
   */
  validate(): void {
    const W = 'BlendJob';
    const { a, b, output } = this;
    if (!a) throw new ElasticFFDError(`${W}.a`, 'expected a LocalPose, got null');
    if (!b) throw new ElasticFFDError(`${W}.b`, 'expected a LocalPose, got null');
    if (!output) throw new ElasticFFDError(`${W}.output`, 'expected a LocalPose, got null');
    const bones = a.translations.length / 3;
    if (!Number.isInteger(bones)) throw new ElasticFFDError(`${W}.a.translations`, `expected 3 values per bone, got a length of ${a.translations.length}`);
    const per: [keyof LocalPose, number][] = [['translations', 3], ['rotations', 4], ['scales', 3]];
    for (const [name, pose] of [['a', a], ['b', b], ['output', output]] as const) {
      for (const [f, k] of per) {
        const arr = pose[f];
        if (!(arr instanceof Float64Array) || arr.length !== k * bones) throw new ElasticFFDError(`${W}.${name}.${f}`, `expected a Float64Array of ${k * bones} values (${k} per bone for ${bones} bones), got ${arr instanceof Float64Array ? `a length of ${arr.length}` : String(arr)}`);
      }
    }
    for (const [f] of per) {
      for (const [name, src] of [['a', a], ['b', b]] as const) {
        const o = output[f], s = src[f];
        if (o !== s && o.buffer === s.buffer && o.byteOffset < s.byteOffset + s.byteLength && s.byteOffset < o.byteOffset + o.byteLength) {
          throw new ElasticFFDError(`${W}.output.${f}`, `overlaps ${name}.${f} without being the same array`);
        }
      }
    }
    if (!(this.weight >= 0 && this.weight <= 1)) throw new ElasticFFDError(`${W}.weight`, `expected a number in 0..1, got ${this.weight}`);
    if (this.rotation !== 'slerp' && this.rotation !== 'nlerp') throw new ElasticFFDError(`${W}.rotation`, `expected 'slerp' or 'nlerp', got ${String(this.rotation)}`);
  }

  /** Blends a and b into output. Allocates nothing; trusts validate() for the lengths. */
  run(): void {
    const { a, b, output } = this;
    if (!a || !b || !output) throw new ElasticFFDError('BlendJob', 'a, b and output must be set (call validate() first)');
    const u = this.weight;
    if (!(u >= 0 && u <= 1)) throw new ElasticFFDError('BlendJob.weight', `expected a number in 0..1, got ${u}`);
    const v = 1 - u;
    const AT = a.translations, BT = b.translations, OT = output.translations;
    const AS = a.scales, BS = b.scales, OS = output.scales;
    for (let i = 0; i < OT.length; i++) { const x = AT[i], y = BT[i]; OT[i] = v * x + u * y; }
    for (let i = 0; i < OS.length; i++) { const x = AS[i], y = BS[i]; OS[i] = v * x + u * y; }
    const AR = a.rotations, BR = b.rotations, OR = output.rotations;
    const slerp = this.rotation === 'slerp';
    for (let o = 0; o < OR.length; o += 4) {
      const ax = AR[o], ay = AR[o + 1], az = AR[o + 2], aw = AR[o + 3];
      let bx = BR[o], by = BR[o + 1], bz = BR[o + 2], bw = BR[o + 3];
      if (slerp) { slerpInto(OR, o, ax, ay, az, aw, bx, by, bz, bw, u); continue; }
      if (ax * bx + ay * by + az * bz + aw * bw < 0) { bx = -bx; by = -by; bz = -bz; bw = -bw; }
      OR[o] = v * ax + u * bx; OR[o + 1] = v * ay + u * by; OR[o + 2] = v * az + u * bz; OR[o + 3] = v * aw + u * bw;
      normalizeAt(OR, o);
    }
  }
}
