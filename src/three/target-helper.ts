/**
 * TargetHelper: draws each limb's IK target (a small ring-and-cross marker,
 * world space) and a line from the limb's hand to it; hidden for a limb with
 * no target. Drawing only; `update()` allocates nothing.
 */
import * as THREE from 'three';

/** What the helper reads: a core Character satisfies it. */
export interface TargetSource {
  readonly limbs: readonly { readonly target: ArrayLike<number> | null }[];
  handPosition(out: Float64Array, limb: number): Float64Array;
}

export interface TargetHelperOptions {
  /** Marker radius, model units. */
  radius: number;
  color: number;
}

export const TARGET_HELPER_DEFAULTS: TargetHelperOptions = {
  radius: 0.04,
  color: 0xff3080,
};

export class TargetHelper {
  readonly object = new THREE.Group();
  readonly options: TargetHelperOptions;
  /** One marker per limb (its position is the target, world space). */
  readonly markers: THREE.Object3D[] = [];
  /** Hand-to-target lines: 2 points per limb, world space. */
  readonly linePositions: Float32Array;

  private readonly source: TargetSource;
  private readonly hand = new Float64Array(3);
  private readonly markerGeometry: THREE.BufferGeometry;
  private readonly lineGeometry = new THREE.BufferGeometry();
  private readonly material: THREE.LineBasicMaterial;
  private readonly lines: THREE.LineSegments;

  constructor(source: TargetSource, options: Partial<TargetHelperOptions> = {}) {
    this.source = source;
    this.options = { ...TARGET_HELPER_DEFAULTS, ...options };
    const r = this.options.radius;
    // A circle in each coordinate plane plus a cross: readable from any view.
    const v: number[] = [];
    const seg = 24;
    for (let plane = 0; plane < 3; plane++) {
      for (let s = 0; s < seg; s++) {
        for (const t of [s, s + 1]) {
          const a = (t / seg) * Math.PI * 2;
          const c = Math.cos(a) * r, d = Math.sin(a) * r;
          v.push(...(plane === 0 ? [c, d, 0] : plane === 1 ? [c, 0, d] : [0, c, d]));
        }
      }
    }
    v.push(-1.5 * r, 0, 0, 1.5 * r, 0, 0, 0, -1.5 * r, 0, 0, 1.5 * r, 0, 0, 0, -1.5 * r, 0, 0, 1.5 * r);
    this.markerGeometry = new THREE.BufferGeometry();
    this.markerGeometry.setAttribute('position', new THREE.Float32BufferAttribute(v, 3));
    this.material = new THREE.LineBasicMaterial({ color: this.options.color, depthTest: false, transparent: true });
    const n = source.limbs.length;
    for (let i = 0; i < n; i++) {
      const m = new THREE.LineSegments(this.markerGeometry, this.material);
      m.name = `target-${i}`;
      m.renderOrder = 12;
      m.visible = false;
      this.markers.push(m);
      this.object.add(m);
    }
    this.linePositions = new Float32Array(6 * n);
    this.lineGeometry.setAttribute('position', new THREE.BufferAttribute(this.linePositions, 3).setUsage(THREE.DynamicDrawUsage));
    this.lines = new THREE.LineSegments(this.lineGeometry, this.material);
    this.lines.frustumCulled = false;
    this.lines.renderOrder = 12;
    this.lines.name = 'hand-to-target';
    this.object.add(this.lines);
    this.object.name = 'TargetHelper';
    this.update();
  }

  update(): void {
    const limbs = this.source.limbs;
    const lp = this.linePositions;
    for (let i = 0; i < this.markers.length; i++) {
      const t = i < limbs.length ? limbs[i].target : null;
      const m = this.markers[i];
      if (t === null) {
        m.visible = false;
        lp.fill(0, 6 * i, 6 * i + 6); // a zero-length segment draws nothing
        continue;
      }
      m.visible = true;
      m.position.set(t[0], t[1], t[2]);
      this.source.handPosition(this.hand, i);
      lp[6 * i] = this.hand[0]; lp[6 * i + 1] = this.hand[1]; lp[6 * i + 2] = this.hand[2];
      lp[6 * i + 3] = t[0]; lp[6 * i + 4] = t[1]; lp[6 * i + 5] = t[2];
    }
    (this.lineGeometry.getAttribute('position') as THREE.BufferAttribute).needsUpdate = true;
  }

  dispose(): void {
    this.object.removeFromParent();
    this.markerGeometry.dispose();
    this.lineGeometry.dispose();
    this.material.dispose();
  }
}
