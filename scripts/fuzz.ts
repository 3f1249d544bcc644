/**
 * `npm run fuzz -- --cases N --seed S [--soak STEPS] [--sim RUNS] [--show K]`:
 * the long fuzz run of issue 15. N seeded CLI cases (glTF/GLB mutants of the
 * shared models through inspect and bake, lattice and point files through
 * deform, rig and vertex-list files through inspect and simulate, flags),
 * run in-process (test/fuzz/harness.ts), then the simulation side through the
 * Character API. Prints the table (docs/gltf.md shows one) and every case that
 * breaks the promise; exits 1 if there is any. A case that runs past 30 s is
 * a hang: a watchdog thread prints it and kills the run.
 */
import { parseArgs } from 'node:util';
import { Worker } from 'node:worker_threads';
import { failures, newSimStats, runFuzz, simulationRun, table } from '../test/fuzz/harness.ts';
import { rng } from '../test/helpers/random.ts';

const USAGE = `usage: npm run fuzz -- [--cases N] [--seed S] [--soak STEPS] [--sim RUNS] [--show K]

  --cases N       seeded CLI cases (default 1000), after the shared models as they are
  --seed S        the seed (default 1; the suite's sample uses 15)
  --sim RUNS      simulation runs through the Character API (default 200)
  --soak STEPS    steps of the one long soak run (default 1000000; 0: none)
  --show K        failures printed of each side (default 20)
Prints the table of outcomes and every case that breaks the promise; exits 1 if there is one.`;
let values: Record<string, string | boolean | undefined>;
try {
  ({ values } = parseArgs({ options: { cases: { type: 'string' }, seed: { type: 'string' }, soak: { type: 'string' }, sim: { type: 'string' }, show: { type: 'string' }, help: { type: 'boolean', short: 'h' } } }));
} catch (e) {
  // parseArgs's own text names the option ("Unknown option '--x'"); not its error class or code
  console.error(`fuzz: ${String((e as Error).message).replace(/\. To specify a positional argument.*$/s, '')}\n\n${USAGE}`);
  process.exit(2);
}
if (values.help) { console.log(USAGE); process.exit(0); }
const n = Number(values.cases ?? 1000), seed = Number(values.seed ?? 1), soak = Number(values.soak ?? 1e6), simRuns = Number(values.sim ?? 200), show = Number(values.show ?? 20);
for (const [k, v] of Object.entries({ cases: n, seed, soak, sim: simRuns, show })) {
  if (!Number.isInteger(v) || v < 0) { console.error(`fuzz: --${k} expects an integer >= 0, got ${v}`); process.exit(2); }
}
// Hang watchdog: the cases run in this thread, so a case that never returns cannot be timed out
// from here. A worker watches a heartbeat; after 30 s without one it prints the case and kills
// the run (a hang is a failure of the promise, reported with the input that caused it).
const beat = new Int32Array(new SharedArrayBuffer(4));
const label = new Uint8Array(new SharedArrayBuffer(1024));
const watchdog = new Worker(`
  const { workerData } = require('node:worker_threads');
  const fs = require('node:fs');
  const beat = new Int32Array(workerData.beat), label = new Uint8Array(workerData.label);
  let last = -1, since = Date.now();
  setInterval(() => {
    const b = Atomics.load(beat, 0);
    if (b !== last) { last = b; since = Date.now(); return; }
    if (Date.now() - since > 30000) {
      const end = label.indexOf(0);
      fs.writeSync(2, 'fuzz: HANG > 30 s in case ' + b + ': ' + Buffer.from(label.subarray(0, end < 0 ? label.length : end)).toString() + '\\n');
      process.kill(process.pid, 'SIGKILL');
    }
  }, 1000);
`, { eval: true, workerData: { beat: beat.buffer, label: label.buffer } });
watchdog.unref();
const enc = new TextEncoder();
const onStart = (text: string) => {
  label.fill(0);
  enc.encodeInto(text.slice(0, 1000), label);
  Atomics.add(beat, 0, 1);
};
const t0 = performance.now();
const results = await runFuzz(n, seed, (_r, i) => { if (i % 500 === 0) process.stderr.write(`  ${i} cases, ${((performance.now() - t0) / 1000).toFixed(0)} s\n`); }, onStart);
const cliS = (performance.now() - t0) / 1000;
const stats = newSimStats();
const r = rng(seed ^ 0x5eed);
const t1 = performance.now();
for (let i = 0; i < simRuns; i++) { onStart(`simulation run ${i}`); simulationRun(r, 60 + Math.floor(r() * 600), stats); }
if (soak > 0) { onStart(`soak of ${soak} steps`); simulationRun(rng(seed + 7), soak, stats, true, onStart); }
const simS = (performance.now() - t1) / 1000;

console.log(`npm run fuzz -- --cases ${n} --seed ${seed} --sim ${simRuns} --soak ${soak}`);
console.log(`${results.length} CLI cases in ${cliS.toFixed(0)} s\n`);
console.log(table(results));
console.log(`\nsimulation (Character API): ${stats.runs} runs, ${stats.steps.toLocaleString('en-US')} steps (one soak of ${soak.toLocaleString('en-US')}), ${stats.refused} calls refused (NaN/infinite target, negative or non-finite step), ${stats.nan} non-finite, ${stats.overBound} stretch outside its bound (largest stretch ${stats.worstStretch.toFixed(3)}, its run's bound ${stats.bound.toFixed(2)}), in ${simS.toFixed(0)} s`);
const bad = failures(results);
for (const f of bad.slice(0, show)) console.log(`  ${f.outcome} (${f.ms.toFixed(0)} ms${f.retimedMs === undefined ? '' : `, ${f.retimedMs.toFixed(0)} ms alone`}) [${f.kind}] ${f.label}\n      ${f.message}`);
for (const f of stats.failures.slice(0, show)) console.log(`  simulation: ${f}`);
process.exitCode = bad.length || stats.failures.length ? 1 : 0;
