/**
 * vitest sequencer: the slowest files start first. On 2 cores the suite's wall
 * time is bounded below by its longest file, and a long file that starts last
 * runs alone at the end: vitest's own order on a clean clone (no results
 * cache) is by file size, which put test/typecheck.test.ts (19 lines, 25 s of
 * tsc CPU) and the allocation test's child processes at the very end of the
 * run (measured: typecheck started at 527 s of a 617 s run).
 *
 * SLOW: the files that take the longest, in seconds of wall time in one
 * clean-clone `bash .ci/run` on the 2-core AMD EPYC with no other work
 * on the machine (a run of main at 1d6508f, 2026-12-18 12:24 UTC, vitest
 * 216.5 s; the default reporter's per-file times). Only the order matters, the numbers say why. Files not listed (new
 * ones included) follow in vitest's own order (its results cache, else
 * larger files first). Keep a file that takes more than ~4 s listed here.
 */
import { relative } from 'node:path';
import { BaseSequencer, type TestSpecification } from 'vitest/node';

export const SLOW: Readonly<Record<string, number>> = {
  'test/core/character/allocation.test.ts': 72,
  'test/app/app.test.ts': 53,
  'test/parallel/worker-allocation.test.ts': 36,
  'test/app/pool.test.ts': 29,
  'test/typecheck.test.ts': 21,
  'test/app/authoring.test.ts': 17,
  'test/core/collide/reach-around.test.ts': 16,
  'test/bake/bake.test.ts': 12,
  'test/core/deformer/deform.test.ts': 12,
  'test/parallel/deform-pool.test.ts': 12,
  'test/core/character/motion.test.ts': 11,
  'test/app/story.test.ts': 11,
  'test/app/forces.test.ts': 9,
  'test/three/gpu/browser.test.ts': 9,
  'test/core/wasm/build.test.ts': 7,
  'test/fuzz/fuzz.test.ts': 7,
  'test/cli/messages.test.ts': 6,
  'test/core/deformer/tolerance.test.ts': 6,
  'test/architecture.test.ts': 6,
  'test/core/builtin/mesh.test.ts': 5,
  'test/parallel/spin-wait.test.ts': 5,
  'test/three/gpu/pack.test.ts': 4,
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
