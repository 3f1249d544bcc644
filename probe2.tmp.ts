import { BUILTIN_RIG, createBuiltinCharacter } from './src/core/builtin/index.ts';
import { Character } from './src/core/character/index.ts';
for (const walk of [false, true, false, true]) {
  const ch = new Character(createBuiltinCharacter(), BUILTIN_RIG);
  if (walk) ch.play('walk', { crossFade: 0 });
  const root = ch.chainRoot(new Float64Array(3), 0);
  const radius = 0.5 * (ch.restReach(0) + ch.maxReach(0));
  const target = new Float64Array(3); let t = 0;
  const step = () => { t += 1/60; target[0] = root[0] + radius * (0.8 + 0.1 * Math.cos(t)); target[1] = root[1] + 0.1 * Math.sin(2 * t); target[2] = root[2] + radius * 0.5; ch.reach(0, target); ch.update(1/60); };
  for (let i = 0; i < 300; i++) step();
  const t0 = performance.now(); for (let i = 0; i < 2000; i++) step(); const ms = performance.now() - t0;
  console.log((globalThis as any).CI/2300, (globalThis as any).PI/2300); (globalThis as any).CI = 0; (globalThis as any).PI = 0;
  console.log(walk ? 'walk' : 'still', (ms / 2000 * 1000).toFixed(0), 'us/update', 'residual', ch.limbs[0].residual.toExponential(2));
}
