/**
 * Builds one `CharacterModel` from a loaded scene graph: the part of glTF
 * loading that does not depend on who parsed the file. `src/io/gltf.ts` (Node,
 * `@gltf-transform/core`) and `src/three/model-from-three.ts` (a three.js
 * scene from `GLTFLoader`) both describe what they read as a `SceneDesc` and
 * call `buildCharacterModel`, so the two paths give the same bones, the same
 * vertex order and the same bind-space positions.
 *
 * Pure TypeScript over src/core: no Node, no three.js, no gltf-transform.
 *
 * Design note (why it is done this way):
 * - Bones are the union of the joints of every skin that a loaded primitive
 *   uses, in depth-first pre-order of the node tree. Pre-order gives
 *   parents[i] < i and makes every subtree a contiguous index range (the
 *   deformers rely on that for "the bone and its descendants"). A bone's
 *   parent is its nearest ancestor node that is a joint.
 * - Local rest transforms are computed from world matrices,
 *   local_i = inverse(world_parent) * world_i, so that the transforms of
 *   non-joint nodes between two joints (an "Armature" node, a helper node)
 *   are folded into the child exactly, whatever their depth. Everything above
 *   the first root bone goes to `rootMatrix`; other roots are expressed
 *   relative to it. A fold that creates shear (non-uniform scale under a
 *   rotation) cannot be a TRS and is reported.
 * - Mesh positions stay in the space the inverse bind matrices (IBMs) expect
 *   (glTF's bind space: the mesh node's own transform is ignored, as the spec
 *   says). With several skins, the first skin's IBMs are kept; for another
 *   skin sharing joints, C_j = IBM_ref_j^-1 * IBM_j must be the same matrix C
 *   for every shared joint, and its vertices are moved by C into the first
 *   skin's bind space. When the C_j differ the skin cannot share one set of
 *   IBMs: its primitives are skipped and reported.
 * - A mesh without a skin that hangs from a joint (RobotExpressive's arms and
 *   legs) is merged as vertices bound 100% to that bone. Its bind-space
 *   positions are p_bind = IBM_b^-1 * W_b^-1 * W_node * p, so that skinning at
 *   rest (W_b * IBM_b * p_bind) gives back its rest world position W_node * p.
 *   A mesh with no skin under no joint is static: skipped, reported.
 * - Leaf bones get a tail (SkeletonDesc.tails): from an empty child node when
 *   the file has one (Blender's `Hand_end`), else estimated from the mesh: the
 *   farthest rest vertex bound mostly (>= 0.5) to the bone, along the
 *   direction from the parent joint. Without a tail a leaf bone (a hand, a
 *   head) has no length.
 */
import { ElasticFFDError, assertFiniteArray } from '../errors.ts';
import { mat3, mat4 } from '../math/index.ts';
import type { CharacterModel, SkeletonDesc, SkinnedMeshDesc } from '../model.ts';
import { MAX_INFLUENCES } from '../model.ts';
import { normalizeSkinWeights } from '../skinning/skinning.ts';
import type { LoadedPart, LoadReport } from './report.ts';
import { buildClips, type SceneAnimation } from './clip-builder.ts';
import { readVrmColliders } from './vrm-colliders.ts';

export type { SceneAnimation, SceneChannel } from './clip-builder.ts';

/** One node of the source scene graph. */
export interface SceneNode {
  /** The node's name; '' when it has none. */
  name: string;
  /** Stable number used to name an unnamed joint `joint_<index>` (the glTF node index). */
  index: number;
  /** Index of the parent in `SceneDesc.nodes`, -1 for a root. */
  parent: number;
  /** Children, in the file's order. */
  children: number[];
  /** Rest world matrix (column-major, 16; scene space, model units). */
  world: Float64Array;
  /** True for a node with no mesh and no children: a candidate bone tail. */
  empty: boolean;
  /** For messages, e.g. `nodes[12] 'Head'`. */
  where: string;
}

export interface SceneSkin {
  /** Joint node indices (into `SceneDesc.nodes`), in the skin's order. */
  joints: number[];
  /** 16 per joint, column-major; null means identity for every joint (glTF default). */
  inverseBindMatrices: Float64Array | null;
  where: string;
}

