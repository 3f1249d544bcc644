// The built CLI's `bench` runs a deform-pool case: `elastic-ffd bench --quick`
// has the paper workload on the pool (bench/suites/workload.ts: 1 worker, the
// smallest pool case; the million's pool cases are not in --quick), so the
// bundled worker script (dist/cli/node-worker.js, scripts/build-cli.mjs) is
// started by the built JavaScript, with tsx unavailable (the hook below also
// reaches the worker: worker_threads inherit the process's --import). The
// record must say what the README's pool figures rely on: `workers`, the
// pool's `threads` (the calling one included) and, under --cpu, `clock:
// 'wall'` (CPU time would add the threads up). The CLI is built by the test
// run's globalSetup (test/helpers/cli-global.ts), as for test/cli/build.test.ts.
// Seen failing: with the worker's script left out of the build
// (scripts/build-cli.mjs without its entry: exit 1), and with the harness's
// per-case clock ignored (bench/harness.ts `c.clock !== 'wall'` dropped:
// "clock": "cpu"). Without the script the pool says so in the project's words
// (src/parallel/node.ts; it printed Node's "Cannot find module" before).
import { execFile } from 'node:child_process';
import { cpSync, mkdirSync, mkdtempSync, rmSync } from 'node:fs';
import { join } from 'node:path';
import { promisify } from 'node:util';
import { describe, expect, it } from 'vitest';
import { NO_TSX } from '../helpers/no-tsx.ts';

const root = join(import.meta.dirname, '..', '..');
const bin = join(root, 'bin', 'elastic-ffd.mjs');
const run = promisify(execFile);


describe('the built CLI: bench', () => {
  it("runs a deform-pool case (--quick --filter workers=, one timed run): its record says workers=1, threads=2 and clock 'wall' under --cpu", { timeout: 120_000 }, async () => {
    const r = await run(process.execPath, ['--import', NO_TSX, bin, 'bench', '--json', '--cpu', '--quick', '--runs', '1', '--filter', 'workers='], { cwd: root, maxBuffer: 16 << 20 });
    const records = JSON.parse(r.stdout) as { name: string; params: Record<string, unknown>; median: number; unit: string; runs: number; suite: string; clock?: string }[];
    expect(records.length).toBeGreaterThan(0);
    for (const rec of records) {
      expect(rec).toMatchObject({ suite: 'workload', unit: 'ms', runs: 1, clock: 'wall' });
      expect(rec.params.workers).toBe(1);
      expect(rec.params.threads).toBe(2); // the pool really split the vertices: a worker thread started and counted itself ready
      expect(rec.median).toBeGreaterThan(0);
      expect(Number.isFinite(rec.median)).toBe(true);
    }
    expect(records.map((rec) => rec.name)).toContain('paper-workload');
  });

  it("a build without the worker's script: the pool case refuses in the project's words (the script's path, 'npm run build'), exit 1, no JSON", { timeout: 120_000 }, async () => {
    // a copy of bin/ and dist/ inside the package (test-output/), so that its imports resolve as the real one's do
    mkdirSync(join(root, 'test-output'), { recursive: true });
    const dir = mkdtempSync(join(root, 'test-output', 'bench-no-worker-'));
    try {
      cpSync(join(root, 'bin'), join(dir, 'bin'), { recursive: true });
      cpSync(join(root, 'dist'), join(dir, 'dist'), { recursive: true, filter: (src) => !src.endsWith('node-worker.js') });
      const err = await run(process.execPath, [join(dir, 'bin', 'elastic-ffd.mjs'), 'bench', '--json', '--quick', '--runs', '1', '--filter', 'workers='], { cwd: dir }).then(
        () => null,
        (e: { code: number; stderr: string; stdout: string }) => e,
      );
      expect(err?.code).toBe(1);
      expect(err?.stdout).toBe('');
      expect(err?.stderr).toMatch(/^elastic-ffd bench: createNodeDeformPool: a worker thread could not start: its script .*dist\/cli\/node-worker\.js is missing \(an incomplete build: run 'npm run build'\)/);
      expect(err?.stderr).not.toMatch(/Cannot find module|MODULE_NOT_FOUND|\n\s+at /);
    } finally {
      rmSync(dir, { recursive: true, force: true });
    }
  });
});
