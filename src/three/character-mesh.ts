/**
 * CharacterMesh: draws a core Character with three.js on the CPU path.
 *
 * Design note. The core writes world-space positions and normals into its own
 * Float32Arrays each frame (`Character.update`). This binding shares those very
 * arrays as the BufferAttribute arrays of a plain `THREE.Mesh` (no
 * SkinnedMesh: skinning and FFD are already applied), so nothing is copied on
 * the JS side; the mesh's matrix is the identity (its vertices are world space).
 *
 * "Upload only what changed", without looking at the vertices (`changes:
 * 'inputs'`, the default). A vertex's output is a function of the world
 * matrices of the bones it is weighted to, and, for a vertex a lattice
 * deforms, of that lattice's control points and its bone's world matrix (and
 * of the options). Once, at construction, the vertices are cut into blocks of
 * `blockVertices` and each block gets a bit set of the bones weighted in it
 * and of the lattices that select vertices in it. `sync()` then does nothing
 * while `outputVersion` has not moved; else it compares the world matrices
 * (16 numbers a bone) and the control points with the ones of its last upload,
 * and uploads the blocks whose bones or lattices moved, neighbouring ones
 * merged (closer than `gapVertices`, at most `maxRanges` ranges). When the
 * options object was replaced, the lattices were rebuilt, or the output moved
 * with none of those inputs (a cause it cannot see), it uploads everything.
 * The cost is per bone, control point and block, not per vertex: 19 bones and
 * 42 blocks for the built-in character (2,682 vertices). The earlier design
 * compared every vertex with a snapshot of the last upload (6 floats a
 * vertex); it remains as `changes: 'compare'`, for a view whose output moves
 * without any of the inputs above (it needs no `outputVersion`). Measured
 * (`npx tsx test/three/sync-measure.ts`, 200 frames of the left arm reaching,
 * this machine's 2 shared, loaded cores): 'inputs' 0.007 ms a sync for the
 * built-in character and 0.04 ms for 74,482 vertices, 'compare' 0.034 and
 * 1.24 ms. The price is coarser uploads, whole blocks and every vertex of a
 * bone that moved in its last digits: 83% of the built-in character per frame
 * on average in that reach (the spine leans: the upper body moves; the IK
 * keeps refining while the hand holds), against 46% found by comparing.
 *
 * The changes are measured from what was last uploaded, not from the last
 * `Character.update`: a `sync()` after several updates (or none) uploads the
 * union of what moved in between.
 *
 * Pass `trackChanges: false` to upload everything whenever `sync()` is called.
 *
 * Hot path: `sync()` allocates nothing (update-range records are pooled; the
 * renderer mutates them and clears the list after uploading).
 */
import * as THREE from 'three';
import { ElasticFFDError } from '../core/errors.ts';
import type { CharacterView, LatticeView } from './types.ts';

export interface CharacterMeshOptions {
  /** Upload only what changed (else everything, whenever `sync()` is called). */
  trackChanges?: boolean;
  /**
   * How changes are found: 'inputs' (bones and lattices that moved, per block of
   * vertices, no vertex read) or 'compare' (every vertex against the last upload).
   */
  changes?: 'inputs' | 'compare';
  /** 'inputs': vertices per block, the unit of upload (an integer >= 1). */
  blockVertices?: number;
  /** Changed runs separated by fewer unchanged vertices than this are merged into one range. */
  gapVertices?: number;
  /** At most this many update ranges per attribute per frame (the last one grows beyond). */
  maxRanges?: number;
}

export const CHARACTER_MESH_DEFAULTS: Readonly<Required<CharacterMeshOptions>> = Object.freeze({
  trackChanges: true,
  changes: 'inputs',
  blockVertices: 64,
  gapVertices: 64,
  maxRanges: 16,
});

