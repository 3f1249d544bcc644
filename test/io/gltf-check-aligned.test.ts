// Review (s7-rev3) of checkGltf's float range check read through a Float32Array on aligned data (s7-inspect2):
// against the DataView path it replaced (the same bytes handed at an odd byteOffset take that path), on an
// interleaved view (byteStride 24: POSITION at 0, NORMAL at 12) whose last vertex's NORMAL ends at the buffer's
// last byte, a sparse accessor's values, and the first bad value's path and order (the spec: each float
// component of each element, element by element). Truth: the element and component where the value was planted.
import { describe, expect, it } from 'vitest';
import { checkGltf } from '../../src/io/gltf-check.ts';

const COUNT = 5;
function gltf(bad: { acc: 0 | 1; e: number; c: number; x: number }[]): { json: unknown; bin: Uint8Array } {
  const bin = new Uint8Array(24 * COUNT + 4 + 12); // view 0: interleaved; then the sparse index (u16 + pad) and one vec3 value
  const f = new DataView(bin.buffer);
  for (let v = 0; v < COUNT; v++) {
    for (let c = 0; c < 3; c++) f.setFloat32(24 * v + 4 * c, v + c / 10, true);
    f.setFloat32(24 * v + 12, 0, true); f.setFloat32(24 * v + 16, 1, true); f.setFloat32(24 * v + 20, 0, true);
  }
  f.setUint16(24 * COUNT, 2, true);
  for (let c = 0; c < 3; c++) f.setFloat32(24 * COUNT + 4 + 4 * c, 0.5, true);
  for (const b of bad) {
    if (b.acc === 0) f.setFloat32(24 * b.e + 4 * b.c, b.x, true);
    else f.setFloat32(24 * b.e + 12 + 4 * b.c, b.x, true);
  }
  const json = {
    asset: { version: '2.0' },
    buffers: [{ byteLength: bin.length }],
    bufferViews: [
      { buffer: 0, byteOffset: 0, byteLength: 24 * COUNT, byteStride: 24, target: 34962 },
      { buffer: 0, byteOffset: 24 * COUNT, byteLength: 2 },
      { buffer: 0, byteOffset: 24 * COUNT + 4, byteLength: 12 },
    ],
    accessors: [
      { bufferView: 0, byteOffset: 0, componentType: 5126, count: COUNT, type: 'VEC3', min: [0, 0.1, 0.2], max: [4, 4.1, 4.2] },
      { bufferView: 0, byteOffset: 12, componentType: 5126, count: COUNT, type: 'VEC3' },
      { componentType: 5126, count: COUNT, type: 'VEC3', sparse: { count: 1, indices: { bufferView: 1, componentType: 5123 }, values: { bufferView: 2 } } },
    ],
    meshes: [{ primitives: [{ attributes: { POSITION: 0, NORMAL: 1, COLOR_0: 2 } }] }],
    nodes: [{ mesh: 0 }],
    scenes: [{ nodes: [0] }],
    scene: 0,
  };
  return { json, bin };
}

/** The message checkGltf throws (null: none), with the BIN chunk at byteOffset 0 (aligned path) or 1 (DataView path). */
function message(json: unknown, bin: Uint8Array, odd: boolean): string | null {
  let b = bin;
  if (odd) { const big = new Uint8Array(bin.length + 1); big.set(bin, 1); b = big.subarray(1); }
  try { checkGltf(json, 'x.glb', { glbBin: b, resources: {}, fileBytes: bin.length + 100 }); return null; } catch (e) { return (e as Error).message; }
}

describe('checkGltf float check, aligned and not (review)', () => {
  it('a clean interleaved file passes both paths', () => {
    const { json, bin } = gltf([]);
    expect(message(json, bin, false)).toBeNull();
    expect(message(json, bin, true)).toBeNull();
  });
  const cases = [
    { name: 'NaN in the last NORMAL, at the buffer view\'s last byte', bad: [{ acc: 1 as const, e: COUNT - 1, c: 2, x: NaN }], want: /accessors\[1\][^)]*\)\[4\]\[2\].*finite/ },
    { name: 'a huge POSITION in the middle, the earliest of two', bad: [{ acc: 0 as const, e: 3, c: 1, x: 2e9 }, { acc: 0 as const, e: 4, c: 0, x: Infinity }], want: /accessors\[0\][^)]*\)\[3\]\[1\].*within/ },
    { name: 'Infinity in POSITION element 0 component 0', bad: [{ acc: 0 as const, e: 0, c: 0, x: -Infinity }], want: /accessors\[0\][^)]*\)\[0\]\[0\].*finite/ },
  ];
  for (const c of cases) {
    it(c.name + ': the same message on both paths, naming element and component', () => {
      const { json, bin } = gltf(c.bad);
      const a = message(json, bin, false), d = message(json, bin, true);
      expect(a).toMatch(c.want);
      expect(a).toBe(d);
    });
  }
  it('the interleaved view alone, ending at the buffer\'s last byte: a NaN in its last float found on both paths', () => {
    const { json, bin } = gltf([{ acc: 1, e: COUNT - 1, c: 2, x: NaN }]);
    const j = json as { buffers: { byteLength: number }[]; bufferViews: unknown[]; accessors: unknown[]; meshes: { primitives: { attributes: Record<string, number> }[] }[] };
    j.buffers[0].byteLength = 24 * COUNT; j.bufferViews.length = 1; j.accessors.length = 2;
    delete j.meshes[0].primitives[0].attributes.COLOR_0;
    const b = bin.slice(0, 24 * COUNT);
    const a = message(json, b, false);
    expect(a).toMatch(/accessors\[1\][^)]*\)\[4\]\[2\].*finite/);
    expect(message(json, b, true)).toBe(a);
  });
  it('a sparse accessor\'s bad value: named by its index in the accessor', () => {
    const { json, bin } = gltf([]);
    new DataView(bin.buffer).setFloat32(24 * COUNT + 4 + 4, NaN, true);
    const a = message(json, bin, false);
    expect(a).toMatch(/accessors\[2\][^)]*\)\[2\]\[1\].*finite/);
    expect(message(json, bin, true)).toBe(a);
  });
});