/** One triangle-list primitive, as read (nothing transformed yet). */
export interface ScenePrimitive {
  where: string;
  mesh: number;
  primitive: number;
  /** The node that instances the mesh. */
  node: number;
  /** Index into `SceneDesc.skins`, or -1 for a mesh with no skin. */
  skin: number;
  /** Mesh-space positions, 3 per vertex. Owned by the builder from here on (may be transformed in place). */
  positions: Float32Array;
  normals: Float32Array | null;
  uvs: Float32Array | null;
  /** RGB 0..1, 3 per vertex. */
  colors: Float32Array | null;
  /** Triangle list. */
  indices: Uint32Array;
  /** 8 per vertex, indices into the skin's joint list (not yet bone indices). */
  joints: Uint16Array | null;
  /** 8 per vertex, as read (not normalised). */
  weights: Float32Array | null;
  material: number;
  /** Optional transform applied to positions before the IBMs (three.js `SkinnedMesh.bindMatrix`); null = identity. */
  bindMatrix?: Float64Array | null;
}

export interface SceneDesc {
  /** File name for messages and the report. */
  file: string;
  /** Model name. */
  name: string;
  nodes: SceneNode[];
  /** Root nodes of the scene, in order (the bone order follows them). */
  roots: number[];
  skins: SceneSkin[];
  /** Primitives in scene depth-first order (the merged vertex order). */
  primitives: ScenePrimitive[];
  /** Counts of the source, for the report. */
  counts: { meshes: number; primitives: number; skins: number };
  /** Warnings and skipped items found by the reader itself. */
  warnings: string[];
  skipped: string[];
  /** The source's animations, as read (clip-builder.ts turns them into `CharacterModel.clips`). */
  animations?: SceneAnimation[];
  /**
   * The file's glTF JSON, when the reader has it and `SceneNode.index` is the
   * glTF node index: its VRMC_springBone colliders become `CharacterModel.colliders`
   * (vrm-colliders.ts). Absent: no colliders are read.
   */
  json?: unknown;
}

/** Entry tolerance when checking that two skins' IBMs differ by one common transform. */
const IBM_TOLERANCE = 1e-4;

/**
 * The model, its report, and `boneNodes`: the scene node (index into
 * `scene.nodes`) of each bone, in bone order, for callers that drive or read
 * the source scene's nodes (the three.js route's `ThreePoseJob`).
 */
