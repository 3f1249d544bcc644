/**
 * The glTF pre-pass: checks a glTF 2.0 document as raw JSON plus its buffer
 * bytes (and a GLB container as raw bytes) before `@gltf-transform/core` reads
 * it, so that a bad file is refused in the project's own words, naming the
 * file and the field path (`nodes[12].children[3]`), what was expected and
 * what was found, and in about the time it takes to read it.
 *
 * Design note: gltf-transform trusts its input. An out-of-range index reaches
 * a user as `Cannot read properties of undefined`, a sparse count of 2^31
 * allocates gigabytes, a node that is its own child sends its world-matrix
 * walk into an endless loop, and a 10,000-deep chain overflows the stack.
 * Everything here is therefore checked against what it refers to, before
 * anything is allocated from it or walked:
 * - the GLB container: header magic, version, total length, chunk lengths and
 *   types (`splitGlb`);
 * - the JSON as a tree: nesting depth, every number finite and within float32
 *   range (a later float32 store or product cannot overflow), every `name` a
 *   string (`checkJsonTree`, iterative: no recursion on attacker depth);
 * - every index (accessor, bufferView, buffer, node, mesh, skin, material,
 *   texture, sampler, image, camera, animation sampler) within its array;
 * - every byte range: buffer byteLength against the real data, bufferView
 *   range inside its buffer, accessor offset + stride x (count - 1) + element
 *   size inside its view, sparse indices and values inside theirs, sparse
 *   indices increasing and below the accessor count;
 * - the node hierarchy: each node has at most one parent, no cycles, depth at
 *   most `maxDepth`, at most `maxNodes` nodes, scene roots are roots;
 * - the work a file asks for: at most `maxVertices` vertices over all mesh
 *   primitives, and accessors with no buffer view (zero-filled, so they cost
 *   memory but no file bytes) bounded by the file's size;
 * - float accessor data: finite and within `maxMagnitude`; node transforms
 *   and the world matrices they compose to, the same.
 * The cost is one pass over the JSON and one over the float data: measured
 * on BrainStem.glb (3.2 MB, 34,159 vertices) in test/io/gltf-check.test.ts's
 * timing-free comparison it is a small part of the load (see docs/gltf.md).
 */
import { ElasticFFDError } from '../core/errors.ts';
import { mat4 } from '../core/math/index.ts';

/** Limits of the pre-pass; each has its reason in docs/gltf.md ("What is checked"). */
export interface GltfLimits {
  /** Most nodes in a file. */
  maxNodes: number;
  /** Deepest node hierarchy (a root is depth 1). */
  maxDepth: number;
  /** Most vertices over all mesh primitives (POSITION counts); the CLI's --max-vertices. */
  maxVertices: number;
  /** Deepest JSON nesting. */
  maxJsonDepth: number;
  /** Largest |x| of a float accessor value, a node transform value or a world matrix entry. */
  maxMagnitude: number;
}

export const GLTF_LIMITS: Readonly<GltfLimits> = Object.freeze({
  maxNodes: 65_536,
  maxDepth: 256,
  maxVertices: 2_000_000,
  maxJsonDepth: 64,
  maxMagnitude: 1e9,
});

/** The largest finite float32. */
export const FLOAT32_MAX = 3.4028234663852886e38;

/** Resolves and checks limits (one place; the CLI passes --max-vertices here). */
export function resolveGltfLimits(given: Partial<GltfLimits> = {}): GltfLimits {
  const out = { ...GLTF_LIMITS, ...given };
  for (const [k, v] of Object.entries(out)) {
    if (typeof v !== 'number' || !(v > 0) || !Number.isFinite(v)) throw new ElasticFFDError(k, `expected a limit > 0, got ${v}`);
  }
  return out;
}

type Obj = Record<string, unknown>;

const GLB_MAGIC = 0x46546c67, CHUNK_JSON = 0x4e4f534a, CHUNK_BIN = 0x004e4942;

