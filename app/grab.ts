/**
 * Grab and carry (issue 12): what happens to an object once a hand has it.
 *
 * - When every limb sent to an object has reached it, the object attaches to
 *   the hand(s): each frame its mesh is put where the hands are (the middle of
 *   the two hands for a two-hand grip), plus the offset it had at the moment
 *   of the grab, so it rides with the elastic arm's wobble.
 * - Dragging a held object (pointer down on it, move, up) moves the limbs'
 *   goals over a plane through the object facing the camera
 *   (`Character.moveTarget`: the reach is not started over); the elastic arm
 *   follows, stretching, squashing and wobbling.
 * - Releasing (a click on the held object, or on the ground) lets the arms
 *   spring back and sends the object home to its stand: it travels there in
 *   simulated time (an ease-out over `RETURN_SECONDS`), so a paused or
 *   stepped app shows the same motion.
 *
 * Positions are world space, model units. The object's `spec.position` is its
 * stand; `current` is where it is drawn.
 */
import * as THREE from 'three';
import type { Character } from 'elastic-ffd/core';
import type { SceneObject } from './scene-objects.ts';

type Vec3 = [number, number, number];

/** Seconds (simulated) an object released by the hand takes to go back to its stand. */
export const RETURN_SECONDS = 0.6;

interface Carried {
  object: SceneObject;
  /** The limbs holding it (one, or two for a two-hand grip). */
  limbs: number[];
  /** Object centre minus the hands' centre at the grab, world units. */
  offset: Vec3;
}

interface Returning {
  object: SceneObject;
  from: Vec3;
  /** Simulated seconds since the release. */
  t: number;
}

export class Grabber {
  /** Objects held by a hand, by object name. */
  private readonly carried = new Map<string, Carried>();
  private readonly returning = new Map<string, Returning>();
  private drag: { name: string; plane: THREE.Plane; start: THREE.Vector3; goals: Vec3[] } | null = null;
  private readonly hand = new Float64Array(3);
  private readonly raycaster = new THREE.Raycaster();
  private readonly ndc = new THREE.Vector2();
  private readonly hit = new THREE.Vector3();
  private readonly goal = new Float64Array(3);

  /** Called when a limb reaches its goal: attaches the object once all its limbs have it. */
  reached(character: Character, objects: readonly SceneObject[], limb: number): void {
    for (const o of objects) {
      const limbs = o.limbs;
      if (!limbs.includes(limb)) continue;
      if (!limbs.every((l) => character.limbs[l]?.reached)) continue;
      o.held = true;
      const c = this.handsCentre(character, limbs);
      const p = o.body.position;
      this.carried.set(o.spec.name, { object: o, limbs: limbs.slice(), offset: [p.x - c[0], p.y - c[1], p.z - c[2]] });
      this.returning.delete(o.spec.name);
    }
  }

  /** Is this object in a hand? */
  holds(o: SceneObject): boolean {
    return this.carried.has(o.spec.name);
  }

  /** The object lets go (its limbs are released by the caller): it goes back to its stand. */
  release(o: SceneObject): void {
    this.carried.delete(o.spec.name);
    if (this.drag?.name === o.spec.name) this.drag = null;
    const p = o.body.position;
    const s = o.spec.position;
    if (Math.hypot(p.x - s[0], p.y - s[1], p.z - s[2]) > 0) this.returning.set(o.spec.name, { object: o, from: [p.x, p.y, p.z], t: 0 });
  }

  /** Forgets every object (a new character, new objects). */
  clear(): void {
    this.carried.clear();
    this.returning.clear();
    this.drag = null;
  }

  /** Where each object is drawn this frame: on the hands, on its way home, or on its stand. `dt`: simulated seconds of this frame. */
  frame(character: Character, dt: number): void {
    for (const c of this.carried.values()) {
      const h = this.handsCentre(character, c.limbs);
      c.object.body.position.set(h[0] + c.offset[0], h[1] + c.offset[1], h[2] + c.offset[2]);
    }
    for (const [name, r] of this.returning) {
      r.t += dt;
      const f = Math.min(1, r.t / RETURN_SECONDS), e = 1 - (1 - f) ** 3;
      const s = r.object.spec.position;
      r.object.body.position.set(r.from[0] + e * (s[0] - r.from[0]), r.from[1] + e * (s[1] - r.from[1]), r.from[2] + e * (s[2] - r.from[2]));
      if (f >= 1) this.returning.delete(name);
    }
  }

  /** Starts dragging a held object from the pointer at NDC (x, y). False when the object is not held. */
  startDrag(o: SceneObject, character: Character, camera: THREE.Camera, x: number, y: number): boolean {
    const c = this.carried.get(o.spec.name);
    if (!c) return false;
    const normal = camera.getWorldDirection(new THREE.Vector3()).negate();
    const plane = new THREE.Plane().setFromNormalAndCoplanarPoint(normal, o.body.position);
    this.ndc.set(x, y);
    this.raycaster.setFromCamera(this.ndc, camera);
    const start = this.raycaster.ray.intersectPlane(plane, new THREE.Vector3());
    if (!start) return false;
    const goals = c.limbs.map((l) => {
      const t = character.limbs[l].target;
      return (t ? [t[0], t[1], t[2]] : [0, 0, 0]) as Vec3;
    });
    this.drag = { name: o.spec.name, plane, start, goals };
    return true;
  }

  /** Moves the dragged object's limbs' goals with the pointer (NDC). */
  dragTo(character: Character, camera: THREE.Camera, x: number, y: number): void {
    const d = this.drag;
    if (!d) return;
    const c = this.carried.get(d.name);
    if (!c) { this.drag = null; return; }
    this.ndc.set(x, y);
    this.raycaster.setFromCamera(this.ndc, camera);
    if (!this.raycaster.ray.intersectPlane(d.plane, this.hit)) return;
    const dx = this.hit.x - d.start.x, dy = this.hit.y - d.start.y, dz = this.hit.z - d.start.z;
    c.limbs.forEach((l, k) => {
      const g = d.goals[k];
      this.goal[0] = g[0] + dx; this.goal[1] = g[1] + dy; this.goal[2] = g[2] + dz;
      character.moveTarget(l, this.goal);
    });
  }

  endDrag(): void {
    this.drag = null;
  }

  get dragging(): boolean {
    return this.drag !== null;
  }

  private handsCentre(character: Character, limbs: readonly number[]): Vec3 {
    let x = 0, y = 0, z = 0;
    for (const l of limbs) {
      const h = character.handPosition(this.hand, l);
      x += h[0]; y += h[1]; z += h[2];
    }
    const n = Math.max(1, limbs.length);
    return [x / n, y / n, z / n];
  }
}
