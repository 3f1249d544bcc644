// Review (s7-rev3) of bin/elastic-ffd.mjs's full-disk exit (eb80547): the check was only on the path that runs
// a command through the bundle; `elastic-ffd --help` and `elastic-ffd` alone (the dispatcher, dist/cli/main.js)
// printed into /dev/full and exited 0. Now the same: exit 1 with one line on stderr; `| head` stays no error.
// Seen failing on eb80547's bin (exit 0, stderr empty).
import { spawnSync } from 'node:child_process';
import { existsSync } from 'node:fs';
import { join } from 'node:path';
import { describe, expect, it } from 'vitest';

const root = join(import.meta.dirname, '..', '..');
const bin = join(root, 'bin', 'elastic-ffd.mjs');

describe('bin: output that cannot be written, dispatcher paths (review)', () => {
  for (const args of ['--help', '']) {
    it(`elastic-ffd ${args || '(no arguments)'} > /dev/full: exit 1 saying so; | head: exit 0`, () => {
      if (!existsSync('/dev/full')) { console.warn('[bin-flush] no /dev/full here: skipped'); return; }
      const full = spawnSync('sh', ['-c', `"${process.execPath}" "${bin}" ${args} > /dev/full`], { cwd: root, encoding: 'utf8' });
      expect(full.stderr).toMatch(/^elastic-ffd: the output could not be written \(ENOSPC\): it is incomplete\n$/);
      expect(full.status).toBe(1);
      const piped = spawnSync('bash', ['-c', `"${process.execPath}" "${bin}" ${args} | head -c 10 >/dev/null; echo "\${PIPESTATUS[0]}"`], { cwd: root, encoding: 'utf8' });
      expect(piped.stderr).toBe('');
      expect(piped.stdout.trim()).toBe(args === '' ? String(spawnSync(process.execPath, [bin], { cwd: root }).status) : '0');
    });
  }
});