/** Splits a GLB container (GLB 2.0: 12-byte header, JSON chunk, optional BIN chunk, unknown chunks skipped). */
export function splitGlb(bytes: Uint8Array, file: string): { json: unknown; bin: Uint8Array | null } {
  if (bytes.length < 20) throw new ElasticFFDError(file, `truncated GLB: ${bytes.length} bytes, less than the 12-byte header and an 8-byte chunk header`);
  const dv = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  if (dv.getUint32(0, true) !== GLB_MAGIC) throw new ElasticFFDError(file, 'not a GLB: it does not start with "glTF"');
  const version = dv.getUint32(4, true);
  if (version !== 2) throw new ElasticFFDError(`${file}: GLB header version`, `expected 2 (glTF 2.0), got ${version}`);
  const length = dv.getUint32(8, true);
  if (length > bytes.length) throw new ElasticFFDError(`${file}: GLB header length`, `truncated GLB: the header says ${length} bytes, the file has ${bytes.length}`);
  if (length < 20) throw new ElasticFFDError(`${file}: GLB header length`, `expected at least 20 bytes (header and a chunk), got ${length}`);
  const jsonLength = dv.getUint32(12, true), jsonType = dv.getUint32(16, true);
  if (jsonType !== CHUNK_JSON) throw new ElasticFFDError(`${file}: GLB chunk 0 type`, `expected the JSON chunk first (0x4E4F534A), got 0x${jsonType.toString(16).toUpperCase()}`);
  if (jsonLength === 0) throw new ElasticFFDError(`${file}: GLB chunk 0 length`, 'the JSON chunk is empty');
  if (20 + jsonLength > length) throw new ElasticFFDError(`${file}: GLB chunk 0 length`, `truncated GLB: the JSON chunk (${jsonLength} bytes) runs past the end of the data (${length} bytes)`);
  let text: string;
  try {
    text = new TextDecoder('utf-8', { fatal: true }).decode(bytes.subarray(20, 20 + jsonLength));
  } catch {
    throw new ElasticFFDError(`${file}: GLB JSON chunk`, 'expected UTF-8 text, found invalid bytes');
  }
  const json = parseJson(text, `${file}: GLB JSON chunk`);
  let bin: Uint8Array | null = null;
  let at = 20 + jsonLength;
  let chunk = 1;
  while (at < length) {
    if (at + 8 > length) throw new ElasticFFDError(`${file}: GLB chunk ${chunk}`, `truncated GLB: ${length - at} bytes left, less than a chunk header`);
    const chunkLength = dv.getUint32(at, true), chunkType = dv.getUint32(at + 4, true);
    if (at + 8 + chunkLength > length) throw new ElasticFFDError(`${file}: GLB chunk ${chunk} length`, `truncated GLB: the chunk (${chunkLength} bytes) runs past the end of the data (${length} bytes)`);
    if (chunkType === CHUNK_BIN) {
      if (chunk !== 1) throw new ElasticFFDError(`${file}: GLB chunk ${chunk}`, 'expected at most one BIN chunk, right after the JSON chunk');
      bin = bytes.subarray(at + 8, at + 8 + chunkLength);
    } else if (chunkType === CHUNK_JSON) {
      throw new ElasticFFDError(`${file}: GLB chunk ${chunk}`, 'expected one JSON chunk, found a second');
    }
    at += 8 + chunkLength;
    chunk++;
  }
  return { json, bin };
}

/** JSON.parse with the project's message (V8's JSON.parse is iterative: deep nesting is checked after, by checkJsonTree). */
export function parseJson(text: string, where: string): unknown {
  try {
    return JSON.parse(text.charCodeAt(0) === 0xfeff ? text.slice(1) : text);
  } catch (err) {
    const m = /position (\d+)/.exec((err as Error).message);
    throw new ElasticFFDError(where, `not valid JSON${m ? ` (at character ${m[1]}${lineCol(text, +m[1])})` : ''}`);
  }
}

function lineCol(text: string, pos: number): string {
  let line = 1, col = 1;
  for (let i = 0; i < pos && i < text.length; i++) {
    if (text[i] === '\n') { line++; col = 1; } else col++;
  }
  return `, line ${line} column ${col}`;
}

/**
 * Walks a parsed JSON value without recursion: nesting at most `maxDepth`,
 * every number finite and, with `float32`, within float32 range. Throws
 * naming the path (`file: nodes[3].translation[0]`). Shared by every JSON
 * input of the project (glTF, lattice, point, rig and vertex-list files).
 */
export function checkJsonTree(value: unknown, where: string, opts: { maxDepth?: number; float32?: boolean; names?: boolean } = {}): void {
  const maxDepth = opts.maxDepth ?? GLTF_LIMITS.maxJsonDepth;
  const limit = opts.float32 ? FLOAT32_MAX : Number.MAX_VALUE;
  // Each entry keeps its parent and key; the path string is built only for a message.
  interface Entry { v: unknown; key: string | number; up: Entry | null; depth: number; free: boolean }
  const stack: Entry[] = [{ v: value, key: '', up: null, depth: 0, free: false }];
  const at = (e: Entry, extra = '') => {
    let p = extra;
    for (let x: Entry | null = e; x && x.up; x = x.up) {
      const parent = x.up.v;
      let seg = typeof x.key === 'number' ? `[${x.key}]` : x.up.up ? `.${x.key}` : String(x.key);
      if (typeof x.key === 'number' && opts.names && x.up.depth === 1 && typeof (parent as Obj[])[x.key]?.name === 'string') {
        seg += ` '${String(((parent as Obj[])[x.key] as Obj).name).slice(0, 60)}'`; // top-level glTF arrays: named as the loader does
      }
      p = seg + p;
    }
    return p ? `${where}: ${p}` : where;
  };
  while (stack.length) {
    const e = stack.pop()!;
    const { v, depth, free } = e;
    if (typeof v === 'number') {
      if (free) continue;
      if (!Number.isFinite(v)) throw new ElasticFFDError(at(e), `expected a finite number, got ${v}`);
      if (Math.abs(v) > limit) throw new ElasticFFDError(at(e), `expected a number within float32 range (|x| <= 3.4e38), got ${v}`);
      continue;
    }
    if (typeof v !== 'object' || v === null) continue;
    if (depth >= maxDepth) throw new ElasticFFDError(at(e), `JSON nested deeper than ${maxDepth} levels`);
    if (Array.isArray(v)) {
      for (let i = v.length - 1; i >= 0; i--) stack.push({ v: v[i], key: i, up: e, depth: depth + 1, free });
    } else {
      for (const k of Object.keys(v)) {
        const child = (v as Obj)[k];
        if (opts.names && !free && k === 'name' && typeof child !== 'string') throw new ElasticFFDError(at(e, e.up ? `.${k}` : k), `expected a string, got ${describe(child)}`);
        // extras and extensions are application data: depth-limited, numbers not checked
        stack.push({ v: child, key: k, up: e, depth: depth + 1, free: free || (opts.names === true && (k === 'extras' || k === 'extensions')) });
      }
    }
  }
}

