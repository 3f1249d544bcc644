/**
 * SkinDirtyTracker: which vertices need skinning this frame, without
 * scanning every vertex.
 *
 * Built once per mesh: bone -> the vertices it influences (weight > 0), as
 * compressed sparse rows (`boneStart[b] .. boneStart[b+1]` in `boneVertices`).
 * Per frame: mark the bones whose skin matrix changed (`markBone`, or
 * `markChangedMatrices` comparing with a snapshot of last frame's), then
 * `collect()` writes the union of their vertices to `vertices` (each once:
 * a stamp per vertex says whether it is already listed this frame) and
 * returns how many. Cost: O(bones) for the comparison plus O(influences of
 * the marked bones), nothing proportional to the mesh; allocation-free.
 * A vertex not listed keeps last frame's skinned output (SkinningJob subset
 * mode: `job.indices = tracker.vertices; job.indexCount = tracker.collect()`).
 * `addVertices` appends vertices to redo for other reasons (a lattice that
 * deforms the skinned output in place). Vertices marked in `exclude` belong
 * to no bone's row: collect() never lists them, only addVertices does (the
 * deform step excludes the lattice vertices, which it skins for another
 * reason: their lattice's result moved).
 */
import { ElasticFFDError } from '../errors.ts';
import { MAX_INFLUENCES } from '../model.ts';

export class SkinDirtyTracker {
  readonly vertexCount: number;
  readonly boneCount: number;
  /** CSR row starts, boneCount + 1 entries. */
  readonly boneStart: Uint32Array;
  /** Vertices per bone, concatenated. */
  readonly boneVertices: Uint32Array;
  /** Output of collect(): the vertices to skin this frame (the first collect() return value of them). */
  readonly vertices: Uint32Array;
  private readonly stamp: Uint32Array;
  private frame = 0;
  private readonly marked: Uint8Array;
  private readonly markedList: Uint32Array;
  private markedCount = 0;
  private readonly snapshot: Float64Array;
  private hasSnapshot = false;

  /** joints/weights: 8 slots per vertex (as SkinningJob); vertices with no weight, or with exclude[v] !== 0, belong to no bone (never listed by collect()). */
  constructor(joints: Uint16Array, weights: Float32Array, vertexCount: number, boneCount: number, exclude: Uint8Array | null = null) {
    if (!Number.isInteger(vertexCount) || vertexCount < 0) throw new ElasticFFDError('SkinDirtyTracker.vertexCount', `expected an integer >= 0, got ${vertexCount}`);
    if (!Number.isInteger(boneCount) || boneCount < 1) throw new ElasticFFDError('SkinDirtyTracker.boneCount', `expected a positive integer, got ${boneCount}`);
    const S = MAX_INFLUENCES;
    if (joints.length < vertexCount * S || weights.length < vertexCount * S) throw new ElasticFFDError('SkinDirtyTracker.joints', `expected ${S} joints and weights per vertex (${vertexCount * S})`);
    if (exclude !== null && exclude.length < vertexCount) throw new ElasticFFDError('SkinDirtyTracker.exclude', `expected one flag per vertex (${vertexCount}), got ${exclude.length}`);
    this.vertexCount = vertexCount;
    this.boneCount = boneCount;
    // bone -> vertices in two passes over the same (vertex, distinct bone) pairs: count, then fill
    const start = new Uint32Array(boneCount + 1);
    const bones = new Int32Array(S);
    for (let v = 0; v < vertexCount; v++) {
      if (exclude !== null && exclude[v] !== 0) continue;
      const nb = distinctBones(bones, joints, weights, v, boneCount);
      for (let q = 0; q < nb; q++) start[bones[q] + 1]++;
    }
    for (let b = 0; b < boneCount; b++) start[b + 1] += start[b];
    const verts = new Uint32Array(start[boneCount]);
    const fill = start.slice(0, boneCount);
    for (let v = 0; v < vertexCount; v++) {
      if (exclude !== null && exclude[v] !== 0) continue;
      const nb = distinctBones(bones, joints, weights, v, boneCount);
      for (let q = 0; q < nb; q++) verts[fill[bones[q]]++] = v;
    }
    this.boneStart = start;
    this.boneVertices = verts;
    this.vertices = new Uint32Array(vertexCount);
    this.stamp = new Uint32Array(vertexCount);
    this.marked = new Uint8Array(boneCount);
    this.markedList = new Uint32Array(boneCount);
    this.snapshot = new Float64Array(boneCount * 16);
  }

  /** Marks bone `b` as moved this frame. */
  markBone(b: number): void {
    if (!(b >= 0 && b < this.boneCount)) throw new ElasticFFDError('SkinDirtyTracker.markBone', `expected a bone index 0..${this.boneCount - 1}, got ${b}`);
    if (this.marked[b] === 0) { this.marked[b] = 1; this.markedList[this.markedCount++] = b; }
  }

  /** True while bone `b` is marked (until collect() or clear()); O(1), no checks (the deform step's segment walk). */
  isMarked(b: number): boolean { return this.marked[b] !== 0; }

  /** Marks every bone (the first frame, or after the mesh's outputs were overwritten). */
  markAll(): void {
    for (let b = 0; b < this.boneCount; b++) this.markBone(b);
  }

