// The `deform` command end to end: main() in-process for most cases, the
// real bin/elastic-ffd.mjs once for success and once for failure. Results
// are checked against the textbook Bézier sum (test/core/bezier/textbook.ts).
import { execFile } from 'node:child_process';
import { existsSync, mkdtempSync, readFileSync, readdirSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { extname, join } from 'node:path';
import { promisify } from 'node:util';
import { afterAll, describe, expect, it, vi } from 'vitest';
import { main } from '../../cli/main.ts';
import { normalTransform, randomAxes, restGrid, rng, textbookInside, textbookJacobianFD, textbookPoint, type TextbookLattice } from '../core/bezier/textbook.ts';

const root = join(import.meta.dirname, '..', '..');
const dir = mkdtempSync(join(tmpdir(), 'elastic-ffd-deform-'));
afterAll(() => rmSync(dir, { recursive: true, force: true }));

let seq = 0;
function file(name: string, text: string): string {
  const p = join(dir, `${seq++}-${name}`);
  writeFileSync(p, text);
  return p;
}

/** Runs main() with console output captured. */
async function cli(...args: string[]): Promise<{ code: number; out: string; err: string }> {
  const out: string[] = [], err: string[] = [];
  const log = vi.spyOn(console, 'log').mockImplementation((...a) => { out.push(a.join(' ')); });
  const error = vi.spyOn(console, 'error').mockImplementation((...a) => { err.push(a.join(' ')); });
  try {
    const code = await main(['deform', ...args]);
    return { code, out: out.join('\n'), err: err.join('\n') };
  } finally {
    log.mockRestore();
    error.mockRestore();
  }
}

/** A tricubic-by-quadratic lattice over a rotated box, control points perturbed (seeded). */
const r = rng(42);
const AXES = randomAxes(r);
const LAT: TextbookLattice = { degree: [3, 2, 2], origin: [0.1, -0.2, 0.3], axes: AXES, size: [2, 1, 1.5], controlPoints: [] };
LAT.controlPoints = restGrid(LAT).map((x) => x + (r() - 0.5) * 0.3);
const triples = (flat: ArrayLike<number>) => Array.from({ length: flat.length / 3 }, (_, q) => [flat[q * 3], flat[q * 3 + 1], flat[q * 3 + 2]]);
const latticeJson = JSON.stringify({ degree: LAT.degree, origin: LAT.origin, size: LAT.size, axes: triples(AXES), controlPoints: triples(LAT.controlPoints) });
const restJson = JSON.stringify({ degree: LAT.degree, origin: LAT.origin, size: LAT.size, axes: triples(AXES) });

/** Points: mostly inside the box, some outside; rounded to 6 decimals like a real file. */
function samplePoints(n: number, seed: number): number[][] {
  const q = rng(seed);
  return Array.from({ length: n }, () => {
    const f = [0, 1, 2].map((a) => (-0.15 + 1.3 * q()) * LAT.size[a]);
    return [0, 1, 2].map((a) => +(LAT.origin[a] + f[0] * AXES[a] + f[1] * AXES[3 + a] + f[2] * AXES[6 + a]).toFixed(6));
  });
}
const PTS = samplePoints(40, 1);
const INSIDE = PTS.filter((p) => textbookInside(LAT, p)).length;

function maxDiff(a: number[][], b: number[][]): number {
  let d = 0;
  a.forEach((p, q) => p.forEach((x, k) => { d = Math.max(d, Math.abs(x - b[q][k])); }));
  return d;
}

function objText(): string {
  const lines = ['# test mesh', 'o thing', 'mtllib none.mtl'];
  PTS.forEach((p, q) => lines.push(q % 5 === 0 ? `v ${p.join(' ')} 0.1 0.2 0.3` : `v  ${p.join('  ')}`));
  lines.push('vt 0.5 0.5', 'vn 0 0 1', 'usemtl skin', 's 1');
  for (let q = 0; q + 2 < PTS.length; q += 3) lines.push(`f ${q + 1}/1/1 ${q + 2}/1/1 ${q + 3}/1/1`);
  return lines.join('\n') + '\n';
}

const NORMALS = PTS.map((_, q) => [[1, 0, 0], [0, 1, 0], [0, 0, -1]][q % 3]);
function plyText(): string {
  const head = ['ply', 'format ascii 1.0', 'comment made by a test', `element vertex ${PTS.length}`,
    'property float x', 'property float y', 'property float z', 'property float nx', 'property float ny', 'property float nz',
    'property uchar red', 'property float s', 'element face 2', 'property list uchar int vertex_indices', 'end_header'];
  const body = PTS.map((p, q) => `${p.join(' ')} ${NORMALS[q].join(' ')} ${q % 256} 0.${q}`);
  return [...head, ...body, '3 0 1 2', '4 3 4 5 6'].join('\n') + '\n';
}

function objPositions(text: string): number[][] {
  return text.split('\n').filter((l) => /^v\s/.test(l)).map((l) => l.trim().split(/\s+/).slice(1, 4).map(Number));
}

function plyRows(text: string): string[][] {
  const lines = text.split('\n');
  const end = lines.indexOf('end_header');
  return lines.slice(end + 1, end + 1 + PTS.length).map((l) => l.split(' '));
}

describe('elastic-ffd deform: formats round-trip', () => {
  const lattice = file('lattice.json', latticeJson);
  const want = PTS.map((p) => textbookPoint(LAT, p));

  for (const precision of ['f64', 'f32']) {
    const tol = precision === 'f64' ? 1e-12 : 1e-5 * 2;
    it(`JSON point set (${precision})`, async () => {
      const out = join(dir, `out-${precision}.json`);
      const res = await cli('--lattice', lattice, '--in', file('pts.json', JSON.stringify(PTS)), '--out', out, '--precision', precision);
      expect(res.code).toBe(0);
      expect(res.out).toMatch(new RegExp(`deformed 40 points \\(${INSIDE} inside the lattice\\)`));
      expect(res.out).toMatch(/ ms /);
      const got = JSON.parse(readFileSync(out, 'utf8'));
      expect(maxDiff(got, want)).toBeLessThan(tol);
    });

    it(`OBJ keeps every non-vertex line and the extra vertex values (${precision})`, async () => {
      const src = objText();
      const out = join(dir, `out-${precision}.obj`);
      const res = await cli('--lattice', lattice, '--in', file('mesh.obj', src), '--out', out, '--precision', precision);
      expect(res.code).toBe(0);
      const text = readFileSync(out, 'utf8');
      expect(maxDiff(objPositions(text), want)).toBeLessThan(tol);
      const a = src.split('\n'), b = text.split('\n');
      expect(b.length).toBe(a.length);
      let outsideSame = 0;
      a.forEach((line, i) => {
        if (!/^v\s/.test(line)) { expect(b[i]).toBe(line); return; }
        const ta = line.trim().split(/\s+/), tb = b[i].trim().split(/\s+/);
        expect(tb.slice(4)).toEqual(ta.slice(4)); // w / colour values kept
        const q = objPositions(a.slice(0, i + 1).join('\n')).length - 1;
        if (!textbookInside(LAT, PTS[q])) { expect(b[i]).toBe(line); outsideSame++; }
      });
      expect(outsideSame).toBe(PTS.length - INSIDE);
    });

    it(`PLY keeps the header and other properties and transforms normals (${precision})`, async () => {
      const src = plyText();
      const out = join(dir, `out-${precision}.ply`);
      const res = await cli('--lattice', lattice, '--in', file('mesh.ply', src), '--out', out, '--precision', precision);
      expect(res.code).toBe(0);
      expect(res.out).toMatch(/normals transformed/);
      const text = readFileSync(out, 'utf8');
      const head = src.slice(0, src.indexOf('end_header'));
      expect(text.startsWith(head)).toBe(true);
      expect(text.trimEnd().split('\n').slice(-2)).toEqual(['3 0 1 2', '4 3 4 5 6']);
      const rows = plyRows(text), srcRows = plyRows(src);
      expect(maxDiff(rows.map((t) => t.slice(0, 3).map(Number)), want)).toBeLessThan(tol);
      rows.forEach((t, q) => {
        expect(t.slice(6)).toEqual(srcRows[q].slice(6)); // red, s
        const n = t.slice(3, 6).map(Number);
        const wantN = textbookInside(LAT, PTS[q]) ? normalTransform(textbookJacobianFD(LAT, PTS[q]), NORMALS[q]) : NORMALS[q];
        expect(maxDiff([n], [wantN])).toBeLessThan(1e-6);
      });
    });
  }

  it('the rest lattice leaves each file byte for byte as it was', async () => {
    const rest = file('rest.json', restJson);
    for (const [name, text] of [['a.json', JSON.stringify(PTS, null, 2) + '\n'], ['a.obj', objText()], ['a.ply', plyText()]]) {
      const input = file(name, text);
      const out = join(dir, `rest-${name}`);
      const res = await cli('--lattice', rest, '--in', input, '--out', out);
      expect(res.code).toBe(0);
      if (name.endsWith('.json')) expect(JSON.parse(readFileSync(out, 'utf8'))).toEqual(PTS);
      else expect(readFileSync(out, 'utf8')).toBe(text);
    }
  });

  it('runs through the real bin/elastic-ffd.mjs', async () => {
    const out = join(dir, 'bin-out.json');
    const { stdout } = await promisify(execFile)(process.execPath, [join(root, 'bin/elastic-ffd.mjs'), 'deform', '--lattice', lattice, '--in', file('bin.json', JSON.stringify(PTS)), '--out', out], { cwd: root });
    expect(stdout).toMatch(/deformed 40 points/);
    expect(maxDiff(JSON.parse(readFileSync(out, 'utf8')), want)).toBeLessThan(1e-12);
  });
});

describe('elastic-ffd deform: bad input gives an error, a non-zero exit and no output file', () => {
  const lat = (o: object) => file('bad-lattice.json', JSON.stringify({ degree: [1, 1, 1], origin: [0, 0, 0], size: [1, 1, 1], ...o }));
  const eight = triples(restGrid({ degree: [1, 1, 1], origin: [0, 0, 0], axes: [1, 0, 0, 0, 1, 0, 0, 0, 1], size: [1, 1, 1] }));
  const goodLattice = lat({});
  const goodJson = () => file('in.json', '[[0.5, 0.5, 0.5]]');
  const cases: [string, () => string[], RegExp][] = [
    ['too few control points', () => ['--lattice', lat({ controlPoints: eight.slice(0, 7) }), '--in', goodJson()], /controlPoints: expected 8 control points for degree \[1, 1, 1\].*got 7/],
    ['too many control points for the degree', () => ['--lattice', lat({ degree: [2, 1, 1], controlPoints: eight }), '--in', goodJson()], /expected 12 control points for degree \[2, 1, 1\]/],
    ['degree 0', () => ['--lattice', lat({ degree: [1, 0, 1] }), '--in', goodJson()], /degree\[1\]: expected an integer degree from 1 to 8, got 0/],
    ['degree 9', () => ['--lattice', lat({ degree: [9, 1, 1] }), '--in', goodJson()], /degree\[0\].*got 9/],
    ['a non-finite number', () => ['--lattice', file('inf.json', '{"degree":[1,1,1],"origin":[0,0,1e999],"size":[1,1,1]}'), '--in', goodJson()], /origin\[2\]: expected a finite number, got Infinity/],
    ['zero size', () => ['--lattice', lat({ size: [1, 0, 1] }), '--in', goodJson()], /size\[1\]: expected a box size >= 1e-9, got 0/],
    ['negative size', () => ['--lattice', lat({ size: [-1, 1, 1] }), '--in', goodJson()], /size\[0\].*got -1/],
    ['non-orthonormal axes', () => ['--lattice', lat({ axes: [[1, 0, 0], [1, 1, 0], [0, 0, 1]] }), '--in', goodJson()], /axes: expected three orthonormal axes/],
    ['a malformed lattice file', () => ['--lattice', file('broken.json', '{"degree": [1,1,'), '--in', goodJson()], /broken\.json: not valid JSON/],
    ['a missing lattice file', () => ['--lattice', join(dir, 'nope.json'), '--in', goodJson()], /nope\.json: cannot read the lattice file/],
    ['a missing input file', () => ['--lattice', goodLattice, '--in', join(dir, 'nope.obj')], /nope\.obj: cannot read the input/],
    ['a malformed OBJ vertex', () => ['--lattice', goodLattice, '--in', file('bad.obj', 'v 0 0 0\nv 1 2\nf 1 2 1\n')], /bad\.obj:2: expected 'v x y z'/],
    ['a non-finite OBJ coordinate', () => ['--lattice', goodLattice, '--in', file('nan.obj', '# x\nv 0 0 0\nv 1 nan 2\n')], /nan\.obj:3: expected a finite number for y/],
    ['a JSON point of two numbers', () => ['--lattice', goodLattice, '--in', file('pair.json', '[[0,0,0],[1,2]]')], /pair\.json: \[1\]: expected a point \[x, y, z\]/],
    ['a JSON point with a string', () => ['--lattice', goodLattice, '--in', file('str.json', '[[0,0,0],[1,"2",3]]')], /str\.json: \[1\]\[1\]: expected a finite number/],
    ['malformed JSON input', () => ['--lattice', goodLattice, '--in', file('cut.json', '[[0,0,0],')], /cut\.json: not valid JSON/],
    ['a binary PLY', () => ['--lattice', goodLattice, '--in', file('bin.ply', 'ply\nformat binary_little_endian 1.0\nelement vertex 0\nend_header\n')], /bin\.ply:2: only ASCII PLY is supported/],
    ['a PLY row with too few values', () => ['--lattice', goodLattice, '--in', file('short.ply', 'ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n1 1\n')], /short\.ply:9: expected 3 values for element 'vertex'/],
    ['a truncated PLY', () => ['--lattice', goodLattice, '--in', file('trunc.ply', 'ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n')], /trunc\.ply:3: the header declares 3 element lines in all \(element 'vertex' 3\), the file has 1 lines/],
    ['an unknown input format', () => ['--lattice', goodLattice, '--in', file('pts.xyz', '0 0 0\n')], /unknown point set format '\.xyz'/],
  ];
  for (const [name, args, re] of cases) {
    it(name, async () => {
      const a = args();
      const out = join(dir, `fail-${seq++}${extname(a[3])}`); // same format as --in

      const before = new Set(readdirSync(dir));
      const res = await cli(...a, '--out', out);
      expect(res.code).not.toBe(0);
      expect(res.err).toMatch(re);
      expect(existsSync(out)).toBe(false);
      const added = readdirSync(dir).filter((f) => !before.has(f));
      expect(added).toEqual([]); // no temporary file left either
    });
  }

  it('an output name of another format is refused', async () => {
    const out = join(dir, 'wrong.obj');
    const res = await cli('--lattice', goodLattice, '--in', goodJson(), '--out', out);
    expect(res.code).toBe(1);
    expect(res.err).toMatch(/wrong\.obj: the output is written in the input's format \(\.json\)/);
    expect(existsSync(out)).toBe(false);
  });

  it('a failed run leaves an existing output file as it was', async () => {
    const out = file('keep.json', 'old contents');
    const res = await cli('--lattice', lat({ size: [0, 1, 1] }), '--in', goodJson(), '--out', out);
    expect(res.code).toBe(1);
    expect(readFileSync(out, 'utf8')).toBe('old contents');
  });

  it('missing options print the usage and exit 2', async () => {
    const res = await cli('--lattice', goodLattice, '--in', goodJson());
    expect(res.code).toBe(2);
    expect(res.err).toMatch(/missing --out/);
    expect(res.err).toMatch(/usage: elastic-ffd deform/);
    expect((await cli('--lattice', goodLattice, '--in', goodJson(), '--out', join(dir, 'x.json'), '--precision', 'f16')).code).toBe(2);
    expect((await cli('--bogus')).code).toBe(2);
  });

  it('the real binary exits non-zero on bad input', async () => {
    const out = join(dir, 'bin-fail.json');
    const err = await promisify(execFile)(process.execPath, [join(root, 'bin/elastic-ffd.mjs'), 'deform', '--lattice', lat({ degree: [0, 1, 1] }), '--in', goodJson(), '--out', out], { cwd: root })
      .then(() => null, (e: { code: number; stderr: string }) => e);
    expect(err?.code).toBe(1);
    expect(err?.stderr).toMatch(/degree\[0\]/);
    expect(existsSync(out)).toBe(false);
  });
});
