// Bad input to the glTF loader, on files made in a temp dir: each must be an
// ElasticFFDError naming the file (and the accessor or field), thrown before
// any unsafe resource is read, and the loader writes nothing.
import { describe, expect, it, beforeAll, afterAll } from 'vitest';
import { mkdirSync, mkdtempSync, readdirSync, readFileSync, rmSync, symlinkSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { ElasticFFDError } from '../../src/core/errors.ts';
import { loadGltf, resourcePath } from '../../src/io/gltf.ts';
import { HAVE_MODELS, modelPath } from './models.ts';

let base: string; // holds secret.bin, outside the model folder
let dir: string; // the model folder
beforeAll(() => {
  base = mkdtempSync(join(tmpdir(), 'effd-bad-'));
  dir = join(base, 'models');
  mkdirSync(dir);
  writeFileSync(join(base, 'secret.bin'), new Uint8Array(64));
});
afterAll(() => { rmSync(base, { recursive: true, force: true }); });

/** A minimal valid skinned glTF (one triangle, one joint) whose single buffer is `uri`, plus a patch. */
function gltfJson(uri: string, patch: (j: Record<string, any>) => void = () => {}): string {
  const j: Record<string, any> = {
    asset: { version: '2.0' },
    scene: 0,
    scenes: [{ nodes: [0, 1] }],
    nodes: [{ name: 'joint' }, { name: 'mesh', mesh: 0, skin: 0 }],
    skins: [{ joints: [0] }],
    meshes: [{ primitives: [{ attributes: { POSITION: 0, JOINTS_0: 1, WEIGHTS_0: 2 } }] }],
    buffers: [{ uri, byteLength: 36 + 12 + 48 }],
    bufferViews: [{ buffer: 0, byteOffset: 0, byteLength: 36 }, { buffer: 0, byteOffset: 36, byteLength: 12 }, { buffer: 0, byteOffset: 48, byteLength: 48 }],
    accessors: [
      { bufferView: 0, componentType: 5126, count: 3, type: 'VEC3', min: [0, 0, 0], max: [1, 1, 0] },
      { bufferView: 1, componentType: 5121, count: 3, type: 'VEC4' },
      { bufferView: 2, componentType: 5126, count: 3, type: 'VEC4' },
    ],
  };
  patch(j);
  return JSON.stringify(j);
}

function triangleBuffer(positions = [0, 0, 0, 1, 0, 0, 0, 1, 0]): Uint8Array {
  const out = new Uint8Array(96);
  new Float32Array(out.buffer, 0, 9).set(positions);
  new Float32Array(out.buffer, 48, 12).set([1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0]);
  return out;
}

function dataUri(bytes: Uint8Array): string {
  return `data:application/octet-stream;base64,${Buffer.from(bytes).toString('base64')}`;
}

async function expectError(path: string, where: RegExp, message: RegExp): Promise<ElasticFFDError> {
  const before = readdirSync(dir).sort();
  let err: unknown;
  try { await loadGltf(path); } catch (e) { err = e; }
  expect(err).toBeInstanceOf(ElasticFFDError);
  const e = err as ElasticFFDError;
  expect(e.where).toMatch(where);
  expect(e.message).toMatch(message);
  expect(readdirSync(dir).sort()).toEqual(before); // nothing written
  return e;
}

describe('glTF loader errors', () => {
  it('accepts the minimal file itself (so that each error below comes from its one defect)', async () => {
    writeFileSync(join(dir, 'ok.bin'), triangleBuffer());
    writeFileSync(join(dir, 'ok.gltf'), gltfJson('ok.bin'));
    const { model } = await loadGltf(join(dir, 'ok.gltf'));
    expect(model.mesh.positions.length).toBe(9);
    expect(model.skeleton.names).toEqual(['joint']);
  });

  it('refuses a buffer URI that leaves the folder (../), before reading it', async () => {
    const p = join(dir, 'escape.gltf');
    writeFileSync(p, gltfJson('../secret.bin'));
    await expectError(p, /escape\.gltf: buffers\[0\]\.uri/, /refused URI '\.\.\/secret\.bin'.*outside the file's folder/);
  });

  it('refuses absolute paths, file: and other URI schemes, and percent-encoded escapes', async () => {
    const p = join(dir, 'abs.gltf');
    writeFileSync(p, gltfJson(join(base, 'secret.bin')));
    await expectError(p, /buffers\[0\]\.uri/, /absolute path/);
    writeFileSync(p, gltfJson(`file://${join(base, 'secret.bin')}`));
    await expectError(p, /buffers\[0\]\.uri/, /'file:' scheme is not allowed/);
    writeFileSync(p, gltfJson('https://example.com/x.bin'));
    await expectError(p, /buffers\[0\]\.uri/, /'https:' scheme/);
    writeFileSync(p, gltfJson('%2e%2e/secret.bin'));
    await expectError(p, /buffers\[0\]\.uri/, /outside the file's folder/);
  });

  it('refuses an image URI that leaves the folder, and a symbolic link that points outside', async () => {
    const p = join(dir, 'image.gltf');
    writeFileSync(p, gltfJson(dataUri(triangleBuffer()), (j) => { j.images = [{ uri: '../tex.png' }]; }));
    await expectError(p, /image\.gltf: images\[0\]\.uri/, /outside the file's folder/);
    symlinkSync(join(base, 'secret.bin'), join(dir, 'link.bin'));
    writeFileSync(p, gltfJson('link.bin'));
    await expectError(p, /buffers\[0\]\.uri/, /link that points outside/);
    rmSync(join(dir, 'link.bin'));
  });

  it('resourcePath: data: URIs need no file, relative paths stay in the folder', () => {
    expect(resourcePath('data:application/octet-stream;base64,AAAA', '/m', 'w')).toBeNull();
    expect(resourcePath('sub/a%20b.bin', '/m', 'w')).toBe('/m/sub/a b.bin');
    expect(() => resourcePath('sub/../../x.bin', '/m', 'w')).toThrow(/outside/);
    expect(() => resourcePath('/etc/passwd', '/m', 'w')).toThrow(/absolute/);
  });

  it.skipIf(!HAVE_MODELS)('reports a truncated .glb', async () => {
    const bytes = readFileSync(modelPath('RiggedSimple.glb'));
    const p = join(dir, 'cut.glb');
    writeFileSync(p, bytes.subarray(0, Math.floor(bytes.length / 2)));
    await expectError(p, /cut\.glb: GLB header length$/, /truncated GLB: the header says 15104 bytes, the file has 7552/);
    writeFileSync(p, bytes.subarray(0, 16));
    await expectError(p, /cut\.glb$/, /truncated GLB/);
  });

  it('reports a JSON that is not glTF, and bytes that are neither GLB nor JSON', async () => {
    const p = join(dir, 'notgltf.gltf');
    writeFileSync(p, JSON.stringify({ hello: 'world' }));
    await expectError(p, /notgltf\.gltf$/, /not a glTF file: no 'asset' object/);
    writeFileSync(p, JSON.stringify({ asset: { version: '1.0' } }));
    await expectError(p, /notgltf\.gltf: asset\.version/, /expected glTF "2\.x", got "1\.0"/);
    writeFileSync(p, '[1, 2, 3]');
    await expectError(p, /notgltf\.gltf$/, /not an object/);
    writeFileSync(p, new Uint8Array([0x89, 0x50, 0x4e, 0x47, 1, 2, 3]));
    await expectError(p, /notgltf\.gltf$/, /neither a GLB .* nor JSON/);
  });

  it('reports a glTF with no skin', async () => {
    const p = join(dir, 'noskin.gltf');
    writeFileSync(p, gltfJson(dataUri(triangleBuffer()), (j) => { delete j.skins; delete j.nodes[1].skin; }));
    await expectError(p, /noskin\.gltf$/, /no skinned mesh/);
  });

  it('reports non-finite values, naming the accessor and the element', async () => {
    const p = join(dir, 'nan.gltf');
    writeFileSync(p, gltfJson(dataUri(triangleBuffer([0, 0, 0, 1, NaN, 0, 0, 1, 0]))));
    await expectError(p, /nan\.gltf: accessors\[0\] \(POSITION of meshes\[0\]\.primitives\[0\]\)\[1\]\[1\]/, /expected a finite number, got NaN/);
    writeFileSync(p, gltfJson(dataUri(triangleBuffer()), (j) => { j.nodes[0].translation = [0, 1e400, 0]; }));
    await expectError(p, /nan\.gltf: nodes\[0\] 'joint'\.translation\[1\]/, /finite/);
  });

  it('reports a missing buffer file and a joint index outside the skin', async () => {
    const p = join(dir, 'missing.gltf');
    writeFileSync(p, gltfJson('nothere.bin'));
    await expectError(p, /missing\.gltf: buffers\[0\]\.uri/, /cannot read buffer 'nothere\.bin'/);
    const buf = triangleBuffer();
    buf[36 + 4] = 7; // vertex 1, slot 0 -> joint 7 of a 1-joint skin, with weight 1
    writeFileSync(p, gltfJson(dataUri(buf)));
    await expectError(p, /missing\.gltf: meshes\[0\]\.primitives\[0\]\.JOINTS\[1\]\[0\]/, /joint 7 is not in the skin/);
  });

  it('reports a file that does not exist', async () => {
    await expectError(join(dir, 'nope.glb'), /nope\.glb$/, /cannot read the file/);
  });
});
