/**
 * The built-in character's own animations, made in code: `idle` (breathing,
 * a weight shift, a slight arm sway), `walk` (a walk cycle in place) and
 * `wave` (the right hand raised, three waves, lowered again).
 *
 * Design note
 * - Each bone's motion is written as rotations about axes of the character's
 *   rest frame at the bone's joint (x = its left, y = up, z = forward), applied
 *   on top of the rest pose: local(t) = Wp^-1 * D(t) * Wp * rest * E(t), with
 *   Wp the parent's rest world rotation, D a rotation about rest-frame axes
 *   and E one about the bone's own axes (the wave twists the upper arm about
 *   its length so that the elbow's hinge bends the forearm upward). So the
 *   clips follow the skeleton's rest pose for any `armAngle`, and the rest
 *   pose and mesh are those of the model without clips.
 * - The motion curves are periodic in the clip's duration, sampled at 30 keys
 *   per second with LINEAR interpolation (slerp for rotations), and the last
 *   key is a copy of the first: each clip loops without a seam (its pose at
 *   time 0 and at its duration are the same numbers). The wave starts and
 *   ends at the rest pose.
 * - Amplitudes (degrees unless marked): idle: chest and spine breathe 1.2 and
 *   0.6 about x, the hips shift 12 mm sideways and roll 1.5 (legs counter-roll
 *   to stay upright), arms sway 3 about x and lift 1.5; walk (1.0 s a cycle,
 *   two steps): thighs swing +-25 about x, knees bend up to 50 in the swing
 *   phase, arms swing +-18 against the legs, the hips bob 15 mm and yaw +-4;
 *   wave: the right upper arm rises 60 and twists 90, the elbow bends 40..80.
 *   Every joint stays inside BUILTIN_LIMITS (the forearms only bend forward,
 *   6..80 degrees; test/core/builtin/clips.test.ts checks every key).
 */
import type { AnimationClip, ClipChannel } from '../anim/clip.ts';
import * as quat from '../math/quat.ts';
import type { SkeletonDesc } from '../model.ts';

/** Names of the built-in clips, in the order of `CharacterModel.clips`. */
export const BUILTIN_CLIP_NAMES = ['idle', 'walk', 'wave'] as const;
/** Keys per second of the built-in clips. */
export const BUILTIN_CLIP_RATE = 30;

const DEG = Math.PI / 180;
type Axis = 'x' | 'y' | 'z';
/** A rotation about a rest-frame axis (D) or, with `own`, about the bone's own axis (E), radians. */
interface Turn { axis: Axis; angle: number; own?: boolean }
/** One bone's motion at a time t: turns and, for the hips, an offset of its joint in rest-frame metres. */
type Motion = (t: number) => { turns: Turn[]; offset?: [number, number, number] };

function axisVec(a: Axis): Float64Array {
  return Float64Array.of(a === 'x' ? 1 : 0, a === 'y' ? 1 : 0, a === 'z' ? 1 : 0);
}

/** Rest world rotations of every bone (composed from the rest locals). */
function restWorldRotations(sk: SkeletonDesc): Float64Array[] {
  const out: Float64Array[] = [];
  for (let i = 0; i < sk.parents.length; i++) {
    const l = sk.restRotations.subarray(4 * i, 4 * i + 4);
    const p = sk.parents[i];
    out.push(p < 0 ? Float64Array.from(l) : quat.multiply(new Float64Array(4), out[p], l) as Float64Array);
  }
  return out;
}

