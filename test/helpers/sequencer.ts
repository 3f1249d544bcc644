/**
 * vitest sequencer: the slowest files start first. On 2 cores the suite's wall
 * time is bounded below by its longest file, and a long file that starts last
 * runs alone at the end: vitest's own order on a clean clone (no results
 * cache) is by file size, which put test/typecheck.test.ts (19 lines, 25 s of
 * tsc CPU) and the allocation test's child processes at the very end of the
 * run (measured: typecheck started at 527 s of a 617 s run).
 *
 * SLOW: the files that take the longest, in seconds of wall time in one
 * clean-clone `bash .ci/run` on the 2-core AMD EPYC with the machine
 * otherwise quiet (a run of main at dbecb84, 2026-12-18 10:44 UTC,
 * vitest 199.6 s; the JSON reporter's per-file start and end), except the
 * allocation test, changed since: its 103 s times 78.7 / 87.0, its CPU
 * after / before (its header says how), and the worker-allocation test, its
 * 22 s times 21.7 / 32.4 (the same, in the same minute). Only the order matters, the numbers say why. Files not listed (new
 * ones included) follow in vitest's own order (its results cache, else
 * larger files first). Keep a file that takes more than ~4 s listed here.
 */
import { relative } from 'node:path';
import { BaseSequencer, type TestSpecification } from 'vitest/node';

export const SLOW: Readonly<Record<string, number>> = {
  'test/core/character/allocation.test.ts': 93,
  'test/app/app.test.ts': 37,
  'test/typecheck.test.ts': 23,
  'test/app/pool.test.ts': 23,
  'test/parallel/worker-allocation.test.ts': 15,
  'test/core/character/motion.test.ts': 13,
  'test/core/wasm/build.test.ts': 10,
  'test/app/authoring.test.ts': 10,
  'test/core/wasm/allocation.test.ts': 9,
  'test/architecture.test.ts': 9,
  'test/core/collide/reach-around.test.ts': 8,
  'test/core/springs/energy.test.ts': 7,
  'test/fuzz/fuzz.test.ts': 5,
  'test/core/deformer/deform.test.ts': 5,
  'test/parallel/deform-pool.test.ts': 5,
  'test/core/builtin/mesh.test.ts': 4,
  'test/bake/bake.test.ts': 4,
  'test/app/story.test.ts': 4,
  'test/cli/messages.test.ts': 4,
};

export default class SlowestFirst extends BaseSequencer {
  override async sort(files: TestSpecification[]): Promise<TestSpecification[]> {
    const root = this.ctx.config.root;
    const cost = (f: TestSpecification) => SLOW[relative(root, f.moduleId).split('\\').join('/')] ?? 0;
    const listed = files.filter((f) => cost(f) > 0).sort((a, b) => cost(b) - cost(a));
    const rest = await super.sort(files.filter((f) => cost(f) === 0));
    return [...listed, ...rest];
  }
}
