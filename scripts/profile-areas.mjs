// The CPU profile of a Character update loop by area: each sample under Character.update goes to the nearest of
// the calls below on its stack (the FFD job, the skinning job, the world write, the planner, the springs...),
// split into WebAssembly (the sample's own frame is a wasm function) and JS; shares of the update's samples.
// Multiply by the same run's CPU ms per update for us a frame (docs/design.md, "The paper reach's cost by area").
//   node --cpu-prof --cpu-prof-dir=/tmp/prof --import tsx scripts/workload-probe.ts paper
//   node scripts/profile-areas.mjs /tmp/prof          # the largest .cpuprofile there (or a file)
import { readdirSync, readFileSync, statSync } from 'node:fs';
import { join } from 'node:path';

const AREAS = [
  ['ffd', 'run@job.ts'], ['skin', 'run@skinning.ts'], ['world-write', 'run@world.ts'],
  ['ik', 'run@planner.ts'], ['ik', 'correct@planner.ts'],
  ['springs', 'stepLattices@character.ts'], ['stretch-targets', 'setStretchTarget@bone-lattice.ts'], ['inertia', 'trackInertia@bone-lattice.ts'],
  ['offsets', 'measureOffsets@character.ts'], ['world-matrices', 'updateWorld@skeleton.ts'], ['world-matrices', 'updateSkinMatrices@skeleton.ts'],
  ['deform-step', 'runBone@deform.ts'], ['update (rest)', 'update@character.ts'],
];
const area = new Map(AREAS.map(([a, k]) => [k, a]));

const arg = process.argv[2] ?? '/tmp/prof';
let file = arg;
if (statSync(arg).isDirectory()) {
  const files = readdirSync(arg).filter((f) => f.endsWith('.cpuprofile')).map((f) => join(arg, f));
  if (files.length === 0) { console.error(`no .cpuprofile in ${arg}`); process.exit(1); }
  file = files.reduce((a, b) => (statSync(b).size > statSync(a).size ? b : a));
}
const p = JSON.parse(readFileSync(file, 'utf8'));
const nodes = new Map(p.nodes.map((n) => [n.id, n]));
const parent = new Map();
for (const n of p.nodes) for (const c of n.children ?? []) parent.set(c, n.id);
const name = (n) => `${n.callFrame.functionName || '(anon)'}@${n.callFrame.url.split('/').pop()}`;
const all = new Map(), wasm = new Map();
let total = 0;
for (let i = 0; i < p.samples.length; i++) {
  const names = [];
  for (let id = p.samples[i]; id !== undefined; id = parent.get(id)) names.push(name(nodes.get(id)));
  if (!names.includes('update@character.ts')) continue;
  const d = p.timeDeltas[i];
  total += d;
  const a = names.map((k) => area.get(k)).find((x) => x !== undefined);
  all.set(a, (all.get(a) ?? 0) + d);
  if (names[0].startsWith('wasm-function')) wasm.set(a, (wasm.get(a) ?? 0) + d);
}
console.log(`${file}: ${(total / 1000).toFixed(0)} ms of samples under Character.update`);
for (const [a, v] of [...all].sort((x, y) => y[1] - x[1])) {
  const w = wasm.get(a) ?? 0;
  console.log(`${a.padEnd(16)} ${(100 * v / total).toFixed(1).padStart(5)}%  (WebAssembly ${(100 * w / total).toFixed(1).padStart(4)}%, JS ${(100 * (v - w) / total).toFixed(1).padStart(4)}%)`);
}
