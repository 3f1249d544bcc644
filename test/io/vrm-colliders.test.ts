// VRMC_springBone colliders read from a glTF (issue 10): a file that carries
// them gets them as the model's colliders (bone space, as the VRM spec puts
// them in the node's local space), 'auto' uses them instead of fitting, and a
// malformed one is an error naming the field path.
import { describe, expect, it, beforeAll, afterAll } from 'vitest';
import { mkdtempSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { readFileSync } from 'node:fs';
import { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';
import { modelFromThree } from '../../src/three/model-from-three.ts';
import { ElasticFFDError } from '../../src/core/errors.ts';
import { HAVE_MODELS, glbWithoutTextures, modelPath } from './models.ts';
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

// The three.js route (GLTFLoader, as the app loads a dropped file) and the Node
// route read the extension with one parser (src/core/scene/vrm-colliders.ts):
// the same colliders on the same bones with the same numbers. The truth for
// "which bone" is the spec (the collider's node index) and three.js's own
// association of that node with its Object3D; RobotExpressive's names are the
// hard case (dots that three.js removes, 'Torso' and 'Head' also naming mesh
// nodes, so names alone cannot say which node is meant).
describe.skipIf(!HAVE_MODELS)('VRMC_springBone colliders: the three.js route gives what the Node route gives', () => {
  const COLLIDERS = [
    { node: 10, shape: { capsule: { offset: [0, 0.05, 0], radius: 0.3, tail: [0, 0.6, 0.01] } } }, // 'Torso' (joint; node 7 'Torso' is a mesh)
    { node: 12, shape: { sphere: { offset: [0, 0.5, 0.125], radius: 0.45 } } }, // 'Head' (joint; node 13 'Head' is a mesh)
    { node: 17, shape: { capsule: { radius: 0.1 } } }, // 'UpperArm.L': offset and tail default to [0, 0, 0]
    { node: 13, shape: { sphere: { radius: 0.2 } } }, // the mesh node 'Head': not a joint, skipped by both
    { node: 9, shape: { sphere: { offset: [1e-7, -0.25, 3.0000000001], radius: 0.21 } } }, // 'Abdomen'
  ];
  let bytes: Uint8Array;
  beforeAll(() => {
    bytes = editGlb(new Uint8Array(glbWithoutTextures(readFileSync(modelPath('RobotExpressive.glb')))), (j) => {
      j.extensionsUsed = [...(j.extensionsUsed ?? []), 'VRMC_springBone'];
      j.extensions = { VRMC_springBone: { specVersion: '1.0', colliders: COLLIDERS } };
    });
  });

  async function bothRoutes(data: Uint8Array, name: string) {
    const file = join(dir, name);
    writeFileSync(file, data);
    const gltf = await new GLTFLoader().parseAsync(data.slice().buffer, '');
    const three = modelFromThree(gltf.scene, name, { associations: gltf.parser.associations as never, file, json: gltf.parser.json });
    return { node: await loadGltf(file), three, gltf };
  }

  it('same bones (by node index), same shapes, same numbers', async () => {
    const { node, three, gltf } = await bothRoutes(bytes, 'robot-vrm.glb');
    const a = node.model.colliders!, b = three.model.colliders!;
    // Node route: the bone of each collider is the joint named as its node in the file
    const json = gltf.parser.json as { nodes: { name: string }[] };
    const kept = COLLIDERS.filter((c) => c.node !== 13);
    expect(a.map((c) => c.bone)).toEqual(kept.map((c) => json.nodes[c.node].name));
    expect(a.map((c) => c.bone)).toEqual(['Torso', 'Head', 'UpperArm.L', 'Abdomen']);
    // three.js route: the bone whose Object3D three.js associates with that glTF node
    const assoc = gltf.parser.associations as Map<unknown, { nodes?: number }>;
    b.forEach((c, i) => {
      const bone = three.model.skeleton.names.indexOf(c.bone);
      expect(assoc.get(three.bones[bone])?.nodes).toBe(kept[i].node);
      expect(bone).toBe(node.model.skeleton.names.indexOf(a[i].bone)); // same bone index on both routes
    });
    expect(b.map((c) => c.bone)).not.toEqual(a.map((c) => c.bone)); // three.js's spelling differs ('UpperArmL'), the bones do not
    // the numbers: exactly the file's (the schema's defaults where absent)
    const strip = (c: (typeof a)[number]) => ({ offset: c.offset, radius: c.radius, tail: c.tail, source: c.source });
    expect(b.map(strip)).toEqual(a.map(strip));
    expect(a.map(strip)).toEqual([
      { offset: [0, 0.05, 0], radius: 0.3, tail: [0, 0.6, 0.01], source: 'vrm' },
      { offset: [0, 0.5, 0.125], radius: 0.45, tail: undefined, source: 'vrm' },
      { offset: [0, 0, 0], radius: 0.1, tail: [0, 0, 0], source: 'vrm' },
      { offset: [1e-7, -0.25, 3.0000000001], radius: 0.21, tail: undefined, source: 'vrm' },
    ]);
    // the skipped one is reported on both routes, in the same words
    const skip = (w: string[]) => w.filter((x) => x.includes('colliders[3]'));
    expect(skip(node.report.warnings)).toEqual([`${join(dir, 'robot-vrm.glb')}: extensions.VRMC_springBone.colliders[3]: node 13 'Head' is not a joint of the loaded model; collider skipped`]);
    expect(skip(three.report.warnings)).toEqual(skip(node.report.warnings));
  });

  it('the app loader (GLTFLoader -> modelFromThree) gives the character those colliders', async () => {
    const { characterFromFile } = await import('../../app/loader.ts');
    const loaded = await characterFromFile(bytes.slice().buffer, 'robot-vrm.glb');
    const { model } = await loadGltf(join(dir, 'robot-vrm.glb'));
    const names = loaded.character.model.skeleton.names;
    expect(loaded.character.model.colliders!.map((c) => [names.indexOf(c.bone), c.offset, c.radius, c.tail]))
      .toEqual(model.colliders!.map((c) => [model.skeleton.names.indexOf(c.bone), c.offset, c.radius, c.tail]));
  });

  it('bad collider data: the same error on both routes, naming the file and the field path', async () => {
    const cases: [unknown, string][] = [
      [[COLLIDERS[0], COLLIDERS[1], { node: 10, shape: { capsule: { radius: 'big' } } }], 'extensions.VRMC_springBone.colliders[2].shape.capsule.radius: expected a radius >= 0 (a finite number), got the string "big"'],
      [[{ node: 10, shape: { capsule: { radius: -0.1 } } }], 'extensions.VRMC_springBone.colliders[0].shape.capsule.radius: expected a radius >= 0 (a finite number), got number -0.1'],
      [[{ node: 10, shape: { sphere: { offset: [0, 1], radius: 0.1 } } }], 'extensions.VRMC_springBone.colliders[0].shape.sphere.offset: expected three finite numbers [x, y, z], got [0,1]'],
      [[{ node: 74, shape: { sphere: {} } }], 'extensions.VRMC_springBone.colliders[0].node: expected a node index 0..73, got number 74'],
      [[{ node: 10, shape: { sphere: {}, capsule: {} } }], "extensions.VRMC_springBone.colliders[0].shape: expected exactly one of 'sphere' or 'capsule'"],
      [[{ node: 10, shape: { sphere: 3 } }], 'extensions.VRMC_springBone.colliders[0].shape.sphere: expected an object, got number 3'],
      [[null], 'extensions.VRMC_springBone.colliders[0]: expected a collider object, got null'],
      [{ a: 1 }, 'extensions.VRMC_springBone.colliders: expected an array of colliders, got an object'],
    ];
    for (const [colliders, message] of cases) {
      const bad = editGlb(bytes, (j) => { j.extensions.VRMC_springBone.colliders = colliders; });
      const file = join(dir, 'bad-vrm.glb');
      writeFileSync(file, bad);
      await expect(loadGltf(file), message).rejects.toThrow(new ElasticFFDError(`${file}: ${message.split(': ')[0]}`, message.split(': ').slice(1).join(': ')));
      const gltf = await new GLTFLoader().parseAsync(bad.slice().buffer, '');
      expect(() => modelFromThree(gltf.scene, 'x', { associations: gltf.parser.associations as never, file, json: gltf.parser.json }), message).toThrow(`${file}: ${message}`);
      const { characterFromFile } = await import('../../app/loader.ts');
      await expect(characterFromFile(bad.slice().buffer, 'bad-vrm.glb'), message).rejects.toThrow(`bad-vrm.glb: ${message}`);
    }
  });
});
