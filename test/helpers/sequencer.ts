/**
 * vitest sequencer: the slowest files start first. On 2 cores the suite's wall
 * time is bounded below by its longest file, and a long file that starts last
 * runs alone at the end: vitest's own order on a clean clone (no results
 * cache) is by file size, which put test/typecheck.test.ts (19 lines, 25 s of
 * tsc CPU) and the allocation test's child processes at the very end of the
 * run (measured: typecheck started at 527 s of a 617 s run).
 *
 * SLOW: the files that take the longest, in seconds: the JSON reporter's
 * per-file times (a file's tests, not its hooks: a browser file's page open
 * in beforeAll is not counted) in a clean-clone `.ci/run` of 8194816
 * (s7-suite merged with main; 2026-12-18 18:48-18:53 UTC, load 7.5-9.7,
 * vitest 289.5 s, 1,060 passed). The order is what counts: the host's phases
 * make every file 1.5-2.5x longer or shorter (the same code's vitest took
 * 164.6 s and 238 s eight minutes apart). Files not listed (new ones
 * included) follow in vitest's own order (its results cache, else larger
 * files first). Keep a file that takes more than ~3 s listed here.
 */
import { relative } from 'node:path';
import { BaseSequencer, type TestSpecification } from 'vitest/node';

export const SLOW: Readonly<Record<string, number>> = {
  'test/core/character/allocation.test.ts': 99.0,
  'test/typecheck.test.ts': 64.7,
  'test/app/app.test.ts': 51.5,
  'test/parallel/worker-allocation.test.ts': 42.9,
  'test/parallel/deform-pool.test.ts': 28.6,
  'test/bake/bake.test.ts': 27.8,
  'test/core/collide/reach-around.test.ts': 23.2,
  'test/core/wasm/build.test.ts': 16.2,
  'test/app/pool.test.ts': 14.3,
  'test/core/deformer/tolerance.test.ts': 11.7,
  'test/app/authoring.test.ts': 10.5,
  'test/core/wasm/ffd.test.ts': 7.9,
  // (s7-rev2's: vitest's own time for the file run alone, 19:16-19:20 UTC, load ~4-7, not a .ci/run)
  'test/core/deformer/skip-list-oracle.test.ts': 7.6,
  'test/cli/bake.test.ts': 6.3,
  'test/core/deformer/deform.test.ts': 6.1,
  'test/cli/messages.test.ts': 5.1,
  'test/io/vrm-colliders.test.ts': 4.8,
  'test/core/wasm/allocation.test.ts': 4.6,
  'test/core/character/reset.test.ts': 4.6,
  'test/cli/build.test.ts': 4.5,
  'test/core/character/reach.test.ts': 4.4,
  'test/three/gpu/reference.test.ts': 4.3,
  'test/fuzz/fuzz.test.ts': 4.2,
  'test/core/character/motion.test.ts': 4.2,
  'test/parallel/spin-wait.test.ts': 4.2,
  'test/architecture.test.ts': 4.1,
  'test/cli/inspect.test.ts': 3.8,
  'test/app/serve.test.ts': 3.7,
  'test/three/animation.test.ts': 3.5,
  'test/core/builtin/mesh.test.ts': 3.5,
  'test/app/story.test.ts': 3.4,
  'test/public-entries.test.ts': 3.3,
  'test/cli/bench.test.ts': 3.2,
  'test/core/wasm/world.test.ts': 3.2,
  'test/three/gpu/pack.test.ts': 3.1,
  'test/cli/code-cache.test.ts': 3.1, // (s7-rev2's, as skip-list-oracle's)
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
