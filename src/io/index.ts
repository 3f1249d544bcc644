// Node-side input/output: glTF loading (gltf-transform), rig and vertex-list files.
export * from '../core/scene/report.ts';
export * from './gltf.ts';
export { buildCharacterModel, computeNormals } from '../core/scene/model-builder.ts';
export type { SceneDesc, SceneNode, ScenePrimitive, SceneSkin } from '../core/scene/model-builder.ts';
export * from './rig-io.ts';
export * from './load-character.ts';
// Hardened input reading (issue 15): file errors in words, BOM, JSON depth walk; glTF pre-pass limits.
export { fsReason, readTextInput, parseJsonInput, readJsonInput } from './input.ts';
export { GLTF_LIMITS, FLOAT32_MAX, resolveGltfLimits, type GltfLimits } from './gltf-check.ts';
