/** A first look at a dropped file, before the glTF loader is even fetched. */

const GLB_MAGIC = 0x46546c67; // 'glTF' little-endian

/** Throws unless the bytes look like a glTF binary or a glTF JSON document; names the file. */
export function checkGltfBytes(bytes: ArrayBuffer, fileName: string): 'glb' | 'gltf' {
  if (bytes.byteLength === 0) throw new Error(`${fileName}: the file is empty`);
  if (bytes.byteLength >= 12 && new DataView(bytes).getUint32(0, true) === GLB_MAGIC) return 'glb';
  const head = new TextDecoder().decode(new Uint8Array(bytes, 0, Math.min(64, bytes.byteLength))).trimStart();
  if (head.startsWith('{')) return 'gltf';
  throw new Error(`${fileName}: not a glTF file (expected a binary .glb starting with "glTF", or a .gltf JSON document)`);
}