/** The one place options are completed and checked. */
function resolveMeshOptions(options: CharacterMeshOptions): Required<CharacterMeshOptions> {
  const o = { ...CHARACTER_MESH_DEFAULTS, ...options };
  if (!Number.isInteger(o.maxRanges) || o.maxRanges < 1) {
    throw new ElasticFFDError('CharacterMeshOptions.maxRanges', `expected an integer >= 1, got ${o.maxRanges}`);
  }
  if (!(o.gapVertices >= 0)) {
    throw new ElasticFFDError('CharacterMeshOptions.gapVertices', `expected a number >= 0, got ${o.gapVertices}`);
  }
  if (!Number.isInteger(o.blockVertices) || o.blockVertices < 1) {
    throw new ElasticFFDError('CharacterMeshOptions.blockVertices', `expected an integer >= 1, got ${o.blockVertices}`);
  }
  if (o.changes !== 'inputs' && o.changes !== 'compare') {
    throw new ElasticFFDError('CharacterMeshOptions.changes', `expected 'inputs' or 'compare', got ${JSON.stringify(o.changes)}`);
  }
  return o;
}

interface Range {
  start: number;
  count: number;
}

export class CharacterMesh {
  readonly mesh: THREE.Mesh;
  readonly geometry: THREE.BufferGeometry;
  readonly material: THREE.Material | THREE.Material[];
  readonly options: Readonly<Required<CharacterMeshOptions>>;
  /** Vertices uploaded by the last `sync()` (0 when nothing changed). */
  uploadedVertices = 0;
  /** Update ranges used by the last `sync()`: first vertex and vertex count, 2 per range. */
  readonly lastRanges: Int32Array;
  lastRangeCount = 0;

  private character: CharacterView;
  private positionAttr!: THREE.BufferAttribute;
  private normalAttr!: THREE.BufferAttribute;
  /** 'compare': positions then normals as last uploaded. */
  private snapshot: Float32Array | null = null;
  // 'inputs': what the last upload was computed from, and which blocks depend on what.
  private lastVersion = NaN;
  private lastOptions: object | undefined = undefined;
  private lastLattices: LatticeView[] = [];
  private latticesBuilt = false;
  private worldSnap = new Float64Array(0);
  private cpSnaps: Float64Array[] = [];
  /** Per block, bit b of word b >> 5: bone b is weighted in the block (`boneWords` words a block). */
  private blockBones = new Uint32Array(0);
  private boneWords = 0;
  /** Per block, bit l: lattice l selects a vertex in the block (`latticeWords` words a block). */
  private blockLattices = new Uint32Array(0);
  private latticeWords = 0;
  private dirtyBones = new Uint32Array(0);
  private dirtyLattices = new Uint32Array(0);
  private blockCount = 0;
  private readonly posPool: Range[] = [];
  private readonly nrmPool: Range[] = [];
  private readonly ownsMaterial: boolean;

  constructor(character: CharacterView, material?: THREE.Material | THREE.Material[], options: CharacterMeshOptions = {}) {
    this.options = Object.freeze(resolveMeshOptions(options));
    this.character = character;
    this.lastRanges = new Int32Array(2 * this.options.maxRanges);
    for (let i = 0; i < this.options.maxRanges; i++) {
      this.posPool.push({ start: 0, count: 0 });
      this.nrmPool.push({ start: 0, count: 0 });
    }
    const mesh = character.model.mesh;
    const geometry = new THREE.BufferGeometry();
    geometry.setIndex(new THREE.BufferAttribute(mesh.indices, 1));
    if (mesh.colors) geometry.setAttribute('color', new THREE.BufferAttribute(mesh.colors, 3));
    if (mesh.uvs) geometry.setAttribute('uv', new THREE.BufferAttribute(mesh.uvs, 2));
    // Groups matter only with an array of materials; an index outside it (-1: none) takes the last one.
    if (mesh.groups && Array.isArray(material) && material.length > 0) {
      for (const g of mesh.groups) geometry.addGroup(g.start, g.count, g.material >= 0 && g.material < material.length ? g.material : material.length - 1);
    }
    this.geometry = geometry;
    this.bindArrays();

    this.ownsMaterial = material === undefined;
    this.material =
      material ??
      new THREE.MeshStandardMaterial({
        color: mesh.colors ? 0xffffff : 0xf0a060,
        vertexColors: mesh.colors !== undefined,
        roughness: 0.6,
        metalness: 0.0,
      });
    this.mesh = new THREE.Mesh(geometry, this.material);
    this.mesh.name = `elastic-ffd:${character.model.name}`;
    // Vertices are in world space already.
    this.mesh.matrixAutoUpdate = false;
    this.mesh.matrix.identity();
    this.mesh.matrixWorld.identity();
    // The bounds move every frame; recomputing them would cost a pass per frame.
    this.mesh.frustumCulled = false;
    this.mesh.castShadow = true;
    geometry.computeBoundingSphere();
    geometry.computeBoundingBox();
  }

