/**
 * Hierarchy offsets (paper 3.1): each lattice bone's children are translated
 * along the bone by the displacement of the bone's tail under its lattice, so
 * a stretched forearm carries the hand with it and the two meet without a gap.
 *
 * Two writers, two buffers (3 per bone, each bone's joint translation in its
 * parent's bone space, added to the local translation by local-to-model):
 * - planned offsets: the IK planner's guess for a stretch factor lambda
 *   (`writeChildOffsets` with (lambda - 1) * length), used while it solves;
 * - measured offsets: `HierarchyOffsetsJob`, read from the control points that
 *   deform the mesh after this frame's spring step, used for the final world
 *   matrices, the skinning and the bake.
 * Entries of bones that are no lattice bone's child stay 0 in both.
 */
import { ElasticFFDError } from '../errors.ts';
import type { BoneLattice } from './bone-lattice.ts';

/** out[child] = lat.childOffset * lat.dir for every child of the lattice's bone (bone-space units). Allocates nothing. */
export function writeChildOffsets(out: Float64Array, lat: BoneLattice, children: Int32Array): void {
  const dir = lat.dir, d = lat.childOffset;
  for (let c = 0; c < children.length; c++) {
    const k = children[c] * 3;
    out[k] = d * dir[0]; out[k + 1] = d * dir[1]; out[k + 2] = d * dir[2];
  }
}

/** Children lists of a parent-index array, one Int32Array per bone (built once). */
export function childrenLists(parents: Int32Array): Int32Array[] {
  const kids: number[][] = Array.from({ length: parents.length }, () => []);
  for (let b = 0; b < parents.length; b++) if (parents[b] >= 0) kids[parents[b]].push(b);
  return kids.map((k) => Int32Array.from(k));
}

/**
 * Bone ranges [first, end) whose world matrices depend on the offsets the
 * lattices write: the subtrees of every lattice bone's children, merged into
 * disjoint ascending ranges (2 ints per range). After the offsets job only
 * these ranges need local-to-model again.
 */
export function offsetRanges(lattices: readonly BoneLattice[], children: Int32Array[], subtreeEnd: Int32Array): Int32Array {
  const ranges: [number, number][] = [];
  for (const lat of lattices) for (const c of children[lat.bone]) ranges.push([c, subtreeEnd[c]]);
  ranges.sort((a, b) => a[0] - b[0]);
  const merged: number[] = [];
  for (const [a, b] of ranges) {
    const n = merged.length;
    if (n > 0 && a <= merged[n - 1]) merged[n - 1] = Math.max(merged[n - 1], b);
    else merged.push(a, b);
  }
  return Int32Array.from(merged);
}

/**
 * Job: measured hierarchy offsets from the lattices' current control points.
 * Input: `lattices` (their packed control points, after the spring step),
 * `children` (per bone). Output: `offsets` (3 per bone); each lattice's
 * `tailOffset` is also refreshed (BoneLattice.measureTail), the displacement
 * the stretch readout and the effector stretch read for the rest of the frame,
 * and so is its `childOffset` (the offset its children carry this frame, which
 * BoneLattice.deform takes out of each vertex before the lattice and puts back
 * after).
 */
export class HierarchyOffsetsJob {
  lattices: readonly BoneLattice[] = [];
  children: Int32Array[] = [];
  offsets: Float64Array | null = null;

  validate(): void {
    if (!this.offsets) throw new ElasticFFDError('HierarchyOffsetsJob.offsets', 'expected an output buffer (3 per bone)');
    const bones = this.children.length;
    if (this.offsets.length !== 3 * bones) throw new ElasticFFDError('HierarchyOffsetsJob.offsets', `expected ${3 * bones} floats (3 per bone), got ${this.offsets.length}`);
    this.lattices.forEach((l, i) => {
      if (!(l.bone >= 0 && l.bone < bones)) throw new ElasticFFDError(`HierarchyOffsetsJob.lattices[${i}].bone`, `expected a bone index 0..${bones - 1}, got ${l.bone}`);
    });
  }

  run(): void {
    const out = this.offsets!, lats = this.lattices;
    for (let i = 0; i < lats.length; i++) {
      const lat = lats[i];
      lat.measureTail();
      lat.childOffset = lat.tailOffset; // the lattice takes it out of the vertices it deforms (BoneLattice.deform)
      writeChildOffsets(out, lat, this.children[lat.bone]);
    }
  }
}
