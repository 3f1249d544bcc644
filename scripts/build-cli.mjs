#!/usr/bin/env node
// Builds the command line into dist/cli/ (what bin/elastic-ffd.mjs loads), so
// that the CLI starts as plain JavaScript instead of compiling TypeScript at
// every start. Run by npm's `prepare` (so `npm ci` on a clone builds it) and by
// `npm run build`; the test run builds it too (test/helpers/cli-global.ts).
//
// esbuild (a devDependency) bundles cli/main.ts and what it imports from src/
// and bench/ as ES modules for Node 20, one chunk per sub-command and shared
// chunks (`splitting`): `elastic-ffd --help` loads main.js alone, the deform
// pool's worker script (node-worker.js) runs from these chunks, and so does a
// program that imports dist/cli/main.js and calls main(). The package's own
// entries (elastic-ffd/core, ...) are bundled; its dependencies
// (@gltf-transform/core) stay imports, resolved from node_modules at run
// time. code-cache.js is cli/code-cache.ts for the bin. Written to a temporary
// folder next to dist/cli and renamed into place, so that a failed build
// leaves the previous one whole (and no code cache of the old bundle).
//
// The commands themselves run from a second build of the same sources:
// dist/cli/cli.cjs, the whole CLI as one CommonJS script with its
// dependencies bundled in, which bin/elastic-ffd.mjs runs through V8's code
// cache (cli/code-cache.ts has the design note: Node 20 caches no ES
// modules). That script calls no import() (a vm.Script cannot; esbuild turns
// them into require()), its import.meta.url is its own file URL, it is ASCII
// (read as latin1, faster than UTF-8), and its first line carries a build id,
// a hash of its text, that a code cache must match. In it, the WebAssembly
// kernels' base64 module (src/core/wasm/kernels-wasm.ts, 0.6 MB of string
// literals) is replaced by one that hands the runtime a reader of the same
// bytes in dist/cli/kernels.wasm (src/core/wasm/module-source.ts), written
// here from that module's own string: the script and its code cache are ~40%
// smaller, and the bytes are read when the kernels are first used, neither
// made into base64 at the start nor decoded back in JavaScript.
// Takes ~0.2 s of CPU (/usr/bin/time, esbuild's process included).
import { build } from 'esbuild';
import { createHash } from 'node:crypto';
import { existsSync, readFileSync, renameSync, rmSync, writeFileSync } from 'node:fs';
import { dirname, join } from 'node:path';
import { fileURLToPath } from 'node:url';

const root = join(dirname(fileURLToPath(import.meta.url)), '..');
const out = join(root, 'dist', 'cli');
const tmp = `${out}.tmp-${process.pid}`;
const quiet = process.argv.includes('--quiet');
const pkg = JSON.parse(readFileSync(join(root, 'package.json'), 'utf8'));
const externals = [...Object.keys(pkg.dependencies ?? {}), ...Object.keys(pkg.peerDependencies ?? {}), ...Object.keys(pkg.devDependencies ?? {})].flatMap((n) => [n, `${n}/*`]);

