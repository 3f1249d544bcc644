// Issue 15 on the command line: text formats as real tools write them (CR,
// CRLF, a byte-order mark, comments), bounded inputs (PLY counts, JSON
// nesting), work caps that name their flag, and outputs written all or
// nothing under the path the user gave. In-process through main().
import { existsSync, mkdtempSync, readFileSync, readdirSync, rmSync, writeFileSync, mkdirSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { afterAll, describe, expect, it } from 'vitest';
import { runCli } from '../fuzz/harness.ts';

const dir = mkdtempSync(join(tmpdir(), 'effd-harden-'));
afterAll(() => rmSync(dir, { recursive: true, force: true }));
let seq = 0;
function file(name: string, data: string): string {
  const p = join(dir, `${seq++}-${name}`);
  writeFileSync(p, data);
  return p;
}
function outDir(): string {
  const d = join(dir, `out-${seq++}`);
  mkdirSync(d);
  return d;
}
// a lattice that moves every control point by +0.5 in x: inside points move by exactly 0.5 (linear precision)
const LATTICE = JSON.stringify({
  degree: [1, 1, 1], origin: [0, 0, 0], size: [1, 1, 1],
  controlPoints: [[0, 0, 0], [0, 0, 1], [0, 1, 0], [0, 1, 1], [1, 0, 0], [1, 0, 1], [1, 1, 0], [1, 1, 1]].map(([x, y, z]) => [x + 0.5, y, z]),
});

describe('text formats real tools write', () => {
  it('an OBJ with old Mac (CR only) line endings is read, deformed and written back with CR', async () => {
    const obj = file('mac.obj', '# made on a Mac\rv 0.25 0.5 0.5\rv 2 2 2\rf 1 2 1\r');
    const out = join(outDir(), 'o.obj');
    const r = await runCli(['deform', '--lattice', file('l.json', LATTICE), '--in', obj, '--out', out]);
    expect(r.code).toBe(0);
    expect(r.out).toMatch(/deformed 2 points \(1 inside/);
    expect(readFileSync(out, 'utf8')).toBe('# made on a Mac\rv 0.75 0.5 0.5\rv 2 2 2\rf 1 2 1\r');
  });
  it('a lattice file and a point file with a UTF-8 byte-order mark; CRLF PLY with comments', async () => {
    const ply = file('w.ply', '\ufeffply\r\nformat ascii 1.0\r\ncomment exported\r\nelement vertex 1\r\nproperty float x\r\nproperty float y\r\nproperty float z\r\nend_header\r\n0.5 0.5 0.5\r\n');
    const out = join(outDir(), 'o.ply');
    const r = await runCli(['deform', '--lattice', file('bom.json', `\ufeff${LATTICE}`), '--in', ply, '--out', out]);
    expect(r.err).toBe('');
    expect(readFileSync(out, 'utf8')).toBe('\ufeffply\r\nformat ascii 1.0\r\ncomment exported\r\nelement vertex 1\r\nproperty float x\r\nproperty float y\r\nproperty float z\r\nend_header\r\n1 0.5 0.5\r\n');
  });
});

describe('bounded inputs', () => {
  it('a PLY header that declares more vertices than the file has lines is refused before allocating', async () => {
    const ply = file('huge.ply', 'ply\nformat ascii 1.0\nelement vertex 4294967296\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n');
    const r = await runCli(['deform', '--lattice', file('l.json', LATTICE), '--in', ply, '--out', join(outDir(), 'o.ply')]);
    expect(r.code).toBe(1);
    expect(r.err).toMatch(/huge\.ply:3: the header declares 4294967296 element lines in all \(element 'vertex' 4294967296\), the file has 1 lines after 'end_header'/);
  });
  it('a JSON point file nested 100,000 deep is refused naming the path, without a stack overflow', async () => {
    const p = file('deep.json', '['.repeat(100_000) + ']'.repeat(100_000));
    const r = await runCli(['deform', '--lattice', file('l.json', LATTICE), '--in', p, '--out', join(outDir(), 'o.json')]);
    expect(r.threw).toBe(false);
    expect(r.err).toMatch(/deep\.json: \[0\]\[0\]\[0\]\[0\]\[0\]\[0\]\[0\]\[0\]: JSON nested deeper than 8 levels/);
  });
  it('a lattice size of 1e308 or a control point beyond float32 is refused naming the field', async () => {
    const big = file('big.json', JSON.stringify({ degree: [1, 1, 1], origin: [0, 0, 0], size: [1e308, 1, 1] }));
    let r = await runCli(['deform', '--lattice', big, '--in', file('p.json', '[[0.5,0.5,0.5]]'), '--out', join(outDir(), 'o.json')]);
    expect(r.err).toMatch(/big\.json: size\[0\]: expected a number within float32 range/);
    const cp = JSON.parse(LATTICE); cp.controlPoints[3][1] = 1e10;
    r = await runCli(['deform', '--lattice', file('cp.json', JSON.stringify(cp)), '--in', file('p.json', '[[0.5,0.5,0.5]]'), '--out', join(outDir(), 'o.json')]);
    expect(r.err).toMatch(/cp\.json: controlPoints\[3\]\[1\]: expected a coordinate within ±1000000000, got 10000000000/);
  });
});

describe('work caps and outputs', () => {
  it('duration x fps over the cap is refused at once, naming --max-frames', async () => {
    const r = await runCli(['simulate', '--builtin', '--reach', '0.5,1.4,0.3', '--duration', '1e6', '--fps', '60']);
    expect(r.code).toBe(1);
    expect(r.err).toMatch(/--duration: 1000000 s at 60 fps is 60000000 frames, more than the limit of 36000 \(shorten --duration, lower --fps, or raise the limit with --max-frames\)/);
    const r2 = await runCli(['simulate', '--builtin', '--reach', '0.5,1.4,0.3', '--duration', '1', '--fps', '60', '--max-frames', '30', '--json']);
    expect(r2.err).toMatch(/60 frames, more than the limit of 30/);
  });
  it("a rig file's frequency that Verlet cannot step at the default step is blamed on the rig file, not on --fixed-step", async () => {
    const rig = file('fast.json', JSON.stringify({ dynamics: { frequency: 100 } }));
    const r = await runCli(['simulate', '--builtin', '--rig', rig, '--reach', '0.5,1.4,0.3']);
    expect(r.code).toBe(1);
    expect(r.err).toContain(`${rig}: dynamics.frequency: Verlet is unstable when 2π·frequency·fixedStep >= 2 (got 2.618 with frequency 100 Hz`);
    // the user gave the step: then it is the step's fault
    const r2 = await runCli(['simulate', '--builtin', '--rig', rig, '--reach', '0.5,1.4,0.3', '--fixed-step', '0.01']);
    expect(r2.err).toMatch(/--fixed-step: Verlet is unstable/);
  });
  it('simulate writes trace and plot together: a plot into a missing folder leaves no trace and no temporary file', async () => {
    const out = outDir();
    const r = await runCli(['simulate', '--builtin', '--reach', '0.5,1.4,0.3', '--duration', '0.2', '--fps', '30',
      '--trace', join(out, 't.json'), '--plot', join(out, 'nowhere', 'p.svg')]);
    expect(r.code).toBe(1);
    expect(r.err).toMatch(/nowhere\/p\.svg: cannot write: the folder '.*nowhere' does not exist/);
    expect(r.err).not.toMatch(/\.tmp/);
    expect(readdirSync(out)).toEqual([]);
    const ok = await runCli(['simulate', '--builtin', '--reach', '0.5,1.4,0.3', '--duration', '0.2', '--fps', '30', '--trace', join(out, 't.json'), '--plot', join(out, 'p.svg')]);
    expect(ok.code).toBe(0);
    expect(readdirSync(out).sort()).toEqual(['p.svg', 't.json']);
  });
  it('deform into a folder that does not exist names the path given, not the temporary file', async () => {
    const target = join(dir, 'missing', 'o.json');
    const r = await runCli(['deform', '--lattice', file('l.json', LATTICE), '--in', file('p.json', '[[0.5,0.5,0.5]]'), '--out', target]);
    expect(r.code).toBe(1);
    expect(r.err).toBe(`elastic-ffd deform: ${target}: cannot write: the folder '${join(dir, 'missing')}' does not exist`);
    expect(existsSync(join(dir, 'missing'))).toBe(false);
  });
});
