/**
 * The clickable objects around the character, placed from the character's own
 * measurements so that the demonstration works at any model scale: some
 * within plain reach of an arm, some that need the elastic stretch, one beyond
 * the maximum stretch. Pure data here (no three.js): `placeObjects` is tested
 * in Node; `scene-objects.ts` turns the specs into meshes.
 *
 * World space, model units; the character stands on y = groundY, faces +Z,
 * its left side is +X.
 */

export type ObjectKind = 'near' | 'stretch' | 'beyond';
export type ObjectShape = 'sphere' | 'cup' | 'box' | 'gem' | 'cone' | 'balloon';

export interface ArmReach {
  /** Limb index in the Character. */
  limb: number;
  /** World position (rest pose) of the arm's chain root, the shoulder (Character.chainRoot). */
  root: [number, number, number];
  /** Reach from `root` at rest length (straight arm) and at full stretch, world units. */
  restReach: number;
  maxReach: number;
  /** Options.maxStretch the reaches were measured with (>= 1). */
  maxStretch: number;
}

export interface ObjectSpec {
  name: string;
  kind: ObjectKind;
  shape: ObjectShape;
  /** Centre of the object: the point the hand reaches for (world space). */
  position: [number, number, number];
  /** Size (radius of its bounding sphere), world units. */
  radius: number;
  color: number;
  /** The arm it was placed for. */
  limb: number;
  /**
   * Stretch ratio a straight arm needs to reach it from its shoulder: 1 + (d - restReach) /
   * elasticLength, d its distance from `ArmReach.root` (< 1: plain reach). The body's lean
   * lowers what is really needed.
   */
  plannedStretch: number;
  /** A large object: a click sends both arms, each hand to its side of it. */
  large?: boolean;
}

interface Slot {
  name: string;
  kind: ObjectKind;
  shape: ObjectShape;
  color: number;
  /** 'outer' side of the arm (+1: the arm's own side), up, forward: a direction, normalised later. */
  dir: [number, number, number];
  /**
   * Distance: for 'near', a fraction of the arm's rest reach from its shoulder; for 'stretch',
   * the stretch ratio a straight arm from the shoulder needs (kept below 85% of the way to
   * maxStretch); for 'beyond', a multiple of the maximum reach.
   */
  amount: number;
  /** Which arm: 0 = the arm on the +X side (left), 1 = the other. */
  arm: 0 | 1;
}

/**
 * The six slots of the demonstration. Issue 11: the objects stand beside the
 * character, not in front of its torso (the camera, camera.ts, looks at it
 * from the front-left), so a reaching arm crosses the screen instead of
 * pointing at the viewer, and no pedestal cuts the body on screen.
 */
export const OBJECT_SLOTS: readonly Slot[] = [
  { name: 'apple', kind: 'near', shape: 'sphere', color: 0xe8332a, dir: [0.7, -0.5, 0.5], amount: 0.75, arm: 0 },
  { name: 'cup', kind: 'near', shape: 'cup', color: 0x2a7de8, dir: [0.65, -0.45, 0.6], amount: 0.8, arm: 1 },
  { name: 'gem', kind: 'stretch', shape: 'gem', color: 0xf2b705, dir: [0.93, 0.05, 0.36], amount: 1.7, arm: 0 },
  { name: 'gift', kind: 'stretch', shape: 'box', color: 0x9b3fd1, dir: [0.9, -0.2, 0.38], amount: 1.8, arm: 1 },
  { name: 'lamp', kind: 'stretch', shape: 'cone', color: 0x22b35a, dir: [0.75, 0.55, 0.36], amount: 1.9, arm: 0 },
  { name: 'balloon', kind: 'beyond', shape: 'balloon', color: 0xff5fa2, dir: [0.7, 0.35, 0.62], amount: 1.3, arm: 1 },
];

/** Smallest distance between two object centres, in object radii (they never touch: 2 would). */
export const MIN_SEPARATION = 2.6;

/**
 * Places the demonstration objects for two arms (`arms[0]` the left, +X side;
 * `arms[1]` the right). With one arm, all slots go to it. `height` is the
 * character's height (world units), which sizes the objects.
 */
