/**
 * vitest sequencer: the slowest files start first. On 2 cores the suite's wall
 * time is bounded below by its longest file, and a long file that starts last
 * runs alone at the end: vitest's own order on a clean clone (no results
 * cache) is by file size, which put test/typecheck.test.ts (19 lines, 25 s of
 * tsc CPU) and the allocation test's child processes at the very end of the
 * run (measured: typecheck started at 527 s of a 617 s run).
 *
 * SLOW: the files that take the longest, in seconds of wall time in one
 * `npx vitest run` on the 2-core AMD EPYC (load 8-15, 2026-12-18, the JSON
 * reporter's per-file start/end): only the order matters, the numbers are
 * there to say why. Files not listed (new ones included) follow in vitest's
 * own order (its results cache, else larger files first). Keep a file that
 * takes more than ~10 s listed here.
 */
import { relative } from 'node:path';
import { BaseSequencer, type TestSpecification } from 'vitest/node';

export const SLOW: Readonly<Record<string, number>> = {
  'test/core/character/allocation.test.ts': 145,
  'test/core/collide/reach-around.test.ts': 103,
  'test/app/app.test.ts': 89,
  'test/typecheck.test.ts': 82,
  'test/app/authoring.test.ts': 56,
  'test/app/story.test.ts': 48,
  'test/core/character/motion.test.ts': 42,
  'test/bake/bake.test.ts': 38,
  'test/architecture.test.ts': 32,
  'test/fuzz/fuzz.test.ts': 24,
  'test/core/wasm/build.test.ts': 22,
  'test/cli/messages.test.ts': 22,
  'test/cli/bake.test.ts': 17,
  'test/cli/inspect.test.ts': 16,
  'test/core/wasm/allocation.test.ts': 15,
  'test/three/animation.test.ts': 15,
  'test/three/gpu/reference.test.ts': 14,
  'test/core/springs/energy.test.ts': 13,
  'test/public-entries.test.ts': 11,
  'test/three/gpu/pack.test.ts': 10,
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
