// Review of cli/code-cache.ts (session 7): a cache that cannot be written (a read-only install, a path under a
// file) costs nothing but the failed open: save() must not serialise the code cache (V8's createCachedData, 7-20 ms
// for the CLI bundle measured on the shared 2-core EPYC, 19:11 UTC) only to throw it away on every run. Counted
// in a new node process (V8 finds the text in its own in-memory cache in this one) through the built loader
// (dist/cli/code-cache.js; run `npm run -s build` first), with vm.Script.prototype.createCachedData wrapped.
// Seen failing before the fix (1 call on the unwritable path).
// And bin/elastic-ffd.mjs writes the cache only after a command that did its work (exit 0, no --help): a cache
// is never rewritten for a workload it already names, so one made by `inspect --help` or by a failed run (the
// dispatcher, the usage text, the error path: 294-308 KB) stood for every later `inspect` (677 KB when made by a
// real one: the command's functions compiled again on every run, for good). Seen failing before the fix (the
// help run wrote the cache).
import { execFile } from 'node:child_process';
import { copyFileSync, cpSync, existsSync, mkdirSync, mkdtempSync, readdirSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { pathToFileURL } from 'node:url';
import { promisify } from 'node:util';
import { afterAll, describe, expect, it } from 'vitest';

const root = join(import.meta.dirname, '..', '..');
const run = promisify(execFile);
const dir = mkdtempSync(join(tmpdir(), 'elastic-ffd-cache-review-'));
afterAll(() => rmSync(dir, { recursive: true, force: true }));

async function load(file: string, cache: string): Promise<{ saved: boolean; serialised: number }> {
  const loader = pathToFileURL(join(root, 'dist', 'cli', 'code-cache.js')).href;
  const code = `import vm from 'node:vm';
let serialised = 0;
const make = vm.Script.prototype.createCachedData;
vm.Script.prototype.createCachedData = function () { serialised++; return make.call(this); };
const { loadCachedScript } = await import(${JSON.stringify(loader)});
const s = loadCachedScript(${JSON.stringify(file)}, ${JSON.stringify(cache)});
s.exports.says();
console.log(JSON.stringify({ saved: s.save('x'), serialised }));`;
  const { stdout } = await run(process.execPath, ['--input-type=module', '-e', code]);
  return JSON.parse(stdout);
}

describe('code cache save()', () => {
  it('serialises nothing where the cache cannot be written, and still writes where it can', async () => {
    const file = join(dir, 'a.cjs');
    writeFileSync(file, `// elastic-ffd build 0123abcd\n"use strict";\nmodule.exports.says = function () { return "A"; };\n`);
    expect(await load(file, join(dir, 'a.cjs', 'under-a-file', 'cache'))).toEqual({ saved: false, serialised: 0 });
    expect(await load(file, join(dir, 'a.cjs.cache'))).toEqual({ saved: true, serialised: 1 });
  });
});

/** A copy of the built CLI without a cache (the tests of inspect-code-cache.test.ts use the checkout's cache file). */
function copyCli(): { bin: string; cache: string; opts: { cwd: string; maxBuffer: number } } {
  const copy = mkdtempSync(join(dir, 'cli-'));
  mkdirSync(join(copy, 'bin'));
  cpSync(join(root, 'dist'), join(copy, 'dist'), { recursive: true });
  const cache = join(copy, 'dist', 'cli', 'cli.cjs.cache');
  rmSync(cache, { force: true });
  copyFileSync(join(root, 'bin', 'elastic-ffd.mjs'), join(copy, 'bin', 'elastic-ffd.mjs'));
  return { bin: join(copy, 'bin', 'elastic-ffd.mjs'), cache, opts: { cwd: copy, maxBuffer: 16 << 20 } };
}

const workloads = (cache: string): string[] => {
  const bytes = readFileSync(cache);
  return JSON.parse(bytes.toString('utf8', 4, 4 + bytes.readUInt32LE(0))).workloads;
};

describe('the bin writes the cache only after a command that did its work', () => {
  it('not after --help or a failed run; after a real run', async () => {
    const { bin, cache, opts } = copyCli();
    const help = await run(process.execPath, [bin, 'inspect', '--help'], opts);
    expect(help.stdout).toMatch(/^usage: elastic-ffd inspect/);
    expect(existsSync(cache)).toBe(false);
    const failed = await run(process.execPath, [bin, 'inspect', join(dir, 'missing.glb')], opts).then(() => null, (e: { code: number }) => e);
    expect(failed?.code).toBe(1);
    expect(existsSync(cache)).toBe(false);
    await run(process.execPath, [bin, 'inspect', '--builtin'], opts);
    expect(workloads(cache)).toEqual(['inspect']);
  });
});

// Two kinds of trouble the cache must not turn into a changed output or exit code: three commands starting at
// once on no cache (each writes its own temporary file and renames it into place: the cache left is one whole
// file that a later run reads), and a cache path that can be neither read nor replaced (a folder there; this
// suite runs as root, for whom a read-only mode is no obstacle).
describe('the code cache under concurrent runs and an unusable cache path', () => {
  it('three runs at once print what a run without the cache prints, and leave one good cache', async () => {
    const { bin, cache, opts } = copyCli();
    const want = await run(process.execPath, [bin, 'inspect', '--builtin'], { ...opts, env: { ...process.env, ELASTIC_FFD_CODE_CACHE: '0' } });
    expect(existsSync(cache)).toBe(false);
    const got = await Promise.all([0, 1, 2].map(() => run(process.execPath, [bin, 'inspect', '--builtin'], opts)));
    for (const g of got) { expect(g.stdout).toBe(want.stdout); expect(g.stderr).toBe(''); }
    expect(workloads(cache)).toEqual(['inspect']);
    const before = readFileSync(cache);
    const again = await run(process.execPath, [bin, 'inspect', '--builtin'], opts);
    expect(again.stdout).toBe(want.stdout);
    expect(readFileSync(cache).equals(before)).toBe(true); // read, not rewritten: V8 took it
    expect(readdirSync(join(cache, '..')).filter((f) => f.includes('.tmp-'))).toEqual([]);
  });

  it('a folder where the cache would be: the same output, exit 0, nothing left behind', async () => {
    const { bin, cache, opts } = copyCli();
    const want = await run(process.execPath, [bin, 'inspect', '--builtin'], { ...opts, env: { ...process.env, ELASTIC_FFD_CODE_CACHE: '0' } });
    mkdirSync(join(cache, 'occupied'), { recursive: true });
    const got = await run(process.execPath, [bin, 'inspect', '--builtin'], opts);
    expect(got.stdout).toBe(want.stdout);
    expect(got.stderr).toBe('');
    expect(readdirSync(join(cache, '..')).filter((f) => f.includes('.tmp-'))).toEqual([]);
  });
});
