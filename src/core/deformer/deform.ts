/**
 * The CPU deform step as a job: linear blend skinning of every vertex, then
 * each bone lattice on its selected vertices (in its bone's space), into one
 * world-space output. The Character runs it each frame; the three.js CPU view
 * (src/three/character-mesh.ts) uploads its output, and the bake
 * (src/io/bake.ts) reads both its output and `skinnedPositions`/
 * `skinnedNormals` (plain skinning, before the lattices) instead of skinning a
 * second time.
 *
 * Inputs: `skinning` (a validated SkinningJob whose outputs are `positions`/
 * `normals`: skin matrices, bind-space positions/normals, joints, weights),
 * `lattices` (their control points and their bones' world matrices, as of
 * this frame). Outputs: `positions`, `normals` (world space, 3 per vertex),
 * and with `keepSkinned` the plain-skinning values of the vertices some
 * lattice deforms (`latticeVertices`) in `skinnedPositions`/`skinnedNormals`;
 * every other vertex's plain skinning is its output itself.
 *
 * Only what changed runs: when no skin matrix and no control point changed
 * since the last run (an idle, unanimated character) the output is already
 * right and `run()` returns false; a lattice exactly at rest is the identity
 * and is skipped. Allocates nothing.
 */
import { ElasticFFDError } from '../errors.ts';
import type { SkinningJob } from '../skinning/index.ts';
import type { BoneLattice } from './bone-lattice.ts';

export class DeformJob {
  skinning: SkinningJob | null = null;
  lattices: readonly BoneLattice[] = [];
  positions: Float32Array | null = null;
  normals: Float32Array | null = null;
  /** Also keep plain skinning of the lattice vertices (the bake reads it). */
  keepSkinned = false;
  /** Plain skinning, world space, 3 per vertex; valid at `latticeVertices` when keepSkinned (else untouched). */
  skinnedPositions: Float32Array = new Float32Array(0);
  skinnedNormals: Float32Array = new Float32Array(0);
  /** Union of the lattices' selected vertices, ascending (set by `validate`). */
  latticeVertices: Uint32Array = new Uint32Array(0);
  /** Run even if nothing changed (the next run only). */
  force = true;
  private lastSkin: Float64Array = new Float64Array(0);

  /** Checks the wiring and sizes the buffers; call after changing inputs or lattices. */
  validate(): void {
    const sj = this.skinning;
    if (!sj) throw new ElasticFFDError('DeformJob.skinning', 'expected a SkinningJob');
    if (!this.positions || sj.positionsOut !== this.positions) throw new ElasticFFDError('DeformJob.positions', 'expected the skinning job to write this buffer (skinning.positionsOut)');
    if (!this.normals || sj.normalsOut !== this.normals) throw new ElasticFFDError('DeformJob.normals', 'expected the skinning job to write this buffer (skinning.normalsOut)');
    sj.validate();
    const n = sj.count;
    this.lattices.forEach((l, i) => {
      const idx = l.selection.indices;
      if (idx.length > 0 && idx[idx.length - 1] >= n) throw new ElasticFFDError(`DeformJob.lattices[${i}]`, `selects vertex ${idx[idx.length - 1]} of a ${n}-vertex mesh`);
    });
    if (this.skinnedPositions.length !== 3 * n) { this.skinnedPositions = new Float32Array(3 * n); this.skinnedNormals = new Float32Array(3 * n); }
    const mark = new Uint8Array(n);
    for (const l of this.lattices) for (const v of l.selection.indices) mark[v] = 1;
    let k = 0;
    for (let v = 0; v < n; v++) k += mark[v];
    this.latticeVertices = new Uint32Array(k);
    k = 0;
    for (let v = 0; v < n; v++) if (mark[v]) this.latticeVertices[k++] = v;
    if (this.lastSkin.length !== sj.skinMatrices!.length) this.lastSkin = new Float64Array(sj.skinMatrices!.length);
    this.force = true;
  }

  /** Deforms when something changed (or `force`); returns true when the output was rewritten. */
  run(): boolean {
    const sj = this.skinning!;
    const m = sj.skinMatrices!, last = this.lastSkin;
    let changed = this.force;
    for (let i = 0; i < m.length; i++) if (m[i] !== last[i]) { changed = true; last[i] = m[i]; }
    const lats = this.lattices;
    for (let i = 0; i < lats.length; i++) if (lats[i].changed) changed = true;
    if (!changed) return false;
    this.force = false;
    sj.run();
    const P = this.positions!, N = this.normals!;
    if (this.keepSkinned) {
      const sp = this.skinnedPositions, sn = this.skinnedNormals, lv = this.latticeVertices;
      for (let q = 0; q < lv.length; q++) {
        const o = lv[q] * 3;
        sp[o] = P[o]; sp[o + 1] = P[o + 1]; sp[o + 2] = P[o + 2];
        sn[o] = N[o]; sn[o + 1] = N[o + 1]; sn[o + 2] = N[o + 2];
      }
    }
    const count = sj.count;
    for (let i = 0; i < lats.length; i++) if (!lats[i].atRest) lats[i].deform(P, N, count);
    return true;
  }
}