function makeClip(sk: SkeletonDesc, name: string, duration: number, motions: Record<string, Motion>): AnimationClip {
  const worldQ = restWorldRotations(sk);
  const n = Math.round(duration * BUILTIN_CLIP_RATE);
  const times = new Float32Array(n + 1);
  for (let k = 0; k <= n; k++) times[k] = (k / n) * duration;
  const channels: ClipChannel[] = [];
  const d = new Float64Array(4), e = new Float64Array(4), step = new Float64Array(4), wp = new Float64Array(4), wpInv = new Float64Array(4);
  for (const [bone, motion] of Object.entries(motions)) {
    const b = sk.names.indexOf(bone);
    if (b < 0) continue; // a skeleton without this bone (not the built-in one): nothing to animate
    const p = sk.parents[b];
    if (p < 0) quat.identity(wp); else quat.copy(wp, worldQ[p]);
    quat.conjugate(wpInv, wp);
    const rest = sk.restRotations.subarray(4 * b, 4 * b + 4);
    const rot = new Float32Array(4 * (n + 1));
    let off: Float32Array | null = null;
    for (let k = 0; k <= n; k++) {
      const m = motion(k === n ? 0 : (k / n) * duration); // the last key is the first: a seamless loop
      quat.identity(d); quat.identity(e);
      for (const turn of m.turns) {
        quat.setAxisAngle(step, axisVec(turn.axis), turn.angle);
        if (turn.own) quat.multiply(e, e, step); else quat.multiply(d, step, d);
      }
      // local = Wp^-1 * D * Wp * rest * E
      const q = quat.multiply(new Float64Array(4), wpInv, d);
      quat.multiply(q, q, wp); quat.multiply(q, q, rest); quat.multiply(q, q, e);
      quat.normalize(q, q);
      // keep consecutive keys in one hemisphere (slerp takes the short way anyway; this keeps the data tidy)
      if (k > 0 && q[0] * rot[4 * k - 4] + q[1] * rot[4 * k - 3] + q[2] * rot[4 * k - 2] + q[3] * rot[4 * k - 1] < 0) quat.set(q, -q[0], -q[1], -q[2], -q[3]);
      rot.set(q, 4 * k);
      if (m.offset) {
        off ??= new Float32Array(3 * (n + 1));
        // the offset is in the rest frame; the joint's translation is in the parent's frame
        const v = quat.rotateVec3(new Float64Array(3), wpInv, m.offset);
        for (let i = 0; i < 3; i++) off[3 * k + i] = sk.restTranslations[3 * b + i] + v[i];
      }
    }
    if (rot[0] * rot[4 * n] + rot[1] * rot[4 * n + 1] + rot[2] * rot[4 * n + 2] + rot[3] * rot[4 * n + 3] < 0) {
      for (let i = 0; i < 4; i++) rot[4 * n + i] = rot[i]; // the same rotation as key 0: make it the same numbers
    }
    channels.push({ bone: b, path: 'rotation', interpolation: 'LINEAR', times: times.slice(), values: rot });
    if (off) channels.push({ bone: b, path: 'translation', interpolation: 'LINEAR', times: times.slice(), values: off });
  }
  return { name, duration, channels };
}

const TAU = 2 * Math.PI;

function idle(sk: SkeletonDesc): AnimationClip {
  const D = 4;
  const ph = (t: number, shift = 0) => TAU * t / D + shift;
  const breath = (t: number) => Math.sin(ph(t)); // one breath per loop
  const sway = (t: number) => Math.sin(ph(t, 0.8));
  const roll = (t: number) => 1.5 * DEG * Math.sin(ph(t, 0.3));
  const arm = (side: 1 | -1): Motion => (t) => ({ turns: [
    { axis: 'x', angle: 3 * DEG * Math.sin(ph(t, side > 0 ? 1.2 : 2.0)) },
    { axis: 'z', angle: side * 1.5 * DEG * (0.5 + 0.5 * breath(t)) },
  ] });
  const forearm: Motion = (t) => ({ turns: [{ axis: 'x', angle: (8 + 2 * Math.sin(ph(t, 1.6))) * DEG, own: true }] });
  return makeClip(sk, 'idle', D, {
    hips: (t) => ({ turns: [{ axis: 'z', angle: roll(t) }], offset: [0.012 * Math.sin(ph(t, 0.3)), 0.003 * breath(t), 0] }),
    spine: (t) => ({ turns: [{ axis: 'x', angle: -0.6 * DEG * breath(t) }, { axis: 'z', angle: -0.7 * roll(t) }] }),
    chest: (t) => ({ turns: [{ axis: 'x', angle: -1.2 * DEG * breath(t) }, { axis: 'z', angle: -0.3 * roll(t) }] }),
    neck: (t) => ({ turns: [{ axis: 'x', angle: 0.8 * DEG * breath(t) }] }),
    head: (t) => ({ turns: [{ axis: 'x', angle: 1.5 * DEG * sway(t) }, { axis: 'y', angle: 2 * DEG * Math.sin(ph(t, 2.4)) }] }),
    'upperarm.L': arm(1), 'upperarm.R': arm(-1),
    'forearm.L': forearm, 'forearm.R': forearm,
    'thigh.L': (t) => ({ turns: [{ axis: 'z', angle: -roll(t) }] }),
    'thigh.R': (t) => ({ turns: [{ axis: 'z', angle: -roll(t) }] }),
  });
}

