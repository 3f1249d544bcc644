// A module hook for `node --import`: under it any import of tsx fails, as where it is not installed
// (the built CLI must run without it: test/cli/build.test.ts, test/cli/bench.test.ts).
export const NO_TSX =
  'data:text/javascript,' +
  encodeURIComponent(
    `import { register } from 'node:module';
register('data:text/javascript,' + encodeURIComponent("export async function resolve(s, c, next) { if (/^tsx(\\\\/|$)/.test(s)) throw Object.assign(new Error('tsx is not installed here'), { code: 'ERR_MODULE_NOT_FOUND' }); return next(s, c); }"));`,
  );
