// The pool's 'spin' wait (DeformPoolOptions.wait), which a browser page's main
// thread uses because Atomics.wait throws there (app/deform-pool.ts): the
// calling thread polls Atomics.load instead of blocking, and the output is the
// same, bit for bit, as the single-thread Character's; the option is checked.
import { afterAll, describe, expect, it } from 'vitest';
import { BUILTIN_RIG, createBuiltinCharacter } from '../../src/core/builtin/index.ts';
import { Character } from '../../src/core/character/index.ts';
import { DeformPool } from '../../src/core/parallel/deform-pool.ts';
import { createNodeDeformPool } from '../../src/parallel/node.ts';
import { startTsWorker } from '../helpers/ts-worker.ts';

const pools: DeformPool[] = [];
afterAll(() => pools.forEach((p) => p.close()));

describe("deform pool, wait: 'spin'", () => {
  it('2 workers and the calling thread spinning: the single-thread output, bit for bit, every frame of a reach and release', async () => {
    const model = createBuiltinCharacter({ forearmRings: 60 });
    const reference = new Character(model, BUILTIN_RIG);
    const split = new Character(model, BUILTIN_RIG, { cpuDeform: false });
    const pool = await createNodeDeformPool(split, { workers: 2, minVertices: 0, wait: 'spin' });
    pools.push(pool);
    expect(pool.threads).toBe(3);
    expect(pool.options.wait).toBe('spin');
    const limb = reference.limbs.findIndex((l) => l.name === 'arm.L');
    const target = new Float64Array(3);
    reference.handPosition(target, limb);
    target[0] += 0.35; target[1] += 0.45; target[2] += 0.3;
    let moved = 0;
    for (let f = 0; f < 120; f++) {
      if (f === 5) { reference.reach(limb, target); split.reach(limb, target); }
      if (f === 70) { reference.reach(limb, null); split.reach(limb, null); }
      reference.update(1 / 60); split.update(1 / 60); pool.update();
      let differ = 0;
      for (let i = 0; i < pool.positions.length; i++) if (pool.positions[i] !== reference.positions[i] || pool.normals[i] !== reference.normals[i]) differ++;
      expect(differ, `frame ${f}`).toBe(0);
      moved = Math.max(moved, reference.limbs[limb].stretch);
    }
    expect(moved).toBeGreaterThan(1.2); // the arm stretched: the lattices worked
  });

  it('a worker whose setup ends just after it counts as ready (its ready hook takes 200 ms) still runs the first frame', async () => {
    // The browser adapter posts 'ready' from that hook and its page starts the first frame at
    // once; a worker that read the generation only after announcing itself missed that frame
    // and the page spun until SPIN_LIMIT_MS (seen: 'did not finish the frame within 5000 ms').
    const model = createBuiltinCharacter();
    const reference = new Character(model, BUILTIN_RIG);
    const split = new Character(model, BUILTIN_RIG, { cpuDeform: false });
    const pool = new DeformPool(split, (shared, part) => startTsWorker(new URL('../helpers/pool-slow-ready-worker.ts', import.meta.url), { shared, part }), { workers: 1, minVertices: 0, wait: 'spin' });
    pools.push(pool);
    while (!pool.ready) await new Promise((r) => setImmediate(r)); // counted as ready: the hook's nap starts now
    reference.reach(0, [0.9, 1.3, 0.5]); split.reach(0, [0.9, 1.3, 0.5]);
    for (let f = 0; f < 10; f++) {
      reference.update(1 / 60); split.update(1 / 60);
      pool.update(); // throws after SPIN_LIMIT_MS if the worker missed a frame
    }
    let differ = 0;
    for (let i = 0; i < pool.positions.length; i++) if (pool.positions[i] !== reference.positions[i]) differ++;
    expect(differ).toBe(0);
  });

  it('a wait other than block or spin is refused in the project\'s words', () => {
    const ch = new Character(createBuiltinCharacter(), BUILTIN_RIG, { cpuDeform: false });
    expect(() => new DeformPool(ch, null, { wait: 'sleep' as never })).toThrow(/DeformPoolOptions\.wait: expected 'block' or 'spin', got "sleep"/);
  });
});
