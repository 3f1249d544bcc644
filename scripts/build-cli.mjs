#!/usr/bin/env node
// Builds the command line into dist/cli/ (what bin/elastic-ffd.mjs loads), so
// that the CLI starts as plain JavaScript instead of compiling TypeScript at
// every start. Run by npm's `prepare` (so `npm ci` on a clone builds it) and by
// `npm run build`; the test run builds it too (test/helpers/cli-global.ts).
//
// esbuild (a devDependency) bundles cli/main.ts and what it imports from src/
// and bench/ as ES modules for Node 20, one chunk per sub-command and shared
// chunks (`splitting`), so `elastic-ffd --help` loads main.js alone and a
// command loads only its own code. The package's own entries
// (elastic-ffd/core, ...) are bundled; its dependencies (@gltf-transform/core)
// stay imports, resolved from node_modules at run time. Written to a temporary
// folder next to dist/cli and renamed into place, so that a failed build
// leaves the previous one whole. Takes ~0.1 s of CPU.
import { build } from 'esbuild';
import { existsSync, readFileSync, renameSync, rmSync } from 'node:fs';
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
    entryPoints: { main: 'cli/main.ts', 'node-worker': 'src/parallel/node-worker.ts' },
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
