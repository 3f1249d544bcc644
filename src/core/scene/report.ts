/**
 * What a loader says about the file it read (glTF through `@gltf-transform/core`
 * in Node, or a three.js scene in the browser): counts, and everything that
 * could not be made elastic. Nothing is dropped silently: a primitive that is
 * not loaded is named in `skipped`, anything changed on the way (weights
 * renormalised, normals computed, morph targets ignored) in `warnings`.
 *
 * Plain data with no Node or three.js import, so the three.js adapter and the
 * web app can use the same type.
 */
export interface LoadedPart {
  /** Human-readable source, e.g. `meshes[0] 'Cesium_Man'.primitives[0]`. */
  where: string;
  /** Index of the source mesh (glTF `meshes[i]`; for three.js the index of the Mesh object in traversal order). */
  mesh: number;
  /** Primitive index within the mesh (0 for three.js meshes). */
  primitive: number;
  /** Name of the node (Object3D) that instances the mesh. */
  node: string;
  /** Index of the source skin, or -1 for a rigid mesh hanging from a bone. */
  skin: number;
  /** For a rigid mesh: the bone it is bound to (100%). */
  bone?: string;
  firstVertex: number;
  vertexCount: number;
  /** Range in `mesh.indices` (also `mesh.groups[k]`). */
  firstIndex: number;
  indexCount: number;
  /** Material index (glTF `materials[i]`, or the order of first use for three.js); -1 = none. */
  material: number;
}

export interface LoadReport {
  /** The file (or scene) name, as given to the loader. */
  file: string;
  /** Meshes, primitives and skins in the source (what the file holds, loaded or not). */
  meshes: number;
  primitives: number;
  skins: number;
  /** Bones, vertices and triangles of the loaded `CharacterModel`. */
  joints: number;
  vertices: number;
  triangles: number;
  /** Things changed or ignored on the way (counts of renormalised weights, computed normals, morph targets, animations...). */
  warnings: string[];
  /** Primitives / meshes not loaded, each with the reason. */
  skipped: string[];
  /** One entry per merged source primitive, in the order of the merged mesh. */
  parts: LoadedPart[];
}
