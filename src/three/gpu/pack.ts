/**
 * GPUDeformPack: everything the GPU deformation reads, in the arrays that are
 * uploaded (layout.ts): per-vertex attribute arrays (made once) and three
 * RGBA32F data textures refreshed by `update()`:
 *   skin    skeleton.skinMatrices, float64 -> float32, 4 texels per bone;
 *   frames  per lattice: its bone's world matrix and inverse, their cofactor
 *           matrices, the box (origin, axes, 1/size) and an "at rest" flag;
 *   points  every lattice's control points: a `LatticePack` (src/three), the
 *           very Float32Arrays `lattice.volume.controlPoints` of the core
 *           copied texel by texel. LatticePack fits as it is: its header texel
 *           q = [first point texel, l, m, n] is what the shader needs to find a
 *           lattice's points and degree.
 *
 * Only what changed is uploaded: `update()` compares each value (rounded to
 * float32) with what the texture holds and flags a texture for upload only
 * when one differs. An idle character uploads nothing; a reaching one uploads
 * the skin and frame textures (19 bones + 3 lattices: 130 texels, 2 kB) and,
 * while its springs move, the points (114 texels, 1.8 kB). Nothing is allocated per
 * call; `rebuild()` (when the core replaced its lattices: a new degree or
 * selection) allocates the lattice parts again.
 *
 * Vertex membership: a vertex may be selected by up to
 * GPU_MAX_LATTICES_PER_VERTEX lattices (two vec4 attributes: ids ascending,
 * i.e. in the order the core applies them, and blend weights). The built-in
 * character and all the shared test models (CesiumMan, RiggedFigure,
 * RiggedSimple, SimpleSkin, RobotExpressive, BrainStem, auto-rigged) have at
 * most one lattice per vertex; a rig with lattices on adjacent bones of one
 * arm has two around the joint. More than four throws (use CharacterMesh).
 */
import * as THREE from 'three';
import { ElasticFFDError } from '../../core/errors.ts';
import { mat4 } from '../../core/math/index.ts';
import { cofactor as cofactor3 } from '../../core/math/mat3.ts';
import { normalizeSkinWeights } from '../../core/skinning/skinning.ts';
import { MAX_INFLUENCES } from '../../core/model.ts';
import { LatticePack } from '../lattice-pack.ts';
import { latticePointCount } from '../lattice-layout.ts';
import {
  F_AXES, F_COF_FROM, F_COF_TO, F_FROM, F_ORIGIN, F_SHIFT, F_TO, FRAME_TEXELS, MAX_DEGREE, GPU_MAX_LATTICES_PER_VERTEX, SKIN_TEXELS,
  GPU_MAX_COLLIDERS, GPU_MAX_COLLIDE_LIMBS,
  type GPUCharacterView, type GPUCollisionView, type GPUDeformInputs, type GPULatticeView,
} from './layout.ts';

export interface GPUDeformPackOptions {
  /** Texels per row of the data textures (each is at most this wide; WebGL2 guarantees 2048). */
  textureWidth: number;
}

export const GPU_DEFORM_PACK_DEFAULTS: Readonly<GPUDeformPackOptions> = Object.freeze({ textureWidth: 256 });

/** Bits of `GPUDeformPack.update()`'s result: which textures were flagged for upload. */
export const UPLOAD_SKIN = 1;
export const UPLOAD_FRAMES = 2;
export const UPLOAD_POINTS = 4;
/** The lattices were rebuilt: new membership attributes and textures. */
export const UPLOAD_LAYOUT = 8;
/** The colliders' uniforms changed (world ends, radii, margin, which limbs are pushed). */
export const UPLOAD_COLLIDERS = 16;

const fround = Math.fround;

