// Node-side input/output: glTF loading (gltf-transform), rig and vertex-list files.
export * from '../core/scene/report.ts';
export * from './gltf.ts';
export { buildCharacterModel, computeNormals } from '../core/scene/model-builder.ts';
export type { SceneDesc, SceneNode, ScenePrimitive, SceneSkin } from '../core/scene/model-builder.ts';
export * from './rig-io.ts';
export * from './load-character.ts';