export function buildCharacterModel(scene: SceneDesc): { model: CharacterModel; report: LoadReport; boneNodes: number[] } {
  const { file, nodes } = scene;
  const warnings = [...scene.warnings];
  const skipped = [...scene.skipped];

  // --- skins actually used by a primitive, and the joint set --------------------------------
  const usedSkins: number[] = [];
  for (const p of scene.primitives) if (p.skin >= 0 && !usedSkins.includes(p.skin)) usedSkins.push(p.skin);
  if (usedSkins.length === 0) {
    throw new ElasticFFDError(file, 'no skinned mesh: the file has no mesh with a skin (JOINTS_0/WEIGHTS_0 and a node.skin); elastic-ffd needs a skinned character');
  }
  const isJoint = new Uint8Array(nodes.length);
  for (const s of usedSkins) {
    const skin = scene.skins[s];
    if (skin.joints.length === 0) throw new ElasticFFDError(skin.where, 'a skin with no joints');
    for (const j of skin.joints) {
      if (!(j >= 0 && j < nodes.length)) throw new ElasticFFDError(`${skin.where}.joints`, `joint node ${j} does not exist`);
      isJoint[j] = 1;
    }
  }

  // --- bone order: depth-first pre-order over the node forest -------------------------------
  const boneOfNode = new Int32Array(nodes.length).fill(-1);
  const boneNodes: number[] = [];
  const visited = new Uint8Array(nodes.length);
  const visit = (root: number): void => {
    const stack = [root];
    while (stack.length) {
      const n = stack.pop()!;
      if (visited[n]) continue;
      visited[n] = 1;
      if (isJoint[n]) { boneOfNode[n] = boneNodes.length; boneNodes.push(n); }
      const ch = nodes[n].children;
      for (let k = ch.length - 1; k >= 0; k--) stack.push(ch[k]);
    }
  };
  for (const r of scene.roots) visit(r);
  for (let n = 0; n < nodes.length; n++) if (nodes[n].parent < 0) visit(n);
  const boneCount = boneNodes.length;
  if (boneCount !== countSet(isJoint)) {
    // a joint that is not reachable from any root (a cycle): cannot happen in a valid file
    throw new ElasticFFDError(file, 'the joints do not form a tree (a node is unreachable from every root)');
  }

  const parents = new Int32Array(boneCount);
  for (let b = 0; b < boneCount; b++) {
    let a = nodes[boneNodes[b]].parent;
    while (a >= 0 && !isJoint[a]) a = nodes[a].parent;
    parents[b] = a >= 0 ? boneOfNode[a] : -1;
    if (parents[b] >= b) throw new ElasticFFDError(nodes[boneNodes[b]].where, 'joint order is not depth-first (internal error)');
  }

  // --- names: keep the file's, name the unnamed, make them unique ----------------------------
  const names: string[] = [];
  const taken = new Set<string>();
  let renamed = 0;
  for (let b = 0; b < boneCount; b++) {
    const node = nodes[boneNodes[b]];
    const base = node.name.trim() !== '' ? node.name : `joint_${node.index}`;
    let name = base;
    for (let k = 2; taken.has(name); k++) name = `${base}_${k}`;
    if (name !== base) renamed++;
    taken.add(name);
    names.push(name);
  }
  const unnamed = boneNodes.filter((n) => nodes[n].name.trim() === '').length;
  if (unnamed) warnings.push(`${unnamed} unnamed joint(s) named joint_<node index>`);
  if (renamed) warnings.push(`${renamed} duplicate joint name(s) made unique with a _<k> suffix`);

  // --- rest local transforms from world matrices ---------------------------------------------
  const firstRootParent = nodes[boneNodes[0]].parent;
  const rootMatrix = firstRootParent >= 0 ? Float64Array.from(nodes[firstRootParent].world) : mat4.create();
  const rootInv = mat4.create();
  if (!mat4.invert(rootInv, rootMatrix)) throw new ElasticFFDError(nodes[firstRootParent].where, 'its world matrix is singular (a zero scale above the skeleton)');
  const restTranslations = new Float64Array(boneCount * 3);
  const restRotations = new Float64Array(boneCount * 4);
  const restScales = new Float64Array(boneCount * 3);
  const worldInv: Float64Array[] = [];
  const local = mat4.create(), back = mat4.create();
  const t = new Float64Array(3), q = new Float64Array(4), s = new Float64Array(3);
  let sheared = 0;
  for (let b = 0; b < boneCount; b++) {
    const node = nodes[boneNodes[b]];
    assertFiniteArray(`${node.where}.matrix`, node.world);
    const inv = mat4.create();
    if (!mat4.invert(inv, node.world)) throw new ElasticFFDError(node.where, 'its world matrix is singular (a zero scale on a joint)');
    worldInv.push(inv);
    const parentInv = parents[b] >= 0 ? worldInv[parents[b]] : rootInv;
    mat4.multiply(local, parentInv, node.world);
    mat4.decompose(t, q, s, local);
    mat4.fromRotationTranslationScale(back, q, t, s);
    let err = 0, mag = 1;
    for (let k = 0; k < 16; k++) { err = Math.max(err, Math.abs(back[k] - local[k])); mag = Math.max(mag, Math.abs(local[k])); }
    if (err > 1e-5 * mag) sheared++;
    restTranslations.set(t, b * 3); restRotations.set(q, b * 4); restScales.set(s, b * 3);
  }
  if (sheared) warnings.push(`${sheared} joint(s) have a sheared rest transform (non-uniform scale under a rotation above them); kept as the nearest TRS`);

  // --- inverse bind matrices: one set for the union of skins ----------------------------------
  const ibms = new Float64Array(boneCount * 16);
  const hasIbm = new Uint8Array(boneCount);
  const skinTransform = new Map<number, Float64Array | null>(); // skin -> C (null = identity)
  const rejected = new Set<number>();
  const ibmOf = (skin: SceneSkin, k: number, out: Float64Array): Float64Array => {
    if (!skin.inverseBindMatrices) return mat4.identity(out) as Float64Array;
    for (let i = 0; i < 16; i++) out[i] = skin.inverseBindMatrices[k * 16 + i];
    return out;
  };
  const ibm = mat4.create(), refInv = mat4.create(), c = mat4.create();
  for (const si of usedSkins) {
    const skin = scene.skins[si];
    if (skin.inverseBindMatrices) {
      if (skin.inverseBindMatrices.length < skin.joints.length * 16) {
        throw new ElasticFFDError(`${skin.where}.inverseBindMatrices`, `expected ${skin.joints.length} matrices (one per joint), got ${Math.floor(skin.inverseBindMatrices.length / 16)}`);
      }
      assertFiniteArray(`${skin.where}.inverseBindMatrices`, skin.inverseBindMatrices, 16);
    }
    let C: Float64Array | null = null;
    let firstShared = -1, worst = 0, worstJoint = -1;
    for (let k = 0; k < skin.joints.length; k++) {
      const b = boneOfNode[skin.joints[k]];
      if (!hasIbm[b]) continue;
      ibmOf(skin, k, ibm);
      if (!mat4.invert(refInv, ibms.subarray(b * 16, b * 16 + 16))) throw new ElasticFFDError(`${skin.where}.inverseBindMatrices[${k}]`, 'singular inverse bind matrix');
      mat4.multiply(c, refInv, ibm);
      if (!C) { C = Float64Array.from(c); firstShared = b; continue; }
      let mag = 1;
      for (let i = 0; i < 16; i++) mag = Math.max(mag, Math.abs(C[i]));
      for (let i = 0; i < 16; i++) {
        const d = Math.abs(c[i] - C[i]) / mag;
        if (d > worst) { worst = d; worstJoint = b; }
      }
    }
    if (C && worst > IBM_TOLERANCE) {
      rejected.add(si);
      skipped.push(`${skin.where}: its inverse bind matrices are not those of the first skin up to one common transform (joints '${names[firstShared]}' and '${names[worstJoint]}' disagree by ${worst.toExponential(2)}); its primitives are not loaded`);
      continue;
    }
    let isIdentity = true;
    if (C) for (let i = 0; i < 16; i++) if (Math.abs(C[i] - (i % 5 === 0 ? 1 : 0)) > 1e-7 * Math.max(1, Math.abs(C[i]))) isIdentity = false;
    skinTransform.set(si, C && !isIdentity ? C : null);
    if (C && !isIdentity) warnings.push(`${skin.where}: its inverse bind matrices differ from the first skin's by a common transform; its vertices were moved into the first skin's bind space`);
    const Cinv = mat4.create();
    if (C && !isIdentity && !mat4.invert(Cinv, C)) throw new ElasticFFDError(`${skin.where}.inverseBindMatrices`, 'singular transform between skins');
    for (let k = 0; k < skin.joints.length; k++) {
      const b = boneOfNode[skin.joints[k]];
      if (hasIbm[b]) continue;
      ibmOf(skin, k, ibm);
      if (C && !isIdentity) mat4.multiply(ibm, ibm, Cinv); // IBM_ref = IBM_skin * C^-1
      ibms.set(ibm, b * 16);
      hasIbm[b] = 1;
    }
  }

  // --- primitives: transform into bind space, remap joints, merge -----------------------------
  interface Loaded { prim: ScenePrimitive; joints: Uint16Array; weights: Float32Array; bone?: string }
  const loaded: Loaded[] = [];
  let computedNormals = 0;
  const M = mat4.create(), tmp = mat4.create();
  for (const prim of scene.primitives) {
    const n = prim.positions.length / 3;
    if (n === 0 || prim.indices.length === 0) { skipped.push(`${prim.where}: empty (no vertices or no triangles)`); continue; }
    let joints: Uint16Array, weights: Float32Array;
    let boneName: string | undefined;
    let flip = false;
    let haveM = false;
    if (prim.skin >= 0) {
      if (rejected.has(prim.skin) || !skinTransform.has(prim.skin)) {
        if (!rejected.has(prim.skin)) skipped.push(`${prim.where}: its skin was not loaded`);
        continue;
      }
      if (!prim.joints || !prim.weights) { skipped.push(`${prim.where}: the node has a skin but the primitive has no JOINTS_0/WEIGHTS_0`); continue; }
      const skin = scene.skins[prim.skin];
      joints = new Uint16Array(n * MAX_INFLUENCES);
      weights = Float32Array.from(prim.weights);
      for (let i = 0; i < n * MAX_INFLUENCES; i++) {
        const k = prim.joints[i];
        if (k >= skin.joints.length) {
          if (weights[i] !== 0) throw new ElasticFFDError(`${prim.where}.JOINTS[${Math.floor(i / MAX_INFLUENCES)}][${i % MAX_INFLUENCES}]`, `joint ${k} is not in the skin (it has ${skin.joints.length} joints)`);
          joints[i] = 0;
        } else joints[i] = boneOfNode[skin.joints[k]];
      }
      const C = skinTransform.get(prim.skin) ?? null;
      mat4.identity(M);
      if (prim.bindMatrix) { mat4.copy(M, prim.bindMatrix); haveM = true; }
      if (C) { mat4.multiply(M, C, M); haveM = true; }
    } else {
      // a mesh without a skin: bind it rigidly to the nearest joint above it
      let a = prim.node;
      while (a >= 0 && !isJoint[a]) a = nodes[a].parent;
      if (a < 0) { skipped.push(`${prim.where}: no skin and not under any joint (static, not elastic)`); continue; }
      const b = boneOfNode[a];
      boneName = names[b];
      // p_bind = IBM_b^-1 * W_b^-1 * W_node * p
      const ibmInv = mat4.create();
      if (!mat4.invert(ibmInv, ibms.subarray(b * 16, b * 16 + 16))) throw new ElasticFFDError(nodes[a].where, 'singular inverse bind matrix');
      mat4.multiply(tmp, worldInv[b], nodes[prim.node].world);
      mat4.multiply(M, ibmInv, tmp);
      haveM = true;
      flip = mat3.determinant(mat3.fromMat4(mat3.create(), nodes[prim.node].world)) < 0;
      joints = new Uint16Array(n * MAX_INFLUENCES);
      weights = new Float32Array(n * MAX_INFLUENCES);
      for (let v = 0; v < n; v++) { joints[v * MAX_INFLUENCES] = b; weights[v * MAX_INFLUENCES] = 1; }
    }
    if (haveM) transformInPlace(prim, M);
    if (flip) {
      const ix = prim.indices;
      for (let i = 0; i + 2 < ix.length; i += 3) { const x = ix[i + 1]; ix[i + 1] = ix[i + 2]; ix[i + 2] = x; }
    }
    if (!prim.normals) { prim.normals = computeNormals(prim.positions, prim.indices); computedNormals++; }
    assertFiniteArray(`${prim.where}: bind-space positions`, prim.positions, 3);
    loaded.push({ prim, joints, weights, bone: boneName });
  }
  if (loaded.length === 0) throw new ElasticFFDError(file, `nothing could be loaded: ${skipped.join('; ')}`);
  if (computedNormals) warnings.push(`${computedNormals} primitive(s) had no normals: computed (area-weighted)`);
  const rigid = loaded.filter((l) => l.prim.skin < 0);
  if (rigid.length) warnings.push(`${rigid.length} mesh primitive(s) without a skin hang from a bone: merged, bound 100% to it (${[...new Set(rigid.map((l) => l.bone))].join(', ')})`);

  let vertexTotal = 0, indexTotal = 0;
  for (const l of loaded) { vertexTotal += l.prim.positions.length / 3; indexTotal += l.prim.indices.length; }
  const anyUv = loaded.some((l) => l.prim.uvs), anyColor = loaded.some((l) => l.prim.colors);
  const mesh: SkinnedMeshDesc = {
    positions: new Float32Array(vertexTotal * 3),
    normals: new Float32Array(vertexTotal * 3),
    indices: new Uint32Array(indexTotal),
    joints: new Uint16Array(vertexTotal * MAX_INFLUENCES),
    weights: new Float32Array(vertexTotal * MAX_INFLUENCES),
    groups: [],
  };
  if (anyUv) mesh.uvs = new Float32Array(vertexTotal * 2);
  if (anyColor) mesh.colors = new Float32Array(vertexTotal * 3).fill(1);
  const parts: LoadedPart[] = [];
  let vo = 0, io = 0, missingUv = 0;
  for (const l of loaded) {
    const p = l.prim, n = p.positions.length / 3;
    mesh.positions.set(p.positions, vo * 3);
    mesh.normals.set(p.normals!, vo * 3);
    mesh.joints.set(l.joints, vo * MAX_INFLUENCES);
    mesh.weights.set(l.weights, vo * MAX_INFLUENCES);
    if (mesh.uvs) { if (p.uvs) mesh.uvs.set(p.uvs, vo * 2); else missingUv++; }
    if (mesh.colors && p.colors) mesh.colors.set(p.colors, vo * 3);
    for (let i = 0; i < p.indices.length; i++) {
      const x = p.indices[i];
      if (x >= n) throw new ElasticFFDError(`${p.where}.indices[${i}]`, `vertex index ${x} out of range (the primitive has ${n} vertices)`);
      mesh.indices[io + i] = x + vo;
    }
    mesh.groups!.push({ start: io, count: p.indices.length, material: p.material });
    parts.push({
      where: p.where, mesh: p.mesh, primitive: p.primitive, node: nodes[p.node].name, skin: p.skin,
      ...(l.bone !== undefined ? { bone: l.bone } : {}),
      firstVertex: vo, vertexCount: n, firstIndex: io, indexCount: p.indices.length, material: p.material,
    });
    vo += n; io += p.indices.length;
  }
  if (missingUv) warnings.push(`${missingUv} primitive(s) have no TEXCOORD_0: their uvs are 0`);

  const { renormalized, zeroWeight } = normalizeSkinWeights(mesh.joints, mesh.weights, boneCount, `${file}: skin weights`);
  if (renormalized) warnings.push(`${renormalized} vertex weight set(s) did not sum to 1: renormalised`);
  if (zeroWeight) warnings.push(`${zeroWeight} vertex(es) had no weight at all: bound 100% to their first joint`);

  const skeleton: SkeletonDesc = {
    names, parents, restTranslations, restRotations, restScales,
    inverseBindMatrices: ibms,
    rootMatrix,
  };
  skeleton.tails = computeTails(scene, boneNodes, boneOfNode, skeleton, mesh, worldInv);

  const model: CharacterModel = { name: scene.name, skeleton, mesh };
  if (scene.json !== undefined) {
    // VRMC_springBone (issue 10): matched to bones by glTF node index, the same on both routes
    const colliders = readVrmColliders(scene.json, boneNodes.map((n) => nodes[n].index), names, file, warnings);
    if (colliders.length) model.colliders = colliders;
  }
  if (scene.animations && scene.animations.length) {
    model.clips = buildClips(scene.animations, {
      parents: nodes.map((n) => n.parent),
      worlds: nodes.map((n) => n.world),
      boneOfNode, boneNodes, boneParents: parents, rootMatrix,
      label: (n) => `nodes[${nodes[n].index}]${nodes[n].name ? ` '${nodes[n].name}'` : ''}`,
    }, warnings);
  }
  const report: LoadReport = {
    file,
    meshes: scene.counts.meshes, primitives: scene.counts.primitives, skins: scene.counts.skins,
    joints: boneCount, vertices: vertexTotal, triangles: indexTotal / 3,
    warnings, skipped, parts,
  };
  return { model, report, boneNodes };
}