  /** (Re)binds the core's arrays as attribute arrays: at construction, and when the core replaced them. */
  private bindArrays(): void {
    const c = this.character;
    const n = c.model.mesh.positions.length / 3;
    if (c.positions.length !== 3 * n) {
      throw new ElasticFFDError('character.positions', `expected 3 x ${n} floats (one per model vertex), got ${c.positions.length}`);
    }
    if (c.normals.length !== 3 * n) {
      throw new ElasticFFDError('character.normals', `expected 3 x ${n} floats (one per model vertex), got ${c.normals.length}`);
    }
    this.positionAttr = new THREE.BufferAttribute(c.positions, 3);
    this.normalAttr = new THREE.BufferAttribute(c.normals, 3);
    this.positionAttr.setUsage(THREE.DynamicDrawUsage);
    this.normalAttr.setUsage(THREE.DynamicDrawUsage);
    this.geometry.setAttribute('position', this.positionAttr);
    this.geometry.setAttribute('normal', this.normalAttr);
    // A new attribute uploads in full on its first draw: what it is computed from is the reference.
    if (this.options.changes === 'compare') {
      this.snapshot ??= new Float32Array(6 * n);
      this.snapshot.set(c.positions, 0);
      this.snapshot.set(c.normals, 3 * n);
    } else {
      if (this.blockCount === 0 && n > 0) this.buildBoneBlocks(n);
      this.takeInputs();
    }
  }

  /** 'inputs': which bones are weighted in each block of vertices (once: the skin weights do not change). */
  private buildBoneBlocks(n: number): void {
    const c = this.character;
    const bv = this.options.blockVertices;
    const bones = c.skeleton.parents.length;
    const words = Math.max(1, Math.ceil(bones / 32));
    const blocks = Math.ceil(n / bv);
    const joints = c.skinJoints ?? c.model.mesh.joints;
    const weights = c.skinWeights ?? c.model.mesh.weights;
    const slots = n > 0 ? Math.floor(joints.length / n) : 0; // influences per vertex (8)
    const bits = new Uint32Array(blocks * words);
    for (let v = 0; v < n; v++) {
      const o = Math.floor(v / bv) * words;
      for (let k = 0; k < slots; k++) {
        if (weights[v * slots + k] === 0) continue;
        const j = joints[v * slots + k];
        if (j < bones) bits[o + (j >> 5)] |= 1 << (j & 31);
      }
    }
    this.blockCount = blocks;
    this.boneWords = words;
    this.blockBones = bits;
    this.dirtyBones = new Uint32Array(words);
    this.worldSnap = new Float64Array(c.skeleton.world.length);
  }

  /** 'inputs': which lattices select vertices in each block (again whenever the core rebuilds its lattices). */
  private buildLatticeBlocks(): void {
    const c = this.character;
    const bv = this.options.blockVertices;
    const lats = c.lattices;
    const words = Math.max(1, Math.ceil(lats.length / 32));
    const bits = new Uint32Array(this.blockCount * words);
    for (let l = 0; l < lats.length; l++) {
      const sel = lats[l].selection;
      const bit = 1 << (l & 31), w = l >> 5;
      if (!sel) {
        for (let b = 0; b < this.blockCount; b++) bits[b * words + w] |= bit;
        continue;
      }
      const idx = sel.indices;
      for (let q = 0; q < idx.length; q++) bits[Math.floor(idx[q] / bv) * words + w] |= bit;
    }
    this.latticeWords = words;
    this.blockLattices = bits;
    this.dirtyLattices = new Uint32Array(words);
    this.lastLattices = lats.slice();
    this.latticesBuilt = true;
    this.cpSnaps = lats.map((l) => new Float64Array(l.volume.controlPoints.length));
  }

