#!/usr/bin/env node
// Entry point of the `elastic-ffd` command: loads the built CLI (dist/cli/main.js,
// plain JavaScript, built by `npm run build`, which npm's `prepare` runs on
// `npm ci` / `npm install`). In a checkout that was never built it says how to
// build it; with ELASTIC_FFD_FROM_SOURCE=1 it runs the TypeScript sources
// through tsx instead (a devDependency: development only, slower to start).
const fromSource = process.env.ELASTIC_FFD_FROM_SOURCE === '1';
let main;
if (fromSource) {
  const { register } = await import('tsx/esm/api');
  register();
  ({ main } = await import('../cli/main.ts'));
} else {
  try {
    ({ main } = await import('../dist/cli/main.js'));
  } catch (e) {
    if (e?.code !== 'ERR_MODULE_NOT_FOUND' || !String(e.message).includes('dist')) throw e;
    console.error("elastic-ffd: the command line is not built (no dist/cli/main.js): run 'npm run build' in the package folder (npm ci does it too)");
    process.exit(1);
  }
}
process.exitCode = await main(process.argv.slice(2));