function countSet(a: Uint8Array): number {
  let n = 0;
  for (let i = 0; i < a.length; i++) n += a[i];
  return n;
}

/** Positions by M, normals by M's inverse transpose (renormalised). In place. */
function transformInPlace(p: ScenePrimitive, M: Float64Array): void {
  const v = new Float64Array(3);
  for (let i = 0; i < p.positions.length; i += 3) {
    v[0] = p.positions[i]; v[1] = p.positions[i + 1]; v[2] = p.positions[i + 2];
    mat4.transformPoint(v, M, v);
    p.positions[i] = v[0]; p.positions[i + 1] = v[1]; p.positions[i + 2] = v[2];
  }
  if (!p.normals) return;
  const inv = mat4.create();
  if (!mat4.invert(inv, M)) throw new ElasticFFDError(p.where, 'singular transform into bind space');
  // normal matrix = transpose(inverse(M)) (upper 3x3)
  const nm = mat4.create();
  for (let r = 0; r < 3; r++) for (let col = 0; col < 3; col++) nm[col * 4 + r] = inv[r * 4 + col];
  for (let i = 0; i < p.normals.length; i += 3) {
    v[0] = p.normals[i]; v[1] = p.normals[i + 1]; v[2] = p.normals[i + 2];
    mat4.transformDirection(v, nm, v);
    const l = Math.hypot(v[0], v[1], v[2]) || 1;
    p.normals[i] = v[0] / l; p.normals[i + 1] = v[1] / l; p.normals[i + 2] = v[2] / l;
  }
}