function dataTexture(data: Float32Array, width: number, height: number, name: string): THREE.DataTexture {
  const t = new THREE.DataTexture(data, width, height, THREE.RGBAFormat, THREE.FloatType);
  t.name = name;
  t.minFilter = THREE.NearestFilter;
  t.magFilter = THREE.NearestFilter;
  t.generateMipmaps = false;
  t.needsUpdate = true;
  return t;
}

function textureShape(texels: number, maxWidth: number): [number, number] {
  const width = Math.max(1, Math.min(maxWidth, texels));
  return [width, Math.max(1, Math.ceil(texels / width))];
}

export class GPUDeformPack implements GPUDeformInputs {
  readonly options: GPUDeformPackOptions;
  readonly vertexCount: number;
  readonly boneCount: number;
  readonly bindPositions: Float32Array;
  readonly bindNormals: Float32Array;
  readonly joints: Uint16Array;
  readonly weights: Float32Array;
  readonly influences: 4 | 8;
  /** Vertices whose skin weights were renormalised (as the core does on load). */
  readonly renormalizedWeights: number;
  latticeIds!: Float32Array;
  latticeBlend!: Float32Array;
  latticeShift!: Float32Array;
  readonly skin: Float32Array;
  readonly skinTexture: THREE.DataTexture;
  frames!: Float32Array;
  frameTexture!: THREE.DataTexture;
  latticePack!: LatticePack;
  /** Increments on every rebuild (the attributes and lattice textures are then new objects). */
  layoutVersion = 0;
  /** Result of the last update() (UPLOAD_* bits). */
  lastUploads = 0;
  /** Largest number of lattices one vertex belongs to. */
  maxLatticesPerVertex = 0;
  /** The colliders' push (layout.ts, GPUDeformInputs): per vertex limb and ignored colliders; uniforms. */
  collide!: Float32Array;
  readonly colliderA = new Float32Array(4 * GPU_MAX_COLLIDERS);
  readonly colliderB = new Float32Array(4 * GPU_MAX_COLLIDERS);
  colliderCount = 0;
  collideMargin = 0;
  limbsOn = 0;
  private collision: GPUCollisionView | null = null;

  private readonly character: GPUCharacterView;
  private lattices: GPULatticeView[] = [];
  private worldViews: Float64Array[] = [];
  private readonly inv = new Float64Array(16);
  private readonly m3 = new Float64Array(9);
  private readonly cofTo = new Float64Array(9);
  private readonly cofFrom = new Float64Array(9);
  private readonly stage = new Float64Array(4 * FRAME_TEXELS);
  private framesChanged = false;

  constructor(character: GPUCharacterView, options: Partial<GPUDeformPackOptions> = {}) {
    this.options = { ...GPU_DEFORM_PACK_DEFAULTS, ...options };
    const w = this.options.textureWidth;
    if (!Number.isInteger(w) || w < 1) throw new ElasticFFDError('GPUDeformPackOptions.textureWidth', `expected an integer >= 1, got ${w}`);
    this.character = character;
    const mesh = character.model.mesh;
    this.vertexCount = mesh.positions.length / 3;
    const sk = character.skeleton;
    if (!(sk.skinMatrices.length > 0) || sk.skinMatrices.length % 16 !== 0) {
      throw new ElasticFFDError('skeleton.skinMatrices', `expected 16 numbers per bone, got a length of ${sk.skinMatrices.length}`);
    }
    if (sk.world.length !== sk.skinMatrices.length) throw new ElasticFFDError('skeleton.world', `expected ${sk.skinMatrices.length} numbers (16 per bone, as skinMatrices), got ${sk.world.length}`);
    this.boneCount = sk.skinMatrices.length / 16;
    if (mesh.normals.length !== mesh.positions.length) throw new ElasticFFDError('model.mesh.normals', `expected ${mesh.positions.length} numbers (3 per vertex), got ${mesh.normals.length}`);
    this.bindPositions = mesh.positions;
    this.bindNormals = mesh.normals;
    // The influences the view skins with (a Character's, normalised on load),
    // else own copies normalised the same way. Read, never written, here.
    const shared = character.skinJoints && character.skinWeights;
    this.joints = shared ? character.skinJoints! : Uint16Array.from(mesh.joints);
    this.weights = shared ? character.skinWeights! : Float32Array.from(mesh.weights);
    if (this.weights.length !== MAX_INFLUENCES * this.vertexCount) {
      throw new ElasticFFDError('model.mesh.weights', `expected ${MAX_INFLUENCES * this.vertexCount} numbers (8 per vertex), got ${this.weights.length}`);
    }
    this.renormalizedWeights = shared
      ? (character.renormalizedWeights ?? 0)
      : normalizeSkinWeights(this.joints, this.weights, this.boneCount, `${character.model.name}: mesh`).renormalized;
    let eight = false;
    for (let v = 0; v < this.vertexCount && !eight; v++) for (let s = 4; s < 8; s++) if (this.weights[8 * v + s] !== 0) { eight = true; break; }
    this.influences = eight ? 8 : 4;

    const [sw, sh] = textureShape(SKIN_TEXELS * this.boneCount, w);
    this.skin = new Float32Array(4 * sw * sh);
    this.skinTexture = dataTexture(this.skin, sw, sh, 'elastic-ffd skin matrices');
    this.rebuild();
    this.update();
  }

