/**
 * vitest sequencer: the slowest files start first. On 2 cores the suite's wall
 * time is bounded below by its longest file, and a long file that starts last
 * runs alone at the end: vitest's own order on a clean clone (no results
 * cache) is by file size, which put test/typecheck.test.ts (19 lines, 25 s of
 * tsc CPU) and the allocation test's child processes at the very end of the
 * run (measured: typecheck started at 527 s of a 617 s run).
 *
 * SLOW: the files that take the longest, in seconds of wall time in one
 * `npx vitest run` from a clean clone on the 2-core AMD EPYC (load 9-13,
 * 2026-12-18 09:14 UTC, the JSON reporter's per-file start and end; the two
 * test/parallel and test/app/pool files of issue 14's worker pool measured
 * alone at load 13 after they were merged): only the order matters, the
 * numbers say why. Files not listed (new ones included) follow in vitest's
 * own order (its results cache, else larger files first). Keep a file that
 * takes more than ~10 s listed here.
 */
import { relative } from 'node:path';
import { BaseSequencer, type TestSpecification } from 'vitest/node';

export const SLOW: Readonly<Record<string, number>> = {
  'test/core/character/allocation.test.ts': 188,
  'test/core/collide/reach-around.test.ts': 127,
  'test/app/app.test.ts': 92,
  'test/typecheck.test.ts': 82,
  'test/parallel/worker-allocation.test.ts': 77,
  'test/core/character/motion.test.ts': 47,
  'test/bake/bake.test.ts': 36,
  'test/fuzz/fuzz.test.ts': 33,
  'test/app/pool.test.ts': 31,
  'test/core/springs/energy.test.ts': 24,
  'test/core/wasm/build.test.ts': 22,
  'test/core/wasm/allocation.test.ts': 22,
  'test/cli/messages.test.ts': 20,
  'test/app/authoring.test.ts': 18,
  'test/architecture.test.ts': 18,
  'test/core/builtin/mesh.test.ts': 16,
  'test/three/animation.test.ts': 16,
  'test/core/character/reach.test.ts': 12,
  'test/app/story.test.ts': 12,
  'test/core/wasm/ffd.test.ts': 12,
  'test/core/character/layering.test.ts': 12,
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
