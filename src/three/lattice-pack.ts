/**
 * LatticePack: every lattice's control points of a character in ONE
 * Float32Array laid out as RGBA32F texels, so that a shader (the GPU FFD path
 * of the paper's future work, Chua & Neumann 2000) can read it as it is from a
 * float texture or a storage buffer. The CPU path does not need it; it is kept
 * current by `update()` (one copy of 3 floats per control point, no allocation).
 *
 * Layout, in texels of 4 floats (`L` lattices, `P` control points in all):
 *   texel q         (0 <= q < L): [firstPointTexel, l, m, n]   (lattice q's degree)
 *   texel L + q                 : [bone, pointCount, 0, 0]
 *   texel 2L + p    (0 <= p < P): [x, y, z, 1]   control point p, bone space of its
 *                                 lattice's bone, model units; lattice after lattice,
 *                                 each in the core's order ((i*(m+1)+j)*(n+1)+k).
 * `firstPointTexel` is absolute (already includes 2L). The array is padded with
 * zeros to `width * height` texels for a `width`-wide texture.
 */
import * as THREE from 'three';
import { ElasticFFDError } from '../core/errors.ts';
import { latticePointCount } from './lattice-layout.ts';
import type { LatticeView } from './types.ts';

export class LatticePack {
  /** Texels per texture row. */
  readonly width: number;
  readonly height: number;
  /** The packed data, 4 floats per texel, width * height texels. */
  readonly data: Float32Array;
  readonly latticeCount: number;
  readonly pointCount: number;
  /** A float texture over `data` (same memory); flagged for upload by `update()`. */
  readonly texture: THREE.DataTexture;

  private readonly lattices: readonly LatticeView[];

  constructor(lattices: readonly LatticeView[], width = 256) {
    if (!Number.isInteger(width) || width < 1) throw new ElasticFFDError('LatticePack.width', `expected an integer >= 1, got ${width}`);
    this.lattices = lattices;
    this.latticeCount = lattices.length;
    let points = 0;
    for (let q = 0; q < lattices.length; q++) {
      const count = latticePointCount(lattices[q].volume.degree);
      if (lattices[q].volume.controlPoints.length !== 3 * count) {
        throw new ElasticFFDError(`lattices[${q}].volume.controlPoints`, `expected ${3 * count} floats, got ${lattices[q].volume.controlPoints.length}`);
      }
      points += count;
    }
    this.pointCount = points;
    const texels = 2 * lattices.length + points;
    this.width = width;
    this.height = Math.max(1, Math.ceil(texels / width));
    this.data = new Float32Array(4 * width * this.height);
    const L = lattices.length;
    let first = 2 * L;
    for (let q = 0; q < L; q++) {
      const d = lattices[q].volume.degree;
      const count = latticePointCount(d);
      this.data.set([first, d[0], d[1], d[2]], 4 * q);
      this.data.set([lattices[q].bone, count, 0, 0], 4 * (L + q));
      for (let p = 0; p < count; p++) this.data[4 * (first + p) + 3] = 1;
      first += count;
    }
    this.texture = new THREE.DataTexture(this.data, width, this.height, THREE.RGBAFormat, THREE.FloatType);
    this.texture.minFilter = THREE.NearestFilter;
    this.texture.magFilter = THREE.NearestFilter;
    this.texture.generateMipmaps = false;
    this.update();
  }

  /** Copies the current control points into the pack and flags the texture for upload. */
  update(): void {
    const data = this.data;
    const L = this.latticeCount;
    for (let q = 0; q < L; q++) {
      const cp = this.lattices[q].volume.controlPoints;
      let t = 4 * data[4 * q];
      for (let p = 0; p < cp.length; p += 3, t += 4) {
        data[t] = cp[p];
        data[t + 1] = cp[p + 1];
        data[t + 2] = cp[p + 2];
      }
    }
    this.texture.needsUpdate = true;
  }

  dispose(): void {
    this.texture.dispose();
  }
}
