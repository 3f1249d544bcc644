// The fuzz harness (issue 15): seeded generators of bad (and benign) inputs
// for every input kind, run through the real CLI in-process (cli/main.ts's
// `main`, console captured), and a classifier that sorts each outcome into
// the columns of the issue's table. Used by test/fuzz/*.test.ts (a small
// seeded sample) and scripts/fuzz.ts (`npm run fuzz -- --cases N --seed S`).
//
// What each column means (an independent check of what the CLI did):
// - accepted: exit 0, and every output file exists and holds only finite
//   numbers (else "NaN / Inf written");
// - refused cleanly: non-zero exit, one message that names the input file
//   (or the flag) followed by a field, index or line, no JavaScript exception
//   text, and the output folder exactly as before (else "output left");
// - internal error text: the message holds text of a JavaScript exception
//   (`Cannot read properties`, `is not a function`, `Maximum call stack`...);
// - internal (reported): the CLI's own "internal error ... please report";
// - stack trace: `main` rejected (the exception would reach the terminal);
// - slow: a refusal that took more than a second; hang: more than 30 s.
import { existsSync, mkdirSync, mkdtempSync, readdirSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { NodeIO } from '@gltf-transform/core';
import { main } from '../../cli/main.ts';
import { BUILTIN_RIG, createBuiltinCharacter } from '../../src/core/builtin/index.ts';
import { Character } from '../../src/core/character/index.ts';
import { ElasticFFDError } from '../../src/core/errors.ts';
import { restJointPositions } from '../../src/core/rig/autorig.ts';
import { rng } from '../helpers/random.ts';

export const MODELS_DIR = process.env.ELASTIC_FFD_MODELS ?? join(import.meta.dirname, '..', '..', '..', 'shared', 'models');
export const MODEL_FILES = ['SimpleSkin.glb', 'SimpleSkin.gltf', 'RiggedSimple.glb', 'RiggedFigure.glb', 'CesiumMan.glb', 'RobotExpressive.glb', 'BrainStem.glb'];
/** Relative weight of each model in the glTF mutants (small files are cheap to load). */
const MODEL_WEIGHT = [3, 3, 3, 3, 1, 1, 0.5];

export type Outcome = 'accepted' | 'refused' | 'unnamed' | 'jsText' | 'internal' | 'stack' | 'nanWritten' | 'outputLeft' | 'benignRefused';

export interface CaseResult {
  kind: string;
  label: string;
  outcome: Outcome;
  ms: number;
  message: string;
  /** For a refusal that took over a second: its time when run again, alone, right after the run (a load spike on a shared machine, or the input?). */
  retimedMs?: number;
}

type Rand = () => number;

export const JS_TEXT = /Cannot read prop|Cannot set prop|is not a function|is not iterable|is not defined|Maximum call stack|Invalid (typed )?array length|out of bounds|outside the bounds|Offset is outside|Unexpected token|Unexpected end of JSON|Unexpected non-whitespace|in JSON at position|TypeError|RangeError|SyntaxError|ReferenceError|ERR_[A-Z_]+|\bE(NOENT|ACCES|ISDIR|NOTDIR|EXIST):|allocation failed|undefined|\[object Object\]/;

// ---------------------------------------------------------------------------------------------
// running the CLI in-process

let quiet = 0;
const realLog = console.log, realError = console.error, realWarn = console.warn;

export async function runCli(argv: string[]): Promise<{ code: number | null; out: string; err: string; threw: boolean; ms: number }> {
  const out: string[] = [], err: string[] = [];
  quiet++;
  console.log = (...a: unknown[]) => { out.push(a.map(String).join(' ')); };
  console.error = (...a: unknown[]) => { err.push(a.map(String).join(' ')); };
  console.warn = (...a: unknown[]) => { err.push(a.map(String).join(' ')); };
  const t0 = performance.now();
  let code: number | null = null, threw = false;
  try {
    code = await main(argv);
  } catch (e) {
    threw = true;
    err.push(String((e as Error)?.stack ?? e));
  } finally {
    if (--quiet === 0) { console.log = realLog; console.error = realError; console.warn = realWarn; }
  }
  return { code, out: out.join('\n'), err: err.join('\n'), threw, ms: performance.now() - t0 };
}

function listDir(dir: string): string[] {
  return existsSync(dir) ? readdirSync(dir).sort() : [];
}

/** Every number in the JSON text is finite (JSON.stringify writes NaN and Infinity as null). */
export function jsonFinite(text: string): boolean {
  if (text.charCodeAt(0) === 0xfeff) text = text.slice(1);
  if (/\bNaN\b|Infinity/.test(text)) return false;
  const v = JSON.parse(text);
  const stack: unknown[] = [v];
  while (stack.length) {
    const x = stack.pop();
    if (x === null) return false;
    if (typeof x === 'number' && !Number.isFinite(x)) return false;
    if (typeof x === 'object' && x) for (const y of Object.values(x)) {
      if (y === null && !Array.isArray(x)) continue; // a null field (settleTime, target) is data, not a number
      stack.push(y);
    }
  }
  return true;
}

/** Output files hold only finite numbers (by format). */
async function outputsFinite(paths: string[]): Promise<boolean> {
  for (const p of paths) {
    if (!existsSync(p)) return false;
    if (p.endsWith('.json')) {
      if (!jsonFinite(readFileSync(p, 'utf8'))) return false;
    } else if (p.endsWith('.svg') || p.endsWith('.obj') || p.endsWith('.ply')) {
      let text = readFileSync(p, 'utf8');
      if (p.endsWith('.ply')) text = text.slice(text.indexOf('end_header'));
      if (/NaN|Infinity|\binf\b/i.test(text.replace(/^\s*(comment|#).*$/gm, ''))) return false;
    } else if (p.endsWith('.glb') || p.endsWith('.gltf')) {
      const doc = p.endsWith('.glb') ? await new NodeIO().readBinary(readFileSync(p)) : await new NodeIO().readJSON({ json: JSON.parse(readFileSync(p, 'utf8')), resources: {} });
      for (const acc of doc.getRoot().listAccessors()) {
        const a = acc.getArray();
        if (a) for (let i = 0; i < a.length; i++) if (!Number.isFinite(a[i])) return false;
      }
    }
  }
  return true;
}

/**
 * Runs one case: `files` are written into a fresh folder (names relative to
 * it), `argv(dir)` gives the command line, `outputs(dir)` the files a success
 * writes, `names` what a refusal must name (a path or a flag).
 */
export async function runCase(c: {
  kind: string; label: string; files: Record<string, string | Uint8Array>;
  argv: (dir: string) => string[]; outputs: (dir: string) => string[]; names: (dir: string) => string[];
  benign?: boolean;
}, root: string): Promise<CaseResult> {
  const dir = mkdtempSync(join(root, 'c-'));
  const outDir = join(dir, 'out');
  mkdirSync(outDir);
  for (const [name, data] of Object.entries(c.files)) writeFileSync(join(dir, name), data);
  const before = listDir(outDir);
  const r = await runCli(c.argv(dir));
  const after = listDir(outDir);
  const message = r.err.split('\n')[0] ?? '';
  let outcome: Outcome;
  if (r.threw) outcome = 'stack';
  else if (r.code === 0) {
    const finite = await outputsFinite(c.outputs(dir)).catch(() => false);
    outcome = finite ? 'accepted' : 'nanWritten';
  } else if (/^\s+at /m.test(r.err)) outcome = 'stack';
  else if (/internal error/.test(r.err)) outcome = 'internal';
  else if (JS_TEXT.test(r.err.replace(/'[^']*'|"[^"]*"/g, ''))) outcome = 'jsText';
  else if (after.join('|') !== before.join('|')) outcome = 'outputLeft';
  else if (!c.names(dir).some((n) => new RegExp(`${escapeRe(n)}(:\\d+)?(: | \\()?`).test(message))) outcome = 'unnamed';
  else outcome = c.benign ? 'benignRefused' : 'refused';
  if (r.code !== 0 && outcome !== 'stack' && after.join('|') !== before.join('|')) outcome = 'outputLeft';
  rmSync(dir, { recursive: true, force: true });
  return { kind: c.kind, label: c.label, outcome, ms: r.ms, message: message.slice(0, 300) || r.err.slice(0, 300) };
}

function escapeRe(s: string): string {
  return s.replace(/[.*+?^${}()|[\]\\]/g, '\\$&');
}

// ---------------------------------------------------------------------------------------------
// generic mutators

const EXTREMES = [1e308, -1e308, 1e39, 3.5e38, -3.5e38, 2 ** 31, 2 ** 32, 2 ** 53, -1, 0, -0, 1e-320, 0.5, 1e15, 1e10, 65536, 255];
const TYPE_SWAPS: unknown[] = [null, 'a', '0', true, false, [], {}, [0], { a: 1 }];

function pick<T>(r: Rand, a: readonly T[]): T {
  return a[Math.floor(r() * a.length)];
}

/** Paths to the values of a JSON tree (at most `max`, breadth-first, long strings skipped as leaves). */
function jsonPaths(v: unknown, max = 4000): (string | number)[][] {
  const out: (string | number)[][] = [];
  const queue: { v: unknown; p: (string | number)[] }[] = [{ v, p: [] }];
  while (queue.length && out.length < max) {
    const { v: x, p } = queue.shift()!;
    if (p.length) out.push(p);
    if (Array.isArray(x)) x.slice(0, 64).forEach((y, i) => queue.push({ v: y, p: [...p, i] }));
    else if (x && typeof x === 'object') for (const k of Object.keys(x)) queue.push({ v: (x as Record<string, unknown>)[k], p: [...p, k] });
  }
  return out;
}

function getAt(v: unknown, p: (string | number)[]): unknown {
  let x = v as Record<string | number, unknown>;
  for (const k of p) x = x?.[k] as Record<string | number, unknown>;
  return x;
}
function setAt(v: unknown, p: (string | number)[], value: unknown): void {
  const parent = getAt(v, p.slice(0, -1)) as Record<string | number, unknown>;
  if (parent && typeof parent === 'object') {
    if (value === undefined) {
      if (Array.isArray(parent)) parent.splice(p[p.length - 1] as number, 1); else delete parent[p[p.length - 1]];
    } else parent[p[p.length - 1]] = value;
  }
}

/** One random JSON-level mutation: an extreme number, a type swap, an index off the end, a deletion, a duplicate. */
export function mutateJson(r: Rand, json: unknown): string {
  const paths = jsonPaths(json);
  if (!paths.length) return 'nothing to mutate';
  const p = pick(r, paths);
  const old = getAt(json, p);
  const where = p.map((k) => (typeof k === 'number' ? `[${k}]` : `.${k}`)).join('');
  const roll = r();
  if (typeof old === 'number' && roll < 0.55) {
    const x = r() < 0.3 && Number.isInteger(old) ? old + pick(r, [1, -1, 1000, 2 ** 31]) : pick(r, EXTREMES);
    setAt(json, p, x);
    return `${where}: number ${old} -> ${x}`;
  }
  if (roll < 0.8) {
    const x = pick(r, TYPE_SWAPS);
    setAt(json, p, structuredClone(x));
    return `${where}: type swap -> ${JSON.stringify(x)}`;
  }
  if (roll < 0.92) {
    setAt(json, p, undefined);
    return `${where}: deleted`;
  }
  const parent = getAt(json, p.slice(0, -1));
  if (Array.isArray(parent)) { parent.push(structuredClone(old)); return `${where}: duplicated`; }
  setAt(json, p, structuredClone(parent));
  return `${where}: replaced by its parent`;
}

/** Byte-level: truncation, byte flips, a 32-bit field overwritten. */
export function mutateBytes(r: Rand, bytes: Uint8Array, focus?: [number, number]): { bytes: Uint8Array; label: string } {
  const b = Uint8Array.from(bytes);
  const [lo, hi] = focus ?? [0, b.length];
  const roll = r();
  if (roll < 0.3) {
    const n = Math.floor(r() * b.length);
    return { bytes: b.subarray(0, n), label: `truncated to ${n} bytes` };
  }
  if (roll < 0.7) {
    const k = 1 + Math.floor(r() * 8);
    for (let i = 0; i < k; i++) b[lo + Math.floor(r() * (hi - lo))] ^= 1 << Math.floor(r() * 8);
    return { bytes: b, label: `${k} bit flips` };
  }
  const at = lo + Math.floor(r() * Math.max(1, (hi - lo - 4) / 4)) * 4;
  const dv = new DataView(b.buffer, b.byteOffset, b.byteLength);
  const v = pick(r, [0, 1, 0xffffffff, 0x7fffffff, 0x80000000, b.length, b.length + 4, 12, 20]);
  if (at + 4 <= b.length) dv.setUint32(at, v, true);
  return { bytes: b, label: `u32 at ${at} = ${v}` };
}

// ---------------------------------------------------------------------------------------------
// glTF / GLB

interface ModelData { name: string; bytes: Uint8Array; json: Record<string, unknown>; bin: Uint8Array | null; glb: boolean }

let models: ModelData[] | null = null;
export function loadModels(): ModelData[] {
  if (models) return models;
  models = [];
  if (!existsSync(MODELS_DIR)) return models;
  for (const name of MODEL_FILES) {
    const bytes = new Uint8Array(readFileSync(join(MODELS_DIR, name)));
    if (name.endsWith('.glb')) {
      const dv = new DataView(bytes.buffer, bytes.byteOffset);
      const jl = dv.getUint32(12, true);
      const json = JSON.parse(new TextDecoder().decode(bytes.subarray(20, 20 + jl)));
      const bl = 20 + jl + 8 <= bytes.length ? dv.getUint32(20 + jl, true) : 0;
      models.push({ name, bytes, json, bin: bl ? bytes.subarray(28 + jl, 28 + jl + bl) : null, glb: true });
    } else {
      models.push({ name, bytes, json: JSON.parse(new TextDecoder().decode(bytes)), bin: null, glb: false });
    }
  }
  return models;
}

/** A GLB container from JSON and BIN (both padded to 4 bytes as the spec says). */
export function packGlb(json: unknown, bin: Uint8Array | null): Uint8Array {
  let text = JSON.stringify(json);
  while (text.length % 4) text += ' ';
  const j = new TextEncoder().encode(text);
  const binLen = bin ? Math.ceil(bin.length / 4) * 4 : 0;
  const total = 12 + 8 + j.length + (bin ? 8 + binLen : 0);
  const out = new Uint8Array(total);
  const dv = new DataView(out.buffer);
  dv.setUint32(0, 0x46546c67, true); dv.setUint32(4, 2, true); dv.setUint32(8, total, true);
  dv.setUint32(12, j.length, true); dv.setUint32(16, 0x4e4f534a, true);
  out.set(j, 20);
  if (bin) { dv.setUint32(20 + j.length, binLen, true); dv.setUint32(24 + j.length, 0x004e4942, true); out.set(bin, 28 + j.length); }
  return out;
}

type Json = Record<string, any>; // eslint-disable-line @typescript-eslint/no-explicit-any

/** The structural classes of the issue, each one function of (json, random). */
export const GLTF_CLASSES: [string, (j: Json, r: Rand) => void][] = [
  ['node its own child', (j, r) => { const i = Math.floor(r() * j.nodes.length); (j.nodes[i].children ??= []).push(i); }],
  ['ancestor as child', (j, r) => {
    const withKids = j.nodes.map((n: Json, i: number) => [n, i]).filter(([n]: [Json]) => n.children?.length);
    if (!withKids.length) return;
    const [n, i] = pick(r, withKids) as [Json, number];
    const c = n.children[0];
    (j.nodes[c].children ??= []).push(i);
  }],
  ['chain 10,000 deep', (j) => { const n0 = j.nodes.length; for (let k = 0; k < 10000; k++) j.nodes.push(k < 9999 ? { children: [n0 + k + 1] } : {}); j.scenes[0].nodes.push(n0); }],
  ['300,000 nodes', (j) => { const n0 = j.nodes.length; const kids: number[] = []; for (let k = 0; k < 300000; k++) { j.nodes.push({}); kids.push(n0 + k); } for (const k of kids) j.scenes[0].nodes.push(k); }],
  ['children holding null', (j, r) => { (pick(r, j.nodes) as Json).children = [null]; }],
  ['scene.nodes holding a string', (j) => { j.scenes[0].nodes = ['0']; }],
  ['node name a number', (j, r) => { (pick(r, j.nodes) as Json).name = 42; }],
  ['sparse count 2^31', (j, r) => { const a = pick(r, j.accessors) as Json; a.sparse = { count: 2 ** 31, indices: { bufferView: 0, componentType: 5125 }, values: { bufferView: 0 } }; }],
  ['byteOffset 2^31', (j, r) => { (pick(r, j.accessors) as Json).byteOffset = 2 ** 31; }],
  ['accessor count 2^31', (j, r) => { (pick(r, j.accessors) as Json).count = 2 ** 31; }],
  ['view past the buffer end', (j, r) => { const v = pick(r, j.bufferViews) as Json; v.byteLength += j.buffers[v.buffer].byteLength; }],
  ['translation 1e308', (j, r) => { const n = pick(r, j.nodes) as Json; delete n.matrix; n.translation = [1e308, 0, 0]; }],
  ['scale 1e30 chain', (j) => { for (const n of j.nodes) { if (!n.matrix) n.scale = [1e30, 1e30, 1e30]; } }],
  ['index off the end', (j, r) => {
    const fields: [string, string][] = [['accessors', 'bufferView'], ['bufferViews', 'buffer'], ['nodes', 'mesh'], ['nodes', 'skin'], ['skins', 'inverseBindMatrices'], ['meshes', 'primitives']];
    const [arr, f] = pick(r, fields);
    const item = pick(r, j[arr] ?? [{}]) as Json;
    if (f === 'primitives') { const p = item.primitives?.[0]; if (p) p.attributes.POSITION = j.accessors.length; return; }
    item[f] = (j[f === 'bufferView' ? 'bufferViews' : f === 'buffer' ? 'buffers' : f === 'mesh' ? 'meshes' : f === 'skin' ? 'skins' : 'accessors']?.length ?? 0) + pick(r, [0, 1, 1000]);
  }],
  ['byteStride odd', (j, r) => { (pick(r, j.bufferViews) as Json).byteStride = pick(r, [1, 3, 256, 0]); }],
  ['extensionsRequired', (j) => { j.extensionsRequired = ['KHR_draco_mesh_compression']; }],
];

/** A glTF or GLB mutant of one of the shared models, through `inspect` (and, when `bake`, through `bake`). */
export function gltfCase(r: Rand, kindOverride?: string) {
  const ms = loadModels();
  const total = MODEL_WEIGHT.reduce((a, b) => a + b, 0);
  let x = r() * total, mi = 0;
  while (x > MODEL_WEIGHT[mi] && mi < ms.length - 1) { x -= MODEL_WEIGHT[mi]; mi++; }
  const m = ms[mi];
  const json = structuredClone(m.json) as Json;
  let label: string, bytes: Uint8Array;
  const roll = r();
  let bin = m.bin;
  if (roll < 0.35) {
    const [name, fn] = pick(r, GLTF_CLASSES);
    fn(json, r);
    label = name;
  } else if (roll < 0.7) {
    label = mutateJson(r, json);
    if (r() < 0.3) label += `; ${mutateJson(r, json)}`;
  } else if (roll < 0.75 && m.glb) {
    bin = null;
    label = 'no BIN chunk';
  } else {
    label = 'bytes';
  }
  bytes = m.glb ? packGlb(json, bin) : new TextEncoder().encode(JSON.stringify(json));
  if (label === 'bytes') {
    const focus: [number, number] | undefined = m.glb && r() < 0.5 ? [0, 28] : undefined;
    const mb = mutateBytes(r, bytes, focus);
    bytes = mb.bytes;
    label = mb.label;
  }
  const file = m.glb ? 'model.glb' : 'model.gltf';
  return {
    kind: kindOverride ?? 'mutated glTF/GLB -> inspect', label: `${m.name}: ${label}`, files: { [file]: bytes }, model: m.name,
    argv: (d: string) => ['inspect', join(d, file), '--json'], outputs: () => [], names: (d: string) => [join(d, file)],
  };
}

/** The shared models as they are: each must be accepted. */
export function validModelCases() {
  return loadModels().map((m) => {
    const file = m.glb ? 'model.glb' : 'model.gltf';
    return {
      kind: 'shared models (valid) -> inspect', label: m.name, files: { [file]: m.bytes },
      argv: (d: string) => ['inspect', join(d, file), '--json'], outputs: () => [], names: (d: string) => [join(d, file)], benign: true,
    };
  });
}

/** A glTF mutant that `inspect` accepted, through `bake` (short run). */
export function bakeCaseFrom(c: ReturnType<typeof gltfCase>) {
  const file = Object.keys(c.files)[0];
  return {
    ...c, kind: 'accepted mutants -> bake',
    argv: (d: string) => ['bake', join(d, file), '--reach', '0.3,1.2,0.4', '--duration', '0.4', '--fps', '20', '--max-targets', '4', '-o', join(d, 'out', 'baked.glb'), '--json'],
    outputs: (d: string) => [join(d, 'out', 'baked.glb')],
    names: (d: string) => [join(d, file), '--reach', '--limb', 'bake'],
  };
}

// ---------------------------------------------------------------------------------------------
// lattice and point files -> deform

function latticeJson(r: Rand): Json {
  const degree = [1 + Math.floor(r() * 3), 1 + Math.floor(r() * 3), 1 + Math.floor(r() * 3)];
  const origin = [r() * 2 - 1, r() * 2 - 1, r() * 2 - 1].map((v) => +v.toFixed(4));
  const size = [0.5 + r(), 0.5 + r(), 0.5 + r()].map((v) => +v.toFixed(4));
  const cps: number[][] = [];
  for (let i = 0; i <= degree[0]; i++) for (let j = 0; j <= degree[1]; j++) for (let k = 0; k <= degree[2]; k++) {
    cps.push([origin[0] + (size[0] * i) / degree[0], origin[1] + (size[1] * j) / degree[1], origin[2] + (size[2] * k) / degree[2]].map((v) => +(v + (r() - 0.5) * 0.2).toFixed(5)));
  }
  return { degree, origin, size, controlPoints: cps };
}

function points(r: Rand, n: number): number[][] {
  return Array.from({ length: n }, () => [0, 1, 2].map(() => +(r() * 3 - 1.5).toFixed(5)));
}

function pointText(fmt: 'json' | 'obj' | 'ply', pts: number[][], r: Rand): string {
  if (fmt === 'json') return JSON.stringify(pts);
  if (fmt === 'obj') return `# points\no p\n${pts.map((p) => `v ${p.join(' ')}`).join('\n')}\n${pts.length >= 3 ? 'f 1 2 3\n' : ''}`;
  const normals = r() < 0.5;
  const head = `ply\nformat ascii 1.0\ncomment fuzz\nelement vertex ${pts.length}\nproperty float x\nproperty float y\nproperty float z\n${normals ? 'property float nx\nproperty float ny\nproperty float nz\n' : ''}end_header\n`;
  return head + pts.map((p) => `${p.join(' ')}${normals ? ' 0 0 1' : ''}`).join('\n') + '\n';
}

/** Benign rewrites that real tools produce: each must still be accepted. */
const BENIGN: [string, (t: string, fmt: string) => string][] = [
  ['CR line endings', (t) => t.replace(/\n/g, '\r')],
  ['CRLF line endings', (t) => t.replace(/\n/g, '\r\n')],
  ['UTF-8 BOM', (t) => `\ufeff${t}`],
  ['comments and blank lines', (t, fmt) => (fmt === 'obj' ? t.replace(/\n/g, '\n# c\n\n') : fmt === 'ply' ? t.replace('format ascii 1.0\n', 'format ascii 1.0\ncomment a\ncomment b\n') : t.replace(/\[\[/, '[ \n [').replace(/,/g, ', '))],
];

export function deformCase(r: Rand) {
  const fmt = pick(r, ['json', 'obj', 'ply'] as const);
  const lat = latticeJson(r);
  const pts = points(r, 5 + Math.floor(r() * 40));
  let latText = JSON.stringify(lat);
  let ptText = pointText(fmt, pts, r);
  let label: string, benign = false;
  const roll = r();
  if (roll < 0.15) {
    const [name, fn] = pick(r, BENIGN);
    if (r() < 0.5) ptText = fn(ptText, fmt); else latText = fn(latText, 'json');
    label = `benign: ${name}`;
    benign = true;
  } else if (roll < 0.45) {
    label = `lattice ${mutateJson(r, lat)}`;
    latText = JSON.stringify(lat);
  } else if (roll < 0.6 && fmt === 'json') {
    label = `points ${mutateJson(r, pts)}`;
    ptText = JSON.stringify(pts);
  } else if (roll < 0.7) {
    const cls = pick(r, ['deep nesting', 'huge PLY count', 'extreme number', 'lattice size 1e308', 'control point 1e39', 'empty']);
    label = cls;
    if (cls === 'deep nesting') { if (r() < 0.5) ptText = '['.repeat(100000) + ']'.repeat(100000); else latText = `{"degree":${'['.repeat(50000)}${']'.repeat(50000)}}`; }
    else if (cls === 'huge PLY count') ptText = pointText('ply', pts, r).replace(/element vertex \d+/, `element vertex ${pick(r, ['99999999999', '4294967296', '2147483647', '1e9'])}`);
    else if (cls === 'extreme number') ptText = ptText.replace(/-?\d+\.\d+/, pick(r, ['1e308', '1e309', '-1e308', 'nan', 'inf', '1e39', '0x10']));
    else if (cls === 'lattice size 1e308') latText = JSON.stringify({ ...lat, size: [1e308, 1, 1], controlPoints: undefined });
    else if (cls === 'control point 1e39') { lat.controlPoints[0] = [1e39, 0, 0]; latText = JSON.stringify(lat); }
    else ptText = '';
  } else {
    const target = r() < 0.5 ? 'points' : 'lattice';
    const mb = mutateBytes(r, new TextEncoder().encode(target === 'points' ? ptText : latText));
    const t = new TextDecoder().decode(mb.bytes);
    if (target === 'points') ptText = t; else latText = t;
    label = `${target} ${mb.label}`;
  }
  return {
    kind: 'lattice / points -> deform', label: `${fmt}: ${label}`, benign,
    files: { 'lattice.json': latText, [`in.${fmt}`]: ptText },
    argv: (d: string) => ['deform', '--lattice', join(d, 'lattice.json'), '--in', join(d, `in.${fmt}`), '--out', join(d, 'out', `out.${fmt}`), ...(r() < 0.3 ? ['--precision', 'f32'] : [])],
    outputs: (d: string) => [join(d, 'out', `out.${fmt}`)],
    names: (d: string) => [join(d, 'lattice.json'), join(d, `in.${fmt}`), join(d, 'out', `out.${fmt}`)],
  };
}

// ---------------------------------------------------------------------------------------------
// rig and vertex-list files -> inspect, simulate

const BUILTIN_BONES = createBuiltinCharacter().skeleton.names;

export function rigCase(r: Rand) {
  const rig = JSON.parse(JSON.stringify(BUILTIN_RIG)) as Json;
  rig.dynamics = { frequency: 3, dampingRatio: 0.5, maxStretch: 2.5, integrator: pick(r, ['verlet', 'exact']) };
  const useList = r() < 0.3;
  let list: Json | null = null;
  if (useList) {
    const lat = rig.lattices[0];
    lat.selection = { mode: 'list', file: 'list.json' };
    list = { bone: lat.bone, vertices: Array.from({ length: 20 }, (_, i) => i * 7) };
  }
  let label: string;
  const roll = r();
  if (roll < 0.3) {
    const f = pick(r, ['frequency', 'dampingRatio', 'maxStretch', 'padding']);
    const v = pick(r, [1e308, 1e15, -1, 0, 1e-300, 100, 101, 50, 10]);
    if (f === 'padding') rig.lattices[0].padding = v; else rig.dynamics[f] = v;
    label = `${f} = ${v}`;
  } else if (roll < 0.85 || !list) {
    label = `rig ${mutateJson(r, rig)}`;
  } else {
    label = `vertex list ${mutateJson(r, list)}`;
  }
  const files: Record<string, string> = { 'rig.json': JSON.stringify(rig) };
  if (list) files['list.json'] = JSON.stringify(list);
  const sim = r() < 0.7;
  const reach = pick(r, ['0.5,1.4,0.3', '-0.5,1.4,0.3', '0,3,0', '2,0,0', '0,1.2,0']);
  return {
    kind: 'rig / vertex lists -> inspect, simulate', label, files,
    argv: (d: string) => sim
      ? ['simulate', '--builtin', '--rig', join(d, 'rig.json'), '--reach', reach, '--duration', '0.5', '--fps', '30', '--trace', join(d, 'out', 't.json'), '--plot', join(d, 'out', 'p.svg'), '--json']
      : ['inspect', '--builtin', '--rig', join(d, 'rig.json'), '--json'],
    outputs: (d: string) => (sim ? [join(d, 'out', 't.json'), join(d, 'out', 'p.svg')] : []),
    names: (d: string) => [join(d, 'rig.json'), join(d, 'list.json'), 'options.', '--limb'],
  };
}

// ---------------------------------------------------------------------------------------------
// flags

export function flagCase(r: Rand) {
  const cmd = pick(r, ['simulate', 'bake', 'deform', 'inspect']);
  const bad = pick(r, ['--duration', '--fps', '--hold', '--reach', '--max-frames', '--max-vertices', '--trace', '--plot', '-o', '--tolerance', '--max-targets', '--precision', '--limb']);
  const value = pick(r, ['-1', '0', '1e308', '1e6', 'NaN', '', 'abc', '10000', '100000', '1e-9', '1,2', '1,2,3', '1e308,0,0', 'inf,0,0', 'missing/x.json', '2.5']);
  const base: Record<string, string[]> = {
    simulate: ['simulate', '--builtin', '--reach', '0.5,1.4,0.3', '--duration', '0.3', '--fps', '30'],
    bake: ['bake', '--builtin', '--reach', '0.5,1.4,0.3', '--duration', '0.3', '--fps', '20', '--max-targets', '4'],
    deform: ['deform'],
    inspect: ['inspect', '--builtin'],
  };
  const files: Record<string, string> = {};
  return {
    kind: 'flags', label: `${cmd} ${bad} ${JSON.stringify(value)}`, files,
    argv: (d: string) => {
      const a = [...base[cmd]];
      if (cmd === 'deform') {
        writeFileSync(join(d, 'l.json'), JSON.stringify({ degree: [1, 1, 1], origin: [0, 0, 0], size: [1, 1, 1] }));
        writeFileSync(join(d, 'p.json'), '[[0.5,0.5,0.5]]');
        a.push('--lattice', join(d, 'l.json'), '--in', join(d, 'p.json'), '--out', join(d, 'out', 'o.json'));
      }
      if (cmd === 'bake' && bad !== '-o') a.push('-o', join(d, 'out', 'b.glb'));
      const v = value.startsWith('missing/') ? join(d, 'out', value) : bad === '-o' || bad === '--trace' || bad === '--plot' ? join(d, 'out', value.replace(/[^a-z0-9.]/gi, '_') || 'x') + (bad === '-o' ? '.glb' : bad === '--plot' ? '.svg' : '.json') : value;
      const i = a.indexOf(bad);
      if (i >= 0) a[i + 1] = v; else a.push(bad, v);
      return a;
    },
    outputs: (d: string) => listDir(join(d, 'out')).map((f) => join(d, 'out', f)),
    names: () => [bad, 'arguments', 'options', '--', 'elastic-ffd', 'out'],
  };
}

// ---------------------------------------------------------------------------------------------
// the simulation side (library): random targets and steps, reach/release toggles, soaks

export interface SimStats { runs: number; steps: number; refused: number; nan: number; overBound: number; worstStretch: number; bound: number; failures: string[] }

/**
 * The range a segment's stretch can reach, from linear systems theory: each
 * control point is a damped oscillator (ratio ζ) following a target whose
 * stretch the IK keeps in [1, S] (S = maxStretch), and the stretch readout is
 * linear in the control points. With h the oscillator's impulse response
 * (∫h = 1), x - 1 = ∫ h(τ)(T(t - τ) - 1) dτ is largest when T = S wherever
 * h > 0 and T = 1 wherever h < 0: 1 + (S - 1) ∫h⁺. For an underdamped
 * oscillator the areas of h's half-waves shrink by q = exp(-πζ/√(1 - ζ²)),
 * so ∫h⁺ = 1/(1 - q) and ∫h⁻ = q/(1 - q); for ζ >= 1, q = 0 (no overshoot).
 * So stretch ∈ [1 - (S - 1) q/(1 - q), 1 + (S - 1)/(1 - q)], for any target
 * motion whatsoever (toggled every frame, at resonance...). 2% of S - 1 is
 * allowed for the time discretisation.
 */
export function stretchBound(maxStretch: number, dampingRatio: number): [number, number] {
  const q = dampingRatio >= 1 ? 0 : Math.exp((-Math.PI * dampingRatio) / Math.sqrt(1 - dampingRatio * dampingRatio));
  const s = maxStretch - 1, slack = 0.02 * s;
  return [1 - (s * q) / (1 - q) - slack, 1 + s / (1 - q) + slack];
}

const SIM_TARGETS = (r: Rand, shoulder: number[], body: number[]): number[] => pick(r, [
  () => [NaN, 0, 0], () => [Infinity, 1, 0], () => [-Infinity, 0, 0],
  () => [1e300, 1e300, -1e300], () => [1e12, 0, 0], () => [-1e9, 5e8, 1e9],
  () => [...shoulder], () => [...body], () => [shoulder[0] + 1e-12, shoulder[1], shoulder[2]],
  () => [r() * 4 - 2, r() * 3, r() * 4 - 2], () => [0, 0, 0],
])();
const SIM_STEPS = [0, 1e-9, 1 / 240, 1 / 60, 1 / 30, 0.1, 1, 10, 1e6, -1 / 60, -1, NaN, Infinity];

/** One random run of the character API; `steps` frames. */
export function simulationRun(r: Rand, steps: number, stats: SimStats, soak = false, heartbeat?: (label: string) => void): void {
  const model = createBuiltinCharacter();
  // a soak runs the skeleton, IK and springs only (the vertices are checked in the short runs)
  const options = { integrator: pick(r, ['verlet', 'exact'] as const), dampingRatio: pick(r, [0.05, 0.4, 1, 3]), frequency: pick(r, [1, 2.5, 8]), cpuDeform: !soak && r() < 0.2 };
  const ch = new Character(model, BUILTIN_RIG, options);
  const maxStretch = ch.options.maxStretch;
  const [lo, hi] = stretchBound(maxStretch, ch.options.dampingRatio);
  stats.runs++;
  const limb = Math.floor(r() * ch.limbs.length);
  const rest = restJointPositions(model.skeleton);
  const root = ch.limbs[limb].chain.joints[0];
  const shoulder = [rest[root * 3], rest[root * 3 + 1], rest[root * 3 + 2]];
  const body = [rest[0], rest[1], rest[2]]; // the root bone: inside the body
  const toggle = r() < 0.4;
  const hand = new Float64Array(3);
  for (let s = 0; s < steps; s++) {
    if (heartbeat && s % 10_000 === 0) heartbeat(`soak step ${s}`);
    try {
      if (toggle) ch.reach(limb, s % 2 ? null : SIM_TARGETS(r, shoulder, body));
      else if (r() < 0.02) ch.reach(limb, r() < 0.3 ? null : SIM_TARGETS(r, shoulder, body));
    } catch (e) {
      if (e instanceof ElasticFFDError) stats.refused++; else { stats.failures.push(`reach threw ${String(e).slice(0, 120)}`); return; }
    }
    const dt = r() < 0.85 ? pick(r, [1 / 60, 1 / 30, 1 / 144]) : pick(r, SIM_STEPS);
    try {
      ch.update(dt);
    } catch (e) {
      if (e instanceof ElasticFFDError) { stats.refused++; continue; }
      stats.failures.push(`update(${dt}) threw ${String(e).slice(0, 120)}`);
      return;
    }
    stats.steps++;
    for (const li of ch.limbs[limb].elastic) {
      const st = ch.lattices[li].currentStretch();
      if (!Number.isFinite(st)) { stats.nan++; stats.failures.push(`stretch ${st} at step ${s} (dt ${dt})`); return; }
      if (st > stats.worstStretch) { stats.worstStretch = st; stats.bound = hi; }
      if (st > hi + 1e-9 || st < lo - 1e-9) { stats.overBound++; stats.failures.push(`stretch ${st} outside [${lo.toFixed(3)}, ${hi.toFixed(3)}] (ζ ${ch.options.dampingRatio}, ${options.integrator}) at step ${s}`); return; }
    }
    ch.handPosition(hand, limb);
    if (!Number.isFinite(hand[0] + hand[1] + hand[2])) { stats.nan++; stats.failures.push(`hand not finite at step ${s} (dt ${dt})`); return; }
    if (options.cpuDeform && s % 16 === 0) {
      const p = ch.positions;
      for (let i = 0; i < p.length; i++) if (!Number.isFinite(p[i])) { stats.nan++; stats.failures.push(`vertex ${i / 3 | 0} not finite at step ${s}`); return; }
    }
  }
}

export function newSimStats(): SimStats {
  return { runs: 0, steps: 0, refused: 0, nan: 0, overBound: 0, worstStretch: 1, bound: 0, failures: [] };
}

// ---------------------------------------------------------------------------------------------
// the table

export const COLUMNS: [Outcome, string][] = [
  ['accepted', 'accepted'], ['refused', 'refused cleanly'], ['benignRefused', 'benign refused'], ['unnamed', 'refused, no file+field'],
  ['jsText', 'internal error text'], ['internal', 'internal (reported)'], ['stack', 'stack trace'],
  ['nanWritten', 'NaN / Inf written'], ['outputLeft', 'output left on failure'],
];

export function table(results: CaseResult[]): string {
  const kinds = [...new Set(results.map((r) => r.kind))];
  const head = ['input', 'cases', ...COLUMNS.map((c) => c[1]), 'refusal > 1 s (again, re-run alone)', 'hang > 30 s', 'slowest refusal (re-run alone)'];
  const lines = [`| ${head.join(' | ')} |`, `|${head.map(() => '---').join('|')}|`];
  for (const k of kinds) {
    const rs = results.filter((r) => r.kind === k);
    const refusals = rs.filter((r) => r.outcome !== 'accepted');
    const cells = [k, rs.length.toLocaleString('en-US'), ...COLUMNS.map(([o]) => rs.filter((r) => r.outcome === o).length.toLocaleString('en-US')),
      `${refusals.filter((r) => r.ms > 1000).length} (${refusals.filter((r) => (r.retimedMs ?? 0) > 1000).length})`, String(rs.filter((r) => r.ms > 30000).length),
      `${Math.max(0, ...refusals.map((r) => r.ms)).toFixed(0)} ms (${Math.max(0, ...refusals.map((r) => r.retimedMs ?? r.ms)).toFixed(0)} ms)`];
    lines.push(`| ${cells.join(' | ')} |`);
  }
  return lines.join('\n');
}

/** The cases that count against the issue's promise. */
export function failures(results: CaseResult[], opts: { timed?: boolean } = {}): CaseResult[] {
  const timed = opts.timed ?? true;
  return results.filter((r) => !['accepted', 'refused'].includes(r.outcome) || (timed && r.outcome !== 'accepted' && (r.retimedMs ?? r.ms) > 1000));
}

/** Runs `n` CLI cases (seeded), in the issue's proportions; `onCase` sees each result. */
export async function runFuzz(n: number, seed: number, onCase?: (r: CaseResult, i: number) => void, onStart?: (label: string) => void): Promise<CaseResult[]> {
  const r = rng(seed);
  const root = mkdtempSync(join(tmpdir(), 'elastic-ffd-fuzz-'));
  const results: CaseResult[] = [];
  const push = (res: CaseResult) => { results.push(res); onCase?.(res, results.length); };
  const slow: [CaseResult, Parameters<typeof runCase>[0]][] = [];
  const runOne = async (c: Parameters<typeof runCase>[0]) => {
    onStart?.(`[${c.kind}] ${c.label}`);
    const res = await runCase(c, root);
    if (res.outcome !== 'accepted' && res.ms > 1000) slow.push([res, c]);
    return res;
  };
  try {
    const haveModels = loadModels().length > 0;
    if (haveModels) for (const c of validModelCases()) push(await runOne(c));
    let bakes = 0;
    for (let i = 0; i < n; i++) {
      const x = r();
      if (x < 0.35 && haveModels) {
        const c = gltfCase(r);
        const res = await runOne(c);
        push(res);
        // a share of the accepted mutants of the small models is baked as well
        if (res.outcome === 'accepted' && !/BrainStem|Robot|Cesium/.test(c.model) && (bakes < 8 || r() < 0.25)) { bakes++; push(await runOne(bakeCaseFrom(c))); }
      } else if (x < 0.68) push(await runOne(deformCase(r)));
      else if (x < 0.97) push(await runOne(rigCase(r)));
      else push(await runOne(flagCase(r)));
    }
    for (const [res, c] of slow) res.retimedMs = (await runOne(c)).ms;
  } finally {
    rmSync(root, { recursive: true, force: true });
  }
  return results;
}
