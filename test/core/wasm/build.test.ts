// The committed WebAssembly binary is current: kernels-wasm.ts (what src/core
// loads) holds exactly kernels.wasm, and where clang 16 is installed a fresh
// build of kernels.c reproduces both (scripts/build-wasm.mjs --check).
import { describe, expect, it } from 'vitest';
import { execFileSync, spawnSync } from 'node:child_process';
import { readFileSync } from 'node:fs';
import { join } from 'node:path';
import { KERNELS_WASM_BASE64 } from '../../../src/core/wasm/kernels-wasm.ts';
import { decodeBase64 } from '../../../src/core/wasm/runtime.ts';

const root = join(import.meta.dirname, '../../..');

function hasClang16(): boolean {
  for (const c of [process.env.CLANG, 'clang-16', 'clang']) {
    if (!c) continue;
    try { if (/clang version 16\./.test(execFileSync(c, ['--version'], { encoding: 'utf8', stdio: ['ignore', 'pipe', 'ignore'] }))) return true; } catch { /* absent */ }
  }
  return false;
}
const clang = hasClang16();
if (!clang) console.warn('[skip] test/core/wasm/build.test.ts: clang 16 not installed (apt-get install clang-16 lld-16); the rebuild check is skipped, the embedded-bytes check still runs');

describe('WebAssembly build', () => {
  it('kernels-wasm.ts embeds exactly src/core/wasm/kernels.wasm (decoded by the core\'s own base64)', () => {
    const file = readFileSync(join(root, 'src/core/wasm/kernels.wasm'));
    const embedded = decodeBase64(KERNELS_WASM_BASE64);
    expect(embedded.length).toBe(file.length);
    expect(Buffer.from(embedded).equals(file)).toBe(true);
    expect(Buffer.from(embedded).toString('base64')).toBe(KERNELS_WASM_BASE64);
  });

  it.skipIf(!clang)('a rebuild of kernels.c with clang 16 reproduces the committed binary (npm run build:wasm is current)', () => {
    const r = spawnSync(process.execPath, ['scripts/build-wasm.mjs', '--check'], { cwd: root, encoding: 'utf8' });
    expect(r.stderr).toBe('');
    expect(r.status).toBe(0);
    expect(r.stdout).toMatch(/up to date/);
  });
});
