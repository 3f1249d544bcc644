// The shipped command line is built JavaScript: bin/elastic-ffd.mjs loads
// dist/cli/main.js (built by scripts/build-cli.mjs, which npm's `prepare` and
// the test run's globalSetup run), runs with tsx unavailable, and says how to
// build it where it was never built. tsx is no runtime dependency.
import { execFile, spawnSync } from 'node:child_process';
import { copyFileSync, existsSync, mkdirSync, mkdtempSync, readFileSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { promisify } from 'node:util';
import { afterAll, describe, expect, it } from 'vitest';
import { NO_TSX } from '../helpers/no-tsx.ts';

const root = join(import.meta.dirname, '..', '..');
const bin = join(root, 'bin', 'elastic-ffd.mjs');
const run = promisify(execFile);
const dir = mkdtempSync(join(tmpdir(), 'elastic-ffd-build-'));
afterAll(() => rmSync(dir, { recursive: true, force: true }));


describe('the built CLI', () => {
  it('package.json: tsx only a devDependency; prepare builds the CLI; dist/ is shipped and git-ignored', () => {
    const pkg = JSON.parse(readFileSync(join(root, 'package.json'), 'utf8'));
    expect(Object.keys(pkg.dependencies)).not.toContain('tsx');
    expect(pkg.devDependencies.tsx).toBeDefined();
    expect(pkg.scripts.prepare).toMatch(/scripts\/build-cli\.mjs/);
    expect(pkg.files).toContain('dist/');
    expect(readFileSync(join(root, '.gitignore'), 'utf8').split('\n')).toContain('dist/');
    expect(existsSync(join(root, 'dist', 'cli', 'main.js'))).toBe(true);
  });

  it('bin/elastic-ffd.mjs runs the built JavaScript with tsx unavailable: --help and inspect --builtin', async () => {
    // The hook is seen to work: loading tsx under it fails.
    await expect(run(process.execPath, ['--import', NO_TSX, '-e', "await import('tsx/esm/api')", '--input-type=module'], { cwd: root })).rejects.toThrow(/tsx is not installed here/);
    const help = await run(process.execPath, ['--import', NO_TSX, bin, '--help'], { cwd: root });
    expect(help.stdout).toMatch(/^usage: elastic-ffd <command>/);
    const inspect = await run(process.execPath, ['--import', NO_TSX, bin, 'inspect', '--builtin', '--json'], { cwd: root, maxBuffer: 16 << 20 });
    const report = JSON.parse(inspect.stdout);
    expect(report.bones.length).toBe(19);
  });

  it('where it was never built, says how to build it and exits 1', async () => {
    mkdirSync(join(dir, 'bin'));
    copyFileSync(bin, join(dir, 'bin', 'elastic-ffd.mjs'));
    const err = await run(process.execPath, [join(dir, 'bin', 'elastic-ffd.mjs'), '--help'], { cwd: dir }).then(
      () => null,
      (e: { code: number; stderr: string; stdout: string }) => e,
    );
    expect(err?.code).toBe(1);
    expect(err?.stderr).toMatch(/the command line is not built \(no dist\/cli\/main\.js\): run 'npm run build'/);
    expect(err?.stdout).toBe('');
  });

  it('output that cannot be written (a full disk: /dev/full) exits 1 saying so; a reader that closes early (| head) is no error', async () => {
    if (!existsSync('/dev/full')) { console.warn('[build] no /dev/full here: the full-disk case is skipped'); return; }
    const full = spawnSync('sh', ['-c', `"${process.execPath}" "${bin}" inspect --builtin > /dev/full`], { cwd: root, encoding: 'utf8' });
    expect(full.status).toBe(1);
    expect(full.stderr).toMatch(/^elastic-ffd: the output could not be written \(ENOSPC\): it is incomplete\n$/);
    const piped = spawnSync('bash', ['-c', `"${process.execPath}" "${bin}" inspect --builtin | head -c 10 >/dev/null; echo "\${PIPESTATUS[0]}"`], { cwd: root, encoding: 'utf8' });
    expect(piped.stdout.trim()).toBe('0');
    expect(piped.stderr).toBe('');
  });
});
