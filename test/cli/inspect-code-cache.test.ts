// The built CLI's commands run as one script through V8's code cache
// (cli/code-cache.ts, dist/cli/cli.cjs): the cache changes no output, a stale
// or broken cache is never used, and a cache that cannot be written is no
// error. The independent truths: V8's own behaviour (it runs the OLD code of a
// cache made for another source of the same length, which is why the loader
// keys the cache on the bundle's build id, size and time), and the CLI run
// from the TypeScript sources in this process.
import { execFile } from 'node:child_process';
import { copyFileSync, cpSync, existsSync, mkdirSync, mkdtempSync, readFileSync, rmSync, utimesSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { pathToFileURL } from 'node:url';
import { promisify } from 'node:util';
import vm from 'node:vm';
import { afterAll, describe, expect, it } from 'vitest';
import { buildId } from '../../cli/code-cache.ts';
import { captureCli } from '../helpers/cli.ts';
import { HAVE_MODELS, modelPath } from '../io/models.ts';

const root = join(import.meta.dirname, '..', '..');
const bin = join(root, 'bin', 'elastic-ffd.mjs');
const run = promisify(execFile);
const dir = mkdtempSync(join(tmpdir(), 'elastic-ffd-cache-'));
afterAll(() => rmSync(dir, { recursive: true, force: true }));

/**
 * A CommonJS script with a build id line whose export says which text it was
 * made from (and a random tag of fixed length: no two tests share a text, a rewrite keeps the length).
 */
function script(name: string, id: string, says: string): string {
  const file = join(dir, name);
  writeFileSync(file, `// elastic-ffd build ${id}\n"use strict";\nmodule.exports.says = function () { return ${JSON.stringify(says)}; }; // ${String(Math.random()).slice(2, 10).padEnd(8, '0')}\n`);
  return file;
}

/**
 * loadCachedScript(file, cache) and then save(workload) in a new node process
 * (in this one V8 would find the text in its own in-memory compilation cache
 * and never read the cache file), with the built loader (dist/cli/code-cache.js).
 */
async function load(file: string, cache: string | null, workload = 'x'): Promise<{ fromCache: boolean; says: string; saved: boolean }> {
  const loader = pathToFileURL(join(root, 'dist', 'cli', 'code-cache.js')).href;
  const code = `import { loadCachedScript } from ${JSON.stringify(loader)};
const s = loadCachedScript(${JSON.stringify(file)}, ${JSON.stringify(cache)});
const says = s.exports.says();
console.log(JSON.stringify({ fromCache: s.fromCache, says, saved: s.save(${JSON.stringify(workload)}) }));`;
  const { stdout } = await run(process.execPath, ['--input-type=module', '-e', code]);
  return JSON.parse(stdout);
}

const header = (cache: string) => {
  const bytes = readFileSync(cache);
  return JSON.parse(bytes.toString('utf8', 4, 4 + bytes.readUInt32LE(0)));
};

describe('loadCachedScript', () => {
  it('V8 alone runs the old code of a cache made for another text of the same length (why the header exists)', () => {
    const tag = String(Math.random()).slice(2, 10).padEnd(8, '0');
    const a = `(function () { return "A${tag}"; })`, b = `(function () { return "B${tag}"; })`;
    const first = new vm.Script(a);
    (first.runInThisContext() as () => string)();
    const stale = new vm.Script(b, { cachedData: first.createCachedData() });
    expect(stale.cachedDataRejected).toBe(false);
    expect((stale.runInThisContext() as () => string)()).toBe(`A${tag}`);
  });

  it('writes a cache after a run without one, reads it back, and adds a new workload once', async () => {
    const file = script('a.cjs', '1234abcd', 'A'), cache = `${file}.cache`;
    expect(await load(file, cache, 'inspect')).toEqual({ fromCache: false, says: 'A', saved: true });
    expect(await load(file, cache, 'inspect')).toEqual({ fromCache: true, says: 'A', saved: false });
    expect(await load(file, cache, 'inspect model')).toEqual({ fromCache: true, says: 'A', saved: true });
    expect(header(cache).workloads).toEqual(['inspect', 'inspect model']);
    // off: no cache read or written
    expect(await load(file, null)).toEqual({ fromCache: false, says: 'A', saved: false });
  });

  it('a cache of another bundle of the same length is not used: the new text runs', async () => {
    const file = script('b.cjs', '1234abcd', 'A'), cache = `${file}.cache`;
    await load(file, cache);
    // a rebuild: same length, another build id and text
    script('b.cjs', '5678abcd', 'B');
    expect(await load(file, cache)).toEqual({ fromCache: false, says: 'B', saved: true });
    // the same build id but an edited file (another modification time): not used either
    const file2 = script('c.cjs', '1234abcd', 'A'), cache2 = `${file2}.cache`;
    await load(file2, cache2);
    script('c.cjs', '1234abcd', 'C');
    utimesSync(file2, new Date(), new Date(Date.now() + 5000));
    expect(await load(file2, cache2)).toEqual({ fromCache: false, says: 'C', saved: true });
  });

  it('a damaged cache is rejected (V8 checksums it), a broken header ignored: the script compiles from its text', async () => {
    const file = script('d.cjs', '1234abcd', 'D'), cache = `${file}.cache`;
    for (const junk of [Buffer.alloc(0), Buffer.from([1, 2, 3]), Buffer.from('\u00ff\u00ff\u00ff\u00ff{"build":'), Buffer.concat([Buffer.from([10, 0, 0, 0]), Buffer.from('not json!!'), Buffer.alloc(64, 7)])]) {
      writeFileSync(cache, junk);
      expect(await load(file, cache)).toEqual({ fromCache: false, says: 'D', saved: true });
    }
    // a good header over V8 data with one byte flipped, and over garbage: without the checksum V8
    // accepted the first and crashed on the second (segmentation fault)
    const good = readFileSync(cache), n = 4 + good.readUInt32LE(0);
    expect(await load(file, cache)).toEqual({ fromCache: true, says: 'D', saved: false });
    const flipped = Buffer.from(good);
    flipped[good.length - 10] ^= 0xff;
    for (const bad of [flipped, Buffer.concat([good.subarray(0, n + 64), Buffer.alloc(good.length - n - 64, 0x5a)])]) {
      writeFileSync(cache, bad);
      expect(await load(file, cache)).toEqual({ fromCache: false, says: 'D', saved: true });
    }
  });

  it('a script without a build id is never cached; an unwritable cache path is no error', async () => {
    const noId = join(dir, 'e.cjs');
    writeFileSync(noId, 'module.exports.says = () => "E";\n');
    expect(buildId(readFileSync(noId, 'latin1'))).toBe('');
    expect(await load(noId, `${noId}.cache`)).toEqual({ fromCache: false, says: 'E', saved: false });
    expect(existsSync(`${noId}.cache`)).toBe(false);
    const file = script('f.cjs', '1234abcd', 'F');
    expect(await load(file, join(dir, 'f.cjs', 'under-a-file', 'cache'))).toEqual({ fromCache: false, says: 'F', saved: false });
  });
});

describe('the built CLI through its code cache', () => {
  const cacheFile = join(root, 'dist', 'cli', 'cli.cjs.cache');
  const bare = { ...process.env, ELASTIC_FFD_CODE_CACHE: '0' };

  it('the bundle is ASCII, strict, calls no import() and carries its build id', () => {
    const text = readFileSync(join(root, 'dist', 'cli', 'cli.cjs'), 'latin1');
    expect(/[^\x00-\x7f]/.test(text)).toBe(false);
    expect(buildId(text)).toMatch(/^[0-9a-f]{32}$/);
    expect(text.split('\n')[1]).toBe('"use strict";');
    expect(text).not.toMatch(/[^\w$.]import\(\s*["'`]/);
  });

  it('the bundle reads the kernels from dist/cli/kernels.wasm: the bytes kernels-wasm.ts embeds, no base64 copy in the script', async () => {
    const { KERNELS_WASM_BASE64 } = await import('../../src/core/wasm/kernels-wasm.ts');
    const { decodeBase64 } = await import('../../src/core/wasm/runtime.ts');
    const wasm = readFileSync(join(root, 'dist', 'cli', 'kernels.wasm'));
    expect(Buffer.from(decodeBase64(KERNELS_WASM_BASE64)).equals(wasm)).toBe(true);
    const text = readFileSync(join(root, 'dist', 'cli', 'cli.cjs'), 'latin1');
    expect(text).not.toContain(KERNELS_WASM_BASE64.slice(0, 100));
    // the script reads that file: without it the command cannot start
    // (in a folder whose path has a space and a '%20': the bundle and its cache are found by path, not URL)
    const copy = mkdtempSync(join(dir, 'no wasm %20-'));
    mkdirSync(join(copy, 'bin'));
    cpSync(join(root, 'dist'), join(copy, 'dist'), { recursive: true });
    rmSync(join(copy, 'dist', 'cli', 'cli.cjs.cache'), { force: true });
    copyFileSync(bin, join(copy, 'bin', 'elastic-ffd.mjs'));
    const ok = await run(process.execPath, [join(copy, 'bin', 'elastic-ffd.mjs'), 'inspect', '--builtin'], { cwd: copy, maxBuffer: 16 << 20 });
    expect(ok.stdout).toMatch(/built-in character 'builtin'/);
    expect(header(join(copy, 'dist', 'cli', 'cli.cjs.cache')).workloads).toEqual(['inspect']);
    rmSync(join(copy, 'dist', 'cli', 'kernels.wasm'));
    const err = await run(process.execPath, [join(copy, 'bin', 'elastic-ffd.mjs'), 'inspect', '--builtin'], { cwd: copy, env: bare }).then(() => null, (e: { code: number; stderr: string }) => e);
    expect(err?.code).not.toBe(0);
    expect(err?.stderr).toMatch(/kernels\.wasm/);
  });

  const cases: [string, string[]][] = [['--builtin', ['inspect', '--builtin']]];
  if (HAVE_MODELS) cases.push(['CesiumMan.glb', ['inspect', modelPath('CesiumMan.glb')]], ['SimpleSkin.gltf --json', ['inspect', modelPath('SimpleSkin.gltf'), '--json']]);
  it.each(cases)('inspect %s prints the same with no cache, writing one, reading it, and from the sources', async (_, argv) => {
    const source = await captureCli(argv);
    expect(source.code).toBe(0);
    const opts = { cwd: root, maxBuffer: 16 << 20 };
    const off = await run(process.execPath, [bin, ...argv], { ...opts, env: bare });
    rmSync(cacheFile, { force: true });
    const writing = await run(process.execPath, [bin, ...argv], opts);
    expect(existsSync(cacheFile)).toBe(true);
    const reading = await run(process.execPath, [bin, ...argv], opts);
    for (const r of [off, writing, reading]) {
      expect(r.stdout).toBe(`${source.out}\n`);
      expect(r.stderr).toBe('');
    }
  });

  it('bad input through the bundle: the project\'s own error naming the file, exit 1, the same as from the sources', async () => {
    for (const argv of [['inspect', join(dir, 'missing.glb')], ['inspect', join(dir, 'not-a-model.txt')]]) {
      const source = await captureCli(argv);
      const err = await run(process.execPath, [bin, ...argv], { cwd: root }).then(() => null, (e: { code: number; stderr: string; stdout: string }) => e);
      expect(err?.code).toBe(1);
      expect(err?.stdout).toBe('');
      expect(err?.stderr).toBe(`${source.err}\n`);
      expect(err?.stderr).toMatch(/^elastic-ffd inspect: .*(missing\.glb: cannot read the file|not-a-model\.txt: expected a \.glb or \.gltf file)/);
    }
  });

  it('a broken cache next to the bundle is ignored (the same output) and replaced by a good one', async () => {
    const want = await run(process.execPath, [bin, 'inspect', '--builtin'], { cwd: root, env: bare, maxBuffer: 16 << 20 });
    writeFileSync(cacheFile, Buffer.alloc(4096, 0x41));
    const got = await run(process.execPath, [bin, 'inspect', '--builtin'], { cwd: root, maxBuffer: 16 << 20 });
    expect(got.stdout).toBe(want.stdout);
    expect(got.stderr).toBe('');
    const h = header(cacheFile);
    expect(h.build).toBe(buildId(readFileSync(join(root, 'dist', 'cli', 'cli.cjs'), 'latin1')));
    expect(h.workloads).toEqual(['inspect']);
  });
});
