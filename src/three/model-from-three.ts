/**
 * Builds a `CharacterModel` from a scene that three.js loaded (`GLTFLoader`),
 * for the web app's drag-and-drop: its SkinnedMeshes, `skeleton.bones` and
 * `skeleton.boneInverses`, and the plain Meshes that hang from a bone.
 *
 * Design note: the scene is described as a `SceneDesc` (nodes with world
 * matrices, skins, primitives in traversal order) and handed to the same
 * builder as the Node loader (`src/core/scene/model-builder.ts`, pure TypeScript with
 * no Node import), so both paths agree on bone order, vertex order and
 * bind-space positions. Differences that come from three.js itself:
 * - names: three.js sanitises node names (`Foot.L` -> `FootL`, `Bone.001` ->
 *   `Bone001`) and renames duplicates (`Torso` -> `Torso_1`). The rig parser
 *   and the auto-rigger accept both spellings.
 * - at most 4 influences per vertex (GLTFLoader reads JOINTS_0/WEIGHTS_0 only)
 *   and weights already normalised by GLTFLoader.
 * - the bind space is `bindMatrix * position` (three.js's "attached" bind mode;
 *   GLTFLoader binds with the identity, which is glTF's own bind space).
 * Pass GLTFLoader's `parser.associations` to name unnamed joints
 * `joint_<glTF node index>` and to number meshes and materials as the file
 * does, exactly as the Node loader; without it, traversal order is used.
 * Pass `parser.json` too to read the file's VRMC_springBone colliders.
 */
import type { AnimationClip as ThreeAnimationClip, BufferAttribute, BufferGeometry, InterleavedBufferAttribute, Material, Mesh, Object3D, Skeleton, SkinnedMesh } from 'three';
import { InterpolateDiscrete, InterpolateLinear, PropertyBinding } from 'three';
import type { ChannelPath, Interpolation } from '../core/anim/clip.ts';
import { ElasticFFDError } from '../core/errors.ts';
import type { CharacterModel } from '../core/model.ts';
import { MAX_INFLUENCES } from '../core/model.ts';
import { buildCharacterModel } from '../core/scene/model-builder.ts';
import type { SceneAnimation, SceneChannel, SceneDesc, SceneNode, ScenePrimitive, SceneSkin } from '../core/scene/model-builder.ts';
import type { LoadReport } from '../core/scene/report.ts';

export type { LoadReport, LoadedPart } from '../core/scene/report.ts';

/** What GLTFLoader records per object in `gltf.parser.associations`. */
export interface ThreeAssociation {
  nodes?: number;
  meshes?: number;
  primitives?: number;
  materials?: number;
}

export interface ModelFromThreeOptions {
  /** GLTFLoader's `gltf.parser.associations` (glTF indices of nodes, meshes, primitives, materials). */
  associations?: Map<unknown, ThreeAssociation>;
  /** Name for messages and the report (default: `name`). */
  file?: string;
  /**
   * GLTFLoader's `gltf.animations`: each becomes a clip of the model (see
   * `threeAnimations` for how tracks are matched to bones). Absent: no clips.
   */
  animations?: readonly ThreeAnimationClip[];
  /**
   * GLTFLoader's `gltf.parser.json` (the file's glTF JSON): its VRMC_springBone
   * colliders become `model.colliders`, read by the same parser as the Node
   * loader (src/core/scene/vrm-colliders.ts) and matched to bones by glTF node
   * index, so it needs `associations` too (without them a warning says the
   * colliders were not read).
   */
  json?: unknown;
}

type Attr = BufferAttribute | InterleavedBufferAttribute;

/**
 * The model and its report, and `bones`: the Object3D of each model bone, in
 * bone order (what `ThreePoseJob` reads when three.js's AnimationMixer drives
 * the scene).
 */
