// `simulate` and `bake` with --gravity, --wind and --colliders (issue 10):
// trace frames carry "penetration"; gravity, wind and colliders are baked like
// everything else (the Khronos validator reports 0 errors); bad flags give a
// clear error, exit code 1 and no file.
import { describe, expect, it, vi, beforeAll, afterAll } from 'vitest';
import { existsSync, mkdtempSync, readFileSync, rmSync } from 'node:fs';
import { createRequire } from 'node:module';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { main } from '../../cli/main.ts';

interface ValidatorReport { issues: { numErrors: number; numWarnings: number } }
const { validateBytes } = createRequire(import.meta.url)('gltf-validator') as { validateBytes(data: Uint8Array): Promise<ValidatorReport> };

async function capture(argv: string[]): Promise<{ code: number; out: string; err: string }> {
  const out: string[] = [], err: string[] = [];
  const log = vi.spyOn(console, 'log').mockImplementation((...a) => { out.push(a.join(' ')); });
  const error = vi.spyOn(console, 'error').mockImplementation((...a) => { err.push(a.join(' ')); });
  try {
    return { code: await main(argv), out: out.join('\n'), err: err.join('\n') };
  } finally { log.mockRestore(); error.mockRestore(); }
}

let dir: string;
beforeAll(() => { dir = mkdtempSync(join(tmpdir(), 'effd-motion-')); });
afterAll(() => { rmSync(dir, { recursive: true, force: true }); });

// a target across the chest of the built-in character, for its right arm (the arm passes the body)
const ACROSS = '0.25,1.15,0.25';

describe('simulate --gravity --wind --colliders', () => {
  it('trace frames gain "penetration": inside the limit with colliders, 0 without', async () => {
    const withC = join(dir, 'with.json'), without = join(dir, 'without.json');
    let r = await capture(['simulate', '--builtin', '--reach', ACROSS, '--limb', 'arm.R', '--duration', '1', '--hold', '0.8', '--gravity', 'on', '--wind', '2,0,1,0.5', '--colliders', 'auto', '--trace', withC]);
    expect(r.err).toBe('');
    expect(r.code).toBe(0);
    r = await capture(['simulate', '--builtin', '--reach', ACROSS, '--limb', 'arm.R', '--duration', '1', '--hold', '0.8', '--trace', without]);
    expect(r.code).toBe(0);
    const a = JSON.parse(readFileSync(withC, 'utf8')), b = JSON.parse(readFileSync(without, 'utf8'));
    for (const f of [...a.frames, ...b.frames]) expect(typeof f.penetration).toBe('number');
    expect(Math.max(...a.frames.map((f: { penetration: number }) => f.penetration))).toBeLessThanOrEqual(0.016);
    expect(b.frames.every((f: { penetration: number }) => f.penetration === 0)).toBe(true);
    // gravity and wind change the motion
    expect(JSON.stringify(a.frames.at(-1).hand)).not.toBe(JSON.stringify(b.frames.at(-1).hand));
  });

  it('bad flags: a clear error naming the flag, exit code 1, no trace', async () => {
    const out = join(dir, 'bad.json');
    for (const [flag, value] of [['--gravity', 'down'], ['--wind', '1,2'], ['--wind', '1,0,0,-1'], ['--colliders', 'all']]) {
      const r = await capture(['simulate', '--builtin', '--reach', '0.5,1,0.3', flag, value, '--trace', out]);
      expect(r.code).toBe(1);
      expect(r.err).toContain(flag);
      expect(r.err).not.toMatch(/at .*\.ts:\d+/);
      expect(existsSync(out)).toBe(false);
    }
  });
});

describe('bake --gravity --wind --colliders', () => {
  it('bakes with the Khronos validator reporting 0 errors', async () => {
    const out = join(dir, 'motion.glb');
    const r = await capture(['bake', '--builtin', '--reach', ACROSS, '--limb', 'arm.R', '--duration', '1', '--hold', '0.6', '--fps', '20', '--gravity', '9.81', '--wind', '1,0,2,0.8', '--colliders', 'auto', '-o', out]);
    expect(r.err).toBe('');
    expect(r.code).toBe(0);
    const report = await validateBytes(new Uint8Array(readFileSync(out)));
    expect(report.issues.numErrors).toBe(0);
  }, 120_000);
});
