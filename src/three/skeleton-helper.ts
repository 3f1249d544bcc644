/**
 * BoneHelper: draws a core skeleton as lines from each bone's joint to its
 * parent's joint, with a point at every joint (world space, from
 * `skeleton.world`, whose translation column is the joint position). Drawing
 * only, separate from the solver; `update()` allocates nothing. On top of the
 * mesh (no depth test). three's own SkeletonHelper needs THREE.Bone objects,
 * which the core does not have.
 */
import * as THREE from 'three';
import { SceneHelper } from './scene-helper.ts';
import type { SkeletonView } from './types.ts';

export interface BoneHelperOptions {
  color: number;
  jointColor: number;
  /** Joint point size, CSS pixels. */
  jointSize: number;
}

export const BONE_HELPER_DEFAULTS: BoneHelperOptions = {
  color: 0x30ff60,
  jointColor: 0xffffff,
  jointSize: 5,
};

export class BoneHelper extends SceneHelper {
  readonly options: BoneHelperOptions;
  /** Joint positions, world space, 3 per bone (owned by the helper). */
  readonly joints: Float32Array;
  /** Bone pairs [child, parent] drawn as lines, 2 per non-root bone. */
  readonly pairs: Uint32Array;

  private readonly skeleton: SkeletonView;
  private readonly geometry = new THREE.BufferGeometry();
  private readonly lineMaterial: THREE.LineBasicMaterial;
  private readonly pointMaterial: THREE.PointsMaterial;

  constructor(skeleton: SkeletonView, options: Partial<BoneHelperOptions> = {}) {
    super();
    this.skeleton = skeleton;
    this.options = { ...BONE_HELPER_DEFAULTS, ...options };
    const n = skeleton.parents.length;
    this.joints = new Float32Array(3 * n);
    const pairs: number[] = [];
    for (let b = 0; b < n; b++) if (skeleton.parents[b] >= 0) pairs.push(b, skeleton.parents[b]);
    this.pairs = new Uint32Array(pairs);
    this.geometry.setAttribute('position', new THREE.BufferAttribute(this.joints, 3).setUsage(THREE.DynamicDrawUsage));
    this.geometry.setIndex(new THREE.BufferAttribute(this.pairs, 1));
    this.lineMaterial = new THREE.LineBasicMaterial({ color: this.options.color, depthTest: false, transparent: true });
    this.pointMaterial = new THREE.PointsMaterial({ color: this.options.jointColor, size: this.options.jointSize, sizeAttenuation: false, depthTest: false, transparent: true });
    // Points draw the geometry's vertices without the index: one per joint.
    const pointsGeometry = new THREE.BufferGeometry();
    pointsGeometry.setAttribute('position', this.geometry.getAttribute('position'));
    const lines = new THREE.LineSegments(this.geometry, this.lineMaterial);
    const points = new THREE.Points(pointsGeometry, this.pointMaterial);
    for (const o of [lines, points]) {
      o.frustumCulled = false;
      o.renderOrder = 11;
      o.matrixAutoUpdate = false;
    }
    lines.name = 'bones';
    points.name = 'joints';
    this.object.name = 'BoneHelper';
    this.object.add(lines, points);
    this.update();
  }

  update(): void {
    if (!this.object.visible) return;
    const w = this.skeleton.world;
    const j = this.joints;
    for (let b = 0, n = j.length / 3; b < n; b++) {
      j[3 * b] = w[16 * b + 12];
      j[3 * b + 1] = w[16 * b + 13];
      j[3 * b + 2] = w[16 * b + 14];
    }
    (this.geometry.getAttribute('position') as THREE.BufferAttribute).needsUpdate = true;
  }

  dispose(): void {
    this.object.removeFromParent();
    this.geometry.dispose();
    for (const c of this.object.children) (c as THREE.Points).geometry.dispose();
    this.lineMaterial.dispose();
    this.pointMaterial.dispose();
  }
}