export function modelFromThree(root: Object3D, name: string, options: ModelFromThreeOptions = {}): { model: CharacterModel; report: LoadReport; bones: Object3D[] } {
  const file = options.file ?? name;
  const assoc = options.associations;
  root.updateMatrixWorld(true);

  const objects: Object3D[] = [];
  root.traverse((o) => { objects.push(o); });
  const indexOf = new Map<Object3D, number>(objects.map((o, i) => [o, i]));
  const nodes: SceneNode[] = objects.map((o, i) => {
    const mesh = o as Mesh;
    const nodeIndex = assoc?.get(o)?.nodes;
    for (let k = 0; k < 16; k++) {
      if (!Number.isFinite(o.matrixWorld.elements[k])) throw new ElasticFFDError(`${file}: object '${o.name}'.matrixWorld[${k}]`, `expected a finite number, got ${o.matrixWorld.elements[k]}`);
    }
    return {
      name: o.name ?? '',
      index: nodeIndex ?? i,
      parent: o === root || !o.parent ? -1 : (indexOf.get(o.parent) ?? -1),
      children: o.children.map((c) => indexOf.get(c)!),
      world: Float64Array.from(o.matrixWorld.elements),
      empty: !mesh.isMesh && o.children.length === 0 && !(o as { isCamera?: boolean }).isCamera && !(o as { isLight?: boolean }).isLight,
      where: `${file}: object '${o.name}'`,
    };
  });

  const warnings: string[] = [];
  const skipped: string[] = [];
  const skeletons: Skeleton[] = [];
  const skins: SceneSkin[] = [];
  const materialIndex = new Map<Material, number>();
  const primitives: ScenePrimitive[] = [];
  let meshCount = 0, morphs = 0, multiMaterial = 0, detached = 0;

  for (let i = 0; i < objects.length; i++) {
    const o = objects[i];
    const m = o as Mesh;
    if (!m.isMesh) {
      if ((o as { isLine?: boolean }).isLine || (o as { isPoints?: boolean }).isPoints) {
        skipped.push(`${file}: object '${o.name}': lines/points are not a triangle mesh: not loaded`);
      }
      continue;
    }
    const meshNumber = assoc?.get(o)?.meshes ?? meshCount;
    const primNumber = assoc?.get(o)?.primitives ?? 0;
    meshCount++;
    const where = `${file}: mesh '${o.name}'`;
    const geo = m.geometry as BufferGeometry;
    const pos = geo.getAttribute('position') as Attr | undefined;
    if (!pos) { skipped.push(`${where}: no position attribute`); continue; }
    const n = pos.count;
    const positions = readAttr(pos, 3, `${where}.geometry.attributes.position`);
    const nrmAttr = geo.getAttribute('normal') as Attr | undefined;
    const normals = nrmAttr && nrmAttr.count === n ? readAttr(nrmAttr, 3, `${where}.geometry.attributes.normal`) : null;
    const uvAttr = geo.getAttribute('uv') as Attr | undefined;
    const uvs = uvAttr && uvAttr.count === n ? readAttr(uvAttr, 2, `${where}.geometry.attributes.uv`) : null;
    const colAttr = geo.getAttribute('color') as Attr | undefined;
    let colors: Float32Array | null = null;
    if (colAttr && colAttr.count === n) {
      colors = new Float32Array(n * 3);
      for (let v = 0; v < n; v++) { colors[v * 3] = colAttr.getX(v); colors[v * 3 + 1] = colAttr.getY(v); colors[v * 3 + 2] = colAttr.getZ(v); }
    }
    let indices: Uint32Array;
    if (geo.index) {
      indices = Uint32Array.from(geo.index.array as ArrayLike<number>);
      indices = indices.subarray(0, indices.length - (indices.length % 3));
    } else {
      indices = new Uint32Array(n - (n % 3));
      for (let v = 0; v < indices.length; v++) indices[v] = v;
    }
    if (geo.morphAttributes?.position?.length) morphs++;
    let material = -1;
    const mat = Array.isArray(m.material) ? m.material[0] : m.material;
    if (Array.isArray(m.material) && m.material.length > 1) multiMaterial++;
    if (mat) {
      const fromFile = assoc?.get(mat)?.materials;
      if (fromFile !== undefined) material = fromFile;
      else {
        if (!materialIndex.has(mat)) materialIndex.set(mat, materialIndex.size);
        material = materialIndex.get(mat)!;
      }
    }

    let skin = -1;
    let joints: Uint16Array | null = null, weights: Float32Array | null = null;
    let bindMatrix: Float64Array | null = null;
    const sm = o as SkinnedMesh;
    if (sm.isSkinnedMesh && sm.skeleton) {
      let s = skeletons.indexOf(sm.skeleton);
      if (s < 0) {
        s = skeletons.length;
        skeletons.push(sm.skeleton);
        const bones = sm.skeleton.bones;
        const ibm = new Float64Array(bones.length * 16);
        const jointNodes = bones.map((b, k) => {
          const bi = indexOf.get(b);
          if (bi === undefined) throw new ElasticFFDError(`${where}.skeleton.bones[${k}]`, `bone '${b.name}' is not in the scene under the given root`);
          const inv = sm.skeleton.boneInverses[k];
          if (!inv) throw new ElasticFFDError(`${where}.skeleton.boneInverses[${k}]`, 'missing inverse bind matrix');
          for (let e = 0; e < 16; e++) {
            const x = inv.elements[e];
            if (!Number.isFinite(x)) throw new ElasticFFDError(`${where}.skeleton.boneInverses[${k}][${e}]`, `expected a finite number, got ${x}`);
            ibm[k * 16 + e] = x;
          }
          return bi;
        });
        skins.push({ joints: jointNodes, inverseBindMatrices: ibm, where: `${file}: skeleton of '${o.name}'` });
      }
      skin = s;
      const si = geo.getAttribute('skinIndex') as Attr | undefined;
      const sw = geo.getAttribute('skinWeight') as Attr | undefined;
      if (si && sw && si.count === n && sw.count === n) {
        joints = new Uint16Array(n * MAX_INFLUENCES);
        weights = new Float32Array(n * MAX_INFLUENCES);
        for (let v = 0; v < n; v++) {
          for (let k = 0; k < 4; k++) {
            const j = si.getComponent(v, k), w = sw.getComponent(v, k);
            if (!Number.isFinite(w) || w < 0) throw new ElasticFFDError(`${where}.geometry.attributes.skinWeight[${v}][${k}]`, `expected a finite weight >= 0, got ${w}`);
            joints[v * MAX_INFLUENCES + k] = j;
            weights[v * MAX_INFLUENCES + k] = w;
          }
        }
      }
      if (sm.bindMode === 'detached') detached++;
      bindMatrix = Float64Array.from(sm.bindMatrix.elements);
    }
    primitives.push({
      where, mesh: meshNumber, primitive: primNumber, node: i, skin,
      positions, normals, uvs, colors, indices, joints, weights, material, bindMatrix,
    });
  }
  if (morphs) warnings.push(`${morphs} mesh(es) have morph targets: ignored (the base shape is used)`);
  if (multiMaterial) warnings.push(`${multiMaterial} mesh(es) with several materials: kept as one group with the first material`);
  if (detached) warnings.push(`${detached} skinned mesh(es) in detached bind mode: loaded with their bind matrix as if attached`);
  if (skins.length) warnings.push('three.js: at most 4 influences per vertex (GLTFLoader reads JOINTS_0/WEIGHTS_0 only)');

  let json = options.json;
  if (json !== undefined && !assoc) {
    const ext = (json as { extensions?: { VRMC_springBone?: unknown } } | null)?.extensions?.VRMC_springBone;
    if (ext !== undefined) warnings.push('extensions.VRMC_springBone: colliders not read (pass GLTFLoader\'s parser.associations to match them to bones)');
    json = undefined;
  }
  const desc: SceneDesc = {
    file, name, nodes, roots: [0], skins, primitives, json,
    counts: { meshes: meshCount, primitives: meshCount, skins: skins.length },
    warnings, skipped,
    animations: options.animations ? threeAnimations(options.animations, objects, root, file, warnings) : undefined,
  };
  const built = buildCharacterModel(desc);
  return { model: built.model, report: built.report, bones: built.boneNodes.map((n) => objects[n]) };
}

