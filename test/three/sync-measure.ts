/**
 * Cost of CharacterMesh.sync() and what it uploads, `changes: 'inputs'`
 * against `changes: 'compare'`, over 200 frames of the left arm reaching
 * (built-in character, and a dense one). Not a test: run it by hand,
 *   npx tsx test/three/sync-measure.ts
 * Prints the median time per sync (ms) and the share of the vertices uploaded
 * per frame on average.
 */
import { CharacterMesh } from '../../src/three/character-mesh.ts';
import { BUILTIN_RIG, createBuiltinCharacter } from '../../src/core/builtin/index.ts';
import { Character } from '../../src/core/character/index.ts';
for (const opts of [{}, { segments: 96, forearmRings: 240 }]) {
  const ch = new Character(createBuiltinCharacter(opts as any), BUILTIN_RIG);
  const n = ch.vertexCount;
  const views = { inputs: new CharacterMesh(ch), compare: new CharacterMesh(ch, undefined, { changes: 'compare' }) };
  const limb = ch.limbs.findIndex((l) => l.name === 'arm.L');
  const t = new Float64Array(3); ch.handPosition(t, limb); t[0] += 0.35; t[1] += 0.45; t[2] += 0.3;
  ch.reach(limb, t);
  const ms: Record<string, number[]> = { inputs: [], compare: [] }, up: Record<string, number> = { inputs: 0, compare: 0 };
  for (let f = 0; f < 200; f++) {
    ch.update(1 / 60);
    for (const k of ['inputs', 'compare'] as const) {
      const v = views[k];
      const t0 = performance.now(); const u = v.sync(); ms[k].push(performance.now() - t0); up[k] += u;
      const a = v.geometry.getAttribute('position') as any; a.clearUpdateRanges(); (v.geometry.getAttribute('normal') as any).clearUpdateRanges();
    }
  }
  const med = (a: number[]) => a.sort((x, y) => x - y)[a.length >> 1];
  console.log(`${n} vertices, reaching (200 frames): inputs ${med(ms.inputs).toFixed(4)} ms/sync, ${(up.inputs / 200 / n * 100).toFixed(1)}% uploaded; compare ${med(ms.compare).toFixed(4)} ms/sync, ${(up.compare / 200 / n * 100).toFixed(1)}% uploaded`);
}
