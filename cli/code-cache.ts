/**
 * Loads the built command line (dist/cli/cli.cjs, one CommonJS script) through
 * V8's code cache: Node 20 has no compile cache for ES modules
 * (module.enableCompileCache is Node 22), but `vm.Script` takes `cachedData`,
 * the bytecode of every function a previous run compiled. With it a command
 * skips parsing and compiling the 1.0 MB script and every function it calls
 * lazily.
 *
 * Design note (speed; README "The command line and the test suite" has the
 * figures and commands):
 * - Why: the command's start compiled its modules (compileSourceTextModule
 *   was the largest item of a CPU profile of `inspect CesiumMan.glb`, ~37 of
 *   500 ms) and then each function as it first ran. Measured at 18:39 UTC
 *   (2026-12-18, the 2-core AMD EPYC, load ~7, median of 11 runs): loading
 *   the script 24.6 ms without the cache, 11.2 ms with it; the whole
 *   `inspect CesiumMan.glb` 420 -> 370 ms of CPU (scripts' /usr/bin/time).
 * - Safety: a cache is used only when its header names this exact bundle:
 *   the build id the build wrote on the bundle's first line (a hash of its
 *   text), the bundle's size and modification time, the Node version, V8
 *   version and architecture. V8 checks its own version and flags again and
 *   may still reject it (`cachedDataRejected`); then the script compiles from
 *   source as without a cache. V8 by itself runs the old code of a cache made
 *   for another text of the same length, and in release builds it neither
 *   writes nor checks a checksum: a flipped byte was accepted and a garbled
 *   payload crashed node (segmentation fault). So the cache is written and
 *   read with V8's `--verify-snapshot-checksum` switched on around the two
 *   calls (and off again), which makes V8 checksum the payload and reject a
 *   damaged one (test/cli/inspect-code-cache.test.ts plants both). A cache
 *   never changes what runs, only whether V8 compiles it again: the output is
 *   the same with and without one (the same test compares them, and with
 *   the output of the sources).
 * - Writing: after a run that had no usable cache, or ran a kind of work the
 *   cache was not made from (`workload`: the command and whether it read a
 *   model file), and did its work (bin/elastic-ffd.mjs: exit 0, no --help; a
 *   usage text or an error path would stand for that workload), the cache is rewritten with what this run compiled, to a
 *   temporary file renamed into place (a concurrent run reads the old or the
 *   new file, never half of one). Any failure (a read-only install, a full
 *   disk) leaves things as they were, silently: the cache is an optimisation.
 *   The temporary file is opened before the cache is made, so a folder that
 *   cannot be written costs the failed open, not V8's serialisation (7-20 ms).
 *   It lives only next to the bundle, never in a shared temporary folder (a
 *   planted cache would be planted code).
 * - `ELASTIC_FFD_CODE_CACHE=0` turns it off (no read, no write).
 */
import { createRequire } from 'node:module';

// require, not ES imports: the ES facade of node:fs reads every export, which
// loads fs's streams (~6 ms measured in a CPU profile of inspect)
const require = createRequire(import.meta.url);
const fs = require('node:fs') as typeof import('node:fs');
const vm = require('node:vm') as typeof import('node:vm');
const v8 = require('node:v8') as typeof import('node:v8');
const { dirname } = require('node:path') as typeof import('node:path');

/** The header the cache file starts with (after a 4-byte little-endian length). */
interface CacheHeader {
  build: string;
  size: number;
  mtimeMs: number;
  node: string;
  v8: string;
  arch: string;
  /** The kinds of work whose functions the cache holds (see `save`). */
  workloads: string[];
}

export interface CachedScript {
  /** `module.exports` of the script. */
  exports: Record<string, unknown>;
  /** Whether a cache was read and V8 accepted it. */
  fromCache: boolean;
  /**
   * Writes the cache when this run had none it could use or did work it was
   * not made from. Never throws; returns whether it wrote.
   */
  save(workload: string): boolean;
}