  /** 'inputs': records the current inputs as those of the current upload. */
  private takeInputs(): void {
    const c = this.character;
    if (!this.sameLattices()) this.buildLatticeBlocks();
    this.worldSnap.set(c.skeleton.world);
    for (let l = 0; l < c.lattices.length; l++) this.cpSnaps[l].set(c.lattices[l].volume.controlPoints);
    this.lastOptions = c.options;
    this.lastVersion = c.outputVersion ?? NaN;
  }

  /** 'inputs': the core's lattices are those the block bits were made for (it replaces them on a rebuild). */
  private sameLattices(): boolean {
    const a = this.character.lattices, b = this.lastLattices;
    if (!this.latticesBuilt || a.length !== b.length) return false;
    for (let l = 0; l < a.length; l++) if (a[l] !== b[l] || a[l].volume.controlPoints.length !== this.cpSnaps[l].length) return false;
    return true;
  }

  /** The character this mesh draws. */
  get source(): CharacterView {
    return this.character;
  }

  /**
   * Marks the changed parts of the position and normal attributes for upload.
   * Call after `Character.update()` and before rendering. Returns the number
   * of vertices that will be uploaded.
   */
  sync(): number {
    const c = this.character;
    if (this.positionAttr.array !== c.positions || this.normalAttr.array !== c.normals) {
      this.bindArrays(); // new attributes upload in full on the next draw
      this.uploadedVertices = c.positions.length / 3;
      this.lastRangeCount = 0;
      return this.uploadedVertices;
    }
    if (!this.options.trackChanges) return this.uploadAll();
    const count = this.options.changes === 'compare' ? this.compareVertices() : this.compareInputs();
    if (count < 0) return this.uploadAll();
    return this.setRanges(count);
  }

  /** Marks both attributes for upload in full (no ranges = the whole buffer). */
  private uploadAll(): number {
    const n = this.character.positions.length / 3;
    this.positionAttr.clearUpdateRanges();
    this.normalAttr.clearUpdateRanges();
    this.positionAttr.needsUpdate = true;
    this.normalAttr.needsUpdate = true;
    this.uploadedVertices = n;
    this.lastRangeCount = 0;
    return n;
  }

  /**
   * 'inputs': the blocks whose bones or lattices moved since the last upload,
   * as vertex ranges in `lastRanges`; returns their count, or -1 for "upload
   * everything".
   */
  private compareInputs(): number {
    const c = this.character;
    const version = c.outputVersion;
    if (version !== undefined && version === this.lastVersion) return 0;
    if (c.options !== this.lastOptions || !this.sameLattices()) {
      this.takeInputs();
      return -1;
    }
    this.lastVersion = version ?? NaN;
    // Bones whose world matrix moved.
    const world = c.skeleton.world, snap = this.worldSnap, dirty = this.dirtyBones;
    dirty.fill(0);
    let any = false;
    for (let b = 0, o = 0; o < world.length; b++, o += 16) {
      let moved = false;
      for (let e = 0; e < 16; e++) if (world[o + e] !== snap[o + e]) { moved = true; snap[o + e] = world[o + e]; }
      if (moved) { dirty[b >> 5] |= 1 << (b & 31); any = true; }
    }
    // Lattices whose control points (bone space) or bone moved.
    const lats = c.lattices, dl = this.dirtyLattices;
    dl.fill(0);
    for (let l = 0; l < lats.length; l++) {
      const cp = lats[l].volume.controlPoints, s = this.cpSnaps[l];
      let moved = false;
      for (let i = 0; i < cp.length; i++) if (cp[i] !== s[i]) { moved = true; s[i] = cp[i]; }
      const bone = lats[l].bone;
      if (moved || (dirty[bone >> 5] & (1 << (bone & 31))) !== 0) { dl[l >> 5] |= 1 << (l & 31); any = true; }
    }
    // The output moved although none of its inputs did: a cause this view cannot see.
    if (!any) return version !== undefined ? -1 : 0;

    const bv = this.options.blockVertices, n = c.positions.length / 3;
    const bw = this.boneWords, lw = this.latticeWords, bb = this.blockBones, bl = this.blockLattices;
    const gap = this.options.gapVertices, maxRanges = this.options.maxRanges, ranges = this.lastRanges;
    let count = 0, runStart = -1, runEnd = -1; // vertices [runStart, runEnd)
    for (let k = 0; k < this.blockCount; k++) {
      let hit = false;
      for (let w = 0; w < bw && !hit; w++) hit = (bb[k * bw + w] & dirty[w]) !== 0;
      for (let w = 0; w < lw && !hit; w++) hit = (bl[k * lw + w] & dl[w]) !== 0;
      if (!hit) continue;
      const start = k * bv, end = Math.min(n, start + bv);
      if (runStart < 0) runStart = start;
      else if (start > runEnd && start - runEnd >= gap && count < maxRanges - 1) {
        // The last slot is kept for the final run, which then grows to the end.
        ranges[2 * count] = runStart;
        ranges[2 * count + 1] = runEnd - runStart;
        count++;
        runStart = start;
      }
      runEnd = end;
    }
    if (runStart >= 0) {
      ranges[2 * count] = runStart;
      ranges[2 * count + 1] = runEnd - runStart;
      count++;
    }
    return count;
  }

