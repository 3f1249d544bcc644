/**
 * Which limb reaches for a target, and where two hands go on a large object:
 * the choices the web app makes on a click and the CLI makes for `--limb`
 * left out. Pure functions of a Character's limbs and rest measurements;
 * nothing here changes the Character.
 *
 * Roles come from limb names as the rig and the auto-rigger write them
 * (`arm.L`, `leg.R`, `neck`, `tail`): arms reach by default; a leg kicks at
 * a target near the floor (below its knee) that it can reach; the neck leans
 * to a target at face height (above the head's joint) within its reach. Among the limbs of the chosen role
 * the one that needs the smallest part of its full reach wins (distance from
 * its own root divided by its reach at full stretch), which is the nearer
 * arm for a target to one side and the less stretched one in front.
 */
import { ElasticFFDError } from '../errors.ts';
import { vec3 } from '../math/index.ts';
import type { Character } from './character.ts';

export type LimbRole = 'arm' | 'leg' | 'neck' | 'tail' | 'other';
export const LIMB_ROLES: readonly LimbRole[] = ['arm', 'leg', 'neck', 'tail', 'other'];

/** The role of a limb from its name. */
export function limbRole(name: string): LimbRole {
  const n = name.toLowerCase();
  if (/arm|hand/.test(n)) return 'arm';
  if (/leg|foot|shin|thigh/.test(n)) return 'leg';
  if (/neck|head/.test(n)) return 'neck';
  if (/tail/.test(n)) return 'tail';
  return 'other';
}

export interface LimbChoiceOptions {
  /** 'auto' (the rules above), or a role to use whenever the character has such a limb. */
  prefer: LimbRole | 'auto';
}

export const LIMB_CHOICE_DEFAULTS: Readonly<LimbChoiceOptions> = Object.freeze({ prefer: 'auto' });

const scratch = new Float64Array(3);

/** World height (y) of a limb's joint `k` of its chain (-1: the effector joint). */
function jointHeight(ch: Character, limb: number, k: number): number {
  const j = ch.limbs[limb].chain.joints;
  ch.skeleton.jointPosition(scratch, j[k < 0 ? j.length + k : k]);
  return scratch[1];
}

function distanceFromRoot(ch: Character, limb: number, target: ArrayLike<number>): number {
  ch.chainRoot(scratch, limb);
  return Math.hypot(scratch[0] - target[0], scratch[1] - target[1], scratch[2] - target[2]);
}

/** The limbs of each role, in limb order. */
export function limbsByRole(ch: Character): Record<LimbRole, number[]> {
  const out: Record<LimbRole, number[]> = { arm: [], leg: [], neck: [], tail: [], other: [] };
  ch.limbs.forEach((l, i) => out[limbRole(l.name)].push(i));
  return out;
}

/**
 * The limb that should reach for `target` (world space), or -1 when the
 * character has none. See the module note for the rules.
 */
export function chooseLimb(ch: Character, target: ArrayLike<number>, options: Partial<LimbChoiceOptions> = {}): number {
  const prefer = options.prefer ?? LIMB_CHOICE_DEFAULTS.prefer;
  if (prefer !== 'auto' && !LIMB_ROLES.includes(prefer)) {
    throw new ElasticFFDError('limbChoice.prefer', `expected 'auto' or one of ${LIMB_ROLES.join(', ')}, got ${JSON.stringify(prefer)}`);
  }
  if (!(Number.isFinite(target[0]) && Number.isFinite(target[1]) && Number.isFinite(target[2]))) {
    throw new ElasticFFDError('target', `expected three finite numbers, got [${Array.from(target).join(', ')}]`);
  }
  if (ch.limbs.length === 0) return -1;
  const roles = limbsByRole(ch);
  let pool: number[] = [];
  if (prefer !== 'auto') pool = roles[prefer];
  else {
    const y = target[1];
    const within = (i: number) => distanceFromRoot(ch, i, target) <= ch.maxReach(i);
    // a leg kicks below its knee (the middle joint of its chain's own part)
    const kickable = roles.leg.filter((i) => {
      const l = ch.limbs[i];
      const knee = Math.floor((l.ownRoot + l.chain.joints.length - 1) / 2);
      return y <= jointHeight(ch, i, knee) && within(i);
    });
    // the head leans to what is at face height (above the head's own joint) and within its reach
    const face = roles.neck.filter((i) => y >= jointHeight(ch, i, -1) && within(i));
    pool = kickable.length ? kickable : face.length ? face : roles.arm;
  }
  if (pool.length === 0) pool = ch.limbs.map((_, i) => i);
  let best = -1, bestScore = Infinity;
  for (const i of pool) {
    const score = distanceFromRoot(ch, i, target) / Math.max(1e-12, ch.maxReach(i));
    if (score < bestScore) { bestScore = score; best = i; }
  }
  return best;
}

/** Two arm limbs and where each grips a large object. */
export interface TwoHandGrip {
  /** Limb indices: the arm on the character's left (+X side at rest) and the one on its right. */
  limbs: [number, number];
  /** World targets of each hand, on either side of the object's centre. */
  targets: [[number, number, number], [number, number, number]];
}

/**
 * Where two hands hold an object of half-width `halfWidth` (world units)
 * centred at `center`: each arm's hand at the centre plus or minus halfWidth
 * along the line between the two shoulders (levelled), the left hand on the
 * left. Null when the character has fewer than two arms.
 */
export function twoHandGrip(ch: Character, center: ArrayLike<number>, halfWidth: number): TwoHandGrip | null {
  if (!(halfWidth >= 0) || !Number.isFinite(halfWidth)) throw new ElasticFFDError('halfWidth', `expected a finite number >= 0, got ${halfWidth}`);
  const arms = limbsByRole(ch).arm;
  if (arms.length < 2) return null;
  // the pair of arms whose own roots are farthest apart (the two shoulders)
  let a = arms[0], b = arms[1], far = -1;
  const pa = new Float64Array(3), pb = new Float64Array(3);
  for (let i = 0; i < arms.length; i++) for (let k = i + 1; k < arms.length; k++) {
    const d = vec3.distance(ch.chainRoot(pa, arms[i]), ch.chainRoot(pb, arms[k]));
    if (d > far) { far = d; a = arms[i]; b = arms[k]; }
  }
  ch.chainRoot(pa, a); ch.chainRoot(pb, b);
  // order: left (larger x at rest, glTF's +X is the character's left) first
  if (pa[0] < pb[0]) { const t = a; a = b; b = t; ch.chainRoot(pa, a); ch.chainRoot(pb, b); }
  const u = vec3.set(new Float64Array(3), pa[0] - pb[0], 0, pa[2] - pb[2]);
  if (vec3.length(u) < 1e-12) vec3.set(u, 1, 0, 0);
  vec3.normalize(u, u);
  const c = [center[0], center[1], center[2]];
  return {
    limbs: [a, b],
    targets: [
      [c[0] + halfWidth * u[0], c[1], c[2] + halfWidth * u[2]],
      [c[0] - halfWidth * u[0], c[1], c[2] - halfWidth * u[2]],
    ],
  };
}
