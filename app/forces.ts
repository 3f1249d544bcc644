/**
 * Secondary motion in the app (issue 10): a "Forces" folder (gravity and
 * wind toggles and sliders, colliders on/off and drawn), shift-click pokes
 * the limb under the cursor, and the colliders drawn as translucent capsules
 * that follow their bones. Wired by main.ts with a few lines; everything it
 * changes goes through `Character.setOptions` and `Character.poke`.
 *
 * Units: gravity and wind in m/s² for a 1.8 m figure (the library scales them
 * to the model: forceUnits 'model'); a poke's impulse in model heights per
 * second, along the view ray.
 */
import * as THREE from 'three';
import type GUI from 'lil-gui';
import type { Character } from 'elastic-ffd/core';
import type { ElasticApp } from './app.ts';

export interface ForceSettings {
  gravity: boolean;
  /** m/s² (for a 1.8 m figure), straight down (-Y). */
  gravityStrength: number;
  wind: boolean;
  /** m/s² (for a 1.8 m figure). */
  windStrength: number;
  /** Degrees about +Y, 0 = toward +X. */
  windDirection: number;
  /** Gusts, fraction of the wind. */
  windGust: number;
  colliders: boolean;
  showColliders: boolean;
  /** Poke strength, model heights per second. */
  poke: number;
}

export const FORCE_SETTINGS_DEFAULTS: Readonly<ForceSettings> = Object.freeze({
  gravity: false, gravityStrength: 9.81, wind: false, windStrength: 3, windDirection: 0, windGust: 0.5,
  colliders: false, showColliders: false, poke: 1,
});

export class ForcesUI {
  readonly settings: ForceSettings = { ...FORCE_SETTINGS_DEFAULTS };
  /** The capsules drawn (children: one mesh per collider). */
  readonly group = new THREE.Group();
  private drawnFor: unknown = null;
  private readonly material = new THREE.MeshBasicMaterial({ color: 0x33aaff, transparent: true, opacity: 0.25, depthWrite: false });
  private readonly up = new THREE.Vector3(0, 1, 0);
  private readonly axis = new THREE.Vector3();
  private readonly ray = new THREE.Raycaster();
  private readonly ndc = new THREE.Vector2();

  constructor(private readonly app: ElasticApp, gui: GUI | null) {
    this.group.name = 'colliders';
    app.stage.scene.add(this.group);
    if (gui) this.addFolder(gui);
  }

  private addFolder(gui: GUI): void {
    const s = this.settings, f = gui.addFolder('Forces');
    const apply = () => this.apply();
    f.add(s, 'gravity').name('gravity').onChange(apply);
    f.add(s, 'gravityStrength', 0, 30, 0.1).name('gravity (m/s²)').onChange(apply);
    f.add(s, 'wind').name('wind').onChange(apply);
    f.add(s, 'windStrength', 0, 20, 0.1).name('wind (m/s²)').onChange(apply);
    f.add(s, 'windDirection', -180, 180, 1).name('wind direction (°)').onChange(apply);
    f.add(s, 'windGust', 0, 2, 0.05).name('gusts').onChange(apply);
    f.add(s, 'colliders').name('body colliders').onChange(apply);
    f.add(s, 'showColliders').name('show colliders').onChange(() => this.update());
    f.add(s, 'poke', 0.1, 5, 0.1).name('poke (shift-click)');
  }

  /** The Character options of the current settings. */
  options(): Parameters<Character['setOptions']>[0] {
    const s = this.settings, a = (s.windDirection * Math.PI) / 180;
    return {
      gravity: s.gravity ? [0, -s.gravityStrength, 0] : [0, 0, 0],
      wind: s.wind ? [s.windStrength * Math.cos(a), 0, -s.windStrength * Math.sin(a)] : [0, 0, 0],
      windGust: s.windGust,
      colliders: s.colliders ? 'auto' : 'none',
    };
  }

  /** Applies the settings to the current character (call after a new one is installed too). */
  apply(): void {
    try {
      this.app.character.setOptions(this.options());
    } catch (e) {
      window.dispatchEvent(new CustomEvent('elastic-ffd:error', { detail: e instanceof Error ? e.message : String(e) }));
    }
    this.update();
  }

  /**
   * Shift-click: pokes the character where the view ray passes nearest to
   * one of its vertices (within 3% of the model height), unless the ray hits
   * one of the app's objects (that shift-click sends both arms). Returns true
   * when something was poked.
   */
  pokeAt(clientX: number, clientY: number): boolean {
    const c = this.app.character, el = this.app.stage.renderer.domElement, rect = el.getBoundingClientRect();
    this.ndc.set(((clientX - rect.left) / rect.width) * 2 - 1, -((clientY - rect.top) / rect.height) * 2 + 1);
    this.ray.setFromCamera(this.ndc, this.app.stage.camera);
    // an object in front of the character keeps the click (shift-click on an object sends both arms)
    if (this.ray.intersectObjects(this.app.objects.map((x) => x.group), true).length > 0) return false;
    const o = this.ray.ray.origin, d = this.ray.ray.direction, p = this.app.drawnPositions; // the pool's output while it deforms
    let best = -1, bestT = Infinity;
    const tol = 0.03 * c.modelHeight;
    for (let v = 0; v < p.length; v += 3) {
      const wx = p[v] - o.x, wy = p[v + 1] - o.y, wz = p[v + 2] - o.z, t = wx * d.x + wy * d.y + wz * d.z;
      if (t <= 0) continue;
      const ex = wx - t * d.x, ey = wy - t * d.y, ez = wz - t * d.z;
      if (ex * ex + ey * ey + ez * ez < tol * tol && t < bestT) { bestT = t; best = v; }
    }
    if (best < 0) return false;
    const k = this.settings.poke * c.modelHeight;
    return c.poke([p[best], p[best + 1], p[best + 2]], [d.x * k, d.y * k, d.z * k]) >= 0;
  }

  /** Rebuilds the capsules for a new collider set; moves them with their bones. Call once per frame. */
  update(): void {
    const col = this.app.character?.collision ?? null;
    this.group.visible = this.settings.showColliders && col !== null;
    if (!this.group.visible || !col) return;
    const C = col.colliders;
    if (this.drawnFor !== C) {
      for (const m of this.group.children) (m as THREE.Mesh).geometry.dispose();
      this.group.clear();
      for (let i = 0; i < C.count; i++) {
        const len = Math.hypot(C.world[i * 6 + 3] - C.world[i * 6], C.world[i * 6 + 4] - C.world[i * 6 + 1], C.world[i * 6 + 5] - C.world[i * 6 + 2]);
        const mesh = new THREE.Mesh(new THREE.CapsuleGeometry(C.radius[i], len, 6, 16), this.material);
        mesh.name = `collider ${C.descs[i].bone}`;
        this.group.add(mesh);
      }
      this.drawnFor = C;
    }
    for (let i = 0; i < C.count; i++) {
      const m = this.group.children[i], w = C.world, o = i * 6;
      m.position.set((w[o] + w[o + 3]) / 2, (w[o + 1] + w[o + 4]) / 2, (w[o + 2] + w[o + 5]) / 2);
      this.axis.set(w[o + 3] - w[o], w[o + 4] - w[o + 1], w[o + 5] - w[o + 2]);
      if (this.axis.lengthSq() > 0) m.quaternion.setFromUnitVectors(this.up, this.axis.normalize());
    }
  }
}
