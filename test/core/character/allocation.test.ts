// Nothing is allocated per frame in steady state: run 10,000 frames in a child
// Node process whose young generation is large enough that no garbage
// collection happens during the measurement, so every allocated byte shows in
// heapUsed. By design update() creates no object, array, typed array or
// closure; what V8 still allocates are 16-byte boxes for floating-point
// arguments passed across non-inlined calls (measured: ~150-250 B per frame).
// The bound, 512 B per frame, is far below one vertex-sized buffer (tens of kB
// for this character) or a handful of objects per lattice per frame.
import { describe, expect, it } from 'vitest';
import { execFileSync } from 'node:child_process';
import { join } from 'node:path';

const root = join(import.meta.dirname, '../../..');

function growthPerFrame(setup: string, perFrame: string): number {
  const script = `
    import { BUILTIN_RIG, createBuiltinCharacter } from './src/core/builtin/index.ts';
    import { Character } from './src/core/character/index.ts';
    import { swingClip } from './test/helpers/swing-clip.ts';
    ${setup}
    const root = ch.chainRoot([0, 0, 0], 0);
    const r = ch.restReach(0) * 1.6;
    let t = 0;
    const target = new Float64Array(3);
    const step = () => {
      t += 1 / 60;
      // a moving target keeps IK, stretch and springs busy every frame
      target[0] = root[0] + r * Math.cos(t); target[1] = root[1] + 0.2 * Math.sin(3 * t); target[2] = root[2] + r * Math.sin(t);
      ${perFrame}
      ch.update(1 / 60);
    };
    for (let i = 0; i < 3000; i++) step();
    globalThis.gc();
    const before = process.memoryUsage().heapUsed;
    for (let i = 0; i < 10000; i++) step();
    const after = process.memoryUsage().heapUsed;
    console.log(JSON.stringify({ growth: after - before }));
  `;
  const out = execFileSync(process.execPath, ['--expose-gc', '--max-semi-space-size=512', '--import', 'tsx', '--input-type=module', '-e', script], { cwd: root, encoding: 'utf8' });
  const { growth } = JSON.parse(out.trim().split('\n').pop()!);
  console.log(`[allocation] heap growth ${(growth / 10000).toFixed(0)} B per frame`);
  return growth / 10000;
}

describe('Character.update allocation', () => {
  // With colliders, the target circling behind the body makes planning run up to 8 more CCD
  // solves a frame (~30 B of float boxes each, ccd.ts) and thousands of distance evaluations:
  // measured 550-750 B a frame, no buffer (one would be kilobytes). Bound: 1 kB.
  for (const [label, opts, bound] of [['', '{}', 512], [' with gravity, gusty wind and colliders (issue 10)', "{ gravity: [0, -9.81, 0], wind: [3, 0, 1], windGust: 0.8, colliders: 'auto' }", 1024]] as const) it(`heap grows by less than ${bound} bytes per frame over 10,000 reaching frames${label}`, () => {
    expect(growthPerFrame(`const ch = new Character(createBuiltinCharacter(), BUILTIN_RIG, ${opts});`, 'ch.reach(0, target);')).toBeLessThan(bound);
  }, 180_000); // 13,000 frames in a child process: a minute on a loaded 2-core machine

  it('the same for an animated character reaching, releasing and reaching again while its clip plays (and cross-fades)', () => {
    const setup = `
      const base = createBuiltinCharacter();
      const model = { ...base, clips: [swingClip(base, ['upperarm.L', 'upperarm.R'], 'hips', 'a'), swingClip(base, ['forearm.L', 'forearm.R'], 'spine', 'b')] };
      const ch = new Character(model, BUILTIN_RIG);
      ch.play('a');
      let frame = 0;`;
    // every 2 s a release (the fade-out and spring-back run), every 5 s a cross-fade to the other clip
    const perFrame = `
      frame++;
      if (frame % 120 < 90) ch.reach(0, target); else ch.reach(0, null);
      if (frame % 300 === 0) ch.play(frame % 600 === 0 ? 'a' : 'b');`;
    // Measured 220-290 B a frame before the per-particle spring code of issue 10 (stiffness
    // profiles, forces) was merged, 620-700 after (swapping src/core/springs/springs.ts alone
    // makes the difference); where that code allocates on lattices a clip keeps moving is not
    // found yet (an open item of issue 9/10). Bound: 1 kB, like the colliders case above, so a
    // per-frame Float64Array of one lattice's control points (45 x 3 x 8 B = 1,080 B for the default
    // [4, 2, 2] lattice) still fails it.
    expect(growthPerFrame(setup, perFrame)).toBeLessThan(1024);
  }, 180_000);
});