function describe(v: unknown): string {
  if (v === undefined) return 'nothing';
  if (v === null) return 'null';
  if (Array.isArray(v)) return `an array of ${v.length}`;
  if (typeof v === 'object') return 'an object';
  if (typeof v === 'string') return JSON.stringify(v.length > 40 ? `${v.slice(0, 40)}...` : v);
  return `${typeof v} ${String(v)}`;
}

/** The bytes of each buffer, as the loader found them. */
export interface GltfBufferSource {
  /** The GLB's BIN chunk, null when there is none or the file is a .gltf. */
  glbBin: Uint8Array | null;
  /** Bytes by URI, as read from the file's folder (data: URIs are not here). */
  resources: Record<string, Uint8Array>;
  /** Size of the file itself, bytes (bounds what zero-filled accessors may allocate). */
  fileBytes: number;
}

const COMPONENT_SIZE: Record<number, number> = { 5120: 1, 5121: 1, 5122: 2, 5123: 2, 5125: 4, 5126: 4 };
const TYPE_COMPONENTS: Record<string, number> = { SCALAR: 1, VEC2: 2, VEC3: 3, VEC4: 4, MAT2: 4, MAT3: 9, MAT4: 16 };
const TOP_ARRAYS = ['accessors', 'animations', 'buffers', 'bufferViews', 'cameras', 'images', 'materials', 'meshes', 'nodes', 'samplers', 'scenes', 'skins', 'textures'] as const;

/** Byte size of one element, matrix columns padded to 4 bytes as the spec says. */
function elementBytes(type: string, comp: number): number {
  const cs = COMPONENT_SIZE[comp];
  if (type === 'MAT2' && cs === 1) return 8;
  if (type === 'MAT3' && cs === 1) return 12;
  if (type === 'MAT3' && cs === 2) return 24;
  return TYPE_COMPONENTS[type] * cs;
}

/**
 * Checks a parsed glTF document and its buffers (see the design note).
 * Throws `ElasticFFDError` naming `file` and the field path.
 */
