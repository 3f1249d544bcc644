/**
 * Vertex-list files (paper section 3, selection mode b): a per-model list of
 * the vertices a bone's lattice deforms, read at run time.
 *
 *   {"bone": "forearm.L", "vertices": [12, 13, 14]}
 *
 * Indices refer to the loaded model's merged mesh (the order of
 * `CharacterModel.mesh`, which `elastic-ffd inspect` prints per part).
 * Errors name the array index at fault (`list.json: vertices[3]`). Pure data
 * checking; reading the file is src/io's job (`readVertexListFile`).
 */
import { ElasticFFDError } from '../errors.ts';
import { resolveBoneName, unknownBoneMessage } from './rigfile.ts';

export interface VertexList {
  /** Bone index in the skeleton. */
  bone: number;
  /** Vertex indices, in the file's order, each once. */
  vertices: Uint32Array;
}

export function parseVertexList(json: unknown, boneNames: readonly string[], vertexCount: number, where: string): VertexList {
  if (!Number.isInteger(vertexCount) || vertexCount < 0) throw new ElasticFFDError(`${where}: vertexCount`, `expected a vertex count (an integer >= 0), got ${vertexCount}`);
  if (typeof json !== 'object' || json === null || Array.isArray(json)) {
    throw new ElasticFFDError(where, 'expected a vertex list: {"bone": "<bone name>", "vertices": [<vertex index>, ...]}');
  }
  const o = json as Record<string, unknown>;
  for (const k of Object.keys(o)) {
    if (k !== 'bone' && k !== 'vertices' && k !== 'comment' && !k.startsWith('$')) {
      throw new ElasticFFDError(`${where}: ${k}`, "unknown field (expected 'bone' and 'vertices')");
    }
  }
  if (typeof o.bone !== 'string' || o.bone === '') throw new ElasticFFDError(`${where}: bone`, 'expected the name of the bone whose lattice uses the list');
  const bone = resolveBoneName(o.bone, boneNames);
  if (bone < 0) throw new ElasticFFDError(`${where}: bone`, unknownBoneMessage(o.bone, boneNames));
  if (!Array.isArray(o.vertices)) throw new ElasticFFDError(`${where}: vertices`, 'expected an array of vertex indices');
  const list = o.vertices as unknown[];
  if (list.length === 0) throw new ElasticFFDError(`${where}: vertices`, 'expected at least one vertex index');
  const vertices = new Uint32Array(list.length);
  const firstAt = new Int32Array(vertexCount).fill(-1);
  for (let k = 0; k < list.length; k++) {
    const v = list[k];
    const at = `${where}: vertices[${k}]`;
    if (typeof v !== 'number' || !Number.isInteger(v)) throw new ElasticFFDError(at, `expected an integer vertex index, got ${JSON.stringify(v)}`);
    if (v < 0 || v >= vertexCount) throw new ElasticFFDError(at, `vertex index ${v} out of range (the mesh has ${vertexCount} vertices: 0..${vertexCount - 1})`);
    if (firstAt[v] >= 0) throw new ElasticFFDError(at, `vertex ${v} is listed twice (first at vertices[${firstAt[v]}])`);
    firstAt[v] = k;
    vertices[k] = v;
  }
  return { bone, vertices };
}

/** The JSON text of a vertex-list file (what `parseVertexList` reads back). */
export function formatVertexList(boneName: string, vertices: ArrayLike<number>): string {
  return `{"bone": ${JSON.stringify(boneName)}, "vertices": [${Array.from(vertices).join(', ')}]}\n`;
}