export function placeObjects(arms: readonly ArmReach[], height: number, groundY: number): ObjectSpec[] {
  if (arms.length === 0) return [];
  const out: ObjectSpec[] = [];
  for (const slot of OBJECT_SLOTS) {
    const arm = arms[Math.min(slot.arm, arms.length - 1)];
    // One arm (a strip, a tail): the other arm's slots go to the mirror side, so no two share a place.
    const own = arm.root[0] >= 0 ? 1 : -1;
    const side = arms.length === 1 ? (slot.arm === 0 ? own : -own) : slot.arm === 0 ? 1 : -1;
    const [a, b, c] = slot.dir;
    const len = Math.hypot(a, b, c);
    const dx = (side * a) / len, dy = b / len, dz = c / len;
    const elastic = arm.maxStretch > 1 ? (arm.maxReach - arm.restReach) / (arm.maxStretch - 1) : 0;
    const radius = 0.045 * height;
    const at = (dd: number): [number, number, number] => [arm.root[0] + dd * dx, Math.max(groundY + 2 * radius, arm.root[1] + dd * dy), arm.root[2] + dd * dz];
    let p: [number, number, number];
    if (slot.kind === 'near') {
      p = at(slot.amount * arm.restReach);
    } else if (slot.kind === 'stretch') {
      // A straight arm from the shoulder would need this stretch; the body's lean takes some
      // of it (for the built-in character a plan of 1.7 to 1.9 needs about 1.55 to 1.85 in the end).
      const lambda = Math.min(slot.amount, 1 + 0.85 * (arm.maxStretch - 1));
      p = at(arm.restReach + (lambda - 1) * elastic);
    } else {
      // Beyond: out of reach at full stretch, with a margin for the body's lean.
      p = at(slot.amount * arm.maxReach);
    }
    const dist = Math.hypot(p[0] - arm.root[0], p[1] - arm.root[1], p[2] - arm.root[2]);
    out.push({
      name: slot.name,
      kind: slot.kind,
      shape: slot.shape,
      position: p,
      radius,
      color: slot.color,
      limb: arm.limb,
      plannedStretch: elastic > 0 ? 1 + (dist - arm.restReach) / elastic : dist / arm.restReach,
    });
  }
  separate(out, arms, groundY);
  return out;
}

/**
 * Moves objects apart until no two centres are closer than MIN_SEPARATION
 * radii (any model size: a tiny model's reaches can put slots within a few
 * radii). The later object of a pair is raised; its planned stretch is
 * measured again from its new place.
 */
function separate(out: ObjectSpec[], arms: readonly ArmReach[], groundY: number): void {
  for (let pass = 0; pass < 4; pass++) {
    let moved = false;
    for (let j = 1; j < out.length; j++) {
      for (let i = 0; i < j; i++) {
        const a = out[i].position, b = out[j].position, min = MIN_SEPARATION * Math.max(out[i].radius, out[j].radius);
        const d = Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
        if (d >= min) continue;
        // raise b until |a - b| = min (horizontal offset kept)
        const h = Math.hypot(a[0] - b[0], a[2] - b[2]);
        b[1] = Math.max(groundY + 2 * out[j].radius, a[1] + Math.sqrt(Math.max(0, min * min - h * h)) * 1.0001);
        moved = true;
      }
    }
    if (!moved) break;
  }
  for (const s of out) {
    const arm = arms.find((a) => a.limb === s.limb) ?? arms[0];
    const elastic = arm.maxStretch > 1 ? (arm.maxReach - arm.restReach) / (arm.maxStretch - 1) : 0;
    const dist = Math.hypot(s.position[0] - arm.root[0], s.position[1] - arm.root[1], s.position[2] - arm.root[2]);
    s.plannedStretch = elastic > 0 ? 1 + (dist - arm.restReach) / elastic : dist / arm.restReach;
  }
}

/** Stretch each arm needs to hold the large ball (a straight arm from its shoulder). */
export const BALL_STRETCH = 1.35;

/**
 * The large object (two arms): a ball low in front of the body, between the
 * shoulders (below the other objects on screen, so it hides none of them),
 * so far forward that each hand, gripping its side (0.8 radius out from the
 * centre, as `twoHandGrip` places them), needs a stretch of BALL_STRETCH.
 * Null with fewer than two arms.
 */
export function largeObject(arms: readonly ArmReach[], height: number, groundY: number): ObjectSpec | null {
  if (arms.length < 2) return null;
  const [l, r] = arms;
  const radius = 0.07 * height;
  const drop = 0.3 * height;
  const cx = (l.root[0] + r.root[0]) / 2, cy = (l.root[1] + r.root[1]) / 2 - drop, cz = (l.root[2] + r.root[2]) / 2;
  const half = Math.hypot(l.root[0] - r.root[0], l.root[2] - r.root[2]) / 2;
  const elastic = l.maxStretch > 1 ? (l.maxReach - l.restReach) / (l.maxStretch - 1) : 0;
  const need = l.restReach + (Math.min(BALL_STRETCH, 1 + 0.85 * (l.maxStretch - 1)) - 1) * elastic;
  const lateral = Math.abs(half - 0.8 * radius);
  const forward = Math.sqrt(Math.max(0, need * need - lateral * lateral - drop * drop));
  const position: [number, number, number] = [cx, Math.max(groundY + 2 * radius, cy), cz + forward];
  const dist = Math.hypot(lateral, drop, forward);
  return {
    name: 'ball', kind: 'stretch', shape: 'sphere', position, radius, color: 0xff8c1a, limb: l.limb, large: true,
    plannedStretch: elastic > 0 ? 1 + (dist - l.restReach) / elastic : dist / l.restReach,
  };
}