  /** True when the character's collision state is not the one packed (colliders toggled, a new margin). */
  collisionChanged(): boolean {
    return (this.character.collision ?? null) !== this.collision;
  }

  /**
   * The per-vertex part of the colliders' push: 1 + the vertex's limb (0:
   * none), the colliders it ignores as bits (allocates; once per collision state).
   */
  private rebuildCollide(): void {
    const n = this.vertexCount, col = this.character.collision ?? null;
    const out = new Float32Array(2 * n);
    if (col) {
      const nc = col.colliders.count;
      if (nc > GPU_MAX_COLLIDERS) throw new ElasticFFDError('collision.colliders', `${nc} body colliders, more than the ${GPU_MAX_COLLIDERS} the GPU path pushes vertices out of; use CharacterMesh (the CPU path) with them`);
      col.limbs.forEach((lc, k) => {
        if (!lc) return;
        if (k >= GPU_MAX_COLLIDE_LIMBS) throw new ElasticFFDError(`collision.limbs[${k}]`, `more than ${GPU_MAX_COLLIDE_LIMBS} limbs with colliders, the most the GPU path handles`);
        const V = lc.vertices;
        for (let q = 0; q < V.length; q++) {
          const v = V[q];
          if (out[2 * v] !== 0) throw new ElasticFFDError(`collision.limbs[${k}].vertices[${q}]`, `vertex ${v} also belongs to limb ${out[2 * v] - 1}: the GPU path pushes a vertex for one limb only; use CharacterMesh (the CPU path)`);
          let bits = 0;
          for (let c = 0; c < nc; c++) if (lc.vertexSkip[q * nc + c]) bits |= 1 << c;
          out[2 * v] = k + 1;
          out[2 * v + 1] = bits;
        }
      });
    }
    this.collide = out;
    this.collision = col;
  }

