/**
 * Reading rig description files and vertex-list files from disk (Node). The
 * checking itself is in src/core/rig (`parseRig`, `parseVertexList`); this
 * module reads the JSON, names the file in every error, and resolves the
 * vertex-list files a rig refers to (`selection: {"mode": "list", "file": ...}`)
 * into inline vertex lists, so that the runtime never touches the disk.
 *
 * A vertex-list path is relative to the rig file and must stay inside the rig
 * file's folder (same rule as glTF buffer URIs: no absolute paths, no `..`
 * escape, no URI scheme).
 */
import { dirname, resolve } from 'node:path';
import { ElasticFFDError } from '../core/errors.ts';
import { parseRig } from '../core/rig/rigfile.ts';
import type { RigSkeleton } from '../core/rig/rigfile.ts';
import type { RigDesc } from '../core/rig/types.ts';
import { parseVertexList } from '../core/rig/vertex-list.ts';
import type { VertexList } from '../core/rig/vertex-list.ts';
import { resourcePath } from './gltf.ts';
import { readJsonInput } from './input.ts';

async function readJsonFile(path: string, what: string): Promise<unknown> {
  return readJsonInput(path, what);
}

/** Reads and checks a vertex-list file against a model's bone names and vertex count. */
export async function readVertexListFile(path: string, boneNames: readonly string[], vertexCount: number): Promise<VertexList> {
  return parseVertexList(await readJsonFile(path, 'vertex-list file'), boneNames, vertexCount, path);
}

/**
 * Reads a rig file, checks it against the skeleton (`parseRig`), and replaces
 * each `selection.file` by the list it holds (`selection.vertices`), checked
 * against `vertexCount`; the list's bone must be the lattice's bone.
 */
export async function readRigFile(path: string, skeleton: RigSkeleton, vertexCount: number): Promise<RigDesc> {
  const where = path;
  const rig = parseRig(await readJsonFile(path, 'rig file'), skeleton, where, { vertexCount });
  const dir = dirname(resolve(path));
  for (let i = 0; i < rig.lattices.length; i++) {
    const lattice = rig.lattices[i];
    const sel = lattice.selection;
    if (sel.mode !== 'list' || sel.file === undefined) continue;
    const at = `${where}: lattices[${i}].selection.file`;
    const full = resourcePath(sel.file, dir, at);
    if (full === null) throw new ElasticFFDError(at, 'expected the path of a vertex-list file, not a data: URI');
    let list: VertexList;
    try {
      list = await readVertexListFile(full, skeleton.names, vertexCount);
    } catch (e) {
      // the list file cannot be read (missing, a folder...): the rig's field that names it is at fault, so
      // name it (an error inside a list that was read names the list file's own field, as it should)
      const read = `${full}: cannot read the vertex-list file: `;
      if (e instanceof ElasticFFDError && e.where === full && e.message.startsWith(read)) {
        throw new ElasticFFDError(at, `cannot read the vertex-list file '${sel.file}' (${full}): ${e.message.slice(read.length)}`);
      }
      throw e;
    }
    const listBone = skeleton.names[list.bone];
    if (listBone !== lattice.bone) {
      throw new ElasticFFDError(at, `the vertex list '${sel.file}' is for bone '${listBone}', but the lattice is on '${lattice.bone}'`);
    }
    lattice.selection = { mode: 'list', file: sel.file, vertices: Array.from(list.vertices) };
  }
  return rig;
}
