/**
 * LatticeHelper: draws every lattice of a character, its edges and its control
 * points, coloured by each point's displacement from rest (blue at rest to red
 * at `displacementScale` or more; see colors.ts). Drawing only: it reads the
 * core's arrays and writes nothing back, and it is separate from the solver.
 *
 * All lattices share one geometry: world-space positions and colours (3 floats
 * per control point, lattice after lattice) drawn twice, as `THREE.Points` and
 * as indexed `THREE.LineSegments` over the same attributes. Control points are
 * stored in bone space (model units); the helper maps them to world space with
 * the bone's world matrix (`skeleton.world`). The geometry is rebuilt only when
 * the set of lattices changes (a degree or selection change rebuilds them in the
 * core); `update()` otherwise allocates nothing. Drawn on top of the mesh
 * (no depth test) so that a lattice inside the body stays visible.
 */
import * as THREE from 'three';
import { ElasticFFDError } from '../core/errors.ts';
import { displacementColor } from './colors.ts';
import { SceneHelper } from './scene-helper.ts';
import { latticeEdges, latticePointCount } from './lattice-layout.ts';
import type { CharacterView, LatticeView } from './types.ts';

export interface LatticeHelperOptions {
  /** Control point size, CSS pixels. */
  pointSize: number;
  /**
   * Displacement drawn red, as a fraction of each lattice's rest extent (the
   * largest side of the box around its rest control points).
   */
  displacementScale: number;
  showEdges: boolean;
  showPoints: boolean;
}

export const LATTICE_HELPER_DEFAULTS: LatticeHelperOptions = {
  pointSize: 6,
  displacementScale: 0.5,
  showEdges: true,
  showPoints: true,
};

export class LatticeHelper extends SceneHelper {
  readonly options: LatticeHelperOptions;
  /** World-space control points of all lattices, 3 per point (owned by the helper). */
  positions = new Float32Array(0);
  /** Colours, 3 per point. */
  colors = new Float32Array(0);
  /** First point of each lattice in `positions` (length lattices + 1). */
  offsets = new Int32Array(1);
  /** Rest extent per lattice (model units), the reference of the colour ramp. */
  extents = new Float64Array(0);

  private readonly character: CharacterView;
  private geometryPoints = new THREE.BufferGeometry();
  private geometryLines = new THREE.BufferGeometry();
  private readonly pointMaterial: THREE.PointsMaterial;
  private readonly lineMaterial: THREE.LineBasicMaterial;
  private readonly points: THREE.Points;
  private readonly lines: THREE.LineSegments;
  /** The lattices and arrays the geometry was built for. */
  private builtFor: readonly LatticeView[] | null = null;
  private builtArrays: (Float32Array | Float64Array)[] = [];

  constructor(character: CharacterView, options: Partial<LatticeHelperOptions> = {}) {
    super();
    this.character = character;
    this.options = { ...LATTICE_HELPER_DEFAULTS, ...options };
    if (!(this.options.displacementScale > 0)) {
      throw new ElasticFFDError('LatticeHelperOptions.displacementScale', `expected a number > 0, got ${this.options.displacementScale}`);
    }
    this.pointMaterial = new THREE.PointsMaterial({
      size: this.options.pointSize,
      sizeAttenuation: false,
      vertexColors: true,
      depthTest: false,
      transparent: true,
    });
    this.lineMaterial = new THREE.LineBasicMaterial({ vertexColors: true, depthTest: false, transparent: true, opacity: 0.8 });
    this.points = new THREE.Points(this.geometryPoints, this.pointMaterial);
    this.lines = new THREE.LineSegments(this.geometryLines, this.lineMaterial);
    for (const o of [this.points, this.lines]) {
      o.frustumCulled = false;
      o.renderOrder = 10;
      o.matrixAutoUpdate = false;
    }
    this.points.name = 'lattice-points';
    this.lines.name = 'lattice-edges';
    this.object.name = 'LatticeHelper';
    this.object.add(this.lines, this.points);
    this.update();
  }

  get pointCount(): number {
    return this.offsets[this.offsets.length - 1];
  }

  /** Number of lattices drawn. */
  get latticeCount(): number {
    return this.offsets.length - 1;
  }

  private needsRebuild(): boolean {
    const lats = this.character.lattices;
    if (lats !== this.builtFor || lats.length !== this.builtArrays.length) return true;
    for (let i = 0; i < lats.length; i++) if (lats[i].volume.controlPoints !== this.builtArrays[i]) return true;
    return false;
  }

