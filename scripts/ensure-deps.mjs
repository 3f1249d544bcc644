// Installs the locked dependencies when node_modules is missing or stale, so that
// `npm start` and `npm test` work on a fresh clone with no other step.
// Stale: a package of package-lock.json (other than an optional one, which npm
// installs for some platforms only) that node_modules does not hold at the
// locked version, or one that it holds at another version, read from npm's own
// record of the install (node_modules/.package-lock.json). Not file times: a
// checkout (git clone, git worktree add, git switch) gives package-lock.json a
// new time without changing it. A node_modules that is a symbolic link (a
// checkout sharing another's install) is never reinstalled from here: `npm ci`
// would empty the folder it points to, under the feet of its owner.
import { existsSync, lstatSync, readFileSync } from 'node:fs';
import { execSync } from 'node:child_process';
import { fileURLToPath } from 'node:url';
import { dirname, join } from 'node:path';

const root = join(dirname(fileURLToPath(import.meta.url)), '..');
const modules = join(root, 'node_modules');
const marker = join(modules, '.package-lock.json');
const lock = join(root, 'package-lock.json');

/** Why node_modules does not match the lock file, or null when it does. */
function staleness() {
  if (!existsSync(marker)) return 'node_modules is missing or was not installed by npm';
  const want = JSON.parse(readFileSync(lock, 'utf8')).packages ?? {};
  const have = JSON.parse(readFileSync(marker, 'utf8')).packages ?? {};
  for (const [path, p] of Object.entries(want)) {
    if (path === '' || p.link) continue;
    if (have[path] ? have[path].version !== p.version : !p.optional) return `${path} is not at the locked version ${p.version}`;
  }
  for (const [path, p] of Object.entries(have)) if (want[path]?.version !== p.version) return `${path} ${p.version} is not in package-lock.json`;
  return null;
}

const why = staleness();
if (why) {
  if (existsSync(modules) && lstatSync(modules).isSymbolicLink()) {
    console.warn(`[elastic-ffd] node_modules is a link to a shared install and does not match package-lock.json (${why}): not reinstalling it from here; run npm ci where it points, or give this checkout its own node_modules`);
  } else {
    console.log(`[elastic-ffd] installing dependencies (npm ci): ${why}`);
    execSync('npm ci --no-audit --no-fund', { cwd: root, stdio: 'inherit' });
  }
}
