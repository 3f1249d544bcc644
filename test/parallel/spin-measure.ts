/**
 * The deform pool's two waits in Node (a measurement script, not a test:
 * `npx tsx test/parallel/spin-measure.ts [workers]`): the calling thread
 * blocking in Atomics.wait ('block') or spinning on Atomics.load ('spin', what
 * a browser page's main thread does: app/deform-pool.ts), against the
 * single-thread DeformJob, on the built-in character at 74,482 vertices
 * reaching; 300 interleaved rounds, medians of wall time. Read the ratios of
 * one run.
 */
import { BUILTIN_RIG, createBuiltinCharacter } from '../../src/core/builtin/index.ts';
import { Character } from '../../src/core/character/index.ts';
import { createNodeDeformPool } from '../../src/parallel/node.ts';
const model = createBuiltinCharacter({ segments: 96, forearmRings: 240 });
const mk = () => new Character(model, BUILTIN_RIG, { cpuDeform: false });
const single = new Character(model, BUILTIN_RIG);
const cs = { block: mk(), spin: mk() };
const workers = Number(process.argv[2] ?? 1);
const pools = { block: await createNodeDeformPool(cs.block, { workers, wait: 'block' }), spin: await createNodeDeformPool(cs.spin, { workers, wait: 'spin' }) };
for (const c of [single, cs.block, cs.spin]) { const t = c.chainRoot([0, 0, 0], 0); c.reach(0, [t[0] + 0.5, t[1] + 0.3, t[2] + 0.4]); for (let i = 0; i < 60; i++) c.update(1 / 60); }
const times: Record<string, number[]> = { block: [], spin: [], single: [] };
for (let r = 0; r < 300; r++) {
  for (const k of (r % 2 ? ['spin', 'block', 'single'] : ['single', 'block', 'spin'])) {
    if (k === 'single') { single.deformJob.force = true; const t0 = performance.now(); single.deformJob.run(); times.single.push(performance.now() - t0); }
    else { const t0 = performance.now(); pools[k as 'block' | 'spin'].update(); times[k].push(performance.now() - t0); }
  }
}
const med = (a: number[]) => a.sort((x, y) => x - y)[a.length >> 1];
console.log(`74,482 vertices, ${workers + 1} threads, median of 300 interleaved: single ${med(times.single).toFixed(2)} ms, pool block ${med(times.block).toFixed(2)} ms, pool spin ${med(times.spin).toFixed(2)} ms`);
pools.block.close(); pools.spin.close();
