/**
 * Loads a skinned glTF 2.0 character (`.glb`, or `.gltf` with its buffers
 * next to it) into one `CharacterModel`, in Node, with `@gltf-transform/core`.
 *
 * Design note:
 * - The file is read by this module first, so that every buffer and image URI
 *   can be checked before anything is read from it: only data: URIs and
 *   relative paths that stay inside the file's folder are accepted (absolute
 *   paths, `..` escapes, symbolic links that leave the folder and `file:` or
 *   other schemes are refused). A GLB container is split here (12-byte
 *   header, JSON chunk, BIN chunk; a length that runs past the end of the file
 *   is reported as truncated); the glTF content itself is parsed by
 *   gltf-transform (`NodeIO.readJSON`), never by hand.
 * - Images are not needed for deformation: those that exist in the folder are
 *   read (gltf-transform keeps them), a missing one is a warning, not an error.
 * - Everything else (bone order, folding of non-joint nodes, several skins,
 *   rigid attachments, weight normalisation) is in `model-builder.ts`, shared
 *   with the three.js path.
 */
import { readFile, realpath } from 'node:fs/promises';
import { basename, dirname, extname, isAbsolute, relative, resolve, sep } from 'node:path';
import { Accessor, Document, NodeIO, Primitive } from '@gltf-transform/core';
import type { ILogger } from '@gltf-transform/core';
import { ElasticFFDError, assertFiniteArray } from '../core/errors.ts';
import type { CharacterModel } from '../core/model.ts';
import { Skeleton } from '../core/skeleton/skeleton.ts';
import { MAX_INFLUENCES } from '../core/model.ts';
import { buildCharacterModel } from '../core/scene/model-builder.ts';
import type { SceneAnimation, SceneChannel, SceneDesc, SceneNode, ScenePrimitive, SceneSkin } from '../core/scene/model-builder.ts';
import type { LoadReport } from '../core/scene/report.ts';
import { checkGltf, parseJson, resolveGltfLimits, splitGlb } from './gltf-check.ts';
import type { GltfLimits } from './gltf-check.ts';
import { fsReason } from './input.ts';
import { bufferReadError, checkRequiredExtensions } from '../core/scene/gltf-json.ts';

export type { LoadReport, LoadedPart } from '../core/scene/report.ts';

export interface GltfLoadResult {
  model: CharacterModel;
  report: LoadReport;
  /** The gltf-transform document as read (animations, materials and textures are there). */
  document: Document;
}

/** Reads and converts a skinned glTF file. Throws `ElasticFFDError` naming the file (and accessor/node) on bad input. */
export async function loadGltf(path: string, limits: Partial<GltfLimits> = {}): Promise<GltfLoadResult> {
  const { document, warnings, json } = await readGltfDocument(path, limits);
  try {
    // json: VRMC_springBone colliders (issue 10), read by the builder (src/core/scene/vrm-colliders.ts)
    const { model, report } = modelFromDocument(document, path, { warnings, json });
    new Skeleton(model.skeleton, `${path}: skeleton`); // its checks (invertible matrices, order) name the file
    return { model, report, document };
  } catch (err) {
    // the core's checks (skeleton, skin) name the model, not the file: put the file in front
    if (err instanceof ElasticFFDError && !err.where.startsWith(path)) {
      throw new ElasticFFDError(err.where ? `${path}: ${err.where}` : path, err.where ? err.message.slice(err.where.length + 2) : err.message);
    }
    throw err;
  }
}

/**
 * Reads a glTF document safely (URIs checked before reading, see the design
 * note). `warnings` collects gltf-transform's own warnings and missing images.
 */
