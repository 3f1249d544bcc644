// cli/formats: point set readers/writers and the atomic file writer.
import { existsSync, mkdtempSync, readFileSync, readdirSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { afterAll, describe, expect, it } from 'vitest';
import { writeFileAtomic } from '../../cli/formats/atomic.ts';
import { formatNumber, formatOf, parsePointSet } from '../../cli/formats/pointset.ts';
import { ElasticFFDError } from '../../src/core/errors.ts';

const dir = mkdtempSync(join(tmpdir(), 'elastic-ffd-formats-'));
afterAll(() => rmSync(dir, { recursive: true, force: true }));

function errorOf(f: () => unknown): ElasticFFDError {
  try { f(); } catch (e) { if (e instanceof ElasticFFDError) return e; throw e; }
  throw new Error('expected an ElasticFFDError');
}

describe('formatOf', () => {
  it('knows .json, .obj and .ply in any case and refuses the rest', () => {
    expect(formatOf('a/b.JSON')).toBe('json');
    expect(formatOf('x.Obj')).toBe('obj');
    expect(formatOf('mesh.ply')).toBe('ply');
    expect(errorOf(() => formatOf('mesh.stl')).message).toMatch(/unknown point set format '\.stl'/);
    expect(errorOf(() => formatOf('noext')).message).toMatch(/no extension/);
  });
});

describe('OBJ', () => {
  it('reads v lines only (with w or colours), writes back with CRLF and spacing kept', () => {
    const text = '# c\r\nv 1 2 3\r\nvt 0.5 0.5\r\n  v\t4.5   5e-1 -6 1.0\r\nvn 0 1 0\r\nv 7 8 9 0.1 0.2 0.3\r\nf 1 2 3\r\n';
    const set = parsePointSet(text, 'obj', 'm.obj');
    expect(Array.from(set.positions)).toEqual([1, 2, 3, 4.5, 0.5, -6, 7, 8, 9]);
    expect(set.normals).toBeNull();
    expect(set.write(set.positions)).toBe(text);
    const moved = set.positions.slice();
    moved[4] = 0.25; moved[8] = -1e-7;
    expect(set.write(moved)).toBe('# c\r\nv 1 2 3\r\nvt 0.5 0.5\r\n  v\t4.5   0.25 -6 1.0\r\nvn 0 1 0\r\nv 7 8 -1e-7 0.1 0.2 0.3\r\nf 1 2 3\r\n');
  });

  it('names the line of a bad vertex', () => {
    expect(errorOf(() => parsePointSet('v 1 2 3\n\nv 1 2 x\n', 'obj', 'm.obj')).where).toBe('m.obj:3');
    expect(errorOf(() => parsePointSet('v 1 2 3\nv 0x10 2 3\n', 'obj', 'm.obj')).message).toMatch(/got '0x10'/);
    expect(errorOf(() => parsePointSet('v\n', 'obj', 'm.obj')).where).toBe('m.obj:1');
  });

  it('an empty file is an empty point set', () => {
    const set = parsePointSet('', 'obj', 'e.obj');
    expect(set.positions.length).toBe(0);
    expect(set.write(set.positions)).toBe('');
  });
});

describe('PLY', () => {
  const header = (extra = '') => `ply\nformat ascii 1.0\nelement face 1\nproperty list uchar int vertex_indices\nelement vertex 2\nproperty list uchar float tags\nproperty double x\nproperty double y\nproperty double z\n${extra}end_header\n`;

  it('finds x, y, z after list properties and in a vertex element that is not first', () => {
    const text = header() + '3 0 1 1\n2 0.5 0.5 1 2 3\n0 4 5 6\n';
    const set = parsePointSet(text, 'ply', 'p.ply');
    expect(Array.from(set.positions)).toEqual([1, 2, 3, 4, 5, 6]);
    expect(set.normals).toBeNull();
    expect(set.write(Float64Array.from([1, 2, 3.5, 4, 5, 6]))).toBe(header() + '3 0 1 1\n2 0.5 0.5 1 2 3.5\n0 4 5 6\n');
  });

  it('reads and writes normals when nx, ny, nz are all there', () => {
    const text = 'ply\nformat ascii 1.0\nelement vertex 1\nproperty float nx\nproperty float x\nproperty float ny\nproperty float y\nproperty float nz\nproperty float z\nend_header\n0 1 0 2 1 3\n';
    const set = parsePointSet(text, 'ply', 'n.ply');
    expect(Array.from(set.positions)).toEqual([1, 2, 3]);
    expect(Array.from(set.normals!)).toEqual([0, 0, 1]);
    expect(set.write(Float64Array.from([1, 2, 4]), Float64Array.from([0, 0.6, 0.8]))).toBe(text.replace('0 1 0 2 1 3', '0 1 0.6 2 0.8 4'));
  });

  it('refuses integer coordinates, missing z, binary files and stray data, naming the line', () => {
    const int = 'ply\nformat ascii 1.0\nelement vertex 1\nproperty int x\nproperty int y\nproperty int z\nend_header\n1 2 3\n';
    expect(errorOf(() => parsePointSet(int, 'ply', 'i.ply')).message).toMatch(/'x' is 'int'; deforming needs float or double/);
    const noz = 'ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n1 2\n';
    expect(errorOf(() => parsePointSet(noz, 'ply', 'z.ply')).message).toMatch(/needs properties x, y and z/);
    expect(errorOf(() => parsePointSet('ply\nformat binary_big_endian 1.0\nend_header\n', 'ply', 'b.ply')).where).toBe('b.ply:2');
    const extra = 'ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n1 2 3\n4 5 6\n';
    expect(errorOf(() => parsePointSet(extra, 'ply', 'x.ply')).where).toBe('x.ply:9');
    expect(errorOf(() => parsePointSet('solid stl\n', 'ply', 's.ply')).message).toMatch(/starting with 'ply'/);
    expect(errorOf(() => parsePointSet('ply\nformat ascii 1.0\nelement vertex 1\n', 'ply', 'h.ply')).message).toMatch(/no 'end_header'/);
    const nan = 'ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n1 inf 3\n';
    expect(errorOf(() => parsePointSet(nan, 'ply', 'f.ply')).message).toMatch(/vertex 0 property 'y', got 'inf'/);
  });
});

describe('JSON points', () => {
  it('reads [[x, y, z], ...] and writes one point per line', () => {
    const set = parsePointSet('[[1, 2, 3], [-0.5, 1e-3, 0]]', 'json', 'p.json');
    expect(Array.from(set.positions)).toEqual([1, 2, 3, -0.5, 0.001, 0]);
    expect(set.write(set.positions)).toBe('[\n  [1, 2, 3],\n  [-0.5, 0.001, 0]\n]\n');
    expect(JSON.parse(set.write(Float64Array.from([0.1 + 0.2, 2, 3, 4, 5, 6])))[0][0]).toBe(0.1 + 0.2);
    expect(parsePointSet('[]', 'json', 'e.json').write(new Float64Array(0))).toBe('[]\n');
  });

  it('names the index at fault', () => {
    expect(errorOf(() => parsePointSet('{"points": []}', 'json', 'o.json')).message).toMatch(/expected a JSON array/);
    expect(errorOf(() => parsePointSet('[[1,2,3],[1,2,null]]', 'json', 'n.json')).where).toBe('n.json: [1][2]');
  });

  it('formatNumber round-trips every double, including -0', () => {
    for (const x of [0.1 + 0.2, -0, 1e-300, 123456789.123456789, Math.PI]) expect(Object.is(Number(formatNumber(x)), x)).toBe(true);
  });
});

describe('writeFileAtomic', () => {
  it('writes the whole file and leaves no temporary file', async () => {
    const p = join(dir, 'a.txt');
    await writeFileAtomic(p, 'hello');
    await writeFileAtomic(p, 'hello again');
    expect(readFileSync(p, 'utf8')).toBe('hello again');
    expect(readdirSync(dir)).toEqual(['a.txt']);
  });

  it('rejects, creating nothing, when the folder does not exist', async () => {
    const p = join(dir, 'missing', 'b.txt');
    // the message names the path the user gave, not the hidden temporary file
    await expect(writeFileAtomic(p, 'x')).rejects.toThrow(`${p}: cannot write: the folder '${join(dir, 'missing')}' does not exist`);
    expect(existsSync(join(dir, 'missing'))).toBe(false);
  });
});