function readAttr(a: Attr, size: number, where: string): Float32Array {
  const n = a.count;
  const out = new Float32Array(n * size);
  for (let v = 0; v < n; v++) {
    for (let k = 0; k < size; k++) {
      const x = a.getComponent(v, k);
      if (!Number.isFinite(x)) throw new ElasticFFDError(`${where}[${v}][${k}]`, `expected a finite number, got ${x}`);
      out[v * size + k] = x;
    }
  }
  return out;
}

const TRACK_PATHS: Record<string, ChannelPath | 'weights'> = { position: 'translation', quaternion: 'rotation', scale: 'scale', morphTargetInfluences: 'weights' };

/**
 * three.js AnimationClips (as GLTFLoader makes them) as scene animations.
 * - A track `<node>.<property>` targets the object that three.js's
 *   `PropertyBinding.findNode` would bind: the root, else the first object in
 *   depth-first order whose (sanitised) name or uuid is `<node>` (GLTFLoader
 *   names a track after the node's name, or its uuid when it has none).
 * - position / quaternion / scale are translation / rotation / scale;
 *   morphTargetInfluences are morph weights (reported, not used); a track on
 *   any other property, or on no object under `root`, is reported.
 * - Interpolation: InterpolateDiscrete is STEP, InterpolateLinear LINEAR, and
 *   a track carrying GLTFLoader's CUBICSPLINE interpolant factory is
 *   CUBICSPLINE (values in glTF's in-tangent, value, out-tangent layout, as
 *   GLTFLoader keeps them). InterpolateSmooth (three's own Catmull-Rom, not a
 *   glTF mode) is reported and not used.
 * - GLTFLoader names an unnamed glTF animation `animation_<index>`; that name
 *   at its own index is read as unnamed, so that the clip is `clip<index>` as
 *   on the Node route.
 */
