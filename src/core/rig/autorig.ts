/**
 * Auto-rigging: a `RigDesc` for a model that comes without a rig file, found
 * from its bone names, else from its skeleton's shape.
 *
 * Design note:
 * - Names are split into lower-case tokens (separators, camelCase, digits:
 *   `mixamorig:LeftForeArm` -> left fore arm, `UpperArmL` (three.js's spelling
 *   of `UpperArm.L`) -> upper arm l, `arm_joint_L_3` -> arm joint l 3), and
 *   each bone gets a side (l/left, r/right) and a part (shoulder, upper arm,
 *   forearm, hand, a generic "arm", finger, leg parts, spine, neck, head,
 *   tail). Helper bones (IK, pole, target, twist, roll, end, nub) are "other".
 * - An arm is found by walking up from the hand (the topmost hand-named bone
 *   of that side; among sibling palms, the one whose child continues the
 *   forearm's direction best) through the arm-named bones of the same side.
 *   Without a hand name (CesiumMan, RiggedFigure: `arm_joint_*`) the longest
 *   chain of arm-named bones is used: its last bone is the hand. The hierarchy
 *   decides the order, never the number in a name (CesiumMan's left arm
 *   counts 4, 3, 2 and its right arm none, 2, 3).
 * - With no arm names at all (BrainStem: no names), the skeleton's shape is
 *   used: two child chains of one bone that mirror each other across that
 *   bone's x (glTF: +Y up, the character faces +Z, its left is +X), level by
 *   level, for at least two joints. The highest such pair is the arms, the
 *   lowest pair that goes down the legs.
 * - A limb's chain starts with up to `spineBones` bones above the arm (never
 *   the skeleton's root) so that the body can lean, then shoulder, upper arm,
 *   forearm, hand; `elastic` is the forearm (the bone whose child is the
 *   hand), the effector is the hand. Models without arms fall back to their
 *   longest bone chain as one limb, when it has a bone with a length.
 */
import type { CharacterModel, SkeletonDesc } from '../model.ts';
import { mat4 } from '../math/index.ts';
import { LATTICE_RIG_DEFAULTS } from './types.ts';
import type { LatticeRigDesc, LimbRigDesc, RigDesc, SelectionDesc } from './types.ts';

export interface AutoRigOptions {
  arms: boolean;
  legs: boolean;
  neck: boolean;
  tail: boolean;
  /** Bones above the shoulder put at the start of each arm chain (the skeleton's root never is). */
  spineBones: number;
  /** Lattice settings for each elastic bone (default: `LATTICE_RIG_DEFAULTS`). */
  lattice: Omit<LatticeRigDesc, 'bone'>;
}

export const AUTORIG_DEFAULTS: Readonly<AutoRigOptions> = Object.freeze({
  arms: true,
  legs: false,
  neck: false,
  tail: false,
  spineBones: 2,
  lattice: LATTICE_RIG_DEFAULTS,
});

export type BoneSide = 'L' | 'R' | null;
export type BonePart =
  | 'shoulder' | 'upperarm' | 'forearm' | 'hand' | 'arm' | 'finger'
  | 'hips' | 'spine' | 'neck' | 'head'
  | 'upperleg' | 'lowerleg' | 'leg' | 'foot' | 'toe' | 'tail' | 'other';

/** Lower-case tokens of a bone name (see the design note). */
export function tokenizeBoneName(name: string): string[] {
  const s = name
    .replace(/^mixamorig\d*[:_]?/i, '')
    .replace(/([a-z])([A-Z])/g, '$1 $2')
    .replace(/([A-Z]+)([A-Z][a-z])/g, '$1 $2')
    .replace(/([A-Za-z])(\d)/g, '$1 $2')
    .replace(/(\d)([A-Za-z])/g, '$1 $2');
  return s.split(/[^A-Za-z0-9]+/).filter(Boolean).map((t) => t.toLowerCase());
}