/** Area-weighted unit vertex normals of a triangle list; a vertex on no triangle gets (0, 0, 1). */
export function computeNormals(positions: ArrayLike<number>, indices: ArrayLike<number>): Float32Array {
  const n = positions.length / 3;
  const acc = new Float64Array(n * 3);
  for (let i = 0; i + 2 < indices.length; i += 3) {
    const a = indices[i] * 3, b = indices[i + 1] * 3, c = indices[i + 2] * 3;
    const ux = positions[b] - positions[a], uy = positions[b + 1] - positions[a + 1], uz = positions[b + 2] - positions[a + 2];
    const vx = positions[c] - positions[a], vy = positions[c + 1] - positions[a + 1], vz = positions[c + 2] - positions[a + 2];
    // cross product: twice the triangle's area along its normal (area weighting for free)
    const nx = uy * vz - uz * vy, ny = uz * vx - ux * vz, nz = ux * vy - uy * vx;
    for (const o of [a, b, c]) { acc[o] += nx; acc[o + 1] += ny; acc[o + 2] += nz; }
  }
  const out = new Float32Array(n * 3);
  for (let v = 0; v < n; v++) {
    const x = acc[v * 3], y = acc[v * 3 + 1], z = acc[v * 3 + 2];
    const l = Math.hypot(x, y, z);
    if (l > 0) { out[v * 3] = x / l; out[v * 3 + 1] = y / l; out[v * 3 + 2] = z / l; } else out[v * 3 + 2] = 1;
  }
  return out;
}

