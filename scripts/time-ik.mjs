// CPU time per update of the bench's `paper-workload` reach loop (WASM path): the whole
// update and the part inside the IK (LimbPlanner run + correct), medians of 5 rounds,
// plus a hash of the output positions (to check that two versions give the same bits).
// Usage: node --import tsx scripts/time-ik.mjs [path of a src/ folder, default ./src]
// For an A/B, run it alternately (A B B A ...) on two checkouts (each in a "type": "module"
// package, or the .ts load as CommonJS and run slower) and compare the medians.
import { resolve } from 'node:path';
import { pathToFileURL } from 'node:url';

const src = resolve(process.argv[2] ?? 'src');
const M = await import(pathToFileURL(`${src}/core/index.ts`).href);
const ch = new M.Character(M.createBuiltinCharacter({ forearmRings: 60 }), M.BUILTIN_RIG, { kernel: 'wasm' });
const root = ch.chainRoot(new Float64Array(3), 0);
const radius = 0.5 * (ch.restReach(0) + ch.maxReach(0));
const target = new Float64Array(3);
let t = 0, ik = 0;
const planner = ch['planner'];
for (const name of ['run', 'correct']) {
  const fn = planner[name].bind(planner);
  planner[name] = (...a) => { const c = process.cpuUsage(); fn(...a); const d = process.cpuUsage(c); ik += d.user + d.system; };
}
const step = () => {
  t += 1 / 60;
  target[0] = root[0] + radius * (0.8 + 0.1 * Math.cos(t)); target[1] = root[1] + 0.1 * Math.sin(2 * t); target[2] = root[2] + radius * 0.5;
  ch.reach(0, target);
  ch.update(1 / 60);
};
for (let i = 0; i < 1000; i++) step();
const N = 600, whole = [], inIK = [];
for (let r = 0; r < 5; r++) {
  ik = 0;
  const c = process.cpuUsage();
  for (let i = 0; i < N; i++) step();
  const d = process.cpuUsage(c);
  whole.push((d.user + d.system) / 1e3 / N); inIK.push(ik / 1e3 / N);
}
const med = (x) => x.slice().sort((a, b) => a - b)[x.length >> 1];
let h = 0;
const u = new Uint32Array(ch.positions.buffer);
for (let i = 0; i < u.length; i++) h = (Math.imul(h, 31) + u[i]) | 0;
console.log(JSON.stringify({ updateMs: +med(whole).toFixed(4), ikMs: +med(inIK).toFixed(4), hash: h }));