const HELPER = new Set(['ik', 'pole', 'target', 'ctrl', 'control', 'helper', 'mch', 'twist', 'roll', 'end', 'nub', 'tip', 'null', 'socket', 'weapon', 'prop', 'fk', 'goal']);
const FINGER = new Set(['thumb', 'index', 'middle', 'ring', 'pinky', 'pinkie', 'little', 'finger', 'fingers', 'digit']);

/** Side and part of a bone from its name alone. */
export function classifyBoneName(name: string): { side: BoneSide; part: BonePart } {
  const t = tokenizeBoneName(name);
  const has = (...w: string[]) => t.some((x) => w.includes(x));
  const pair = (a: string[], b: string[]) => t.some((x, i) => a.includes(x) && b.includes(t[i + 1] ?? ''));
  const left = has('l', 'left', 'lf', 'lft');
  const right = has('r', 'right', 'rt', 'rgt');
  const side: BoneSide = left && !right ? 'L' : right && !left ? 'R' : null;
  let part: BonePart = 'other';
  if (t.some((x) => HELPER.has(x))) part = 'other';
  else if (t.some((x) => FINGER.has(x))) part = 'finger';
  else if (has('hand', 'palm', 'wrist')) part = 'hand';
  else if (has('forearm', 'lowerarm', 'lowarm', 'elbow', 'radius', 'ulna') || pair(['fore', 'lower', 'low'], ['arm'])) part = 'forearm';
  else if (has('upperarm', 'uparm', 'humerus', 'shldr') || pair(['upper', 'up'], ['arm'])) part = 'upperarm';
  else if (has('shoulder', 'clavicle', 'clav', 'collar', 'collarbone', 'scapula')) part = 'shoulder';
  else if (has('toe', 'toes', 'toebase', 'ball')) part = 'toe';
  else if (has('foot', 'feet', 'ankle', 'heel')) part = 'foot';
  else if (has('thigh', 'upperleg', 'upleg', 'femur') || pair(['upper', 'up'], ['leg']) || (side && has('hip'))) part = 'upperleg';
  else if (has('shin', 'calf', 'knee', 'lowerleg', 'crus') || pair(['lower', 'low'], ['leg'])) part = 'lowerleg';
  else if (has('tail')) part = 'tail';
  else if (has('neck')) part = 'neck';
  else if (has('head', 'skull')) part = 'head';
  else if (has('arm', 'arms')) part = 'arm';
  else if (has('leg', 'legs')) part = 'leg';
  else if (has('hips', 'hip', 'pelvis')) part = 'hips';
  else if (has('spine', 'chest', 'torso', 'abdomen', 'body', 'back', 'waist', 'belly', 'stomach', 'upperchest', 'ribs')) part = 'spine';
  return { side, part };
}

/** Rest joint positions in world space (rootMatrix applied), 3 per bone. */
export function restJointPositions(skeleton: SkeletonDesc): Float64Array {
  const n = skeleton.parents.length;
  const world = new Float64Array(n * 16);
  const local = mat4.create();
  const root = skeleton.rootMatrix ?? mat4.create();
  const out = new Float64Array(n * 3);
  for (let b = 0; b < n; b++) {
    mat4.fromRotationTranslationScale(local,
      skeleton.restRotations.subarray(b * 4, b * 4 + 4),
      skeleton.restTranslations.subarray(b * 3, b * 3 + 3),
      skeleton.restScales.subarray(b * 3, b * 3 + 3));
    const p = skeleton.parents[b];
    const w = world.subarray(b * 16, b * 16 + 16);
    mat4.multiply(w, p >= 0 ? world.subarray(p * 16, p * 16 + 16) : root, local);
    out[b * 3] = w[12]; out[b * 3 + 1] = w[13]; out[b * 3 + 2] = w[14];
  }
  return out;
}

