// The deform pool's split, measured without threads: the pool's parts are run one after another on the
// calling thread, each timed by CPU time, so a loaded machine does not skew the split's balance. The
// slowest thread's CPU time is the frame's critical path on an unloaded machine with a core per thread
// (wall time = the calling thread's preparation + the slowest thread + the handoff).
//   npx tsx scripts/pool-balance.ts [threads] [million|paper]   (env WARM: frames before, N: frames measured)
import { millionModel, paperModel, workloadTarget } from '../bench/suites/workload.ts';
import { BUILTIN_RIG, Character, DeformPool, DeformThread, type DeformShared } from 'elastic-ffd/core';

const threads = Number(process.argv[2] ?? 2), which = process.argv[3] ?? 'million';
const ch = new Character(which === 'paper' ? paperModel() : millionModel(), BUILTIN_RIG, { cpuDeform: false });
const fakes: DeformThread[] = [];
let control: Int32Array | null = null;
const pool = new DeformPool(ch, (shared: DeformShared, thread: number) => {
  fakes[thread] = new DeformThread(shared, thread);
  control = new Int32Array(shared.control);
  Atomics.add(control, 3, 1); // [READY]
  return { terminate() {} };
}, { workers: threads - 1, minVertices: 0 });
const cpu = () => { const u = process.cpuUsage(); return (u.user + u.system) / 1000; };
const per: number[] = new Array(threads).fill(0);
let prepMs = 0, t0 = 0;
// the pool's own part runs the fakes after itself, then marks them done ([LEFT] = 0): no thread, no wait
const own = (pool as unknown as { own: DeformThread }).own;
const ownRun = own.run.bind(own);
own.run = () => {
  let t = cpu(); prepMs = t - t0; ownRun(); per[0] = cpu() - t;
  for (let k = 1; k < threads; k++) { t = cpu(); fakes[k].run(); per[k] = cpu() - t; }
  if (control) Atomics.store(control, 1, 0); // [LEFT]
};
const root = ch.chainRoot(new Float64Array(3), 0), radius = 0.5 * (ch.restReach(0) + ch.maxReach(0)), target = new Float64Array(3);
const WARM = Number(process.env.WARM ?? 120), N = Number(process.env.N ?? 60);
const rows: number[][] = [];
let t = 0;
for (let i = 0; i < WARM + N; i++) {
  t += 1 / 60; workloadTarget(target, root, radius, t); ch.reach(0, target);
  const a = cpu(); ch.update(1 / 60); const upd = cpu() - a;
  t0 = cpu(); pool.update();
  if (i >= WARM) rows.push([upd, prepMs, ...per]);
}
const med = (k: number) => rows.map((r) => r[k]).sort((x, y) => x - y)[rows.length >> 1];
const parts = per.map((_, k) => med(2 + k));
const crit = rows.map((r) => r[0] + r[1] + Math.max(...r.slice(2))).sort((x, y) => x - y)[rows.length >> 1];
const sum = rows.map((r) => r.reduce((a, b) => a + b, 0)).sort((x, y) => x - y)[rows.length >> 1];
console.log(`${which}, ${threads} threads, frames ${WARM}-${WARM + N} (CPU ms, medians): Character.update ${med(0).toFixed(2)}, pool prep ${med(1).toFixed(2)}, threads ${parts.map((x) => x.toFixed(2)).join(' / ')}; critical path ${crit.toFixed(2)}, all on one thread ${sum.toFixed(2)}`);
pool.close();
