/**
 * A first look at a dropped file, before the glTF loader is even fetched:
 * that it is glTF at all, and the causes GLTFLoader would report in its own
 * terms or not at all (a .gltf whose .bin did not come with it reads as
 * `vertex index 8508 out of range`): a buffer in another file, a required
 * extension it cannot decode. Said in the CLI's words (src/core/scene/gltf-json.ts).
 */
import { bufferReadError, checkRequiredExtensions, externalBuffers } from 'elastic-ffd/core';

const GLB_MAGIC = 0x46546c67; // 'glTF' little-endian

/**
 * Required extensions GLTFLoader decodes without an extra decoder (the app
 * sets no DRACOLoader, KTX2Loader or meshopt decoder).
 */
export const APP_EXTENSIONS: readonly string[] = [
  'KHR_mesh_quantization', 'KHR_texture_transform', 'KHR_materials_unlit', 'KHR_materials_emissive_strength',
  'KHR_materials_ior', 'KHR_materials_specular', 'KHR_materials_transmission', 'KHR_materials_volume',
  'KHR_materials_clearcoat', 'KHR_materials_sheen', 'KHR_materials_iridescence', 'KHR_materials_anisotropy',
  'KHR_lights_punctual', 'EXT_texture_webp', 'EXT_texture_avif', 'EXT_mesh_gpu_instancing',
];

function glbJson(bytes: ArrayBuffer): unknown {
  const dv = new DataView(bytes);
  if (bytes.byteLength < 20 || dv.getUint32(16, true) !== 0x4e4f534a) return null; // first chunk 'JSON'
  const len = dv.getUint32(12, true);
  if (20 + len > bytes.byteLength) return null;
  try { return JSON.parse(new TextDecoder().decode(new Uint8Array(bytes, 20, len))); } catch { return null; }
}

/** Throws unless the bytes look like a glTF binary or a glTF JSON document that the app can read alone; names the file. */
export function checkGltfBytes(bytes: ArrayBuffer, fileName: string): 'glb' | 'gltf' {
  if (bytes.byteLength === 0) throw new Error(`${fileName}: the file is empty`);
  let kind: 'glb' | 'gltf';
  let json: unknown = null;
  if (bytes.byteLength >= 12 && new DataView(bytes).getUint32(0, true) === GLB_MAGIC) {
    kind = 'glb';
    json = glbJson(bytes);
  } else {
    const head = new TextDecoder().decode(new Uint8Array(bytes, 0, Math.min(64, bytes.byteLength))).trimStart();
    if (!head.startsWith('{')) throw new Error(`${fileName}: not a glTF file (expected a binary .glb starting with "glTF", or a .gltf JSON document)`);
    kind = 'gltf';
    try { json = JSON.parse(new TextDecoder().decode(bytes)); } catch { json = null; }
  }
  if (json) {
    checkRequiredExtensions(json, fileName, APP_EXTENSIONS);
    const ext = externalBuffers(json)[0];
    if (ext) throw bufferReadError(fileName, ext.index, ext.uri, 'a file dropped on the page comes alone: embed the buffers (data: URIs) or use the .glb');
  }
  return kind;
}
