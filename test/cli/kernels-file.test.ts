// Review (s7-rev3) of the built CLI's kernel file (scripts/build-cli.mjs: the one-script build reads the
// WebAssembly kernels from dist/cli/kernels.wasm, src/core/wasm/module-source.ts). A copy of the package's
// bin/ and dist/ with that file missing, or cut short: the command stops before any output with one line in
// the project's words naming the file, exit 1; no Node stack trace (the rule: no JavaScript exception text
// reaches a user), and no silent run on the JS kernels (a module that does not validate reads as an engine
// without SIMD there). Seen failing on the build before this review: a missing file printed
// "Error: ENOENT: no such file or directory, stat '.../kernels.wasm'" and its stack; a truncated one ran
// inspect to exit 0 on the JS kernels.
import { execFile } from 'node:child_process';
import { copyFileSync, cpSync, mkdirSync, mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { promisify } from 'node:util';
import { afterAll, describe, expect, it } from 'vitest';

const root = join(import.meta.dirname, '..', '..');
const run = promisify(execFile);
const dir = mkdtempSync(join(tmpdir(), 'elastic-ffd-kfile-'));
afterAll(() => rmSync(dir, { recursive: true, force: true }));

function copy(name: string): string {
  const c = join(dir, name);
  mkdirSync(join(c, 'bin'), { recursive: true });
  cpSync(join(root, 'dist'), join(c, 'dist'), { recursive: true });
  rmSync(join(c, 'dist', 'cli', 'cli.cjs.cache'), { force: true });
  copyFileSync(join(root, 'bin', 'elastic-ffd.mjs'), join(c, 'bin', 'elastic-ffd.mjs'));
  return c;
}

async function inspect(c: string): Promise<{ code: number; stdout: string; stderr: string }> {
  const env = { ...process.env, ELASTIC_FFD_CODE_CACHE: '0' };
  return run(process.execPath, [join(c, 'bin', 'elastic-ffd.mjs'), 'inspect', '--builtin'], { cwd: c, env }).then(
    (r) => ({ code: 0, stdout: r.stdout, stderr: r.stderr }),
    (e: { code: number; stdout: string; stderr: string }) => ({ code: e.code, stdout: e.stdout, stderr: e.stderr }),
  );
}

describe('the built CLI without its kernels file (review)', () => {
  it('missing: one line naming the file, exit 1, no stack trace, no output', async () => {
    const c = copy('missing');
    rmSync(join(c, 'dist', 'cli', 'kernels.wasm'));
    const r = await inspect(c);
    expect(r.code).toBe(1);
    expect(r.stdout).toBe('');
    expect(r.stderr).toMatch(/^elastic-ffd: .*kernels\.wasm: not found .*npm run build/);
    expect(r.stderr).not.toMatch(/\n\s+at |Error:|ENOENT/);
    expect(r.stderr.trim().split('\n')).toHaveLength(1);
  });

  it('cut short: the same, with the sizes', async () => {
    const c = copy('short');
    const f = join(c, 'dist', 'cli', 'kernels.wasm'), bytes = readFileSync(f);
    writeFileSync(f, bytes.subarray(0, 1000));
    const r = await inspect(c);
    expect(r.code).toBe(1);
    expect(r.stdout).toBe('');
    expect(r.stderr).toMatch(new RegExp(`^elastic-ffd: .*kernels\\.wasm: 1000 bytes, expected ${bytes.length} `));
    expect(r.stderr).not.toMatch(/\n\s+at |Error:/);
  });

  it('intact: runs (the check passes the file the build wrote)', async () => {
    const r = await inspect(copy('intact'));
    expect(r.code).toBe(0);
    expect(r.stdout).toMatch(/built-in character 'builtin'/);
    expect(r.stderr).toBe('');
  });
});