  private rebuild(): void {
    const lats = this.character.lattices;
    const offsets = new Int32Array(lats.length + 1);
    const edgeLists: Uint32Array[] = [];
    let total = 0;
    const extents = new Float64Array(lats.length);
    for (let q = 0; q < lats.length; q++) {
      const lat = lats[q];
      const count = latticePointCount(lat.volume.degree);
      if (lat.volume.controlPoints.length !== 3 * count || lat.restControlPoints.length !== 3 * count) {
        throw new ElasticFFDError(`lattices[${q}]`, `expected ${3 * count} control point floats for degree [${Array.from(lat.volume.degree).join(', ')}]`);
      }
      offsets[q] = total;
      edgeLists.push(latticeEdges(lat.volume.degree, total));
      total += count;
      // Rest extent: the largest side of the rest control points' box.
      const r = lat.restControlPoints;
      let best = 0;
      for (let a = 0; a < 3; a++) {
        let lo = Infinity, hi = -Infinity;
        for (let p = a; p < r.length; p += 3) {
          if (r[p] < lo) lo = r[p];
          if (r[p] > hi) hi = r[p];
        }
        best = Math.max(best, hi - lo);
      }
      extents[q] = best > 0 ? best : 1;
    }
    offsets[lats.length] = total;
    let edgeTotal = 0;
    for (const e of edgeLists) edgeTotal += e.length;
    const index = new Uint32Array(edgeTotal);
    let at = 0;
    for (const e of edgeLists) { index.set(e, at); at += e.length; }

    this.positions = new Float32Array(3 * total);
    this.colors = new Float32Array(3 * total);
    this.offsets = offsets;
    this.extents = extents;
    this.geometryPoints.dispose();
    this.geometryLines.dispose();
    const pos = new THREE.BufferAttribute(this.positions, 3).setUsage(THREE.DynamicDrawUsage);
    const col = new THREE.BufferAttribute(this.colors, 3).setUsage(THREE.DynamicDrawUsage);
    this.geometryPoints = new THREE.BufferGeometry();
    this.geometryPoints.setAttribute('position', pos);
    this.geometryPoints.setAttribute('color', col);
    this.geometryLines = new THREE.BufferGeometry();
    this.geometryLines.setAttribute('position', pos);
    this.geometryLines.setAttribute('color', col);
    this.geometryLines.setIndex(new THREE.BufferAttribute(index, 1));
    this.points.geometry = this.geometryPoints;
    this.lines.geometry = this.geometryLines;
    this.builtFor = lats;
    this.builtArrays = lats.map((l) => l.volume.controlPoints);
  }

  /** Recomputes world positions and colours from the character's current state. */
  update(): void {
    if (this.needsRebuild()) this.rebuild();
    this.lines.visible = this.options.showEdges;
    this.points.visible = this.options.showPoints;
    this.pointMaterial.size = this.options.pointSize;
    if (!this.object.visible) return;
    const lats = this.character.lattices;
    const world = this.character.skeleton.world;
    const pos = this.positions;
    const col = this.colors;
    for (let q = 0; q < lats.length; q++) {
      const lat = lats[q];
      const cp = lat.volume.controlPoints;
      const rest = lat.restControlPoints;
      const o = 16 * lat.bone;
      const m0 = world[o], m1 = world[o + 1], m2 = world[o + 2];
      const m4 = world[o + 4], m5 = world[o + 5], m6 = world[o + 6];
      const m8 = world[o + 8], m9 = world[o + 9], m10 = world[o + 10];
      const m12 = world[o + 12], m13 = world[o + 13], m14 = world[o + 14];
      const inv = 1 / (this.options.displacementScale * this.extents[q]);
      let w = 3 * this.offsets[q];
      for (let p = 0; p < cp.length; p += 3, w += 3) {
        const x = cp[p], y = cp[p + 1], z = cp[p + 2];
        pos[w] = m0 * x + m4 * y + m8 * z + m12;
        pos[w + 1] = m1 * x + m5 * y + m9 * z + m13;
        pos[w + 2] = m2 * x + m6 * y + m10 * z + m14;
        const dx = x - rest[p], dy = y - rest[p + 1], dz = z - rest[p + 2];
        displacementColor(col, Math.sqrt(dx * dx + dy * dy + dz * dz) * inv, w);
      }
    }
    const pa = this.geometryPoints.getAttribute('position') as THREE.BufferAttribute;
    const ca = this.geometryPoints.getAttribute('color') as THREE.BufferAttribute;
    pa.needsUpdate = true;
    ca.needsUpdate = true;
  }

  dispose(): void {
    this.object.removeFromParent();
    this.geometryPoints.dispose();
    this.geometryLines.dispose();
    this.pointMaterial.dispose();
    this.lineMaterial.dispose();
  }
}