const ARMISH: readonly BonePart[] = ['shoulder', 'upperarm', 'forearm', 'hand', 'arm'];
const LEGISH: readonly BonePart[] = ['upperleg', 'lowerleg', 'leg'];

interface Limb {
  name: string;
  chain: number[];
  elastic: number[];
  line: string;
}

export function autoRig(model: CharacterModel, options: Partial<AutoRigOptions> = {}): { rig: RigDesc; found: string[] } {
  const o: AutoRigOptions = { ...AUTORIG_DEFAULTS, ...options };
  const sk = model.skeleton;
  const names = sk.names;
  const n = names.length;
  const parents = sk.parents;
  const children: number[][] = Array.from({ length: n }, () => []);
  for (let b = 0; b < n; b++) if (parents[b] >= 0) children[parents[b]].push(b);
  const P = restJointPositions(sk);
  const pos = (b: number): [number, number, number] => [P[b * 3], P[b * 3 + 1], P[b * 3 + 2]];
  const info = names.map((nm) => classifyBoneName(nm));
  let scale = 0;
  for (let a = 0; a < n; a++) for (let k = 0; k < 3; k++) scale = Math.max(scale, Math.abs(P[a * 3 + k] - P[k]));
  scale = scale || 1;
  const tail = (b: number): [number, number, number] | null => {
    if (!sk.tails || !Number.isFinite(sk.tails[b * 3])) return null;
    // tail is in the bone's local space; only its world direction/length matter here
    const w = boneWorld(sk, b);
    const t = [sk.tails[b * 3], sk.tails[b * 3 + 1], sk.tails[b * 3 + 2]];
    return [w[0] * t[0] + w[4] * t[1] + w[8] * t[2] + w[12], w[1] * t[0] + w[5] * t[1] + w[9] * t[2] + w[13], w[2] * t[0] + w[6] * t[1] + w[10] * t[2] + w[14]];
  };
  const sub = (a: number[], b: number[]) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
  const len = (v: number[]) => Math.hypot(v[0], v[1], v[2]);
  const cos = (a: number[], b: number[]) => {
    const l = len(a) * len(b);
    return l > 0 ? (a[0] * b[0] + a[1] * b[1] + a[2] * b[2]) / l : 0;
  };
  const boneLength = (b: number, next?: number): number => {
    if (next !== undefined) return len(sub(pos(next), pos(b)));
    if (children[b].length) return Math.max(...children[b].map((c) => len(sub(pos(c), pos(b)))));
    const t = tail(b);
    return t ? len(sub(t, pos(b))) : 0;
  };
  /** The candidate whose own direction (to its main child, or tail) best continues `from -> candidate`. */
  const bestContinuation = (cands: number[], from: number): number => {
    let best = cands[0], bestScore = -Infinity;
    for (const c of cands) {
      const d = sub(pos(c), pos(from));
      const next = children[c].length ? pos(children[c][0]) : tail(c);
      const score = next ? cos(d, sub(next, pos(c))) : -1;
      if (score > bestScore + 1e-9) { bestScore = score; best = c; }
    }
    return best;
  };
  const isAncestor = (a: number, b: number) => { for (let p = parents[b]; p >= 0; p = parents[p]) if (p === a) return true; return false; };
  const longestPath = (top: number, ok: (b: number) => boolean): number[] => {
    let best: number[] = [top];
    for (const c of children[top]) {
      if (!ok(c)) continue;
      const p = [top, ...longestPath(c, ok)];
      if (p.length > best.length) best = p;
    }
    return best;
  };
  const spinePrefix = (top: number, avoid: (b: number) => boolean): number[] => {
    const out: number[] = [];
    for (let b = parents[top]; b >= 0 && out.length < o.spineBones; b = parents[b]) {
      if (parents[b] < 0 || avoid(b)) break;
      out.unshift(b);
    }
    return out;
  };
  const fmt = (chain: number[]) => chain.map((b) => names[b]).join(' > ');

  const limbs: Limb[] = [];
  const found: string[] = [];

  // ---- arms by name --------------------------------------------------------------------------
  const armByName = (s: 'L' | 'R'): Limb | null => {
    const armish = (b: number) => info[b].side === s && ARMISH.includes(info[b].part);
    const avoid = (b: number) => armish(b) || info[b].part === 'finger' || LEGISH.includes(info[b].part);
    let hands = names.map((_, b) => b).filter((b) => info[b].side === s && info[b].part === 'hand');
    hands = hands.filter((h) => !hands.some((x) => x !== h && isAncestor(x, h)));
    hands = hands.filter((h) => parents[h] >= 0 && (armish(parents[h]) || info[parents[h]].part === 'other' && info[parents[h]].side === s));
    let arm: number[];
    let how: string;
    let hasHand: boolean;
    if (hands.length) {
      const groups = new Map<number, number[]>();
      for (const h of hands) groups.set(parents[h], [...(groups.get(parents[h]) ?? []), h]);
      // the hand group deepest in the hierarchy wins; among sibling palms, the best continuation of the forearm
      let forearm = -1, depth = -1;
      for (const f of groups.keys()) {
        let d = 0;
        for (let p = f; p >= 0; p = parents[p]) d++;
        if (d > depth) { depth = d; forearm = f; }
      }
      const hand = bestContinuation(groups.get(forearm)!, forearm);
      arm = [hand];
      for (let b = forearm; b >= 0 && (b === forearm || armish(b)); b = parents[b]) arm.unshift(b);
      how = 'by name';
      hasHand = true;
    } else {
      const tops = names.map((_, b) => b).filter((b) => armish(b) && !(parents[b] >= 0 && armish(parents[b])));
      let path: number[] = [];
      for (const t of tops) {
        const p = longestPath(t, armish);
        if (p.length > path.length) path = p;
      }
      if (path.length === 0) return null;
      const last = path[path.length - 1];
      if ((path.length <= 2 || info[last].part === 'forearm') && children[last].length) {
        path.push(bestContinuation(children[last], last));
        how = 'by name (the hand is the unnamed bone below the forearm)';
        hasHand = true;
      } else if (path.length >= 3 && info[last].part !== 'forearm') {
        how = 'by name (no hand name: the last arm bone is the hand)';
        hasHand = true;
      } else {
        how = 'by name (no hand bone: the forearm is the effector)';
        hasHand = false;
        if (boneLength(last) <= 1e-6 * scale) return null;
      }
      arm = path;
    }
    const chain = [...spinePrefix(arm[0], avoid), ...arm];
    const elastic = hasHand ? [arm[arm.length - 2]] : [arm[arm.length - 1]];
    return {
      name: `arm.${s}`, chain, elastic,
      line: `arm.${s}: ${how}: ${fmt(chain)}; elastic ${names[elastic[0]]}, effector ${names[chain[chain.length - 1]]}`,
    };
  };

  // ---- mirrored chains from the geometry -------------------------------------------------------
  interface Pair { branch: number; levels: [number, number][]; err: number }
  const mirrorPairs = (): Pair[] => {
    const pairs: Pair[] = [];
    const mirrorErr = (a: number, b: number, mid: number): number => {
      const pa = pos(a), pb = pos(b);
      const sep = Math.abs(pa[0] - pb[0]);
      if (sep < 0.02 * scale) return Infinity;
      const e = Math.abs(pa[0] - mid + (pb[0] - mid)) + Math.abs(pa[1] - pb[1]) + Math.abs(pa[2] - pb[2]);
      return e <= 0.1 * sep + 1e-9 * scale ? e / sep : Infinity;
    };
    for (let B = 0; B < n; B++) {
      const ch = children[B];
      const mid = pos(B)[0];
      for (let i = 0; i < ch.length; i++) for (let j = i + 1; j < ch.length; j++) {
        const e0 = mirrorErr(ch[i], ch[j], mid);
        if (!Number.isFinite(e0)) continue;
        const levels: [number, number][] = [[ch[i], ch[j]]];
        let err = e0;
        for (;;) {
          const [a, b] = levels[levels.length - 1];
          let best: [number, number] | null = null, be = Infinity;
          for (const ca of children[a]) for (const cb of children[b]) {
            const e = mirrorErr(ca, cb, mid);
            if (e < be) { be = e; best = [ca, cb]; }
          }
          if (!best) break;
          levels.push(best);
          err = Math.max(err, be);
        }
        // left (+X) first
        const lv = levels.map(([a, b]) => (pos(a)[0] >= pos(b)[0] ? [a, b] : [b, a]) as [number, number]);
        pairs.push({ branch: B, levels: lv, err });
      }
    }
    return pairs.filter((p) => p.levels.length >= 2);
  };
  const direction = (p: Pair) => sub(pos(p.levels[p.levels.length - 1][0]), pos(p.branch));

  /**
   * Which joints of a mirrored chain are the forearm and the hand. The chain
   * stops at its first branching joint b (fingers, claws): when b's children
   * are short next to the bone leading to b, b is the hand (its children are
   * fingers) and its parent the forearm; when they are long, b is the forearm
   * and its best-continuing child the hand. A chain that does not branch ends
   * with the hand when it has 3 joints or more, with the forearm otherwise.
   */
  const geometryArm = (levels: number[]): { arm: number[]; elastic: number[]; note: string } => {
    const i = levels.findIndex((b) => children[b].length >= 2);
    if (i >= 0) {
      const b = levels[i];
      const arm = levels.slice(0, i + 1);
      const dIn = i > 0 ? len(sub(pos(b), pos(levels[i - 1]))) : 0;
      const dOut = Math.max(...children[b].map((c) => len(sub(pos(c), pos(b)))));
      if (i > 0 && dOut < 0.6 * dIn) return { arm, elastic: [levels[i - 1]], note: '' };
      arm.push(bestContinuation(children[b], b));
      return { arm, elastic: [b], note: '' };
    }
    const arm = [...levels];
    if (arm.length >= 3) return { arm, elastic: [arm[arm.length - 2]], note: '' };
    const last = arm[arm.length - 1];
    if (children[last].length) { arm.push(children[last][0]); return { arm, elastic: [last], note: '' }; }
    return { arm, elastic: [last], note: ' (no hand bone: the forearm is the effector)' };
  };

  if (o.arms) {
    const byName = [armByName('L'), armByName('R')].filter((l): l is Limb => l !== null);
    if (byName.length) {
      limbs.push(...byName);
      for (const l of byName) found.push(l.line);
      for (const s of ['L', 'R']) if (!byName.some((l) => l.name === `arm.${s}`)) found.push(`arm.${s}: not found by name`);
    } else {
      const pairs = mirrorPairs().filter((p) => { const d = direction(p); return d[1] <= 0.7 * len(d); });
      pairs.sort((a, b) => pos(b.branch)[1] - pos(a.branch)[1] || a.err - b.err);
      const legsLike = (p: Pair) => { const d = direction(p); return d[1] < -Math.abs(d[0]); };
      const armPair = pairs.length >= 2 ? pairs[0] : pairs.find((p) => !legsLike(p));
      if (armPair) {
        const prefix = [...spinePrefix(armPair.branch, () => false), armPair.branch].filter((b) => parents[b] >= 0).slice(-Math.max(0, o.spineBones));
        for (const [k, s] of [[0, 'L'], [1, 'R']] as const) {
          const { arm, elastic, note } = geometryArm(armPair.levels.map((lv) => lv[k]));
          const chain = [...prefix, ...arm];
          limbs.push({ name: `arm.${s}`, chain, elastic, line: '' });
          found.push(`arm.${s}: from the geometry (no arm names): ${fmt(chain)}; elastic ${names[elastic[0]]}, effector ${names[chain[chain.length - 1]]}${note}`);
        }
        found.push(`arms: two mirrored chains (${armPair.levels.length} joints each, across x = ${pos(armPair.branch)[0].toFixed(3)}) branch from '${names[armPair.branch]}'`);
      }
    }
  }

  // ---- legs --------------------------------------------------------------------------------
  if (o.legs) {
    const legByName = (s: 'L' | 'R'): Limb | null => {
      const legish = (b: number) => info[b].side === s && LEGISH.includes(info[b].part);
      let feet = names.map((_, b) => b).filter((b) => info[b].side === s && info[b].part === 'foot' && parents[b] >= 0 && legish(parents[b]));
      feet = feet.filter((f) => !feet.some((x) => x !== f && isAncestor(x, f)));
      let leg: number[];
      if (feet.length) {
        leg = [feet[0]];
        for (let b = parents[feet[0]]; b >= 0 && legish(b); b = parents[b]) leg.unshift(b);
      } else {
        const tops = names.map((_, b) => b).filter((b) => legish(b) && !(parents[b] >= 0 && legish(parents[b])));
        leg = [];
        for (const t of tops) { const p = longestPath(t, (b) => legish(b) || info[b].side === s && (info[b].part === 'foot' || info[b].part === 'toe')); if (p.length > leg.length) leg = p; }
        if (leg.length === 0) return null;
        leg = leg.slice(0, 3);
      }
      const elastic = leg.length >= 3 ? [leg[1]] : [leg[leg.length - 1]];
      const chain = leg.length >= 3 ? leg.slice(0, 3) : leg;
      return { name: `leg.${s}`, chain, elastic, line: `leg.${s}: by name: ${fmt(chain)}; elastic ${names[elastic[0]]}, effector ${names[chain[chain.length - 1]]}` };
    };
    const byName = [legByName('L'), legByName('R')].filter((l): l is Limb => l !== null);
    if (byName.length) { limbs.push(...byName); for (const l of byName) found.push(l.line); } else {
      const pairs = mirrorPairs().filter((p) => { const d = direction(p); return d[1] < -Math.abs(d[0]); });
      pairs.sort((a, b) => pos(a.branch)[1] - pos(b.branch)[1] || a.err - b.err);
      const legPair = pairs[0];
      if (legPair) {
        for (const [k, s] of [[0, 'L'], [1, 'R']] as const) {
          const leg = legPair.levels.map((lv) => lv[k]).slice(0, 3);
          const elastic = leg.length >= 3 ? [leg[1]] : [leg[leg.length - 1]];
          limbs.push({ name: `leg.${s}`, chain: leg, elastic, line: '' });
          found.push(`leg.${s}: from the geometry (no leg names): ${fmt(leg)}; elastic ${names[elastic[0]]}, effector ${names[leg[leg.length - 1]]}`);
        }
      } else found.push('legs: none found (no leg names, no mirrored chains going down)');
    }
  }

  // ---- neck --------------------------------------------------------------------------------
  if (o.neck) {
    const isNeck = (b: number) => info[b].part === 'neck';
    const heads = names.map((_, b) => b).filter((b) => info[b].part === 'head' && parents[b] >= 0 && isNeck(parents[b]));
    let chain: number[] = [];
    if (heads.length) {
      chain = [heads[0]];
      for (let b = parents[heads[0]]; b >= 0 && isNeck(b); b = parents[b]) chain.unshift(b);
    } else {
      for (const t of names.map((_, b) => b).filter((b) => isNeck(b) && !(parents[b] >= 0 && isNeck(parents[b])))) {
        const p = longestPath(t, (b) => isNeck(b) || info[b].part === 'head');
        if (p.length > chain.length) chain = p;
      }
    }
    if (chain.length >= 2) {
      const elastic = [chain[chain.length - 2]];
      limbs.push({ name: 'neck', chain, elastic, line: '' });
      found.push(`neck: by name: ${fmt(chain)}; elastic ${names[elastic[0]]}, effector ${names[chain[chain.length - 1]]}`);
    } else found.push('neck: none found by name');
  }

  // ---- tail --------------------------------------------------------------------------------
  if (o.tail) {
    const isTail = (b: number) => info[b].part === 'tail';
    let chain: number[] = [];
    for (const t of names.map((_, b) => b).filter((b) => isTail(b) && !(parents[b] >= 0 && isTail(parents[b])))) {
      const p = longestPath(t, isTail);
      if (p.length > chain.length) chain = p;
    }
    if (chain.length >= 2) {
      const elastic = chain.slice(0, -1);
      limbs.push({ name: 'tail', chain, elastic, line: '' });
      found.push(`tail: by name: ${fmt(chain)}; elastic ${elastic.map((b) => names[b]).join(', ')}, effector ${names[chain[chain.length - 1]]}`);
    } else found.push('tail: none found by name');
  }

  // ---- no arms: the longest chain as one limb -----------------------------------------------------
  if (o.arms && !limbs.some((l) => l.name.startsWith('arm.'))) {
    found.unshift(`no arms found (${n} bones; no arm names, no mirrored side chains)`);
    if (!limbs.length) {
      let path: number[] = [];
      for (let b = 0; b < n; b++) if (parents[b] < 0) { const p = longestPath(b, () => true); if (p.length > path.length) path = p; }
      const last = path[path.length - 1];
      const eps = 1e-6 * scale;
      let elastic: number[] = [];
      if (path.length >= 2 && boneLength(path[path.length - 2], last) > eps) elastic = [path[path.length - 2]];
      else if (boneLength(last) > eps) elastic = [last];
      if (elastic.length) {
        limbs.push({ name: 'limb', chain: path, elastic, line: '' });
        found.push(`limb: the longest bone chain ${fmt(path)} made one limb so that it can stretch; elastic ${names[elastic[0]]}, effector ${names[last]}`);
      } else {
        const where = pos(path[0]).map((x) => +x.toFixed(4)).join(', ');
        found.push(`no limb: the only chain ${fmt(path)} has no bone with a length to stretch (its joints are at the same point, (${where})); a rig file can still add lattices`);
      }
    }
  }

  // ---- the rig --------------------------------------------------------------------------------
  const rigLimbs: LimbRigDesc[] = limbs.map((l) => ({ name: l.name, chain: l.chain.map((b) => names[b]), elastic: l.elastic.map((b) => names[b]) }));
  const lattices: LatticeRigDesc[] = [];
  for (const l of rigLimbs) for (const e of l.elastic) {
    if (lattices.some((x) => x.bone === e)) continue;
    const d = o.lattice;
    lattices.push({ bone: e, degree: [d.degree[0], d.degree[1], d.degree[2]], padding: d.padding, selection: { ...d.selection } as SelectionDesc });
  }
  if (lattices.length) found.push(`lattices: ${lattices.map((x) => x.bone).join(', ')} (degree ${o.lattice.degree.join('x')}, padding ${o.lattice.padding})`);
  return { rig: { limbs: rigLimbs, lattices }, found };
}

function boneWorld(sk: SkeletonDesc, b: number): Float64Array {
  const chain: number[] = [];
  for (let x = b; x >= 0; x = sk.parents[x]) chain.unshift(x);
  const w = Float64Array.from(sk.rootMatrix ?? mat4.create());
  const l = mat4.create();
  for (const x of chain) {
    mat4.fromRotationTranslationScale(l, sk.restRotations.subarray(x * 4, x * 4 + 4), sk.restTranslations.subarray(x * 3, x * 3 + 3), sk.restScales.subarray(x * 3, x * 3 + 3));
    mat4.multiply(w, w, l);
  }
  return w;
}