  /** 'compare': every vertex against the snapshot of the last upload; the changed runs in `lastRanges`, returns their count. */
  private compareVertices(): number {
    const c = this.character;
    const pos = c.positions;
    const nrm = c.normals;
    const n = pos.length / 3;
    const snap = this.snapshot!;
    const off = 3 * n;
    const gap = this.options.gapVertices;
    const maxRanges = this.options.maxRanges;
    const ranges = this.lastRanges;
    let count = 0;
    let runStart = -1;
    let lastChanged = -2;
    for (let v = 0; v < n; v++) {
      const a = 3 * v;
      const b = off + a;
      const p0 = pos[a], p1 = pos[a + 1], p2 = pos[a + 2];
      const n0 = nrm[a], n1 = nrm[a + 1], n2 = nrm[a + 2];
      // `!==` so that NaN in the snapshot always counts as a change.
      if (p0 !== snap[a] || p1 !== snap[a + 1] || p2 !== snap[a + 2] || n0 !== snap[b] || n1 !== snap[b + 1] || n2 !== snap[b + 2]) {
        snap[a] = p0; snap[a + 1] = p1; snap[a + 2] = p2;
        snap[b] = n0; snap[b + 1] = n1; snap[b + 2] = n2;
        if (runStart < 0) {
          runStart = v;
        } else if (v - lastChanged > gap) {
          // The last slot is kept for the final run, which then grows to the end.
          if (count < maxRanges - 1) {
            ranges[2 * count] = runStart;
            ranges[2 * count + 1] = lastChanged + 1 - runStart;
            count++;
            runStart = v;
          }
        }
        lastChanged = v;
      }
    }
    if (runStart >= 0) {
      ranges[2 * count] = runStart;
      ranges[2 * count + 1] = lastChanged + 1 - runStart;
      count++;
    }
    return count;
  }

  /** Hands the `count` ranges of `lastRanges` to both attributes as update ranges. */
  private setRanges(count: number): number {
    const ranges = this.lastRanges;
    this.lastRangeCount = count;
    let uploaded = 0;
    const pr = this.positionAttr.updateRanges;
    const nr = this.normalAttr.updateRanges;
    pr.length = 0;
    nr.length = 0;
    for (let r = 0; r < count; r++) {
      const start = 3 * ranges[2 * r];
      const len = 3 * ranges[2 * r + 1];
      uploaded += ranges[2 * r + 1];
      const p = this.posPool[r];
      p.start = start;
      p.count = len;
      pr.push(p);
      const q = this.nrmPool[r];
      q.start = start;
      q.count = len;
      nr.push(q);
    }
    if (count > 0) {
      this.positionAttr.needsUpdate = true;
      this.normalAttr.needsUpdate = true;
    }
    this.uploadedVertices = uploaded;
    return uploaded;
  }

  /** Recomputes the geometry's bounding box and sphere from the current positions (for framing a camera). */
  computeBounds(): THREE.Box3 {
    this.geometry.computeBoundingBox();
    this.geometry.computeBoundingSphere();
    return this.geometry.boundingBox!;
  }

  dispose(): void {
    this.mesh.removeFromParent();
    this.geometry.dispose();
    if (this.ownsMaterial) {
      const m = this.material;
      if (Array.isArray(m)) m.forEach((x) => x.dispose());
      else m.dispose();
    }
  }
}