/**
 * Tails of leaf bones, in each bone's local space (NaN triples elsewhere).
 * From an empty child node when there is one, else from the mesh (see the
 * design note at the top).
 */
function computeTails(
  scene: SceneDesc, boneNodes: number[], boneOfNode: Int32Array, skeleton: SkeletonDesc,
  mesh: SkinnedMeshDesc, worldInv: Float64Array[],
): Float64Array {
  const { nodes } = scene;
  const B = boneNodes.length;
  const tails = new Float64Array(B * 3).fill(NaN);
  const hasChild = new Uint8Array(B);
  for (let b = 0; b < B; b++) if (skeleton.parents[b] >= 0) hasChild[skeleton.parents[b]] = 1;
  const head = (b: number): [number, number, number] => {
    const w = nodes[boneNodes[b]].world;
    return [w[12], w[13], w[14]];
  };
  const need: number[] = [];
  const v = new Float64Array(3);
  for (let b = 0; b < B; b++) {
    if (hasChild[b]) continue;
    const node = nodes[boneNodes[b]];
    const end = node.children.find((c) => nodes[c].empty && boneOfNode[c] < 0);
    if (end !== undefined) {
      const w = nodes[end].world;
      v[0] = w[12]; v[1] = w[13]; v[2] = w[14];
      mat4.transformPoint(v, worldInv[b], v);
      if (Math.hypot(v[0], v[1], v[2]) > 0) { tails.set(v, b * 3); continue; }
    }
    need.push(b);
  }
  if (need.length === 0) return tails;
  // Estimate from the mesh: rest positions of the vertices bound mostly to the bone.
  const dirs = new Map<number, [number, number, number]>();
  for (const b of need) {
    const h = head(b);
    const p = skeleton.parents[b];
    let d: [number, number, number] | null = null;
    if (p >= 0) {
      const ph = head(p);
      const dx = h[0] - ph[0], dy = h[1] - ph[1], dz = h[2] - ph[2];
      const l = Math.hypot(dx, dy, dz);
      if (l > 0) d = [dx / l, dy / l, dz / l];
    }
    if (!d) {
      // no parent direction: the bone's own +Y axis (glTF exporters point bones along +Y)
      const w = nodes[boneNodes[b]].world;
      const l = Math.hypot(w[4], w[5], w[6]) || 1;
      d = [w[4] / l, w[5] / l, w[6] / l];
    }
    dirs.set(b, d);
  }
  // Per vertex: the skin matrix sum_j w_j * (W_j * IBM_j), with each joint's W_j * IBM_j made once
  // (the same product, so the same bits, as making it per influence: that took ~28 of the ~64 ms of
  // building CesiumMan's model in a CPU profile of `elastic-ffd inspect`, ~5 ms after). Only the 12
  // entries mat4.transformPoint reads are summed, in scalars, and the point transformed as it does
  // (the same operations in the same order, so the same bits): this loop runs once, mostly before V8
  // optimises it, where each array access and each boxed float counts: on inspect CesiumMan.glb the
  // 16-entry sum in a Float64Array took ~3% of the samples of 5 CPU profiles in computeTails and ~2%
  // more inlined into its caller (19:06 UTC), and allocated ~7.2 MB of heap numbers (of ~47 MB in all;
  // ~5.0 MB after: a sampling heap profile that keeps collected objects, 19:12 UTC).
  const extent = new Map<number, number>();
  const jointSkin = new Float64Array(B * 16), made = new Uint8Array(B);
  const dirOf: ([number, number, number] | undefined)[] = new Array(B);
  for (const [b, d] of dirs) dirOf[b] = d;
  const nv = mesh.positions.length / 3;
  for (let i = 0; i < nv; i++) {
    let best = -1, bw = 0;
    for (let s = 0; s < MAX_INFLUENCES; s++) {
      const w = mesh.weights[i * MAX_INFLUENCES + s];
      if (w > bw) { bw = w; best = mesh.joints[i * MAX_INFLUENCES + s]; }
    }
    const d = bw < 0.5 ? undefined : dirOf[best];
    if (d === undefined) continue;
    // rest world position: sum_j w_j * W_j * IBM_j * p (s<row><col>: the skin matrix, column-major m[col * 4 + row])
    let s00 = 0, s10 = 0, s20 = 0, s01 = 0, s11 = 0, s21 = 0, s02 = 0, s12 = 0, s22 = 0, s03 = 0, s13 = 0, s23 = 0;
    for (let s = 0; s < MAX_INFLUENCES; s++) {
      const w = mesh.weights[i * MAX_INFLUENCES + s];
      if (w === 0) continue;
      const j = mesh.joints[i * MAX_INFLUENCES + s];
      if (!made[j]) { mat4.multiply(jointSkin.subarray(j * 16, j * 16 + 16), nodes[boneNodes[j]].world, skeleton.inverseBindMatrices.subarray(j * 16, j * 16 + 16)); made[j] = 1; }
      const o = j * 16;
      s00 += w * jointSkin[o]; s10 += w * jointSkin[o + 1]; s20 += w * jointSkin[o + 2];
      s01 += w * jointSkin[o + 4]; s11 += w * jointSkin[o + 5]; s21 += w * jointSkin[o + 6];
      s02 += w * jointSkin[o + 8]; s12 += w * jointSkin[o + 9]; s22 += w * jointSkin[o + 10];
      s03 += w * jointSkin[o + 12]; s13 += w * jointSkin[o + 13]; s23 += w * jointSkin[o + 14];
    }
    const px = mesh.positions[i * 3], py = mesh.positions[i * 3 + 1], pz = mesh.positions[i * 3 + 2];
    const hw = nodes[boneNodes[best]].world;
    const e = (s00 * px + s01 * py + s02 * pz + s03 - hw[12]) * d[0] + (s10 * px + s11 * py + s12 * pz + s13 - hw[13]) * d[1] + (s20 * px + s21 * py + s22 * pz + s23 - hw[14]) * d[2];
    if (e > (extent.get(best) ?? 0)) extent.set(best, e);
  }
  for (const b of need) {
    const e = extent.get(b);
    if (!e) continue;
    const h = head(b), d = dirs.get(b)!;
    v[0] = h[0] + d[0] * e; v[1] = h[1] + d[1] * e; v[2] = h[2] + d[2] * e;
    mat4.transformPoint(v, worldInv[b], v);
    tails.set(v, b * 3);
  }
  return tails;
}
