// Rig and vertex-list files on disk: the vertex lists a rig names are read
// (relative to the rig file, never outside its folder) and inlined; errors
// name the file.
import { describe, expect, it, beforeAll, afterAll } from 'vitest';
import { mkdirSync, mkdtempSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { ElasticFFDError } from '../../src/core/errors.ts';
import { readRigFile, readVertexListFile } from '../../src/io/rig-io.ts';

const skeleton = { names: ['hips', 'upperarm.L', 'forearm.L', 'hand.L'], parents: Int32Array.from([-1, 0, 1, 2]) };
let base: string, dir: string;
beforeAll(() => {
  base = mkdtempSync(join(tmpdir(), 'effd-rig-'));
  dir = join(base, 'rigs');
  mkdirSync(join(dir, 'lists'), { recursive: true });
  writeFileSync(join(dir, 'lists', 'forearm.json'), JSON.stringify({ bone: 'forearm.L', vertices: [3, 1, 2] }));
  writeFileSync(join(dir, 'lists', 'hand.json'), JSON.stringify({ bone: 'hand.L', vertices: [0] }));
  writeFileSync(join(base, 'outside.json'), JSON.stringify({ bone: 'forearm.L', vertices: [1] }));
});
afterAll(() => { rmSync(base, { recursive: true, force: true }); });

function rig(file: string) {
  return { limbs: [{ name: 'arm.L', chain: ['upperarm.L', 'forearm.L', 'hand.L'] }], lattices: [{ bone: 'forearm.L', selection: { mode: 'list', file } }] };
}

async function rejects(p: Promise<unknown>, where: RegExp, message: RegExp): Promise<void> {
  const e = await p.then(() => null, (err) => err);
  expect(e).toBeInstanceOf(ElasticFFDError);
  expect((e as ElasticFFDError).where).toMatch(where);
  expect((e as ElasticFFDError).message).toMatch(message);
}

describe('readRigFile', () => {
  it('inlines a vertex-list file given relative to the rig file', async () => {
    const p = join(dir, 'rig.json');
    writeFileSync(p, JSON.stringify(rig('lists/forearm.json')));
    const r = await readRigFile(p, skeleton, 10);
    expect(r.lattices[0].selection).toEqual({ mode: 'list', file: 'lists/forearm.json', vertices: [3, 1, 2] });
  });

  it("refuses a list outside the rig file's folder, a list for another bone, and a list index out of range", async () => {
    const p = join(dir, 'rig.json');
    writeFileSync(p, JSON.stringify(rig('../outside.json')));
    await rejects(readRigFile(p, skeleton, 10), /rig\.json: lattices\[0\]\.selection\.file$/, /outside the file's folder/);
    writeFileSync(p, JSON.stringify(rig('lists/hand.json')));
    await rejects(readRigFile(p, skeleton, 10), /lattices\[0\]\.selection\.file$/, /is for bone 'hand\.L', but the lattice is on 'forearm\.L'/);
    writeFileSync(p, JSON.stringify(rig('lists/forearm.json')));
    await rejects(readRigFile(p, skeleton, 3), /forearm\.json: vertices\[0\]$/, /out of range/);
  });

  it('names the file when it is missing or not JSON', async () => {
    await rejects(readRigFile(join(dir, 'none.json'), skeleton, 10), /none\.json$/, /cannot read the rig file/);
    writeFileSync(join(dir, 'bad.json'), '{"limbs": [');
    await rejects(readRigFile(join(dir, 'bad.json'), skeleton, 10), /bad\.json$/, /not valid JSON/);
    await rejects(readVertexListFile(join(dir, 'nolist.json'), skeleton.names, 10), /nolist\.json$/, /cannot read the vertex-list file/);
  });

  it("a list the rig names that cannot be read: the rig file's field is named, with the list's path and why (found by the fuzzer: the message named only the list's path)", async () => {
    const p = join(dir, 'rig.json');
    writeFileSync(p, JSON.stringify(rig('lists/none.json')));
    await rejects(readRigFile(p, skeleton, 10), /rig\.json: lattices\[0\]\.selection\.file$/, /cannot read the vertex-list file 'lists\/none\.json' \(.*lists\/none\.json\): no such file or folder/);
    writeFileSync(p, JSON.stringify(rig('lists')));
    await rejects(readRigFile(p, skeleton, 10), /rig\.json: lattices\[0\]\.selection\.file$/, /cannot read the vertex-list file 'lists' \(.*\): it is a folder, not a file/);
  });
});
