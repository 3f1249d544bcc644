/**
 * Animation clips from a loaded scene graph: the part of glTF animation
 * loading that does not depend on who parsed the file (the Node reader and
 * the three.js loader path both describe their animations as
 * `SceneAnimation`s and `buildCharacterModel` calls `buildClips`).
 *
 * Design note (why it is done this way):
 * - A channel on a joint becomes a channel on that joint's bone, its keys
 *   copied unchanged when nothing is folded between the joint and its parent
 *   bone (the usual case: CesiumMan, RobotExpressive, RiggedFigure), so a
 *   clip's keys are the file's keys.
 * - The model builder folds non-joint nodes into the bones below them:
 *   local_b = P_b * L_b, where L_b is the joint node's own TRS and P_b the
 *   fixed product of the non-joint nodes between b and its parent bone
 *   (inverse(rootMatrix) * the nodes above, for a root bone). When P_b is a
 *   rigid motion with a uniform scale s (translation p, rotation r), P_b * T R S
 *   = T(p + s r t) * (r R) * (s S): every path of the fold depends only on the
 *   same path of the joint, and the maps are affine in the key values (linear
 *   in the CUBICSPLINE tangents), so they commute with STEP, LINEAR (slerp is
 *   invariant under a left multiplication by a unit quaternion) and the
 *   Hermite spline. Each key and tangent is mapped once here; the clip plays
 *   exactly what the file plays. A fold with a non-uniform scale (shear) is
 *   not a TRS: that bone's channels are dropped and reported.
 * - A channel on a non-joint node above joints changes P_b of the bones
 *   below it. When its keys are all the same value (BrainStem animates the
 *   node above its root joint with T, R and S keys that all equal its rest
 *   transform), P_b is again a fixed matrix for the clip and the fold above
 *   stays exact; when that matrix differs from the rest fold, the bones below
 *   get every path (constant single-key channels for the paths the file does
 *   not animate; test/three/animation-synthetic.test.ts covers it). A
 *   non-joint node whose values change cannot be folded without resampling
 *   two animations into one: its channels are dropped and reported, as are
 *   channels on nodes that are not above any joint (a rigid mesh under a
 *   bone, a camera) and morph-target `weights` channels (morph targets are
 *   not deformed).
 * - Clip names are kept; unnamed clips are `clip<i>` (i = the index of the
 *   animation in the file), duplicates get a `_<k>` suffix. The duration is
 *   the last key time of every channel of the source animation, dropped ones
 *   included, as three.js's AnimationClip computes it, so that looping wraps
 *   at the same time on both routes.
 */
import { type AnimationClip, type ChannelPath, type ClipChannel, type Interpolation, keyStride, pathWidth, validateClip } from '../anim/clip.ts';
import { ElasticFFDError } from '../errors.ts';
import { mat4 } from '../math/index.ts';

/** One animation channel of the source, as read. */
export interface SceneChannel {
  /** Target node: index into SceneDesc.nodes. */
  node: number;
  path: ChannelPath | 'weights';
  interpolation: Interpolation;
  /** Key times, seconds. */
  times: Float32Array;
  /** Key values, glTF layout (CUBICSPLINE: in-tangent, value, out-tangent per key). Decoded floats. */
  values: Float32Array;
  /** For messages, e.g. `animations[0] 'Walk'.channels[3]`. */
  where: string;
}

export interface SceneAnimation {
  /** The file's name; '' when unnamed. */
  name: string;
  /** Index of the animation in the source (names an unnamed clip `clip<index>`). */
  index: number;
  channels: SceneChannel[];
  where: string;
}

/** What buildClips needs of the model builder's result. */
export interface ClipBuildInput {
  /** Per scene node: parent index, -1 for a root. */
  parents: readonly number[];
  /** Per scene node: rest world matrix, 16. */
  worlds: readonly Float64Array[];
  /** Per scene node: its bone index, or -1 for a non-joint node. */
  boneOfNode: Int32Array;
  /** Per bone: its scene node. */
  boneNodes: readonly number[];
  /** Per bone: parent bone, -1 for a root. */
  boneParents: Int32Array;
  /** The skeleton's rootMatrix (the rest world of the first root bone's parent node). */
  rootMatrix: Float64Array;
  /** Node label for messages (`nodes[2] 'Hips'`). */
  label: (node: number) => string;
}

/** Relative tolerance for "this fold is the identity" / "these keys are one value". */
const SAME = 1e-7;

function sameMat(a: ArrayLike<number>, b: ArrayLike<number>, tol = SAME): boolean {
  let mag = 1;
  for (let i = 0; i < 16; i++) mag = Math.max(mag, Math.abs(a[i]), Math.abs(b[i]));
  for (let i = 0; i < 16; i++) if (Math.abs(a[i] - b[i]) > tol * mag) return false;
  return true;
}
const IDENTITY = mat4.create();

