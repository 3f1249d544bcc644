// `simulate --carry` and `bake --carry` (issue 12): the hand grabs the target,
// carries it along the timed points of a path file and the trace shows the
// hand on the carried object; a bad path file names the file and the point.
import { afterAll, beforeAll, describe, expect, it, vi } from 'vitest';
import { existsSync, mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { createRequire } from 'node:module';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { captureCli } from '../helpers/cli.ts';

const { validateBytes } = createRequire(import.meta.url)('gltf-validator') as { validateBytes(data: Uint8Array): Promise<{ issues: { numErrors: number } }> };

const capture = (argv: string[]) => captureCli(argv);

let dir: string;
beforeAll(() => { dir = mkdtempSync(join(tmpdir(), 'effd-carry-')); });
afterAll(() => { rmSync(dir, { recursive: true, force: true }); });

/** A smooth drag from `a` to `b` starting at t0 over `span` seconds, a point every 0.1 s. */
function drag(a: number[], b: number[], t0: number, span: number) {
  const n = Math.round(span / 0.1);
  return Array.from({ length: n + 1 }, (_, k) => {
    const f = (1 - Math.cos((Math.PI * k) / n)) / 2;
    return { time: t0 + (span * k) / n, target: a.map((v, i) => v + f * (b[i] - v)) };
  });
}

describe('--carry', () => {
  it('simulate: the hand reaches, carries the object along the path, and the trace shows it moving with the hand', async () => {
    const file = join(dir, 'path.json'), trace = join(dir, 'trace.json');
    const a = [0.7, 1.05, 0.35], b = [0.8, 1.3, 0.5];
    writeFileSync(file, JSON.stringify({ points: drag(a, b, 1, 1.2) }));
    const { code, out } = await capture(['simulate', '--builtin', '--reach', a.join(','), '--carry', file, '--hold', '3', '--duration', '4', '--trace', trace, '--json']);
    expect(code).toBe(0);
    const s = JSON.parse(out.trim().split('\n').pop()!);
    expect(s.carryDistance).toBeLessThan(0.02 * (1.6 / 1.8));
    const t = JSON.parse(readFileSync(trace, 'utf8'));
    const at = (time: number) => t.frames[Math.round(time * 60)];
    expect(at(0.9).target).toEqual(a);
    for (let i = 0; i < 3; i++) expect(at(2.5).target[i]).toBeCloseTo(b[i], 12);
    // the recorded distance is the hand to the carried object, frame by frame
    for (const f of t.frames.slice(Math.round(0.9 * 60), Math.round(3 * 60))) expect(f.distance).toBeLessThanOrEqual(s.carryDistance + 1e-12);
    // text mode says it carried
    expect((await capture(['simulate', '--builtin', '--reach', a.join(','), '--carry', file, '--hold', '3', '--duration', '3.2'])).out).toMatch(/carried it, hand within/);
  });

  it('bake: the carry scenario bakes to a file that validates', async () => {
    const file = join(dir, 'path2.json'), outFile = join(dir, 'carry.glb');
    writeFileSync(file, JSON.stringify(drag([0.7, 1.05, 0.35], [0.75, 1.2, 0.45], 0.8, 0.6)));
    const { code } = await capture(['bake', '--builtin', '--reach', '0.7,1.05,0.35', '--carry', file, '--hold', '1.6', '--duration', '2', '--fps', '20', '-o', outFile]);
    expect(code).toBe(0);
    expect((await validateBytes(new Uint8Array(readFileSync(outFile)))).issues.numErrors).toBe(0);
  });

  it('a bad path file: the file and the point at fault, exit 1, no output', async () => {
    const file = join(dir, 'bad.json'), trace = join(dir, 'bad-trace.json');
    writeFileSync(file, JSON.stringify({ points: [{ time: 0, target: [0, 1, 0] }, { time: 1, target: [0, 'x', 0] }] }));
    const bad = await capture(['simulate', '--builtin', '--reach', '0.7,1,0.3', '--carry', file, '--trace', trace]);
    expect(bad.code).toBe(1);
    expect(bad.err).toMatch(/bad\.json: points\[1\]\.target: expected three finite numbers/);
    expect(existsSync(trace)).toBe(false);
    writeFileSync(file, '{"points": [');
    expect((await capture(['simulate', '--builtin', '--reach', '0.7,1,0.3', '--carry', file])).err).toMatch(/bad\.json: not valid JSON/);
    expect((await capture(['simulate', '--builtin', '--reach', '0.7,1,0.3', '--carry', join(dir, 'none.json')])).err).toMatch(/none\.json: cannot read the carry path file/);
  });
});
