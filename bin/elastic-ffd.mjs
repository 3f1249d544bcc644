#!/usr/bin/env node
// Entry point of the `elastic-ffd` command: runs the built CLI (plain
// JavaScript in dist/cli/, built by `npm run build`, which npm's `prepare` runs
// on `npm ci` / `npm install`). `--help` and unknown commands load the
// dispatcher alone (dist/cli/main.js, a few KB); a command runs the whole CLI
// as one script (dist/cli/cli.cjs) through V8's code cache (dist/cli/cli.cjs.cache,
// written next to it after a run; cli/code-cache.ts has the design note;
// ELASTIC_FFD_CODE_CACHE=0 turns the cache off). In a checkout that was never
// built it says how to build it; with ELASTIC_FFD_FROM_SOURCE=1 it runs the
// TypeScript sources through tsx instead (a devDependency: development only,
// slower to start).
const argv = process.argv.slice(2);
const fromSource = process.env.ELASTIC_FFD_FROM_SOURCE === '1';
let main, COMMAND_NAMES;
if (fromSource) {
  const { register } = await import('tsx/esm/api');
  register();
  ({ main } = await import('../cli/main.ts'));
} else {
  try {
    ({ main, COMMAND_NAMES } = await import('../dist/cli/main.js'));
  } catch (e) {
    if (e?.code !== 'ERR_MODULE_NOT_FOUND' || !String(e.message).includes('dist')) throw e;
    console.error("elastic-ffd: the command line is not built (no dist/cli/main.js): run 'npm run build' in the package folder (npm ci does it too)");
    process.exit(1);
  }
}
if (!fromSource && COMMAND_NAMES.includes(argv[0])) {
  const [{ loadCachedScript }, { fileURLToPath }] = await Promise.all([import('../dist/cli/code-cache.js'), import('node:url')]);
  const file = fileURLToPath(new URL('../dist/cli/cli.cjs', import.meta.url));
  const cli = loadCachedScript(file, process.env.ELASTIC_FFD_CODE_CACHE === '0' ? null : `${file}.cache`);
  process.exitCode = await cli.exports.main(argv);
  // what the cache holds: the command, and whether it read a model file (the glTF reader's functions); written
  // only after a command that did its work (exit 0, no --help): a cache is not rewritten for a workload it names,
  // so one made by a usage text or an error path would stand for every later run of that command
  // (test/cli/code-cache.test.ts)
  if (process.exitCode === 0 && !argv.slice(1).some((a) => a === '--help' || a === '-h')) cli.save(`${argv[0]}${argv.some((a) => /\.(glb|gltf)$/i.test(a)) ? ' model' : ''}`);
} else {
  process.exitCode = await main(argv);
}
// Exit once stdout and stderr have taken everything written: what node would still do here is
// V8's housekeeping, mostly an incremental mark-compact of the heap finished before exit
// (10-27 ms between main's end and the exit event on inspect CesiumMan.glb, --trace-gc).
// A stream that could not take the output (a full disk: ENOSPC) makes the exit non-zero, with a
// line on stderr (when stderr itself still works); a reader that went away (EPIPE: `| head`) is not
// an error of ours (test/cli/build.test.ts). Also after --help, no command or an unknown one (the
// dispatcher alone), and from the sources.
let open = 2, stderrOk = true;
const flushed = (err) => {
  if (err && err.code !== 'EPIPE') {
    process.exitCode = 1;
    if (stderrOk) process.stderr.write(`elastic-ffd: the output could not be written (${err.code ?? 'write error'}): it is incomplete\n`);
  }
  if (--open === 0) process.exit();
};
process.stderr.write('', (err) => { if (err) stderrOk = false; flushed(err); });
process.stdout.write('', flushed);