try {
  await build({
    absWorkingDir: root,
    // the deform pool's worker script (src/parallel/node.ts starts ./node-worker.js next to its chunk: `bench` runs the pool)
    entryPoints: { main: 'cli/main.ts', 'node-worker': 'src/parallel/node-worker.ts', 'code-cache': 'cli/code-cache.ts' },
    outdir: tmp,
    bundle: true,
    splitting: true,
    format: 'esm',
    platform: 'node',
    target: 'node20',
    // The package's own entries (elastic-ffd/core, /io, ...) are bundled; its
    // dependencies stay imports (resolved from node_modules at run time).
    external: externals,
    legalComments: 'none',
    logLevel: 'warning',
  });
  // the kernels' bytes, from the module the sources use (its exports: exactly KERNELS_WASM_BASE64)
  const kernelsModule = join(root, 'src', 'core', 'wasm', 'kernels-wasm.ts');
  const k = await build({ absWorkingDir: root, entryPoints: [kernelsModule], bundle: true, write: false, format: 'cjs', platform: 'neutral', logLevel: 'warning' });
  const km = { exports: {} };
  new Function('module', 'exports', k.outputFiles[0].text)(km, km.exports);
  if (Object.keys(km.exports).join() !== 'KERNELS_WASM_BASE64' || typeof km.exports.KERNELS_WASM_BASE64 !== 'string') {
    throw new Error(`src/core/wasm/kernels-wasm.ts no longer exports just the string KERNELS_WASM_BASE64 (it exports ${Object.keys(km.exports).join(', ')}): update scripts/build-cli.mjs`);
  }
  const wasm = Buffer.from(km.exports.KERNELS_WASM_BASE64, 'base64');
  if (wasm.toString('base64').replace(/=+$/, '') !== km.exports.KERNELS_WASM_BASE64.replace(/=+$/, '')) throw new Error('src/core/wasm/kernels-wasm.ts: not canonical base64');
  writeFileSync(join(tmp, 'kernels.wasm'), wasm);
  const kernelsFromFile = {
    name: 'kernels-from-file',
    setup(b) {
      b.onLoad({ filter: /[\\/]src[\\/]core[\\/]wasm[\\/]kernels-wasm\.ts$/ }, () => ({
        loader: 'js',
        // The runtime takes the bytes from the source set here (src/core/wasm/module-source.ts), read on
        // the kernels' first use; the string is never read. statSync: a missing file, or one of another
        // size than the one written here (a truncated copy), stops the script at its start with a line on
        // stderr naming the file, exit 1 (not a silent fall back to the JS kernels: a module that does
        // not validate reads there as an engine without SIMD; nor a Node stack trace:
        // test/cli/kernels-file.test.ts).
        resolveDir: join(root, 'src', 'core', 'wasm'),
        contents: [
          'import { setKernelsModuleSource } from "./module-source.ts";',
          'const fs = require("node:fs"), file = require("node:path").join(__dirname, "kernels.wasm");',
          'let size = -1;',
          'try { size = fs.statSync(file).size; } catch {}',
          `if (size !== ${wasm.length}) {`,
          `  process.stderr.write("elastic-ffd: " + file + ": " + (size < 0 ? "not found" : size + " bytes, expected ${wasm.length}") + " (the WebAssembly kernels of the built command line): run 'npm run build' in the package folder\\n");`,
          '  process.exit(1);',
          '}',
          'setKernelsModuleSource(() => fs.readFileSync(file));',
          'export const KERNELS_WASM_BASE64 = "";',
        ].join('\n'),
      }));
    },
  };
  const peerAndDev = [...Object.keys(pkg.peerDependencies ?? {}), ...Object.keys(pkg.devDependencies ?? {})].flatMap((n) => [n, `${n}/*`]);
  const one = await build({
    absWorkingDir: root,
    entryPoints: ['cli/main.ts'],
    outfile: join(tmp, 'cli.cjs'),
    write: false,
    bundle: true,
    format: 'cjs',
    platform: 'node',
    target: 'node20',
    // import('x') -> Promise.resolve().then(() => require('x')): a vm.Script has no import() in Node 20
    supported: { 'dynamic-import': false },
    define: { 'import.meta.url': '__elastic_ffd_import_meta_url' },
    // the dependencies (@gltf-transform/core) are bundled, so that the code cache holds them too
    external: peerAndDev,
    plugins: [kernelsFromFile],
    charset: 'ascii',
    legalComments: 'none',
    logLevel: 'warning',
  });
  // charset 'ascii' escapes strings, regular expressions and identifiers; what is left outside ASCII is in comments
  const body = one.outputFiles[0].text.replace(/[^\x00-\x7f]/g, '?');
  if (!body.startsWith('"use strict";\n')) throw new Error('the CommonJS build does not start with "use strict"');
  // after the directive, so that the script stays strict (as its ES module sources are)
  const text = `"use strict";\nvar __elastic_ffd_import_meta_url = require("node:url").pathToFileURL(__filename).href;\n${body.slice(14)}`;
  const id = createHash('sha256').update(text).digest('hex').slice(0, 32);
  writeFileSync(join(tmp, 'cli.cjs'), `// elastic-ffd build ${id}\n${text}`);
  const old = `${out}.old-${process.pid}`;
  if (existsSync(out)) renameSync(out, old);
  renameSync(tmp, out);
  rmSync(old, { recursive: true, force: true });
  if (!quiet) console.log(`elastic-ffd: built ${out}`);
} catch (e) {
  rmSync(tmp, { recursive: true, force: true });
  console.error(`elastic-ffd: building the CLI failed: ${e instanceof Error ? e.message : String(e)}`);
  process.exit(1);
}
