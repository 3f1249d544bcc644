// VRMC_springBone colliders read from a glTF (issue 10): a file that carries
// them gets them as the model's colliders (bone space, as the VRM spec puts
// them in the node's local space), 'auto' uses them instead of fitting, and a
// malformed one is an error naming the field path.
import { describe, expect, it, beforeAll, afterAll } from 'vitest';
import { mkdtempSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { BUILTIN_RIG, createBuiltinCharacter } from '../../src/core/builtin/index.ts';
import { Character } from '../../src/core/character/index.ts';
import { bakeToGLB } from '../../src/bake/bake.ts';
import { loadGltf } from '../../src/io/gltf.ts';

let dir: string, glb: Uint8Array;
beforeAll(async () => {
  dir = mkdtempSync(join(tmpdir(), 'effd-vrm-'));
  glb = await bakeToGLB({ model: createBuiltinCharacter(), rig: BUILTIN_RIG }, { target: [0.5, 1, 0.3], limb: null, hold: 0, duration: 0, fps: 10 });
});
afterAll(() => rmSync(dir, { recursive: true, force: true }));

/** A copy of the GLB with its JSON edited (chunks re-packed, 4-byte aligned). */
function editGlb(bytes: Uint8Array, edit: (json: Record<string, any>) => void): Uint8Array {
  const dv = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  const jsonLen = dv.getUint32(12, true);
  const json = JSON.parse(new TextDecoder().decode(bytes.subarray(20, 20 + jsonLen)));
  const rest = bytes.subarray(20 + jsonLen);
  edit(json);
  let text = new TextEncoder().encode(JSON.stringify(json));
  const pad = (4 - (text.length % 4)) % 4;
  if (pad) { const t = new Uint8Array(text.length + pad).fill(0x20); t.set(text); text = t; }
  const out = new Uint8Array(12 + 8 + text.length + rest.length);
  const o = new DataView(out.buffer);
  o.setUint32(0, 0x46546c67, true); o.setUint32(4, 2, true); o.setUint32(8, out.length, true);
  o.setUint32(12, text.length, true); o.setUint32(16, 0x4e4f534a, true);
  out.set(text, 20); out.set(rest, 20 + text.length);
  return out;
}

function nodeIndex(json: Record<string, any>, name: string): number {
  return json.nodes.findIndex((n: { name?: string }) => n.name === name);
}

describe('VRMC_springBone colliders', () => {
  it('are read into model.colliders and used by colliders: auto', async () => {
    const file = join(dir, 'vrm.glb');
    writeFileSync(file, editGlb(glb, (j) => {
      j.extensionsUsed = [...(j.extensionsUsed ?? []), 'VRMC_springBone'];
      j.extensions = { ...(j.extensions ?? {}), VRMC_springBone: { specVersion: '1.0', colliders: [
        { node: nodeIndex(j, 'chest'), shape: { capsule: { offset: [0, 0, 0], radius: 0.11, tail: [0, 0.2, 0] } } },
        { node: nodeIndex(j, 'head'), shape: { sphere: { offset: [0, 0.1, 0], radius: 0.1 } } },
      ] } };
    }));
    const { model } = await loadGltf(file);
    expect(model.colliders).toEqual([
      { bone: 'chest', offset: [0, 0, 0], radius: 0.11, source: 'vrm', tail: [0, 0.2, 0] },
      { bone: 'head', offset: [0, 0.1, 0], radius: 0.1, source: 'vrm' },
    ]);
    const ch = new Character(model, BUILTIN_RIG, { colliders: 'auto' });
    expect(ch.collision!.colliders.descs.map((d) => d.source)).toEqual(['vrm', 'vrm']);
    // the sphere's world centre is the head bone's matrix times the offset
    const w = ch.skeleton.world, b = ch.skeleton.boneIndex('head') * 16;
    expect(ch.collision!.colliders.world[6 + 1]).toBeCloseTo(w[b + 5] * 0.1 + w[b + 13], 9);
  });

  it('a malformed collider is an error naming the field', async () => {
    const cases: [(j: Record<string, any>) => unknown, RegExp][] = [
      [(j) => [{ node: 9999, shape: { sphere: { radius: 0.1 } } }], /colliders\[0\]\.node/],
      [(j) => [{ node: nodeIndex(j, 'chest'), shape: { sphere: { radius: -1 } } }], /colliders\[0\]\.shape\.sphere\.radius/],
      [(j) => [{ node: nodeIndex(j, 'chest'), shape: { capsule: { radius: 0.1, tail: [0, 'x', 0] } } }], /colliders\[0\]\.shape\.capsule\.tail/],
      [(j) => [{ node: nodeIndex(j, 'chest'), shape: {} }], /colliders\[0\]\.shape/],
    ];
    for (const [make, re] of cases) {
      const file = join(dir, 'bad.glb');
      writeFileSync(file, editGlb(glb, (j) => { j.extensions = { VRMC_springBone: { colliders: make(j) } }; }));
      await expect(loadGltf(file)).rejects.toThrow(re);
    }
  });
});
