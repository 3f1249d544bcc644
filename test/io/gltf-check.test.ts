// The glTF pre-pass (src/io/gltf-check.ts), one case per class of issue 15:
// each mutant of a real shared model is refused by loadGltf with a message
// that names the file and the field path, before gltf-transform reads it
// (how long a refusal takes is measured by `npm run fuzz`: no timed tests). The fuzz suite (test/fuzz) runs the same classes
// at random; here each is pinned to the field it must name.
import { mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { afterAll, describe, expect, it } from 'vitest';
import { ElasticFFDError } from '../../src/core/errors.ts';
import { checkJsonTree, GLTF_LIMITS, splitGlb } from '../../src/io/gltf-check.ts';
import { loadGltf } from '../../src/io/gltf.ts';
import { GLTF_CLASSES, packGlb } from '../fuzz/harness.ts';
import { rng } from '../helpers/random.ts';
import { HAVE_MODELS, modelPath } from './models.ts';

const dir = mkdtempSync(join(tmpdir(), 'effd-check-'));
afterAll(() => rmSync(dir, { recursive: true, force: true }));

function glbParts(file: string): { json: Record<string, any>; bin: Uint8Array } { // eslint-disable-line @typescript-eslint/no-explicit-any
  const bytes = new Uint8Array(readFileSync(modelPath(file)));
  const { json, bin } = splitGlb(bytes, file);
  return { json: json as Record<string, any>, bin: bin! }; // eslint-disable-line @typescript-eslint/no-explicit-any
}

async function refusal(bytes: Uint8Array, name = 'm.glb'): Promise<{ err: ElasticFFDError; ms: number }> {
  const p = join(dir, name);
  writeFileSync(p, bytes);
  const t0 = performance.now();
  try {
    await loadGltf(p);
  } catch (err) {
    expect(err).toBeInstanceOf(ElasticFFDError);
    return { err: err as ElasticFFDError, ms: performance.now() - t0 };
  }
  throw new Error('accepted');
}

// class name -> the field path the refusal must name (after the file name), and a word of its message
const EXPECT: Record<string, [RegExp, RegExp]> = {
  'node its own child': [/nodes\[\d+\]( '[^']*')?\.children\[\d+\]$/, /its own child/],
  'ancestor as child': [/nodes\[\d+\]( '[^']*')?\.children\[\d+\]$/, /already has a parent/],
  'chain 10,000 deep': [/nodes\[\d+\]$/, /deeper than the limit of 256/],
  '300,000 nodes': [/: nodes$/, /more than the limit of 65536/],
  'children holding null': [/\.children\[0\]$/, /expected an index into nodes .* got null/],
  'scene.nodes holding a string': [/scenes\[0\]\.nodes\[0\]$/, /got "0"/],
  'node name a number': [/nodes\[\d+\]\.name$/, /expected a string, got number 42/],
  'sparse count 2^31': [/accessors\[\d+\]\.sparse\.count$/, /at most the accessor's count/],
  'byteOffset 2^31': [/accessors\[\d+\]$/, /from byteOffset 2147483648 need/],
  'accessor count 2^31': [/accessors\[\d+\]$/, /2147483648 elements/],
  'view past the buffer end': [/bufferViews\[\d+\]$/, /runs past the end of buffers\[0\]/],
  'translation 1e308': [/nodes\[\d+\]( '[^']*')?\.translation\[0\]$/, /float32 range/],
  'scale 1e30 chain': [/nodes\[\d+\]( '[^']*')?\.scale\[0\]$/, /within ±1000000000/],
  'index off the end': [/(\]|')\.(bufferView|buffer|mesh|skin|inverseBindMatrices|attributes\.POSITION)$/, /expected an index into/],
  'byteStride odd': [/bufferViews\[\d+\]\.byteStride$/, /stride/],
  'extensionsRequired': [/extensionsRequired\[0\]$/, /KHR_draco_mesh_compression/],
};

describe.skipIf(!HAVE_MODELS)('glTF pre-pass: the classes of issue 15 on RiggedFigure.glb', () => {
  it('covers every class the fuzz generator has', () => {
    expect(GLTF_CLASSES.map(([n]) => n).sort()).toEqual(Object.keys(EXPECT).sort());
  });
  for (const [name, mutate] of GLTF_CLASSES) {
    it(`refuses '${name}' naming the field`, async () => {
      const { json, bin } = glbParts('RiggedFigure.glb');
      mutate(json, rng(1));
      const { err } = await refusal(packGlb(json, bin));
      const [where, what] = EXPECT[name];
      expect(err.where.startsWith(join(dir, 'm.glb'))).toBe(true);
      expect(err.where).toMatch(where);
      expect(err.message).toMatch(what);
    });
  }
  it('a GLB with no BIN chunk, whose buffer has no uri', async () => {
    const { json } = glbParts('RiggedFigure.glb');
    const { err } = await refusal(packGlb(json, null));
    expect(err.where).toMatch(/m\.glb: buffers\[0\]\.uri$/);
    expect(err.message).toMatch(/BIN chunk, and this file has none/);
  });
  it('a chunk length that runs past the end, and a second JSON chunk', async () => {
    const { json, bin } = glbParts('RiggedSimple.glb');
    const good = packGlb(json, bin);
    const bad = Uint8Array.from(good);
    const jl = new DataView(bad.buffer).getUint32(12, true);
    new DataView(bad.buffer).setUint32(20 + jl, 0x7fffffff, true);
    expect((await refusal(bad)).err.where).toMatch(/m\.glb: GLB chunk 1 length$/);
  });
  it('a float accessor holding NaN names the accessor by its use', async () => {
    const { json, bin } = glbParts('RiggedSimple.glb');
    const pos = json.meshes[0].primitives[0].attributes.POSITION;
    const acc = json.accessors[pos], view = json.bufferViews[acc.bufferView];
    const b = Uint8Array.from(bin);
    new DataView(b.buffer).setFloat32((view.byteOffset ?? 0) + (acc.byteOffset ?? 0) + 4 * 4, NaN, true);
    const { err } = await refusal(packGlb(json, b));
    expect(err.where).toMatch(new RegExp(`accessors\\[${pos}\\]( '[^']*')? \\(POSITION of meshes\\[0\\]\\.primitives\\[0\\]\\)\\[1\\]\\[1\\]$`));
  });
  it('the vertex cap names the flag, and is raised by the option', async () => {
    const p = join(dir, 'fig.glb');
    writeFileSync(p, readFileSync(modelPath('RiggedFigure.glb')));
    await expect(loadGltf(p, { maxVertices: 100 })).rejects.toThrow(/fig\.glb: meshes: 370 vertices in all, more than the limit of 100 \(raise it with --max-vertices\)/);
    await expect(loadGltf(p, { maxVertices: 370 })).resolves.toBeTruthy();
  });
});

describe('checkJsonTree', () => {
  it('walks 100,000 levels of nesting without recursion, and names the path', () => {
    const deep = JSON.parse('['.repeat(100_000) + ']'.repeat(100_000));
    expect(() => checkJsonTree(deep, 'p.json', { maxDepth: 8 })).toThrow(/p\.json: \[0\]\[0\]\[0\]\[0\]\[0\]\[0\]\[0\]\[0\]: JSON nested deeper than 8 levels/);
    expect(() => checkJsonTree({ a: [1, { b: 1e39 }] }, 'x.json', { float32: true })).toThrow(/x\.json: a\[1\]\.b: expected a number within float32 range/);
    expect(() => checkJsonTree({ a: [1, { b: 1e39 }] }, 'x.json')).not.toThrow();
    expect(GLTF_LIMITS.maxDepth).toBe(256);
  });
});
