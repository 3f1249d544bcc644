/**
 * Checks on a glTF document's JSON that the Node reader (src/io/gltf.ts) and
 * the web app's loader (app/gltf-check.ts) both make, so that they report the
 * same cause in the same words: a required extension neither can decode, and
 * a buffer that cannot be read. Pure (no file system, no DOM).
 */
import { ElasticFFDError } from '../errors.ts';

interface JsonWithExtensions { extensionsRequired?: unknown; buffers?: { uri?: unknown }[] }

/**
 * Throws ElasticFFDError(`${file}: extensionsRequired[i]`, ...) for the first
 * required extension not in `supported` (what this reader can decode).
 */
export function checkRequiredExtensions(json: unknown, file: string, supported: readonly string[]): void {
  const req = (json as JsonWithExtensions | null)?.extensionsRequired;
  if (!Array.isArray(req)) return;
  req.forEach((name, i) => {
    if (typeof name === 'string' && supported.includes(name)) return;
    const reads = supported.length ? `it reads ${supported.join(', ')}` : 'it reads no glTF extension';
    throw new ElasticFFDError(`${file}: extensionsRequired[${i}]`, `unsupported extension '${String(name)}': the file cannot be read without it (${reads})`);
  });
}

/** The error for buffer `index` with URI `uri` that could not be read, and why. */
export function bufferReadError(file: string, index: number, uri: string, why: string): ElasticFFDError {
  return new ElasticFFDError(`${file}: buffers[${index}].uri`, `cannot read buffer '${uri}': ${why}`);
}

/** Buffers that live in other files (not data: URIs, not the GLB's own chunk): index and URI. */
export function externalBuffers(json: unknown): { index: number; uri: string }[] {
  const buffers = (json as JsonWithExtensions | null)?.buffers;
  if (!Array.isArray(buffers)) return [];
  const out: { index: number; uri: string }[] = [];
  buffers.forEach((b, index) => { if (b && typeof b.uri === 'string' && !b.uri.startsWith('data:')) out.push({ index, uri: b.uri }); });
  return out;
}
