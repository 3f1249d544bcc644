/**
 * Reads a model's local pose from a three.js scene that something else
 * animates (three.js's `AnimationMixer` playing GLTFLoader's clips): the
 * browser's alternative to sampling `model.clips` with the core's
 * `SamplingJob`. Both give the same pose (test/three/animation.test.ts).
 *
 * Design note: each bone's local transform is computed from world matrices,
 * local_b = inverse(world of its parent bone) * world_b (for a root bone,
 * inverse(skeleton.rootMatrix) * world_b), then split into translation,
 * rotation and scale; exactly what the model builder does for the rest pose.
 * So whatever three.js moves between two joints (a folded helper node, an
 * animated node above the skeleton) lands in the bone below it, frame by
 * frame, with no resampling. A sheared product (non-uniform scale under a
 * rotation) is kept as its nearest TRS, as at load; a bone under a parent
 * with a zero scale (no inverse) gets the identity. run() creates no object
 * or array (measured: ~120 B of V8's boxed doubles per run for 40 bones); it
 * reads `Object3D.matrixWorld` (call `scene.updateMatrixWorld()` after the
 * mixer, before run()).
 */
import type { Object3D } from 'three';
import type { LocalPose } from '../core/anim/pose.ts';
import { ElasticFFDError } from '../core/errors.ts';
import { mat4 } from '../core/math/index.ts';
import type { SkeletonDesc } from '../core/model.ts';

export class ThreePoseJob {
  /** The skeleton the pose is for (parents, rootMatrix). */
  skeleton: SkeletonDesc | null = null;
  /** The three.js object of each bone, in bone order (`modelFromThree(...).bones`). */
  bones: readonly Object3D[] | null = null;
  /** Written by run(): local TRS of every bone. */
  output: LocalPose | null = null;

  private readonly inv = mat4.create();
  private readonly local = mat4.create();
  private readonly rootInv = mat4.create();
  private readonly t = new Float64Array(3);
  private readonly r = new Float64Array(4);
  private readonly s = new Float64Array(3);

  /** Throws ElasticFFDError naming the field at fault: missing fields, bone and pose counts that differ, a singular rootMatrix. */
  validate(): void {
    const W = 'ThreePoseJob';
    const { skeleton, bones, output } = this;
    if (!skeleton) throw new ElasticFFDError(`${W}.skeleton`, 'expected a SkeletonDesc, got null');
    const n = skeleton.parents.length;
    if (!bones || bones.length !== n) throw new ElasticFFDError(`${W}.bones`, `expected ${n} objects (one per bone), got ${bones ? bones.length : 'null'}`);
    bones.forEach((b, i) => { if (!b || !b.matrixWorld) throw new ElasticFFDError(`${W}.bones[${i}]`, 'expected an Object3D'); });
    if (!output) throw new ElasticFFDError(`${W}.output`, 'expected a LocalPose, got null');
    if (output.translations.length !== 3 * n || output.rotations.length !== 4 * n || output.scales.length !== 3 * n) {
      throw new ElasticFFDError(`${W}.output`, `expected a pose of ${n} bones (3, 4 and 3 values per bone)`);
    }
    if (!mat4.invert(this.rootInv, skeleton.rootMatrix ?? mat4.create())) throw new ElasticFFDError(`${W}.skeleton.rootMatrix`, 'singular matrix');
  }

  /** Writes `output` from the bones' current matrixWorld. Creates no object (call validate() once first). */
  run(): void {
    const { skeleton, bones, output } = this;
    if (!skeleton || !bones || !output) throw new ElasticFFDError('ThreePoseJob', 'skeleton, bones and output must be set (call validate() first)');
    const parents = skeleton.parents, inv = this.inv, local = this.local, t = this.t, r = this.r, s = this.s;
    for (let b = 0; b < parents.length; b++) {
      const p = parents[b];
      const w = bones[b].matrixWorld.elements;
      if (p < 0) mat4.multiply(local, this.rootInv, w);
      else {
        if (!mat4.invert(inv, bones[p].matrixWorld.elements)) { mat4.identity(local); } else mat4.multiply(local, inv, w);
      }
      mat4.decompose(t, r, s, local);
      output.translations[3 * b] = t[0]; output.translations[3 * b + 1] = t[1]; output.translations[3 * b + 2] = t[2];
      output.rotations[4 * b] = r[0]; output.rotations[4 * b + 1] = r[1]; output.rotations[4 * b + 2] = r[2]; output.rotations[4 * b + 3] = r[3];
      output.scales[3 * b] = s[0]; output.scales[3 * b + 1] = s[1]; output.scales[3 * b + 2] = s[2];
    }
  }
}
