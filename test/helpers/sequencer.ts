/**
 * vitest sequencer: the slowest files start first. On 2 cores the suite's wall
 * time is bounded below by its longest file, and a long file that starts last
 * runs alone at the end: vitest's own order on a clean clone (no results
 * cache) is by file size, which put test/typecheck.test.ts (19 lines, 25 s of
 * tsc CPU) and the allocation test's child processes at the very end of the
 * run (measured: typecheck started at 527 s of a 617 s run).
 *
 * SLOW: the files that take the longest, in seconds of wall time in one
 * `npx vitest run` of this worktree on the 2-core AMD EPYC (s5-suite at
 * 62aa8d2, 2026-12-18 13:43 UTC, vitest 413 s; the default reporter's
 * per-file times, which count a file's hooks, e.g. a browser file's page
 * open in beforeAll; the JSON reporter's count its tests only). The machine
 * was shared with other engineers' work, load average 8-12, so the seconds
 * are long and noisy (reach-around 66 s here, 26 s in a run at load 4-7 an
 * hour earlier): the order is what counts. app.test.ts has since taken in
 * the Forces folder's test (forces.test.ts, 9.5 s with its own page open).
 * The numbers say why. Files not listed (new ones
 * included) follow in vitest's own order (its results cache, else larger
 * files first). Keep a file that takes more than ~4 s listed here.
 */
import { relative } from 'node:path';
import { BaseSequencer, type TestSpecification } from 'vitest/node';

export const SLOW: Readonly<Record<string, number>> = {
  'test/core/character/allocation.test.ts': 119,
  'test/app/app.test.ts': 98,
  'test/typecheck.test.ts': 83,
  // (its checker made cheaper since, ac12ee9: 3% less CPU for the file alone, 12.6 -> 12.2 s in an A/B run; still fourth)
  'test/core/collide/reach-around.test.ts': 62,
  'test/parallel/worker-allocation.test.ts': 41,
  'test/app/pool.test.ts': 39,
  'test/app/authoring.test.ts': 29,
  'test/core/character/motion.test.ts': 25,
  'test/bake/bake.test.ts': 24,
  'test/cli/messages.test.ts': 21,
  'test/fuzz/fuzz.test.ts': 20,
  'test/parallel/deform-pool.test.ts': 20,
  'test/core/wasm/build.test.ts': 19,
  'test/core/deformer/deform.test.ts': 18,
  'test/core/springs/energy.test.ts': 17,
  'test/architecture.test.ts': 17,
  'test/three/animation.test.ts': 13,
  'test/app/story.test.ts': 13,
  'test/three/gpu/browser.test.ts': 13,
  'test/core/wasm/allocation.test.ts': 10,
  'test/core/deformer/tolerance.test.ts': 8,
  'test/public-entries.test.ts': 7,
  'test/three/gpu/pack.test.ts': 6,
  'test/cli/bake.test.ts': 6,
  'test/core/wasm/skinning.test.ts': 5,
  'test/core/character/reach.test.ts': 5,
  'test/io/vrm-colliders.test.ts': 4,
  // merged from main after that run: 5.8 s alone (`npx vitest run` of it, load 6)
  'test/core/wasm/world.test.ts': 6,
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