  /** Copies the colliders' world ends and radii, the margin and the pushed limbs (float32); true when one changed. */
  private updateColliders(): boolean {
    const col = this.collision, A = this.colliderA, B = this.colliderB;
    let changed = false;
    const nc = col ? col.colliders.count : 0;
    if (nc !== this.colliderCount) { this.colliderCount = nc; changed = true; }
    if (!col) {
      if (this.limbsOn !== 0) { this.limbsOn = 0; changed = true; }
      return changed;
    }
    const W = col.colliders.world, R = col.colliders.radius;
    for (let c = 0; c < nc; c++) {
      for (let a = 0; a < 3; a++) {
        const x = fround(W[6 * c + a]), y = fround(W[6 * c + 3 + a]);
        if (x !== A[4 * c + a]) { A[4 * c + a] = x; changed = true; }
        if (y !== B[4 * c + a]) { B[4 * c + a] = y; changed = true; }
      }
      const r = fround(R[c]);
      if (r !== A[4 * c + 3]) { A[4 * c + 3] = r; changed = true; }
    }
    const m = fround(col.margin);
    if (m !== this.collideMargin) { this.collideMargin = m; changed = true; }
    let on = 0;
    const limbs = this.character.limbs;
    if (limbs) {
      for (let k = 0; k < col.limbs.length && k < GPU_MAX_COLLIDE_LIMBS; k++) {
        const l = limbs[k];
        if (col.limbs[k] && l && (l.target || l.settling)) on |= 1 << k;
      }
    }
    if (on !== this.limbsOn) { this.limbsOn = on; changed = true; }
    return changed;
  }

  /** Control points of every lattice, LatticePack layout (the point texture's data). */
  get points(): Float32Array {
    return this.latticePack.data;
  }

  get pointTexture(): THREE.DataTexture {
    return this.latticePack.texture;
  }

  /** True when the character's lattice list is not the one packed (the core rebuilt its lattices). */
  latticesChanged(): boolean {
    const now = this.character.lattices;
    if (now.length !== this.lattices.length) return true;
    for (let q = 0; q < now.length; q++) if (now[q] !== this.lattices[q]) return true;
    return false;
  }

  /** Lays out the lattice parts again: membership attributes, frame and point textures (allocates). */
  rebuild(): void {
    const lattices = this.character.lattices.slice();
    const n = this.vertexCount, K = GPU_MAX_LATTICES_PER_VERTEX;
    const ids = new Float32Array(K * n).fill(-1);
    const blend = new Float32Array(K * n);
    const shift = new Float32Array(K * n);
    const count = new Uint8Array(n);
    let most = 0;
    lattices.forEach((lat, q) => {
      const where = `lattices[${q}]${lat.boneName ? ` (bone '${lat.boneName}')` : ''}`;
      const d = lat.volume.degree;
      for (let a = 0; a < 3; a++) {
        if (!Number.isInteger(d[a]) || d[a] < 1 || d[a] > MAX_DEGREE) throw new ElasticFFDError(`${where}.volume.degree[${a}]`, `expected an integer from 1 to ${MAX_DEGREE}, got ${d[a]}`);
      }
      const points = 3 * latticePointCount(d);
      if (lat.volume.controlPoints.length !== points) throw new ElasticFFDError(`${where}.volume.controlPoints`, `expected ${points} numbers, got ${lat.volume.controlPoints.length}`);
      if (lat.restControlPoints.length !== points) throw new ElasticFFDError(`${where}.restControlPoints`, `expected ${points} numbers, got ${lat.restControlPoints.length}`);
      if (!(Number.isInteger(lat.bone) && lat.bone >= 0 && lat.bone < this.boneCount)) throw new ElasticFFDError(`${where}.bone`, `expected a bone index 0..${this.boneCount - 1}, got ${lat.bone}`);
      for (let a = 0; a < 3; a++) if (!(lat.volume.size[a] > 0)) throw new ElasticFFDError(`${where}.volume.size[${a}]`, `expected a box extent > 0, got ${lat.volume.size[a]}`);
      const sel = lat.selection;
      if (sel.blend.length !== sel.indices.length) throw new ElasticFFDError(`${where}.selection.blend`, `expected one weight per selected vertex (${sel.indices.length}), got ${sel.blend.length}`);
      const wd = lat.shiftWeight;
      if (wd && wd.length !== sel.indices.length) throw new ElasticFFDError(`${where}.shiftWeight`, `expected one weight per selected vertex (${sel.indices.length}), got ${wd.length}`);
      for (let i = 0; i < sel.indices.length; i++) {
        const v = sel.indices[i], b = sel.blend[i];
        if (!(Number.isInteger(v) && v >= 0 && v < n)) throw new ElasticFFDError(`${where}.selection.indices[${i}]`, `expected a vertex index 0..${n - 1}, got ${v}`);
        if (!(b >= 0 && b <= 1)) throw new ElasticFFDError(`${where}.selection.blend[${i}]`, `expected a weight in [0, 1], got ${b}`);
        const slot = count[v];
        if (slot > 0 && ids[K * v + slot - 1] === q) throw new ElasticFFDError(`${where}.selection.indices[${i}]`, `vertex ${v} is listed twice`);
        if (slot >= K) {
          throw new ElasticFFDError(`${where}.selection.indices[${i}]`, `vertex ${v} is in more than ${K} lattices, the most the GPU path handles per vertex; use CharacterMesh (the CPU path) for this rig`);
        }
        ids[K * v + slot] = q;
        blend[K * v + slot] = b;
        shift[K * v + slot] = wd ? wd[i] : 0;
        count[v] = slot + 1;
        if (slot + 1 > most) most = slot + 1;
      }
    });
    this.latticeIds = ids;
    this.latticeBlend = blend;
    this.latticeShift = shift;
    this.maxLatticesPerVertex = most;
    this.lattices = lattices;
    this.worldViews = lattices.map((l) => this.character.skeleton.world.subarray(16 * l.bone, 16 * l.bone + 16));

    this.frameTexture?.dispose();
    const [fw, fh] = textureShape(FRAME_TEXELS * lattices.length, this.options.textureWidth);
    this.frames = new Float32Array(4 * fw * fh); // uploaded in full first (a new texture), then only when a value changes
    this.frameTexture = dataTexture(this.frames, fw, fh, 'elastic-ffd lattice frames');
    this.latticePack?.dispose();
    this.latticePack = new LatticePack(lattices, this.options.textureWidth);
    this.latticePack.texture.name = 'elastic-ffd lattice control points';
    this.rebuildCollide();
    this.layoutVersion++;
  }