export function checkGltf(json: unknown, file: string, src: GltfBufferSource, limits: GltfLimits = GLTF_LIMITS): void {
  const W = (path: string) => `${file}: ${path}`;
  const fail = (path: string, msg: string): never => { throw new ElasticFFDError(W(path), msg); };
  if (typeof json !== 'object' || json === null || Array.isArray(json)) throw new ElasticFFDError(file, `not a glTF file: expected a JSON object, got ${describe(json)}`);
  const root = json as Obj;
  if (Array.isArray(root.nodes) && root.nodes.length > limits.maxNodes) fail('nodes', `${root.nodes.length} nodes, more than the limit of ${limits.maxNodes}`);
  checkJsonTree(root, file, { maxDepth: limits.maxJsonDepth, float32: true, names: true });

  const asset = root.asset;
  if (typeof asset !== 'object' || asset === null || Array.isArray(asset)) fail('asset', 'expected an object with version "2.0" (glTF requires it)');
  const version = (asset as Obj).version;
  if (typeof version !== 'string' || !/^2\.\d+$/.test(version)) fail('asset.version', `expected glTF "2.x", got ${describe(version)}`);

  if (root.extensionsRequired !== undefined) {
    const req = root.extensionsRequired;
    if (!Array.isArray(req)) fail('extensionsRequired', `expected an array of extension names, got ${describe(req)}`);
    (req as unknown[]).forEach((e, i) => {
      if (typeof e !== 'string') fail(`extensionsRequired[${i}]`, `expected an extension name, got ${describe(e)}`);
    });
    if ((req as unknown[]).length) {
      fail('extensionsRequired', `the file requires ${(req as string[]).map((e) => `"${e}"`).join(', ')}, which elastic-ffd does not read (convert the file first, e.g. with 'gltf-transform copy' after decoding)`);
    }
  }

  // top-level arrays: arrays of objects
  const arrays: Record<string, Obj[]> = {};
  for (const key of TOP_ARRAYS) {
    const a = root[key];
    if (a === undefined) { arrays[key] = []; continue; }
    if (!Array.isArray(a)) fail(key, `expected an array, got ${describe(a)}`);
    (a as unknown[]).forEach((x, i) => {
      if (typeof x !== 'object' || x === null || Array.isArray(x)) fail(`${key}[${i}]`, `expected an object, got ${describe(x)}`);
    });
    arrays[key] = a as Obj[];
  }
  const { accessors, buffers, bufferViews, nodes, meshes, skins, scenes, materials, textures, images, samplers, cameras, animations } = arrays;
  if (nodes.length > limits.maxNodes) fail('nodes', `${nodes.length} nodes, more than the limit of ${limits.maxNodes}`);

  const int = (v: unknown, path: string, min: number, what: string): number => {
    if (typeof v !== 'number' || !Number.isInteger(v) || v < min) fail(path, `expected ${what} (an integer >= ${min}), got ${describe(v)}`);
    return v as number;
  };
  const optInt = (v: unknown, path: string, min: number, what: string, fallback: number): number => (v === undefined ? fallback : int(v, path, min, what));
  const ref = (v: unknown, path: string, target: string): number => {
    const n = arrays[target]?.length ?? 0;
    if (typeof v !== 'number' || !Number.isInteger(v) || v < 0 || v >= n) {
      fail(path, n ? `expected an index into ${target} (0..${n - 1}), got ${describe(v)}` : `expected an index into ${target}, but the file has no ${target} (got ${describe(v)})`);
    }
    return v as number;
  };
  const optRef = (v: unknown, path: string, target: string): number => (v === undefined ? -1 : ref(v, path, target));
  const obj = (v: unknown, path: string, what: string): Obj => {
    if (typeof v !== 'object' || v === null || Array.isArray(v)) fail(path, `expected ${what} (an object), got ${describe(v)}`);
    return v as Obj;
  };
  const arr = (v: unknown, path: string, what: string): unknown[] => {
    if (!Array.isArray(v)) fail(path, `expected ${what} (an array), got ${describe(v)}`);
    return v as unknown[];
  };
  const nums = (v: unknown, path: string, n: number, what: string): number[] => {
    const a = arr(v, path, what);
    if (a.length !== n) fail(path, `expected ${what}: ${n} numbers, got ${a.length}`);
    a.forEach((x, i) => { if (typeof x !== 'number') fail(`${path}[${i}]`, `expected a finite number, got ${describe(x)}`); });
    return a as number[];
  };

  const M = limits.maxMagnitude;

  // ---- buffers: the real bytes, against byteLength
  const bufferBytes: Uint8Array[] = buffers.map((b, i) => {
    const path = `buffers[${i}]`;
    const byteLength = int(b.byteLength, `${path}.byteLength`, 1, 'a length in bytes');
    let data: Uint8Array | null;
    if (b.uri === undefined) {
      if (i !== 0 || !src.glbBin) fail(`${path}.uri`, src.glbBin === null && i === 0 ? 'missing: a buffer with no uri is a GLB\'s BIN chunk, and this file has none' : 'missing: only the first buffer of a GLB may have no uri (its BIN chunk)');
      data = src.glbBin;
    } else if (typeof b.uri !== 'string') {
      return fail(`${path}.uri`, `expected a string, got ${describe(b.uri)}`);
    } else if (/^data:/i.test(b.uri)) {
      data = decodeDataUri(b.uri, W(`${path}.uri`));
    } else {
      data = src.resources[b.uri] ?? null;
      if (!data) fail(`${path}.uri`, `the buffer '${b.uri}' was not read`);
    }
    if (data!.byteLength < byteLength) fail(`${path}.byteLength`, `the buffer is truncated: byteLength says ${byteLength} bytes, ${b.uri === undefined ? 'the BIN chunk' : `'${String(b.uri).slice(0, 60)}'`} has ${data!.byteLength}`);
    return data!.subarray(0, byteLength);
  });

  // ---- bufferViews: inside their buffer
  const viewRanges = bufferViews.map((v, i) => {
    const path = `bufferViews[${i}]`;
    const b = ref(v.buffer, `${path}.buffer`, 'buffers');
    const off = optInt(v.byteOffset, `${path}.byteOffset`, 0, 'a byte offset', 0);
    const len = int(v.byteLength, `${path}.byteLength`, 1, 'a length in bytes');
    const blen = bufferBytes[b].byteLength;
    if (off + len > blen) fail(path, `the view (byteOffset ${off} + byteLength ${len} = ${off + len}) runs past the end of buffers[${b}] (${blen} bytes)`);
    let stride = 0;
    if (v.byteStride !== undefined) {
      stride = int(v.byteStride, `${path}.byteStride`, 4, 'a stride in bytes');
      if (stride > 252 || stride % 4 !== 0) fail(`${path}.byteStride`, `expected a multiple of 4 from 4 to 252, got ${stride}`);
    }
    return { buffer: b, off, len, stride };
  });

  // ---- accessors: inside their view; data finite
  let zeroFilled = 0;
  const accessorInfo = accessors.map((a, i) => {
    const path = `accessors[${i}]`;
    const comp = a.componentType;
    if (typeof comp !== 'number' || !(comp in COMPONENT_SIZE)) fail(`${path}.componentType`, `expected 5120, 5121, 5122, 5123, 5125 or 5126, got ${describe(comp)}`);
    const type = a.type;
    if (typeof type !== 'string' || !(type in TYPE_COMPONENTS)) fail(`${path}.type`, `expected SCALAR, VEC2, VEC3, VEC4, MAT2, MAT3 or MAT4, got ${describe(type)}`);
    const count = int(a.count, `${path}.count`, 1, 'an element count');
    if (a.normalized !== undefined && typeof a.normalized !== 'boolean') fail(`${path}.normalized`, `expected true or false, got ${describe(a.normalized)}`);
    const cs = COMPONENT_SIZE[comp as number];
    const comps = TYPE_COMPONENTS[type as string];
    const esize = elementBytes(type as string, comp as number);
    const off = optInt(a.byteOffset, `${path}.byteOffset`, 0, 'a byte offset', 0);
    let view = -1, stride = esize;
    if (a.bufferView !== undefined) {
      view = ref(a.bufferView, `${path}.bufferView`, 'bufferViews');
      const vr = viewRanges[view];
      if (off % cs !== 0) fail(`${path}.byteOffset`, `expected a multiple of the component size (${cs}), got ${off}`);
      if (vr.stride) {
        if (vr.stride < esize) fail(`bufferViews[${view}].byteStride`, `stride ${vr.stride} is less than the element size of ${path} (${esize} bytes)`);
        stride = vr.stride;
      }
      const end = off + stride * (count - 1) + esize;
      if (end > vr.len) fail(path, `${count} elements of ${esize} bytes (stride ${stride}) from byteOffset ${off} need ${end} bytes, bufferViews[${view}] has ${vr.len}`);
    } else {
      if (a.byteOffset !== undefined && off !== 0) fail(`${path}.byteOffset`, 'expected no byte offset on an accessor without a bufferView');
      zeroFilled += count * esize;
      if (zeroFilled > 16 * src.fileBytes + (1 << 20)) fail(path, `accessors without a bufferView (zero-filled) would allocate ${zeroFilled} bytes, more than 16 times the file's size`);
    }
    let sparse: { count: number; idx: Uint32Array; values: { view: number; off: number } } | null = null;
    if (a.sparse !== undefined) {
      const sp = obj(a.sparse, `${path}.sparse`, 'sparse storage');
      const sc = int(sp.count, `${path}.sparse.count`, 1, 'a count of sparse elements');
      if (sc > count) fail(`${path}.sparse.count`, `expected at most the accessor's count (${count}), got ${sc}`);
      const si = obj(sp.indices, `${path}.sparse.indices`, 'the sparse indices');
      const ic = si.componentType;
      if (ic !== 5121 && ic !== 5123 && ic !== 5125) fail(`${path}.sparse.indices.componentType`, `expected 5121, 5123 or 5125, got ${describe(ic)}`);
      const iv = ref(si.bufferView, `${path}.sparse.indices.bufferView`, 'bufferViews');
      const ioff = optInt(si.byteOffset, `${path}.sparse.indices.byteOffset`, 0, 'a byte offset', 0);
      const ics = COMPONENT_SIZE[ic as number];
      if (ioff + sc * ics > viewRanges[iv].len) fail(`${path}.sparse.indices`, `${sc} indices of ${ics} bytes from byteOffset ${ioff} need ${ioff + sc * ics} bytes, bufferViews[${iv}] has ${viewRanges[iv].len}`);
      const sv = obj(sp.values, `${path}.sparse.values`, 'the sparse values');
      const vv = ref(sv.bufferView, `${path}.sparse.values.bufferView`, 'bufferViews');
      const voff = optInt(sv.byteOffset, `${path}.sparse.values.byteOffset`, 0, 'a byte offset', 0);
      if (voff + sc * esize > viewRanges[vv].len) fail(`${path}.sparse.values`, `${sc} values of ${esize} bytes from byteOffset ${voff} need ${voff + sc * esize} bytes, bufferViews[${vv}] has ${viewRanges[vv].len}`);
      // indices strictly increasing, below count
      const ivr = viewRanges[iv];
      const bytes = bufferBytes[ivr.buffer];
      const dv = new DataView(bytes.buffer, bytes.byteOffset + ivr.off + ioff, sc * ics);
      const idx = new Uint32Array(sc);
      let prev = -1;
      for (let k = 0; k < sc; k++) {
        const x = ics === 1 ? dv.getUint8(k) : ics === 2 ? dv.getUint16(k * 2, true) : dv.getUint32(k * 4, true);
        if (x <= prev || x >= count) fail(`${path}.sparse.indices[${k}]`, `expected increasing indices below the accessor's count (${count}), got ${x} after ${prev}`);
        idx[k] = prev = x;
      }
      sparse = { count: sc, idx, values: { view: vv, off: voff } };
    }
    return { comp: comp as number, type: type as string, count, comps, esize, off, view, stride, sparse };
  });

  /** What uses each accessor, for messages: `accessors[0] 'pos' (POSITION of meshes[0].primitives[0])`. */
  const usage: string[] = new Array(accessors.length);
  const accessorLabel = (i: number) => {
    const nm = typeof accessors[i].name === 'string' ? ` '${String(accessors[i].name).slice(0, 60)}'` : '';
    return `accessors[${i}]${nm}${usage[i] ? ` (${usage[i]})` : ''}`;
  };
  const accessorOf = (v: unknown, path: string, types: string[] | null, use?: string): (typeof accessorInfo)[number] => {
    const i = ref(v, path, 'accessors');
    if (use && usage[i] === undefined) usage[i] = use;
    const info = accessorInfo[i];
    if (types && !types.includes(info.type)) fail(path, `accessors[${i}] is ${info.type}, expected ${types.join(' or ')}`);
    return info;
  };

  // ---- images, samplers, textures, materials
  images.forEach((im, i) => {
    if (im.bufferView !== undefined) ref(im.bufferView, `images[${i}].bufferView`, 'bufferViews');
    if (im.uri !== undefined && typeof im.uri !== 'string') fail(`images[${i}].uri`, `expected a string, got ${describe(im.uri)}`);
    if (im.bufferView === undefined && im.uri === undefined) fail(`images[${i}]`, "expected a 'uri' or a 'bufferView'");
    if (im.mimeType !== undefined && typeof im.mimeType !== 'string') fail(`images[${i}].mimeType`, `expected a string, got ${describe(im.mimeType)}`);
  });
  textures.forEach((t, i) => {
    optRef(t.sampler, `textures[${i}].sampler`, 'samplers');
    optRef(t.source, `textures[${i}].source`, 'images');
  });
  void samplers;
  const textureInfo = (v: unknown, path: string) => {
    if (v === undefined) return;
    const t = obj(v, path, 'a texture reference');
    ref(t.index, `${path}.index`, 'textures');
    optInt(t.texCoord, `${path}.texCoord`, 0, 'a TEXCOORD set', 0);
  };
  materials.forEach((m, i) => {
    const path = `materials[${i}]`;
    if (m.pbrMetallicRoughness !== undefined) {
      const p = obj(m.pbrMetallicRoughness, `${path}.pbrMetallicRoughness`, 'PBR parameters');
      textureInfo(p.baseColorTexture, `${path}.pbrMetallicRoughness.baseColorTexture`);
      textureInfo(p.metallicRoughnessTexture, `${path}.pbrMetallicRoughness.metallicRoughnessTexture`);
      if (p.baseColorFactor !== undefined) nums(p.baseColorFactor, `${path}.pbrMetallicRoughness.baseColorFactor`, 4, 'an RGBA factor');
    }
    for (const k of ['normalTexture', 'occlusionTexture', 'emissiveTexture']) textureInfo(m[k], `${path}.${k}`);
    if (m.emissiveFactor !== undefined) nums(m.emissiveFactor, `${path}.emissiveFactor`, 3, 'an RGB factor');
    if (m.alphaMode !== undefined && m.alphaMode !== 'OPAQUE' && m.alphaMode !== 'MASK' && m.alphaMode !== 'BLEND') fail(`${path}.alphaMode`, `expected OPAQUE, MASK or BLEND, got ${describe(m.alphaMode)}`);
    if (m.doubleSided !== undefined && typeof m.doubleSided !== 'boolean') fail(`${path}.doubleSided`, `expected true or false, got ${describe(m.doubleSided)}`);
  });
  cameras.forEach((c, i) => {
    if (c.type !== 'perspective' && c.type !== 'orthographic') fail(`cameras[${i}].type`, `expected "perspective" or "orthographic", got ${describe(c.type)}`);
    obj(c[c.type as string], `cameras[${i}].${c.type as string}`, 'the camera parameters');
  });

  // ---- meshes: attributes, indices, morph targets; the vertex cap
  let vertices = 0;
  meshes.forEach((m, mi) => {
    const prims = arr(m.primitives, `meshes[${mi}].primitives`, 'the primitives');
    if (prims.length === 0) fail(`meshes[${mi}].primitives`, 'expected at least one primitive');
    prims.forEach((pv, pi) => {
      const path = `meshes[${mi}].primitives[${pi}]`;
      const p = obj(pv, path, 'a primitive');
      const attrs = obj(p.attributes, `${path}.attributes`, 'the vertex attributes');
      let n = -1;
      for (const [sem, v] of Object.entries(attrs)) {
        const types = sem === 'POSITION' || sem === 'NORMAL' ? ['VEC3'] : sem === 'TANGENT' || /^(JOINTS|WEIGHTS)_\d+$/.test(sem) ? ['VEC4'] : /^TEXCOORD_\d+$/.test(sem) ? ['VEC2'] : /^COLOR_\d+$/.test(sem) ? ['VEC3', 'VEC4'] : null;
        const info = accessorOf(v, `${path}.attributes.${sem}`, types, `${sem} of ${path}`);
        if (sem === 'POSITION' && info.comp !== 5126) fail(`${path}.attributes.POSITION`, `accessors[${v as number}] has componentType ${info.comp}, expected 5126 (float)`);
        if (n >= 0 && info.count !== n) fail(`${path}.attributes.${sem}`, `accessors[${v as number}] has ${info.count} elements, the primitive's other attributes ${n}`);
        n = info.count;
      }
      if (attrs.POSITION !== undefined) vertices += accessorInfo[attrs.POSITION as number].count;
      if (p.indices !== undefined) {
        const info = accessorOf(p.indices, `${path}.indices`, ['SCALAR']);
        if (info.comp !== 5121 && info.comp !== 5123 && info.comp !== 5125) fail(`${path}.indices`, `accessors[${p.indices as number}] has componentType ${info.comp}, expected 5121, 5123 or 5125 (unsigned)`);
      }
      if (p.mode !== undefined && (typeof p.mode !== 'number' || !Number.isInteger(p.mode) || p.mode < 0 || p.mode > 6)) fail(`${path}.mode`, `expected a primitive mode 0..6, got ${describe(p.mode)}`);
      optRef(p.material, `${path}.material`, 'materials');
      if (p.targets !== undefined) {
        arr(p.targets, `${path}.targets`, 'morph targets').forEach((t, ti) => {
          const tt = obj(t, `${path}.targets[${ti}]`, 'a morph target');
          for (const [sem, v] of Object.entries(tt)) {
            const info = accessorOf(v, `${path}.targets[${ti}].${sem}`, null);
            if (n >= 0 && info.count !== n) fail(`${path}.targets[${ti}].${sem}`, `accessors[${v as number}] has ${info.count} elements, the primitive's attributes ${n}`);
          }
        });
      }
    });
    if (m.weights !== undefined) arr(m.weights, `meshes[${mi}].weights`, 'morph weights').forEach((w, k) => { if (typeof w !== 'number') fail(`meshes[${mi}].weights[${k}]`, `expected a number, got ${describe(w)}`); });
  });
  if (vertices > limits.maxVertices) {
    throw new ElasticFFDError(`${file}: meshes`, `${vertices} vertices in all, more than the limit of ${limits.maxVertices} (raise it with --max-vertices)`);
  }

  // ---- nodes: references, transforms, hierarchy
  const parent = new Int32Array(nodes.length).fill(-1);
  const local: Float64Array[] = nodes.map((nd, i) => {
    const path = `nodes[${i}]${typeof nd.name === 'string' ? ` '${nd.name.slice(0, 60)}'` : ''}`;
    optRef(nd.mesh, `${path}.mesh`, 'meshes');
    optRef(nd.skin, `${path}.skin`, 'skins');
    optRef(nd.camera, `${path}.camera`, 'cameras');
    if (nd.weights !== undefined) arr(nd.weights, `${path}.weights`, 'morph weights').forEach((w, k) => { if (typeof w !== 'number') fail(`${path}.weights[${k}]`, `expected a number, got ${describe(w)}`); });
    if (nd.children !== undefined) {
      arr(nd.children, `${path}.children`, 'child node indices').forEach((c, k) => {
        const ci = ref(c, `${path}.children[${k}]`, 'nodes');
        if (ci === i) fail(`${path}.children[${k}]`, `node ${i} is its own child`);
        if (parent[ci] >= 0) fail(`${path}.children[${k}]`, `node ${ci} already has a parent (nodes[${parent[ci]}]); a glTF node has at most one parent`);
        parent[ci] = i;
      });
    }
    const m = new Float64Array(16);
    const mag = (a: number[], p: string) => a.forEach((x, k) => { if (Math.abs(x) > M) fail(`${p}[${k}]`, `expected a value within ±${M}, got ${x}`); });
    if (nd.matrix !== undefined) {
      if (nd.translation !== undefined || nd.rotation !== undefined || nd.scale !== undefined) fail(`${path}.matrix`, "expected either 'matrix' or translation/rotation/scale, not both");
      const a = nums(nd.matrix, `${path}.matrix`, 16, 'a column-major 4x4 matrix');
      mag(a, `${path}.matrix`);
      m.set(a);
    } else {
      const t = nd.translation === undefined ? [0, 0, 0] : nums(nd.translation, `${path}.translation`, 3, 'a translation [x, y, z]');
      const r = nd.rotation === undefined ? [0, 0, 0, 1] : nums(nd.rotation, `${path}.rotation`, 4, 'a unit quaternion [x, y, z, w]');
      const s = nd.scale === undefined ? [1, 1, 1] : nums(nd.scale, `${path}.scale`, 3, 'a scale [x, y, z]');
      mag(t, `${path}.translation`); mag(s, `${path}.scale`);
      const len = Math.hypot(r[0], r[1], r[2], r[3]);
      if (!(Math.abs(len - 1) < 0.01)) fail(`${path}.rotation`, `expected a unit quaternion [x, y, z, w], got length ${len}`);
      mat4.fromRotationTranslationScale(m, r, t, s);
    }
    return m;
  });

  // every node reached from the roots once: no cycle (a cycle has no root), depth bounded
  const depth = new Int32Array(nodes.length);
  const world: Float64Array[] = new Array(nodes.length);
  const order: number[] = [];
  for (let i = 0; i < nodes.length; i++) if (parent[i] < 0) { depth[i] = 1; order.push(i); world[i] = local[i]; }
  for (let q = 0; q < order.length; q++) {
    const i = order[q];
    if (depth[i] > limits.maxDepth) fail(`nodes[${i}]`, `the node hierarchy is deeper than the limit of ${limits.maxDepth} levels`);
    const w = world[i];
    for (let k = 0; k < 16; k++) {
      if (!(Math.abs(w[k]) <= M)) fail(`nodes[${i}]`, `its world matrix (the product of its ancestors' transforms) has an entry ${w[k]}, beyond ±${M}`);
    }
    const ch = nodes[i].children as number[] | undefined;
    if (!ch) continue;
    for (const c of ch) {
      depth[c] = depth[i] + 1;
      world[c] = mat4.multiply(new Float64Array(16), w, local[c]) as Float64Array;
      order.push(c);
    }
  }
  if (order.length < nodes.length) {
    let i = 0;
    while (depth[i] !== 0) i++;
    const cycle: number[] = [];
    for (let j = i, guard = 0; guard <= nodes.length && !cycle.includes(j); j = parent[j], guard++) cycle.push(j);
    fail(`nodes[${i}]`, `the node hierarchy has a cycle (${cycle.map((c) => `nodes[${c}]`).join(' is a child of ')}...)`);
  }

  // ---- skins
  skins.forEach((s, si) => {
    const path = `skins[${si}]`;
    const joints = arr(s.joints, `${path}.joints`, 'the joint node indices');
    if (joints.length === 0) fail(`${path}.joints`, 'expected at least one joint');
    if (joints.length > 65_535) fail(`${path}.joints`, `${joints.length} joints, more than 65535 (joint indices are 16-bit)`);
    const seen = new Set<number>();
    joints.forEach((j, k) => {
      const ji = ref(j, `${path}.joints[${k}]`, 'nodes');
      if (seen.has(ji)) fail(`${path}.joints[${k}]`, `node ${ji} is listed twice`);
      seen.add(ji);
    });
    if (s.inverseBindMatrices !== undefined) {
      const info = accessorOf(s.inverseBindMatrices, `${path}.inverseBindMatrices`, ['MAT4'], `inverseBindMatrices of ${path}`);
      if (info.comp !== 5126) fail(`${path}.inverseBindMatrices`, `accessors[${s.inverseBindMatrices as number}] has componentType ${info.comp}, expected 5126 (float)`);
      if (info.count < joints.length) fail(`${path}.inverseBindMatrices`, `accessors[${s.inverseBindMatrices as number}] has ${info.count} matrices for ${joints.length} joints`);
    }
    optRef(s.skeleton, `${path}.skeleton`, 'nodes');
  });

  // ---- scenes
  scenes.forEach((sc, si) => {
    if (sc.nodes === undefined) return;
    const seen = new Set<number>();
    arr(sc.nodes, `scenes[${si}].nodes`, 'root node indices').forEach((n, k) => {
      const ni = ref(n, `scenes[${si}].nodes[${k}]`, 'nodes');
      if (parent[ni] >= 0) fail(`scenes[${si}].nodes[${k}]`, `node ${ni} is a child of nodes[${parent[ni]}]; a scene lists root nodes only`);
      if (seen.has(ni)) fail(`scenes[${si}].nodes[${k}]`, `node ${ni} is listed twice`);
      seen.add(ni);
    });
  });
  optRef(root.scene, 'scene', 'scenes');

  // ---- animations (indices and sampler accessors)
  animations.forEach((an, ai) => {
    const path = `animations[${ai}]`;
    const samp = arr(an.samplers, `${path}.samplers`, 'the samplers');
    samp.forEach((s, k) => {
      const sp = obj(s, `${path}.samplers[${k}]`, 'a sampler');
      const input = accessorOf(sp.input, `${path}.samplers[${k}].input`, ['SCALAR'], `input of ${path}.samplers[${k}]`);
      if (input.comp !== 5126) fail(`${path}.samplers[${k}].input`, `expected a float accessor of key times, got componentType ${input.comp}`);
      accessorOf(sp.output, `${path}.samplers[${k}].output`, null, `output of ${path}.samplers[${k}]`);
      if (sp.interpolation !== undefined && sp.interpolation !== 'LINEAR' && sp.interpolation !== 'STEP' && sp.interpolation !== 'CUBICSPLINE') fail(`${path}.samplers[${k}].interpolation`, `expected LINEAR, STEP or CUBICSPLINE, got ${describe(sp.interpolation)}`);
    });
    arr(an.channels, `${path}.channels`, 'the channels').forEach((c, k) => {
      const ch = obj(c, `${path}.channels[${k}]`, 'a channel');
      const s = ch.sampler;
      if (typeof s !== 'number' || !Number.isInteger(s) || s < 0 || s >= samp.length) fail(`${path}.channels[${k}].sampler`, `expected an index into ${path}.samplers (0..${samp.length - 1}), got ${describe(s)}`);
      const t = obj(ch.target, `${path}.channels[${k}].target`, 'a channel target');
      optRef(t.node, `${path}.channels[${k}].target.node`, 'nodes');
      if (t.path !== 'translation' && t.path !== 'rotation' && t.path !== 'scale' && t.path !== 'weights' && t.path !== 'pointer') fail(`${path}.channels[${k}].target.path`, `expected translation, rotation, scale or weights, got ${describe(t.path)}`);
    });
  });

  // float data: finite and within maxMagnitude
  accessorInfo.forEach((info, i) => {
    if (info.comp !== 5126) return;
    const check = (bytes: Uint8Array, base: number, stride: number, n: number, label: (e: number) => number) => {
      // Aligned data on a little-endian host (the usual case: glTF aligns accessors to 4 bytes) is read
      // through a Float32Array, the same values in the same order as DataView.getFloat32(.., true), which
      // was ~1.5% of inspect CesiumMan.glb's CPU profile (a call per float in code that runs once).
      // test/io/gltf-check.test.ts's NaN in a GLB's POSITION takes this path (a plant that skips the
      // check here fails it), test/io/gltf-errors.test.ts's nan.gltf (a data: URI) the DataView one.
      const end = n > 0 ? base + (n - 1) * stride + info.comps * 4 : base;
      if (LITTLE_ENDIAN && n > 0 && (bytes.byteOffset + base) % 4 === 0 && stride % 4 === 0 && end <= bytes.byteLength) {
        const f = new Float32Array(bytes.buffer, bytes.byteOffset + base, (end - base) / 4), step = stride / 4, comps = info.comps;
        for (let e = 0; e < n; e++) {
          const at = e * step;
          for (let c = 0; c < comps; c++) {
            const x = f[at + c];
            if (!(Math.abs(x) <= M)) fail(`${accessorLabel(i)}[${label(e)}][${c}]`, Number.isFinite(x) ? `expected a value within ±${M}, got ${x}` : `expected a finite number, got ${x}`);
          }
        }
        return;
      }
      const dv = new DataView(bytes.buffer, bytes.byteOffset);
      for (let e = 0; e < n; e++) {
        const at = base + e * stride;
        for (let c = 0; c < info.comps; c++) {
          const x = dv.getFloat32(at + c * 4, true);
          if (!(Math.abs(x) <= M)) fail(`${accessorLabel(i)}[${label(e)}][${c}]`, Number.isFinite(x) ? `expected a value within ±${M}, got ${x}` : `expected a finite number, got ${x}`);
        }
      }
    };
    if (info.view >= 0) {
      const vr = viewRanges[info.view];
      check(bufferBytes[vr.buffer], vr.off + info.off, info.stride, info.count, (e) => e);
    }
    if (info.sparse) {
      const { idx, values } = info.sparse;
      const vr = viewRanges[values.view];
      check(bufferBytes[vr.buffer], vr.off + values.off, info.esize, info.sparse.count, (e) => idx[e]);
    }
  });
}

/** Whether this host stores floats little-endian (glTF's byte order): then a Float32Array reads glTF floats as they are. */
const LITTLE_ENDIAN = new Uint8Array(new Float32Array([1]).buffer)[3] === 0x3f;

/** Decodes a base64 data: URI (the only encoding glTF buffers use). */
function decodeDataUri(uri: string, where: string): Uint8Array {
  const comma = uri.indexOf(',');
  if (comma < 0 || !/;base64$/i.test(uri.slice(0, comma))) throw new ElasticFFDError(where, 'expected a base64 data: URI (data:application/octet-stream;base64,...)');
  const payload = uri.slice(comma + 1);
  if (!/^[A-Za-z0-9+/]*={0,2}$/.test(payload)) throw new ElasticFFDError(where, 'the data: URI holds characters that are not base64');
  return Buffer.from(payload, 'base64');
}