function walk(sk: SkeletonDesc): AnimationClip {
  const D = 1;
  const ph = (t: number) => TAU * t / D;
  // left thigh forward (negative angle about x) while sin > 0; the right leg half a cycle later
  const thigh = (side: 1 | -1): Motion => (t) => ({ turns: [{ axis: 'x', angle: -side * 25 * DEG * Math.sin(ph(t)) }] });
  // the knee bends while the leg swings forward (its thigh angle decreasing)
  const knee = (side: 1 | -1) => (t: number) => { const c = (1 + side * Math.cos(ph(t))) / 2; return 50 * DEG * c * c; };
  const shin = (side: 1 | -1): Motion => (t) => ({ turns: [{ axis: 'x', angle: knee(side)(t) }] });
  const foot = (side: 1 | -1): Motion => (t) => ({ turns: [{ axis: 'x', angle: side * 10 * DEG * Math.sin(ph(t)) - 0.5 * knee(side)(t) }] });
  // arms swing against the legs: the left arm forward with the right leg
  const arm = (side: 1 | -1): Motion => (t) => ({ turns: [{ axis: 'x', angle: side * 18 * DEG * Math.sin(ph(t)) }] });
  const forearm = (side: 1 | -1): Motion => (t) => ({ turns: [{ axis: 'x', angle: (20 - side * 8 * Math.sin(ph(t))) * DEG, own: true }] });
  return makeClip(sk, 'walk', D, {
    hips: (t) => ({ turns: [{ axis: 'y', angle: 4 * DEG * Math.sin(ph(t)) }], offset: [0, -0.0075 + 0.0075 * Math.cos(2 * ph(t)), 0] }),
    chest: (t) => ({ turns: [{ axis: 'y', angle: -6 * DEG * Math.sin(ph(t)) }] }),
    head: (t) => ({ turns: [{ axis: 'y', angle: 2 * DEG * Math.sin(ph(t)) }] }),
    'thigh.L': thigh(1), 'thigh.R': thigh(-1),
    'shin.L': shin(1), 'shin.R': shin(-1),
    'foot.L': foot(1), 'foot.R': foot(-1),
    'upperarm.L': arm(1), 'upperarm.R': arm(-1),
    'forearm.L': forearm(1), 'forearm.R': forearm(-1),
  });
}

function wave(sk: SkeletonDesc): AnimationClip {
  const D = 2;
  // raise over 0.4 s, three waves of 0.4 s, lower over 0.4 s; smoothstep in and out
  const smooth = (x: number) => { const c = Math.min(1, Math.max(0, x)); return c * c * (3 - 2 * c); };
  const up = (t: number) => smooth(t / 0.4) * (1 - smooth((t - 1.6) / 0.4));
  const waving = (t: number) => (t > 0.4 && t < 1.6 ? Math.sin(TAU * (t - 0.4) / 0.4) : 0);
  return makeClip(sk, 'wave', D, {
    // the right arm (on -x) rises sideways: a negative turn about z lifts it; it twists about its length so that
    // the elbow hinge (its local x) bends the forearm upward, in the character's frontal plane
    'upperarm.R': (t) => ({ turns: [{ axis: 'z', angle: -60 * DEG * up(t) }, { axis: 'y', angle: 90 * DEG * up(t), own: true }] }),
    'forearm.R': (t) => ({ turns: [{ axis: 'x', angle: (60 + 20 * waving(t)) * DEG * up(t), own: true }] }),
    'hand.R': (t) => ({ turns: [{ axis: 'x', angle: 10 * DEG * waving(t) * up(t), own: true }] }),
    chest: (t) => ({ turns: [{ axis: 'z', angle: 3 * DEG * up(t) }] }),
    head: (t) => ({ turns: [{ axis: 'z', angle: 4 * DEG * up(t) }, { axis: 'y', angle: -8 * DEG * up(t) }] }),
  });
}

/** The built-in clips (`idle`, `walk`, `wave`) for a skeleton of the built-in character. */
export function createBuiltinClips(skeleton: SkeletonDesc): AnimationClip[] {
  return [idle(skeleton), walk(skeleton), wave(skeleton)];
}