  /**
   * Copies the current skin matrices, lattice frames and control points in
   * and flags for upload the textures whose float32 contents changed.
   * Returns the UPLOAD_* bits (also in `lastUploads`). Allocates nothing
   * unless the core rebuilt its lattices.
   */
  update(): number {
    let flags = 0;
    if (this.latticesChanged() || this.collisionChanged()) {
      this.rebuild();
      flags |= UPLOAD_LAYOUT;
    }
    if (this.updateColliders()) flags |= UPLOAD_COLLIDERS;
    // skin matrices: model (bind) space -> world space
    const m = this.character.skeleton.skinMatrices, s = this.skin;
    let skinChanged = false;
    for (let i = 0; i < m.length; i++) {
      const v = fround(m[i]);
      if (v !== s[i]) { s[i] = v; skinChanged = true; }
    }
    if (skinChanged) { this.skinTexture.needsUpdate = true; flags |= UPLOAD_SKIN; }

    // lattices: control points (moved? at rest?) and bone frames
    this.framesChanged = false;
    let pointsChanged = false;
    const pd = this.latticePack.data;
    for (let q = 0; q < this.lattices.length; q++) {
      const lat = this.lattices[q];
      const cp = lat.volume.controlPoints, rest = lat.restControlPoints;
      let atRest = true;
      for (let p = 0, t = 4 * pd[4 * q]; p < cp.length; p += 3, t += 4) {
        const x = cp[p], y = cp[p + 1], z = cp[p + 2];
        if (x !== rest[p] || y !== rest[p + 1] || z !== rest[p + 2]) atRest = false;
        if (fround(x) !== pd[t] || fround(y) !== pd[t + 1] || fround(z) !== pd[t + 2]) pointsChanged = true;
      }
      this.writeFrame(q, lat, atRest);
    }
    if (pointsChanged) { this.latticePack.update(); flags |= UPLOAD_POINTS; }
    if (this.framesChanged) { this.frameTexture.needsUpdate = true; flags |= UPLOAD_FRAMES; }
    this.lastUploads = flags;
    return flags;
  }

