// The whole project type-checks under strict TypeScript (tsconfig.json covers
// src, app, cli, bench, test and scripts): vitest strips types without
// checking them, so without this a type error would pass every other test.
// src/core is checked a second time with its own tsconfig (lib ES2022 only,
// no @types): there the compiler itself refuses the DOM and Node.
import { describe, expect, it } from 'vitest';
import { spawnSync } from 'node:child_process';
import { join } from 'node:path';

const root = join(import.meta.dirname, '..');
const tsc = join(root, 'node_modules', 'typescript', 'bin', 'tsc');

describe('typescript', () => {
  it.each([['tsconfig.json'], ['src/core/tsconfig.json']])('tsc --noEmit -p %s reports no error', (project) => {
    const r = spawnSync(process.execPath, [tsc, '--noEmit', '-p', project], { cwd: root, encoding: 'utf8' });
    expect(r.stdout + r.stderr).toBe('');
    expect(r.status).toBe(0);
  }, 300_000);
});
