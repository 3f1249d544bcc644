// Interleaved A/B of the deform pool on `million` reaching, 2 threads: this tree against another (env OLD, a copy of
// src/, bench/ and package.json (the bench's `elastic-ffd/core` import resolves through it):
// `mkdir -p /tmp/pool-old && git archive main src bench package.json | tar -x -C /tmp/pool-old`), frame by frame
// in one process, outputs compared bit for bit every frame. The threads run in this process one after another (as
// scripts/pool-balance.ts): CPU time of the update (both threads' work) and of the slower thread (the critical path).
//   npx tsx scripts/pool-ab.mts [new|old: the tree imported first]   (env WARM: frames before, N: frames measured)
import { fileURLToPath } from 'node:url';
const first = process.argv[2] ?? 'new';
const roots = { new: fileURLToPath(new URL('..', import.meta.url)), old: process.env.OLD ?? '/tmp/pool-old' } as const;
const order = first === 'new' ? ['new', 'old'] as const : ['old', 'new'] as const;
type Side = { ch: any; pool: any; ms: number[]; crit: number[] };
const sides: Record<string, Side> = {};
for (const k of order) {
  const r = roots[k];
  const core = await import(`${r}/src/core/index.ts`); // (both trees' own modules: no package self-reference)
  const wl = await import(`${r}/bench/suites/workload.ts`);
  const ch = new core.Character(wl.millionModel(), core.BUILTIN_RIG, { cpuDeform: false });
  const fakes: any[] = []; let control: Int32Array | null = null;
  const pool = new core.DeformPool(ch, (shared: any, thread: number) => { fakes[thread] = new core.DeformThread(shared, thread); control = new Int32Array(shared.control); Atomics.add(control, 3, 1); return { terminate() {} }; }, { workers: 1, minVertices: 0 });
  const own = pool.own; const ownRun = own.run.bind(own);
  const s: Side = { ch, pool, ms: [], crit: [] };
  const cpu = () => { const u = process.cpuUsage(); return (u.user + u.system) / 1000; };
  own.run = () => { let t = cpu(); ownRun(); const a = cpu() - t; t = cpu(); fakes[1].run(); const b = cpu() - t; s.crit.push(Math.max(a, b)); Atomics.store(control!, 1, 0); };
  (s as any).wl = wl; sides[k] = s;
}
const cpu = () => { const u = process.cpuUsage(); return (u.user + u.system) / 1000; };
const WARM = Number(process.env.WARM ?? 5), N = Number(process.env.N ?? 65);
const A = sides.new, B = sides.old;
const targ = (s: Side) => { const root = s.ch.chainRoot(new Float64Array(3), 0); return { root, radius: 0.5 * (s.ch.restReach(0) + s.ch.maxReach(0)), target: new Float64Array(3) }; };
const ta = targ(A), tb = targ(B);
let t = 0, diff = 0; const ra: number[] = [], rb: number[] = [], ca: number[] = [], cb: number[] = [];
for (let i = 0; i < WARM + N; i++) {
  t += 1 / 60;
  for (const [s, tt] of (i % 2 === 0 ? [[A, ta], [B, tb]] : [[B, tb], [A, ta]]) as [Side, any][]) {
    (s as any).wl.workloadTarget(tt.target, tt.root, tt.radius, t); s.ch.reach(0, tt.target); s.ch.update(1 / 60);
    const c0 = cpu(); s.pool.update(); const d = cpu() - c0;
    if (i >= WARM) { (s === A ? ra : rb).push(d); (s === A ? ca : cb).push(s.crit[s.crit.length - 1]); }
  }
  const pa = A.pool.positions, pb = B.pool.positions, na = A.pool.normals, nb = B.pool.normals;
  for (let q = 0; q < pa.length; q++) if (pa[q] !== pb[q] || na[q] !== nb[q]) diff++;
}
const sum = (x: number[]) => x.reduce((a, b) => a + b, 0), med = (x: number[]) => [...x].sort((a, b) => a - b)[x.length >> 1];
const ratios = ra.map((x, i) => x / rb[i]);
console.log(`frames ${WARM}-${WARM + N}, ${first} imported first: update (both threads' work) new ${(sum(ra) / N).toFixed(2)} old ${(sum(rb) / N).toFixed(2)} ms = ${(sum(ra) / sum(rb)).toFixed(3)} (per-frame median ${med(ratios).toFixed(3)}); slowest thread new ${(sum(ca) / N).toFixed(2)} old ${(sum(cb) / N).toFixed(2)} = ${(sum(ca) / sum(cb)).toFixed(3)}; floats differing ${diff}`);
for (const s of [A, B]) s.pool.close();