  /**
   * Frame texels of lattice q (layout.ts): matrices, their cofactors, box,
   * at-rest flag. Composed in float64 scratch, then compared and copied as
   * float32 (plain indexed writes: a helper taking the values as arguments
   * would box each double, ~0.6 kB a frame, measured).
   */
  private writeFrame(q: number, lat: GPULatticeView, atRest: boolean): void {
    const f = this.frames, o = 4 * q * FRAME_TEXELS;
    if (atRest) {
      // Skipped by the shader: only the flag matters; the rest stays as it is.
      const flag = o + 4 * F_ORIGIN + 3;
      if (f[flag] !== 0) { f[flag] = 0; this.framesChanged = true; }
      return;
    }
    const world = this.worldViews[q], inv = this.inv, st = this.stage, vol = lat.volume;
    // The core inverts the bone's world matrix only for a lattice it runs (not at rest); so do we.
    if (mat4.invert(inv, world) === null) throw new ElasticFFDError(`bone '${lat.boneName ?? lat.bone}'`, 'world matrix is singular');
    for (let i = 0; i < 16; i++) {
      st[4 * F_TO + i] = inv[i]; // columns: texel F_TO + c holds inv[4c .. 4c+3]
      st[4 * F_FROM + i] = world[i];
    }
    st[4 * F_ORIGIN] = vol.origin[0]; st[4 * F_ORIGIN + 1] = vol.origin[1]; st[4 * F_ORIGIN + 2] = vol.origin[2]; st[4 * F_ORIGIN + 3] = 1;
    const ax = vol.axes, sz = vol.size;
    for (let a = 0; a < 3; a++) {
      const t = 4 * (F_AXES + a);
      st[t] = ax[3 * a]; st[t + 1] = ax[3 * a + 1]; st[t + 2] = ax[3 * a + 2]; st[t + 3] = 1 / sz[a];
    }
    // cofactor matrices of the 3x3 blocks (normals), and the sign of det(to) det(from), as FFDJob
    const m3 = this.m3;
    let sign = 1;
    for (let k = 0; k < 2; k++) {
      const src = k === 0 ? inv : world, cof = k === 0 ? this.cofTo : this.cofFrom, base = 4 * (k === 0 ? F_COF_TO : F_COF_FROM);
      for (let c = 0; c < 3; c++) for (let r = 0; r < 3; r++) m3[3 * c + r] = src[4 * c + r];
      cofactor3(cof, m3);
      if (m3[0] * cof[0] + m3[1] * cof[1] + m3[2] * cof[2] < 0) sign = -sign;
      for (let c = 0; c < 3; c++) {
        st[base + 4 * c] = cof[3 * c]; st[base + 4 * c + 1] = cof[3 * c + 1]; st[base + 4 * c + 2] = cof[3 * c + 2]; st[base + 4 * c + 3] = 0;
      }
    }
    st[4 * F_COF_TO + 3] = sign;
    const d = lat.childOffset ?? 0, dir = lat.dir;
    st[4 * F_SHIFT] = dir ? d * dir[0] : 0; st[4 * F_SHIFT + 1] = dir ? d * dir[1] : 0; st[4 * F_SHIFT + 2] = dir ? d * dir[2] : 0; st[4 * F_SHIFT + 3] = 0;
    let changed = false;
    for (let i = 0; i < st.length; i++) {
      const v = fround(st[i]);
      if (v !== f[o + i]) { f[o + i] = v; changed = true; }
    }
    if (changed) this.framesChanged = true;
  }

  dispose(): void {
    this.skinTexture.dispose();
    this.frameTexture.dispose();
    this.latticePack.dispose();
  }
}
