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
 * in beforeAll is not counted) in the clean-clone `.ci/run` of bbd759a
 * (2026-12-18 17:33-17:36 UTC, vitest 164.6 s, the host in a fast phase),
 * with the files s7-suite made cheaper scaled by what they measured in A/B
 * pairs against that code (same phase, one file at a time; the factor in the
 * comment). The order is what counts: a run on a loaded machine takes
 * 1.5-2x as long for every file. Files not listed (new ones included) follow
 * in vitest's own order (its results cache, else larger files first). Keep a
 * file that takes more than ~2.5 s listed here.
 */
import { relative } from 'node:path';
import { BaseSequencer, type TestSpecification } from 'vitest/node';

export const SLOW: Readonly<Record<string, number>> = {
  'test/core/character/allocation.test.ts': 33, // 38.4 x 0.86 (windows of 500 frames)
  'test/app/app.test.ts': 30, // 39.3 x 0.75 (device pixel ratio 0.5)
  'test/typecheck.test.ts': 22.8,
  'test/parallel/worker-allocation.test.ts': 20, // 27.4 x ~0.75 (default character, windows of 500)
  'test/core/collide/reach-around.test.ts': 10.6,
  'test/parallel/deform-pool.test.ts': 10.6,
  'test/app/pool.test.ts': 10.3, // 19.5 x 0.53 (no frames while the workers start)
  'test/bake/bake.test.ts': 10.0,
  'test/app/authoring.test.ts': 8, // 9.2 x 0.86
  'test/core/wasm/build.test.ts': 7.4,
  'test/core/deformer/tolerance.test.ts': 6.9,
  'test/core/deformer/deform.test.ts': 6.8,
  'test/core/character/motion.test.ts': 6.6,
  'test/fuzz/fuzz.test.ts': 6.0,
  'test/core/wasm/allocation.test.ts': 5.2,
  'test/three/animation.test.ts': 5.0,
  'test/cli/messages.test.ts': 4.6,
  'test/architecture.test.ts': 4.0,
  'test/core/builtin/mesh.test.ts': 3.3,
  'test/public-entries.test.ts': 3.0,
  'test/core/springs/energy.test.ts': 2.9,
  'test/three/gpu/pack.test.ts': 2.9,
  'test/core/wasm/skinning.test.ts': 2.8,
  'test/app/story.test.ts': 2.6, // 4.4 x 0.6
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