/** A fold as a TRS with uniform scale, or null when it has a non-uniform scale or a shear. */
interface Fold { t: Float64Array; r: Float64Array; s: number; identity: boolean }
function foldOf(m: Float64Array): Fold | null {
  const t = new Float64Array(3), r = new Float64Array(4), s = new Float64Array(3);
  mat4.decompose(t, r, s, m);
  const back = mat4.fromRotationTranslationScale(mat4.create(), r, t, s);
  if (!sameMat(back, m, 1e-6)) return null;
  const us = (s[0] + s[1] + s[2]) / 3;
  if (Math.abs(s[0] - us) > 1e-6 * us || Math.abs(s[1] - us) > 1e-6 * us || Math.abs(s[2] - us) > 1e-6 * us) return null;
  return { t, r, s: us, identity: sameMat(m, IDENTITY) };
}

/** Maps a key value (or, with `tangent`, a tangent) of `path` through fold f, in place at v[o..]. */
function foldValue(v: Float32Array, o: number, path: ChannelPath, f: Fold, tangent: boolean): void {
  if (path === 'rotation') {
    // r * q (a linear map of R^4: applies to tangents as to values)
    const ax = f.r[0], ay = f.r[1], az = f.r[2], aw = f.r[3];
    const bx = v[o], by = v[o + 1], bz = v[o + 2], bw = v[o + 3];
    v[o] = aw * bx + ax * bw + ay * bz - az * by;
    v[o + 1] = aw * by - ax * bz + ay * bw + az * bx;
    v[o + 2] = aw * bz + ax * by - ay * bx + az * bw;
    v[o + 3] = aw * bw - ax * bx - ay * by - az * bz;
  } else if (path === 'scale') {
    v[o] *= f.s; v[o + 1] *= f.s; v[o + 2] *= f.s;
  } else {
    // p + s r t (tangents: s r t)
    const qx = f.r[0], qy = f.r[1], qz = f.r[2], qw = f.r[3];
    const x = v[o], y = v[o + 1], z = v[o + 2];
    const tx = 2 * (qy * z - qz * y), ty = 2 * (qz * x - qx * z), tz = 2 * (qx * y - qy * x);
    const rx = x + qw * tx + (qy * tz - qz * ty), ry = y + qw * ty + (qz * tx - qx * tz), rz = z + qw * tz + (qx * ty - qy * tx);
    v[o] = f.s * rx + (tangent ? 0 : f.t[0]);
    v[o + 1] = f.s * ry + (tangent ? 0 : f.t[1]);
    v[o + 2] = f.s * rz + (tangent ? 0 : f.t[2]);
  }
}

/** True when every key has the same value (and, for CUBICSPLINE, zero tangents). */
function isConstant(ch: SceneChannel, width: number): boolean {
  const stride = ch.interpolation === 'CUBICSPLINE' ? 3 * width : width;
  const vo = ch.interpolation === 'CUBICSPLINE' ? width : 0;
  const n = ch.times.length, V = ch.values;
  for (let k = 0; k < n; k++) {
    for (let i = 0; i < width; i++) {
      const a = V[vo + i], b = V[k * stride + vo + i];
      if (Math.abs(a - b) > SAME * Math.max(1, Math.abs(a))) return false;
      if (vo && (Math.abs(V[k * stride + i]) > SAME || Math.abs(V[k * stride + 2 * width + i]) > SAME)) return false;
    }
  }
  return true;
}

/** Throws naming the channel unless its key times are finite, >= 0 and strictly increasing (glTF 2.0, 3.11) and its values finite. */
function checkTimes(ch: SceneChannel): void {
  const T = ch.times;
  if (T.length === 0) throw new ElasticFFDError(`${ch.where}: sampler input`, 'expected at least one key time');
  for (let k = 0; k < T.length; k++) {
    if (!Number.isFinite(T[k]) || T[k] < 0) throw new ElasticFFDError(`${ch.where}: sampler input[${k}]`, `expected a finite time in seconds >= 0, got ${T[k]}`);
    if (k > 0 && !(T[k] > T[k - 1])) throw new ElasticFFDError(`${ch.where}: sampler input[${k}]`, `expected strictly increasing key times, got ${T[k]} after ${T[k - 1]}`);
  }
  for (let i = 0; i < ch.values.length; i++) {
    if (!Number.isFinite(ch.values[i])) throw new ElasticFFDError(`${ch.where}: sampler output[${i}]`, `expected a finite number, got ${ch.values[i]}`);
  }
}