  /**
   * Marks the bones whose 16 skin-matrix values differ from those of the last
   * call (all bones on the first call), and remembers these for the next.
   * O(bones). Returns how many bones are marked now.
   */
  markChangedMatrices(skinMatrices: Float64Array): number {
    const B = this.boneCount, snap = this.snapshot;
    if (skinMatrices.length < B * 16) throw new ElasticFFDError('SkinDirtyTracker.skinMatrices', `expected ${B * 16} values (16 per bone), got ${skinMatrices.length}`);
    for (let b = 0; b < B; b++) {
      const o = b * 16;
      let changed = !this.hasSnapshot;
      for (let i = 0; i < 16; i++) {
        const x = skinMatrices[o + i];
        if (snap[o + i] !== x) { changed = true; snap[o + i] = x; }
      }
      if (changed) this.markBone(b);
    }
    this.hasSnapshot = true;
    return this.markedCount;
  }

  /**
   * Marks the bones `other` has marked now (for a second tracker over the same
   * bones and skin matrices, e.g. another set of vertices: one
   * markChangedMatrices comparison serves both; this tracker's own snapshot is
   * then not updated, so it must not be given to markChangedMatrices later).
   * O(marked bones of `other`).
   */
  markLike(other: SkinDirtyTracker): void {
    if (other.boneCount !== this.boneCount) throw new ElasticFFDError('SkinDirtyTracker.markLike', `expected a tracker over ${this.boneCount} bones, got ${other.boneCount}`);
    for (let i = 0; i < other.markedCount; i++) this.markBone(other.markedList[i]);
  }

  /**
   * How many entries collect() would go through now: the row lengths of the
   * marked bones summed (an upper bound of the vertices it lists). O(marked bones).
   */
  pending(): number {
    let k = 0;
    for (let i = 0; i < this.markedCount; i++) { const b = this.markedList[i]; k += this.boneStart[b + 1] - this.boneStart[b]; }
    return k;
  }

  /** Clears the marks without listing (the caller redoes every vertex anyway). */
  clear(): void {
    for (let i = 0; i < this.markedCount; i++) this.marked[this.markedList[i]] = 0;
    this.markedCount = 0;
    this.collectNone();
  }

  private collectNone(): void {
    let f = this.frame + 1;
    if (f === 0xffffffff) { this.stamp.fill(0); f = 1; }
    this.frame = f;
    this.listed = 0;
  }

  /** Forgets the matrix snapshot: the next markChangedMatrices marks every bone. */
  invalidate(): void { this.hasSnapshot = false; }

  /**
   * Writes the vertices of the marked bones to `vertices` (each once) and
   * clears the marks. Returns their number. Allocation-free.
   */
  collect(): number {
    let f = this.frame + 1;
    if (f === 0xffffffff) { this.stamp.fill(0); f = 1; }
    this.frame = f;
    const st = this.stamp, out = this.vertices, start = this.boneStart, bv = this.boneVertices;
    let n = 0;
    for (let i = 0; i < this.markedCount; i++) {
      const b = this.markedList[i];
      this.marked[b] = 0;
      for (let p = start[b], e = start[b + 1]; p < e; p++) {
        const v = bv[p];
        if (st[v] !== f) { st[v] = f; out[n++] = v; }
      }
    }
    this.markedCount = 0;
    this.listed = n;
    return n;
  }

  private listed = 0;

  /**
   * Adds `list[0..count)` (vertex indices) to this frame's `vertices` after
   * collect(), skipping those already listed (same stamp), and returns the
   * new total. For vertices that must be redone although none of their bones
   * moved: e.g. a lattice's selection when the lattice deforms in place after
   * skinning (this frame or last). O(count), allocation-free.
   */
  addVertices(list: ArrayLike<number>, count = list.length): number {
    const st = this.stamp, out = this.vertices, f = this.frame, V = this.vertexCount;
    let n = this.listed;
    for (let q = 0; q < count; q++) {
      const v = list[q];
      if (!(v >= 0 && v < V)) throw new ElasticFFDError(`SkinDirtyTracker.addVertices[${q}]`, `expected a vertex index 0..${V - 1}, got ${v}`);
      if (st[v] !== f) { st[v] = f; out[n++] = v; }
    }
    this.listed = n;
    return n;
  }
}

/**
 * The bones vertex v has a weight > 0 on, each once (a bone listed in two
 * slots counts once), into out[0..]; returns how many. Checks each index
 * against boneCount (the error names the vertex and slot).
 */
function distinctBones(out: Int32Array, joints: Uint16Array, weights: Float32Array, v: number, boneCount: number): number {
  const S = MAX_INFLUENCES;
  let n = 0;
  for (let s = 0; s < S; s++) {
    const k = v * S + s;
    if (!(weights[k] > 0)) continue;
    const b = joints[k];
    if (b >= boneCount) throw new ElasticFFDError(`SkinDirtyTracker.joints[${v}][${s}]`, `vertex ${v}, slot ${s}: expected a joint index 0..${boneCount - 1}, got ${b}`);
    let dup = false;
    for (let t = 0; t < n; t++) if (out[t] === b) { dup = true; break; }
    if (!dup) out[n++] = b;
  }
  return n;
}
