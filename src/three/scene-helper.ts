import * as THREE from 'three';

/**
 * What the debug helpers (LatticeHelper, BoneHelper) share: one group to add
 * to the scene, and `visible`, which redraws when the helper is shown again
 * (a hidden helper skips its per-frame update).
 */
export abstract class SceneHelper {
  /** Add this to the scene. */
  readonly object = new THREE.Group();

  /** Redraws from the current state (no-op while hidden). */
  abstract update(): void;

  set visible(v: boolean) {
    this.object.visible = v;
    if (v) this.update();
  }

  get visible(): boolean {
    return this.object.visible;
  }
}