function localOf(input: ClipBuildInput, n: number): Float64Array {
  const p = input.parents[n];
  if (p < 0) return Float64Array.from(input.worlds[n]);
  const inv = mat4.create();
  if (!mat4.invert(inv, input.worlds[p])) throw new ElasticFFDError(input.label(p), 'its world matrix is singular');
  return mat4.multiply(mat4.create(), inv, input.worlds[n]) as Float64Array;
}

/**
 * Converts the scene's animations into clips on the model's bones (see the
 * design note). Everything not used goes into `warnings` (one line per clip
 * and reason). Throws ElasticFFDError naming the channel for malformed key
 * data (times not increasing, a values count that does not match).
 */
export function buildClips(animations: readonly SceneAnimation[], input: ClipBuildInput, warnings: string[]): AnimationClip[] {
  const { parents, boneOfNode, boneNodes, boneParents } = input;
  const nodeCount = parents.length, boneCount = boneNodes.length;
  // nodes above at least one joint: their motion moves bones
  const aboveJoint = new Uint8Array(nodeCount);
  for (const bn of boneNodes) for (let a = parents[bn]; a >= 0; a = parents[a]) aboveJoint[a] = 1;
  const locals: (Float64Array | null)[] = new Array(nodeCount).fill(null);
  const local = (n: number) => (locals[n] ??= localOf(input, n));
  const rootInv = mat4.create();
  if (!mat4.invert(rootInv, input.rootMatrix)) throw new ElasticFFDError(input.label(boneNodes[0]), 'the transform above the skeleton is singular');

  /** The fold P_b of every bone, with the given non-joint node locals replaced. */
  const folds = (override: Map<number, Float64Array>): Float64Array[] => {
    const world: (Float64Array | null)[] = new Array(nodeCount).fill(null);
    const W = (n: number): Float64Array => {
      const hit = world[n];
      if (hit) return hit;
      const l = override.get(n) ?? local(n);
      const p = parents[n];
      const w = p < 0 ? Float64Array.from(l) : mat4.multiply(mat4.create(), W(p), l) as Float64Array;
      world[n] = w;
      return w;
    };
    const out: Float64Array[] = [];
    for (let b = 0; b < boneCount; b++) {
      const pn = parents[boneNodes[b]];
      const above = pn >= 0 ? W(pn) : mat4.create();
      const pb = boneParents[b];
      let inv: Float64Array;
      if (pb < 0) inv = rootInv as Float64Array;
      else {
        inv = mat4.create();
        mat4.invert(inv, W(boneNodes[pb]));
      }
      out.push(mat4.multiply(mat4.create(), inv, above) as Float64Array);
    }
    return out;
  };
  const restFolds = folds(new Map());

  const clips: AnimationClip[] = [];
  /** reason -> the clips and nodes it concerns (one warning line per reason). */
  const notes = new Map<string, { clips: string[]; items: Set<string> }>();
  const taken = new Set<string>();
  for (const anim of animations) {
    const base = anim.name.trim() !== '' ? anim.name : `clip${anim.index}`;
    let name = base;
    for (let k = 2; taken.has(name); k++) name = `${base}_${k}`;
    if (name !== base) warnings.push(`${anim.where}: duplicate animation name, renamed '${name}'`);
    taken.add(name);
    const clipLabel = `${anim.where} (clip '${name}')`;
    let duration = 0;
    // per bone, per path: the source channel
    const onBone = new Map<number, SceneChannel>();
    const override = new Map<number, Float64Array>();
    const morph = new Set<string>(), notAbove = new Set<string>(), moving = new Set<string>(), folded = new Set<string>();
    const nodeTRS = new Map<number, { t: Float64Array; r: Float64Array; s: Float64Array }>();
    for (const ch of anim.channels) {
      checkTimes(ch);
      if (ch.times.length) duration = Math.max(duration, ch.times[ch.times.length - 1]);
      if (ch.path === 'weights') { morph.add(input.label(ch.node)); continue; }
      const b = boneOfNode[ch.node];
      if (b >= 0) {
        const key = b * 3 + ['translation', 'rotation', 'scale'].indexOf(ch.path);
        if (onBone.has(key)) throw new ElasticFFDError(ch.where, `node ${input.label(ch.node)} ${ch.path} is animated by two channels of the same animation (glTF allows one)`);
        onBone.set(key, ch);
        continue;
      }
      if (!aboveJoint[ch.node]) { notAbove.add(`${input.label(ch.node)} ${ch.path}`); continue; }
      const w = pathWidth(ch.path);
      if (ch.times.length === 0 || ch.values.length < (ch.interpolation === 'CUBICSPLINE' ? 3 : 1) * w) {
        throw new ElasticFFDError(ch.where, `expected at least one key of ${w} values`);
      }
      if (!isConstant(ch, w)) { moving.add(`${input.label(ch.node)} ${ch.path}`); continue; }
      let trs = nodeTRS.get(ch.node);
      if (!trs) {
        trs = { t: new Float64Array(3), r: new Float64Array(4), s: new Float64Array(3) };
        mat4.decompose(trs.t, trs.r, trs.s, local(ch.node));
        nodeTRS.set(ch.node, trs);
      }
      const vo = ch.interpolation === 'CUBICSPLINE' ? w : 0;
      const dst = ch.path === 'translation' ? trs.t : ch.path === 'rotation' ? trs.r : trs.s;
      for (let i = 0; i < w; i++) dst[i] = ch.values[vo + i];
      folded.add(`${input.label(ch.node)} ${ch.path}`);
    }
    for (const [n, trs] of nodeTRS) override.set(n, mat4.fromRotationTranslationScale(mat4.create(), trs.r, trs.t, trs.s) as Float64Array);
    const clipFolds = override.size ? folds(override) : restFolds;

    const channels: ClipChannel[] = [];
    const sheared: string[] = [];
    for (let b = 0; b < boneCount; b++) {
      const srcs = [0, 1, 2].map((p) => onBone.get(b * 3 + p));
      const changed = clipFolds !== restFolds && !sameMat(clipFolds[b], restFolds[b]);
      if (!changed && !srcs.some((s) => s)) continue;
      const f = foldOf(clipFolds[b]);
      if (!f) { sheared.push(input.label(boneNodes[b])); continue; }
      let restTRS: { t: Float64Array; r: Float64Array; s: Float64Array } | null = null;
      (['translation', 'rotation', 'scale'] as const).forEach((path, p) => {
        const src = srcs[p];
        const w = pathWidth(path);
        if (src) {
          const ch: ClipChannel = { bone: b, path, interpolation: src.interpolation, times: Float32Array.from(src.times), values: Float32Array.from(src.values) };
          const stride = keyStride(ch);
          if (ch.values.length !== stride * ch.times.length) {
            throw new ElasticFFDError(`${src.where}`, `expected ${stride * ch.times.length} output values (${stride} per key for ${ch.times.length} keys, ${path} ${src.interpolation}), got ${ch.values.length}`);
          }
          if (!f.identity) {
            for (let k = 0; k < ch.times.length; k++) {
              if (src.interpolation === 'CUBICSPLINE') {
                foldValue(ch.values, k * stride, path, f, true);
                foldValue(ch.values, k * stride + w, path, f, false);
                foldValue(ch.values, k * stride + 2 * w, path, f, true);
              } else foldValue(ch.values, k * stride, path, f, false);
            }
          }
          channels.push(ch);
        } else if (changed) {
          // the fold above changed for this clip: this path is a constant of the clip, P_b * (the joint's own rest TRS)
          if (!restTRS) {
            restTRS = { t: new Float64Array(3), r: new Float64Array(4), s: new Float64Array(3) };
            mat4.decompose(restTRS.t, restTRS.r, restTRS.s, local(boneNodes[b]));
          }
          const v = Float32Array.from(path === 'translation' ? restTRS.t : path === 'rotation' ? restTRS.r : restTRS.s);
          foldValue(v, 0, path, f, false);
          channels.push({ bone: b, path, interpolation: 'STEP', times: Float32Array.of(0), values: v });
        }
      });
    }
    const clip: AnimationClip = { name, duration, channels };
    validateClip(clip, boneCount, clipLabel);
    clips.push(clip);
    const note = (reason: string, items: Iterable<string>) => {
      const e = notes.get(reason) ?? { clips: [], items: new Set<string>() };
      e.clips.push(name);
      for (const i of items) e.items.add(i);
      notes.set(reason, e);
    };
    if (morph.size) note('morph-target weights channels not used (morph targets are not deformed)', morph);
    if (notAbove.size) note('channels on nodes that are neither joints nor above a joint not used', notAbove);
    if (moving.size) note('channels with changing values on non-joint nodes above joints not used (folding them into the joints would need resampling)', moving);
    if (folded.size) note('constant channels on non-joint nodes above joints folded exactly into the joints below', folded);
    if (sheared.length) note('joint channels not used: a non-uniform scale folded above the joint makes its animated transform a shear', sheared);
  }
  for (const [reason, e] of notes) warnings.push(`animations: ${reason}, in ${e.clips.length} clip(s) (${e.clips.join(', ')}): ${[...e.items].join(', ')}`);
  return clips;
}