export async function readGltfDocument(path: string, limits: Partial<GltfLimits> = {}): Promise<{ document: Document; warnings: string[]; json: unknown }> {
  const checkLimits = resolveGltfLimits(limits);
  const file = path;
  let bytes: Uint8Array;
  try {
    bytes = await readFile(path);
  } catch (err) {
    throw new ElasticFFDError(file, `cannot read the file: ${fsReason(err, path)}`);
  }
  const dir = dirname(resolve(path));
  const warnings: string[] = [];
  let json: unknown;
  const resources: Record<string, Uint8Array> = {};
  let glbBin: Uint8Array | null = null;
  if (bytes.length >= 4 && bytes[0] === 0x67 && bytes[1] === 0x6c && bytes[2] === 0x54 && bytes[3] === 0x46) {
    const glb = splitGlb(bytes, file);
    json = glb.json;
    if (glb.bin) resources['@glb.bin'] = glbBin = glb.bin;
  } else {
    const text = new TextDecoder('utf-8').decode(bytes);
    if (!/^\s*[{[]/.test(text.charCodeAt(0) === 0xfeff ? text.slice(1) : text)) throw new ElasticFFDError(file, 'not a glTF file: neither a GLB (it does not start with "glTF") nor JSON');
    json = parseJson(text, file);
  }
  checkGltfJson(json, file);
  // gltf-transform's core reader is used without extensions: none can be decoded
  checkRequiredExtensions(json, file, []);
  const gltf = json as GltfJson;

  // Resources: refuse unsafe URIs before reading anything.
  const buffers = gltf.buffers ?? [];
  for (let i = 0; i < buffers.length; i++) {
    const uri = buffers[i].uri;
    if (uri === undefined) continue;
    const where = `${file}: buffers[${i}].uri`;
    const full = resourcePath(uri, dir, where);
    if (full === null) continue;
    await assertInside(full, dir, where, uri);
    try {
      resources[uri] = await readFile(full);
    } catch (err) {
      // the same words as the app's loader (src/core/scene/gltf-json.ts), the reason in ours (never Node's text)
      const e = err as NodeJS.ErrnoException;
      throw bufferReadError(file, i, uri, e.code === 'ENOENT' ? `no such file beside ${basename(file)}` : fsReason(err, full));
    }
    const want = buffers[i].byteLength;
    if (typeof want === 'number' && resources[uri].byteLength < want) {
      throw new ElasticFFDError(where, `buffer '${uri}' is truncated: ${resources[uri].byteLength} bytes, byteLength says ${want}`);
    }
  }
  const images = gltf.images ?? [];
  for (let i = 0; i < images.length; i++) {
    const uri = images[i].uri;
    if (uri === undefined) continue;
    const where = `${file}: images[${i}].uri`;
    const full = resourcePath(uri, dir, where);
    if (full === null) continue;
    await assertInside(full, dir, where, uri);
    try {
      resources[uri] = await readFile(full);
    } catch {
      warnings.push(`images[${i}] '${uri}' could not be read (textures are not needed for deformation)`);
      resources[uri] = new Uint8Array(0);
    }
  }

  // The pre-pass (src/io/gltf-check.ts): every index, range, count and number, before gltf-transform reads anything.
  checkGltf(gltf, file, { glbBin, resources, fileBytes: bytes.length }, checkLimits);

  const io = new NodeIO().setLogger(collectingLogger(warnings));
  const original = structuredClone(json); // the reader may edit it; extensions it does not know are read from this
  try {
    const document = await io.readJSON({ json: gltf as never, resources: resources as Record<string, Uint8Array<ArrayBuffer>> });
    return { document, warnings, json: original };
  } catch (err) {
    // The pre-pass should leave gltf-transform nothing to refuse: reaching here is a gap in it.
    throw new ElasticFFDError(file, `internal error: the file passed elastic-ffd's checks but gltf-transform could not read it; please report this with the file`);
  }
}

interface GltfJson {
  asset?: { version?: unknown };
  buffers?: { uri?: string; byteLength?: number }[];
  images?: { uri?: string }[];
}

function checkGltfJson(json: unknown, file: string): void {
  if (typeof json !== 'object' || json === null || Array.isArray(json)) throw new ElasticFFDError(file, 'not a glTF file: the JSON is not an object');
  const asset = (json as GltfJson).asset;
  if (!asset || typeof asset !== 'object') throw new ElasticFFDError(file, "not a glTF file: no 'asset' object (glTF requires asset.version)");
  if (typeof asset.version !== 'string' || !/^2\.\d+$/.test(asset.version)) {
    throw new ElasticFFDError(`${file}: asset.version`, `expected glTF "2.x", got ${asset.version === undefined ? 'nothing' : JSON.stringify(asset.version)}`);
  }
  for (const key of ['buffers', 'images'] as const) {
    const a = (json as Record<string, unknown>)[key];
    if (a !== undefined && !Array.isArray(a)) throw new ElasticFFDError(`${file}: ${key}`, 'expected an array');
    if (Array.isArray(a)) a.forEach((b, i) => {
      if (typeof b !== 'object' || b === null) throw new ElasticFFDError(`${file}: ${key}[${i}]`, 'expected an object');
      const uri = (b as { uri?: unknown }).uri;
      if (uri !== undefined && typeof uri !== 'string') throw new ElasticFFDError(`${file}: ${key}[${i}].uri`, 'expected a string');
    });
  }
}

/**
 * The absolute path a resource URI points to, or null for a data: URI.
 * Throws for anything that is not a relative path inside `dir`.
 */
export function resourcePath(uri: string, dir: string, where: string): string | null {
  if (/^data:/i.test(uri)) return null;
  const scheme = /^([a-z][a-z0-9+.-]*):/i.exec(uri);
  if (scheme && !/^[a-z]:[\\/]/i.test(uri)) {
    throw new ElasticFFDError(where, `refused URI '${uri}': the '${scheme[1]}:' scheme is not allowed (only data: URIs and relative paths inside the file's folder)`);
  }
  let decoded: string;
  try {
    decoded = decodeURIComponent(uri);
  } catch {
    throw new ElasticFFDError(where, `refused URI '${uri}': malformed percent-encoding`);
  }
  if (isAbsolute(decoded) || /^[a-z]:[\\/]/i.test(decoded) || decoded.startsWith('\\')) {
    throw new ElasticFFDError(where, `refused URI '${uri}': an absolute path (only relative paths inside the file's folder)`);
  }
  const full = resolve(dir, decoded);
  const rel = relative(dir, full);
  if (rel === '' || rel === '..' || rel.startsWith(`..${sep}`) || isAbsolute(rel)) {
    throw new ElasticFFDError(where, `refused URI '${uri}': it points outside the file's folder`);
  }
  return full;
}

/** Refuses a resource whose real path (symbolic links resolved) leaves the folder. Missing files pass (reported on read). */
async function assertInside(full: string, dir: string, where: string, uri: string): Promise<void> {
  let real: string, realDir: string;
  try {
    real = await realpath(full);
    realDir = await realpath(dir);
  } catch {
    return;
  }
  const rel = relative(realDir, real);
  if (rel === '' || rel === '..' || rel.startsWith(`..${sep}`) || isAbsolute(rel)) {
    throw new ElasticFFDError(where, `refused URI '${uri}': a link that points outside the file's folder`);
  }
}

function collectingLogger(warnings: string[]): ILogger {
  return {
    debug: () => {},
    info: () => {},
    warn: (text: string) => { warnings.push(`gltf-transform: ${text}`); },
    error: (text: string) => { warnings.push(`gltf-transform: ${text}`); },
  };
}

const MODE_NAMES = ['POINTS', 'LINES', 'LINE_LOOP', 'LINE_STRIP', 'TRIANGLES', 'TRIANGLE_STRIP', 'TRIANGLE_FAN'];

/**
 * Converts a gltf-transform document into a `CharacterModel` and its report.
 * `file` names the source in messages; the model is named after its base name.
 */
export function modelFromDocument(
  doc: Document, file: string, options: { name?: string; warnings?: string[]; json?: unknown } = {},
): { model: CharacterModel; report: LoadReport } {
  const root = doc.getRoot();
  const gNodes = root.listNodes();
  const nodeIndex = new Map(gNodes.map((n, i) => [n, i]));
  const accessorIndex = new Map(root.listAccessors().map((a, i) => [a, i]));
  const meshIndex = new Map(root.listMeshes().map((m, i) => [m, i]));
  const materialIndex = new Map(root.listMaterials().map((m, i) => [m, i]));
  const skinIndex = new Map(root.listSkins().map((s, i) => [s, i]));
  const warnings = [...(options.warnings ?? [])];
  const skipped: string[] = [];
  const label = (kind: string, i: number, name: string) => `${kind}[${i}]${name ? ` '${name}'` : ''}`;

  const nodes: SceneNode[] = gNodes.map((n, i) => {
    const where = `${file}: ${label('nodes', i, n.getName())}`;
    assertFiniteArray(`${where}.translation`, n.getTranslation());
    assertFiniteArray(`${where}.rotation`, n.getRotation());
    assertFiniteArray(`${where}.scale`, n.getScale());
    const parent = n.getParentNode();
    return {
      name: n.getName() ?? '',
      index: i,
      parent: parent ? nodeIndex.get(parent)! : -1,
      children: n.listChildren().map((c) => nodeIndex.get(c)!),
      world: Float64Array.from(n.getWorldMatrix()),
      empty: !n.getMesh() && !n.getCamera() && !n.getSkin() && n.listChildren().length === 0,
      where,
    };
  });

  const scenes = root.listScenes();
  const scene = root.getDefaultScene() ?? scenes[0] ?? null;
  if (scenes.length > 1) warnings.push(`${scenes.length} scenes: only ${scene ? `'${scene.getName()}' (the default)` : 'the first'} is loaded`);
  const roots = scene ? scene.listChildren().map((c) => nodeIndex.get(c)!) : nodes.filter((n) => n.parent < 0).map((n) => n.index);

  const skins: SceneSkin[] = root.listSkins().map((s, i) => {
    const where = `${file}: ${label('skins', i, s.getName())}`;
    const acc = s.getInverseBindMatrices();
    let ibm: Float64Array | null = null;
    if (acc) {
      if (acc.getType() !== 'MAT4') throw new ElasticFFDError(`${where}.inverseBindMatrices`, `expected a MAT4 accessor, got ${acc.getType()}`);
      ibm = Float64Array.from(readAccessor(acc, 16));
      assertFiniteArray(`${file}: ${label('accessors', accessorIndex.get(acc)!, acc.getName())} (inverseBindMatrices of ${label('skins', i, s.getName())})`, ibm, 16);
    }
    return { joints: s.listJoints().map((j) => nodeIndex.get(j)!), inverseBindMatrices: ibm, where };
  });

  const primitives: ScenePrimitive[] = [];
  const instanced = new Set<number>();
  let generatedIndices = 0, converted = 0, morphs = 0, extraSets = 0;
  const visit = (ni: number, seen: Set<number>) => {
    if (seen.has(ni)) return;
    seen.add(ni);
    const node = gNodes[ni];
    const mesh = node.getMesh();
    if (mesh) {
      const mi = meshIndex.get(mesh)!;
      instanced.add(mi);
      const skin = node.getSkin();
      mesh.listPrimitives().forEach((prim, pi) => {
        const where = `${file}: ${label('meshes', mi, mesh.getName())}.primitives[${pi}]`;
        const res = readPrimitive(prim, where, file, accessorIndex, skin !== null);
        if (typeof res === 'string') { skipped.push(`${where}: ${res}`); return; }
        generatedIndices += res.generated ? 1 : 0;
        converted += res.converted ? 1 : 0;
        extraSets += res.extraSets;
        if (prim.listTargets().length) morphs++;
        const mat = prim.getMaterial();
        primitives.push({
          ...res.prim, where, mesh: mi, primitive: pi, node: ni,
          skin: skin ? skinIndex.get(skin)! : -1,
          material: mat ? materialIndex.get(mat)! : -1,
        });
      });
    }
    for (const c of node.listChildren()) visit(nodeIndex.get(c)!, seen);
  };
  const seen = new Set<number>();
  for (const r of roots) visit(r, seen);
  root.listMeshes().forEach((m, mi) => {
    if (!instanced.has(mi)) skipped.push(`${file}: ${label('meshes', mi, m.getName())}: not used by any node of the scene`);
  });
  if (generatedIndices) warnings.push(`${generatedIndices} primitive(s) had no indices: generated`);
  if (converted) warnings.push(`${converted} triangle strip/fan primitive(s) converted to triangle lists`);
  if (morphs) warnings.push(`${morphs} primitive(s) have morph targets: ignored (the base shape is used)`);
  if (extraSets) warnings.push(`${extraSets} primitive(s) have more than 8 influences (JOINTS_2...): only JOINTS_0/1 and WEIGHTS_0/1 are used`);
  const animations: SceneAnimation[] = root.listAnimations().map((a, ai) => {
    const where = `${file}: ${label('animations', ai, a.getName())}`;
    const samplers = a.listSamplers();
    const channels: SceneChannel[] = [];
    a.listChannels().forEach((c, ci) => {
      const cw = `${where}.channels[${ci}]`;
      const target = c.getTargetNode(), path = c.getTargetPath(), sampler = c.getSampler();
      if (!target || !path) { warnings.push(`${cw}: no target node or path: not used`); return; }
      if (!sampler) throw new ElasticFFDError(`${cw}.sampler`, 'missing sampler');
      const sw = `${where}.samplers[${samplers.indexOf(sampler)}]`;
      const input = sampler.getInput(), output = sampler.getOutput();
      if (!input) throw new ElasticFFDError(`${sw}.input`, 'missing accessor');
      if (!output) throw new ElasticFFDError(`${sw}.output`, 'missing accessor');
      if (input.getType() !== 'SCALAR') throw new ElasticFFDError(`${sw}.input`, `expected a SCALAR accessor of key times, got ${input.getType()}`);
      const interpolation = sampler.getInterpolation();
      if (path !== 'weights') {
        const want = path === 'rotation' ? 'VEC4' : 'VEC3';
        if (output.getType() !== want) throw new ElasticFFDError(`${sw}.output`, `expected a ${want} accessor for ${path}, got ${output.getType()}`);
      }
      const size = path === 'rotation' ? 4 : path === 'weights' ? 1 : 3;
      channels.push({
        node: nodeIndex.get(target)!, path, interpolation,
        times: readAccessor(input, 1), values: readAccessor(output, size === 1 ? output.getElementSize() : size),
        where: `${cw} (${sw})`,
      });
    });
    return { name: a.getName() ?? '', index: ai, channels, where };
  });

  let primitiveCount = 0;
  for (const m of root.listMeshes()) primitiveCount += m.listPrimitives().length;
  const desc: SceneDesc = {
    file,
    name: options.name ?? basename(file, extname(file)),
    nodes, roots, skins, primitives,
    counts: { meshes: root.listMeshes().length, primitives: primitiveCount, skins: root.listSkins().length },
    warnings, skipped, animations,
    // the file's JSON (gltf-transform drops unknown extensions); node i here is the JSON's nodes[i]
    json: options.json,
  };
  return buildCharacterModel(desc);
}

/** An accessor's elements as floats (normalised integers decoded), `size` per element. */
function readAccessor(acc: Accessor, size: number): Float32Array {
  const count = acc.getCount();
  const arr = acc.getArray();
  if (arr instanceof Float32Array && !acc.getNormalized() && arr.length === count * size) return Float32Array.from(arr);
  const out = new Float32Array(count * size);
  const el: number[] = [];
  for (let i = 0; i < count; i++) {
    acc.getElement(i, el);
    for (let k = 0; k < size; k++) out[i * size + k] = el[k] ?? 0;
  }
  return out;
}

type PrimRead = Omit<ScenePrimitive, 'where' | 'mesh' | 'primitive' | 'node' | 'skin' | 'material'>;

function readPrimitive(
  prim: Primitive, where: string, file: string, accessorIndex: Map<Accessor, number>, skinned: boolean,
): string | { prim: PrimRead; generated: boolean; converted: boolean; extraSets: number } {
  const mode = prim.getMode();
  if (mode < 4 || mode > 6) return `mode ${MODE_NAMES[mode] ?? mode} is not a triangle mesh: not loaded`;
  const pos = prim.getAttribute('POSITION');
  if (!pos) return 'no POSITION attribute';
  const accWhere = (acc: Accessor, sem: string) =>
    `${file}: accessors[${accessorIndex.get(acc)}]${acc.getName() ? ` '${acc.getName()}'` : ''} (${sem} of ${where.slice(file.length + 2)})`;
  const expectType = (acc: Accessor, sem: string, types: string[]) => {
    if (!types.includes(acc.getType())) throw new ElasticFFDError(accWhere(acc, sem), `expected ${types.join(' or ')}, got ${acc.getType()}`);
  };
  expectType(pos, 'POSITION', ['VEC3']);
  const n = pos.getCount();
  const positions = readAccessor(pos, 3);
  assertFiniteArray(accWhere(pos, 'POSITION'), positions, 3);

  let normals: Float32Array | null = null;
  const nrm = prim.getAttribute('NORMAL');
  if (nrm) {
    expectType(nrm, 'NORMAL', ['VEC3']);
    if (nrm.getCount() !== n) throw new ElasticFFDError(accWhere(nrm, 'NORMAL'), `expected ${n} elements (as POSITION), got ${nrm.getCount()}`);
    normals = readAccessor(nrm, 3);
    assertFiniteArray(accWhere(nrm, 'NORMAL'), normals, 3);
  }
  let uvs: Float32Array | null = null;
  const uv = prim.getAttribute('TEXCOORD_0');
  if (uv && uv.getCount() === n && uv.getType() === 'VEC2') {
    uvs = readAccessor(uv, 2);
    assertFiniteArray(accWhere(uv, 'TEXCOORD_0'), uvs, 2);
  }
  let colors: Float32Array | null = null;
  const col = prim.getAttribute('COLOR_0');
  if (col && col.getCount() === n && (col.getType() === 'VEC3' || col.getType() === 'VEC4')) {
    const size = col.getType() === 'VEC3' ? 3 : 4;
    const raw = readAccessor(col, size);
    assertFiniteArray(accWhere(col, 'COLOR_0'), raw, size);
    colors = new Float32Array(n * 3);
    for (let i = 0; i < n; i++) for (let k = 0; k < 3; k++) colors[i * 3 + k] = raw[i * size + k];
  }

  // indices: read or generate, check range, convert strips and fans
  const idx = prim.getIndices();
  let list: Uint32Array;
  let generated = false;
  if (idx) {
    list = Uint32Array.from(idx.getArray() as ArrayLike<number>);
    for (let i = 0; i < list.length; i++) {
      if (list[i] >= n) throw new ElasticFFDError(`${accWhere(idx, 'indices')}[${i}]`, `vertex index ${list[i]} out of range (${n} vertices)`);
    }
  } else {
    list = new Uint32Array(n);
    for (let i = 0; i < n; i++) list[i] = i;
    generated = true;
  }
  let indices: Uint32Array;
  let converted = false;
  if (mode === 4) {
    indices = list.subarray(0, list.length - (list.length % 3));
  } else {
    converted = true;
    const tris = Math.max(0, list.length - 2);
    indices = new Uint32Array(tris * 3);
    for (let i = 0; i < tris; i++) {
      if (mode === 5) {
        // glTF: p_i = {v_i, v_(i+(1+i%2)), v_(i+(2-i%2))}
        indices[i * 3] = list[i]; indices[i * 3 + 1] = list[i + 1 + (i % 2)]; indices[i * 3 + 2] = list[i + 2 - (i % 2)];
      } else {
        // fan: p_i = {v_(i+1), v_(i+2), v_0}
        indices[i * 3] = list[i + 1]; indices[i * 3 + 1] = list[i + 2]; indices[i * 3 + 2] = list[0];
      }
    }
  }

  let joints: Uint16Array | null = null, weights: Float32Array | null = null;
  let extraSets = 0;
  if (skinned && prim.getAttribute('JOINTS_0') && prim.getAttribute('WEIGHTS_0')) {
    joints = new Uint16Array(n * MAX_INFLUENCES);
    weights = new Float32Array(n * MAX_INFLUENCES);
    for (let set = 0; set < 2; set++) {
      const J = prim.getAttribute(`JOINTS_${set}`), W = prim.getAttribute(`WEIGHTS_${set}`);
      if (!J && !W) continue;
      if (!J || !W) throw new ElasticFFDError(`${where}`, `JOINTS_${set} and WEIGHTS_${set} must come together`);
      expectType(J, `JOINTS_${set}`, ['VEC4']);
      expectType(W, `WEIGHTS_${set}`, ['VEC4']);
      if (J.getCount() !== n || W.getCount() !== n) throw new ElasticFFDError(accWhere(W, `WEIGHTS_${set}`), `expected ${n} elements (as POSITION)`);
      const jr = J.getArray() as ArrayLike<number>;
      const wr = readAccessor(W, 4);
      for (let i = 0; i < n; i++) {
        for (let k = 0; k < 4; k++) {
          const w = wr[i * 4 + k];
          if (!Number.isFinite(w) || w < 0) throw new ElasticFFDError(`${accWhere(W, `WEIGHTS_${set}`)}[${i}][${k}]`, `expected a finite weight >= 0, got ${w}`);
          const j = jr[i * 4 + k];
          if (!Number.isInteger(j) || j < 0) throw new ElasticFFDError(`${accWhere(J, `JOINTS_${set}`)}[${i}][${k}]`, `expected a joint index, got ${j}`);
          joints[i * MAX_INFLUENCES + set * 4 + k] = j;
          weights[i * MAX_INFLUENCES + set * 4 + k] = w;
        }
      }
    }
    if (prim.getAttribute('JOINTS_2') || prim.getAttribute('WEIGHTS_2')) extraSets = 1;
  }
  return { prim: { positions, normals, uvs, colors, indices, joints, weights }, generated, converted, extraSets };
}