export function threeAnimations(clips: readonly ThreeAnimationClip[], objects: readonly Object3D[], root: Object3D, file: string, warnings: string[]): SceneAnimation[] {
  const byName = new Map<string, number>();
  objects.forEach((o, i) => {
    if (o.name && !byName.has(o.name)) byName.set(o.name, i);
    if (!byName.has(o.uuid)) byName.set(o.uuid, i);
  });
  const unused: string[] = [];
  const out = clips.map((clip, ci) => {
    const where = `${file}: animations[${ci}]${clip.name ? ` '${clip.name}'` : ''}`;
    const channels: SceneChannel[] = [];
    clip.tracks.forEach((track, ti) => {
      const tw = `${where}.tracks[${ti}] '${track.name}'`;
      const parsed = PropertyBinding.parseTrackName(track.name);
      const node = parsed.nodeName === root.name || parsed.nodeName === root.uuid ? 0 : byName.get(parsed.nodeName ?? '');
      const path = TRACK_PATHS[parsed.propertyName];
      if (node === undefined) { unused.push(`${tw}: no object of that name under the root`); return; }
      if (!path || parsed.propertyIndex !== undefined || parsed.objectName !== undefined) { unused.push(`${tw}: property '${parsed.propertyName}' is not a transform`); return; }
      const factory = (track as unknown as { createInterpolant?: { isInterpolantFactoryMethodGLTFCubicSpline?: boolean } }).createInterpolant;
      let interpolation: Interpolation;
      if (factory?.isInterpolantFactoryMethodGLTFCubicSpline) interpolation = 'CUBICSPLINE';
      else if (track.getInterpolation() === InterpolateDiscrete) interpolation = 'STEP';
      else if (track.getInterpolation() === InterpolateLinear) interpolation = 'LINEAR';
      else { unused.push(`${tw}: three.js smooth (Catmull-Rom) interpolation is not a glTF interpolation`); return; }
      channels.push({ node, path, interpolation, times: Float32Array.from(track.times), values: Float32Array.from(track.values), where: tw });
    });
    const unnamed = clip.name === `animation_${ci}`;
    return { name: unnamed ? '' : clip.name, index: ci, channels, where };
  });
  if (unused.length) warnings.push(`animations: ${unused.length} track(s) not used: ${unused.join('; ')}`);
  return out;
}
