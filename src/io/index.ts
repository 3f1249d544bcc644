// Node-side input/output: glTF loading (gltf-transform), rig and vertex-list files.
export * from './report.ts';
export * from './gltf.ts';
export { buildCharacterModel, computeNormals } from './model-builder.ts';
export type { SceneDesc, SceneNode, ScenePrimitive, SceneSkin } from './model-builder.ts';
export * from './rig-io.ts';
export * from './load-character.ts';