/** The build id on the first line of a bundle (`// elastic-ffd build <id>`), or '' when there is none. */
export function buildId(source: string): string {
  const m = /^\/\/ elastic-ffd build ([0-9a-f]+)\n/.exec(source.slice(0, 80));
  return m ? m[1] : '';
}

/** `f()` with V8 writing and checking code cache checksums (see the design note). */
function withChecksums<T>(f: () => T): T {
  v8.setFlagsFromString('--verify-snapshot-checksum');
  try {
    return f();
  } finally {
    v8.setFlagsFromString('--no-verify-snapshot-checksum');
  }
}

function readHeader(bytes: Buffer): { header: CacheHeader; data: Buffer } | null {
  if (bytes.length < 4) return null;
  const n = bytes.readUInt32LE(0);
  if (n > 4096 || 4 + n > bytes.length) return null;
  try {
    const header = JSON.parse(bytes.toString('utf8', 4, 4 + n)) as CacheHeader;
    return Array.isArray(header.workloads) ? { header, data: bytes.subarray(4 + n) } : null;
  } catch {
    return null;
  }
}

/**
 * Runs the CommonJS script `file` (as Node would a .cjs module: `require`,
 * `module`, `exports`, `__filename`, `__dirname`) with the code cache
 * `cacheFile` (null: none). The script must not call `import()` (a vm.Script
 * cannot in Node 20 without a flag; the build turns them into `require`).
 */
export function loadCachedScript(file: string, cacheFile: string | null): CachedScript {
  // the build writes the bundle in ASCII (scripts/build-cli.mjs), so latin1 reads it as UTF-8 would, faster
  const source = fs.readFileSync(file, 'latin1');
  const stat = fs.statSync(file);
  const want: Omit<CacheHeader, 'workloads'> = {
    build: buildId(source), size: stat.size, mtimeMs: stat.mtimeMs,
    node: process.version, v8: process.versions.v8, arch: process.arch,
  };
  let cached: { header: CacheHeader; data: Buffer } | null = null;
  if (cacheFile && want.build) {
    try {
      cached = readHeader(fs.readFileSync(cacheFile));
    } catch {
      cached = null; // absent or unreadable: compile from source
    }
    const h = cached?.header;
    if (h && (h.build !== want.build || h.size !== want.size || h.mtimeMs !== want.mtimeMs || h.node !== want.node || h.v8 !== want.v8 || h.arch !== want.arch)) cached = null;
  }
  const wrapper = `(function (exports, require, module, __filename, __dirname) {${source}\n})`;
  const script = withChecksums(() => new vm.Script(wrapper, { filename: file, cachedData: cached?.data }));
  const fromCache = !!cached && !script.cachedDataRejected;
  const mod = { exports: {} as Record<string, unknown> };
  (script.runInThisContext() as (...a: unknown[]) => void)(mod.exports, createRequire(file), mod, file, dirname(file));
  const had = fromCache ? cached!.header.workloads : [];
  return {
    exports: mod.exports,
    fromCache,
    save(workload: string): boolean {
      if (!cacheFile || !want.build || had.includes(workload)) return false;
      const tmp = `${cacheFile}.tmp-${process.pid}`;
      // the file opened before the cache is made: where it cannot be written (a read-only install) nothing is
      // serialised for nothing (createCachedData: 7-20 ms for the CLI bundle, test/cli/code-cache.test.ts)
      let fd = -1;
      try {
        fd = fs.openSync(tmp, 'w');
      } catch {
        return false;
      }
      try {
        const header = Buffer.from(JSON.stringify({ ...want, workloads: [...had, workload] } satisfies CacheHeader), 'utf8');
        const len = Buffer.alloc(4);
        len.writeUInt32LE(header.length, 0);
        fs.writeFileSync(fd, Buffer.concat([len, header, withChecksums(() => script.createCachedData())]));
        fs.closeSync(fd);
        fd = -1;
        fs.renameSync(tmp, cacheFile);
        return true;
      } catch {
        try { if (fd >= 0) fs.closeSync(fd); } catch { /* closed */ }
        try { fs.rmSync(tmp, { force: true }); } catch { /* nothing to clean */ }
        return false;
      }
    },
  };
}
