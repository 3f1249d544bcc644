/**
 * vitest globalSetup: builds the command line (scripts/build-cli.mjs, esbuild,
 * ~0.1 s of CPU) once before the test files run, so that the tests that spawn
 * bin/elastic-ffd.mjs run the JavaScript built from the sources under test,
 * never a stale dist/ from an earlier build.
 */
import { spawnSync } from 'node:child_process';
import { join } from 'node:path';

export function setup(): void {
  const root = join(import.meta.dirname, '..', '..');
  const r = spawnSync(process.execPath, [join(root, 'scripts', 'build-cli.mjs'), '--quiet'], { cwd: root, encoding: 'utf8' });
  if (r.status !== 0) throw new Error(`building the CLI for the tests failed:\n${r.stdout}${r.stderr}`);
}
