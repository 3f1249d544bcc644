/**
 * The benchmark harness behind `npm run bench` (bench/run.ts) and
 * `elastic-ffd bench` (cli/commands/bench.ts).
 *
 * ---- Writing a suite -------------------------------------------------------
 * A suite is a module in bench/suites/ exporting `suite: BenchSuite`, listed
 * with one line in bench/suites/index.ts. `cases(ctx)` returns the cases;
 * nothing heavy happens there: each case allocates its inputs in `setup()`
 * (seeded: use `seededRandom` from bench/suite.ts, where the interface lives) and drops them in `teardown()`, so that only
 * one case's data is alive at a time. `run()` is the timed operation.
 *
 *   export const suite: BenchSuite = {
 *     name: 'skinning',
 *     description: 'linear blend skinning, 4 influences',
 *     cases: (ctx) => [100_000, ...(ctx.quick ? [] : [1_000_000])].map((n) => {
 *       let job: SkinningJob;
 *       return {
 *         name: 'skinning', params: { vertices: n, influences: 4 },
 *         unit: 'verts/s', work: n,              // throughput: work * calls / second
 *         setup() { job = makeJob(n, seededRandom(1)); },
 *         run() { job.run(); },
 *         teardown() { job = undefined!; },
 *       };
 *     }),
 *   };
 *
 * Measures: 'throughput' (default; `work` units per run() call, reported per
 * second in `unit`, e.g. 'verts/s') or 'time' (milliseconds per call, `unit`
 * 'ms', or microseconds with `unit` 'us'). setup() may add params (e.g. which kernel it got).
 *
 * ---- How it measures --------------------------------------------------------
 * Per case: setup, warm-up (calls for >= warmupMs, at least 3), then up to
 * `runs` runs, each timing as many calls as fill minRunMs (at least one), and
 * stopping early (never below 3 runs) once the case has used maxCaseMs. The
 * record's `median` is the median over runs; `min`/`max` are the extremes.
 * Output: a table, or with --json one JSON array of records
 * {"name","params":{...},"median","unit","runs", ...} (README, "Benchmark
 * records"); with --cpu also "clock": 'cpu', or 'wall' for a case on several
 * threads (BenchCase.clock: CPU time would add the threads up).
 */
import { SUITES } from './suites/index.ts';
import type { BenchCase, BenchContext, ParamValue } from './suite.ts';

export type { BenchCase, BenchContext, BenchSuite, ParamValue } from './suite.ts';
export { seededRandom } from './suite.ts';

export interface BenchRecord {
  name: string;
  params: Record<string, ParamValue>;
  median: number;
  unit: string;
  runs: number;
  min: number;
  max: number;
  suite: string;
  /**
   * Present with --cpu: 'cpu', the clock was this process's CPU time, not the wall clock; 'wall', the
   * case runs on several threads and was timed by the wall clock all the same (BenchCase.clock).
   */
  clock?: 'cpu' | 'wall';
}

export interface BenchOptions {
  quick: boolean;
  filter: string | null;
  json: boolean;
  runs: number;
  minRunMs: number;
  warmupMs: number;
  maxCaseMs: number;
  /**
   * 'cpu': time runs by this process's CPU time (user + system) instead of
   * the wall clock: on a shared, overloaded machine the wall clock counts the
   * time other processes hold the core (measured here at a load average of
   * ~20 on 2 cores: wall-clock figures 10-20x worse than CPU time).
   */
  clock: 'wall' | 'cpu';
}

export const BENCH_DEFAULTS: Readonly<BenchOptions> = Object.freeze({
  quick: false, filter: null, json: false, runs: 7, minRunMs: 150, warmupMs: 300, maxCaseMs: 8000, clock: 'wall',
});

/** Milliseconds of this process's CPU time (user + system). */
function cpuNow(): number {
  const u = process.cpuUsage();
  return (u.user + u.system) / 1000;
}

const QUICK: Partial<BenchOptions> = { runs: 3, minRunMs: 40, warmupMs: 250, maxCaseMs: 2000 };

export function caseLabel(c: { name: string; params: Record<string, ParamValue> }): string {
  return [c.name, ...Object.entries(c.params).map(([k, v]) => `${k}=${v}`)].join(' ');
}

function median(xs: number[]): number {
  const s = xs.slice().sort((a, b) => a - b);
  const h = s.length >> 1;
  return s.length % 2 ? s[h] : (s[h - 1] + s[h]) / 2;
}

/** Runs one case and returns its record. */
export async function measureCase(c: BenchCase, suite: string, o: BenchOptions): Promise<BenchRecord> {
  await c.setup?.();
  try {
    const time = c.measure === 'time';
    const work = c.work ?? 1;
    const cpu = o.clock === 'cpu' && c.clock !== 'wall';
    const now = cpu ? cpuNow : () => performance.now();
    let t0 = performance.now();
    let calls = 0;
    while (calls < 3 || performance.now() - t0 < o.warmupMs) { c.run(); calls++; }
    const values: number[] = [];
    const start = performance.now();
    for (let r = 0; r < o.runs; r++) {
      let n = 0;
      t0 = now();
      let dt = 0;
      do { c.run(); n++; dt = now() - t0; } while (dt < o.minRunMs);
      values.push(time ? (c.unit === 'us' ? (1000 * dt) / n : dt / n) : (work * n) / (dt / 1000));
      if (r >= 2 && performance.now() - start > o.maxCaseMs) break;
    }
    return {
      name: c.name, params: { ...c.params }, median: median(values), unit: c.unit, runs: values.length,
      min: Math.min(...values), max: Math.max(...values), suite, ...(o.clock === 'cpu' ? { clock: cpu ? 'cpu' as const : 'wall' as const } : {}),
    };
  } finally {
    await c.teardown?.();
  }
}

function formatValue(x: number): string {
  if (x >= 1e6) return `${(x / 1e6).toFixed(2)} M`;
  if (x >= 1e3) return `${(x / 1e3).toFixed(2)} k`;
  return x.toPrecision(4);
}

export function parseBenchArgs(argv: string[]): BenchOptions | string {
  const o: BenchOptions = { ...BENCH_DEFAULTS };
  let runs: number | null = null;
  for (let i = 0; i < argv.length; i++) {
    const a = argv[i];
    if (a === '--json') o.json = true;
    else if (a === '--quick') o.quick = true;
    else if (a === '--filter') { const v = argv[++i]; if (v === undefined) return '--filter needs a substring'; o.filter = v; }
    else if (a.startsWith('--filter=')) o.filter = a.slice(9);
    else if (a === '--cpu') o.clock = 'cpu';
    else if (a === '--runs') { const v = Number(argv[++i]); if (!Number.isInteger(v) || v < 1) return '--runs needs a positive integer'; runs = v; }
    else return `unknown option '${a}'`;
  }
  if (o.quick) Object.assign(o, QUICK);
  if (runs !== null) o.runs = runs;
  return o;
}

export const BENCH_USAGE = `usage: npm run bench -- [--json] [--filter <substring>] [--quick] [--runs N] [--cpu]
       elastic-ffd bench [same options]

Runs the benchmark suites of bench/suites/ (seeded inputs, warm-up, median of
several runs) and prints a table, or with --json one JSON array of records
{"name", "params", "median", "unit", "runs", "min", "max", "suite"}.

  --json             JSON only on stdout (progress goes to stderr)
  --filter S         only cases whose label contains S (label: "name key=value ...")
  --quick            fewer, smaller cases and shorter runs
  --runs N           timed runs per case (default ${BENCH_DEFAULTS.runs}; --quick ${QUICK.runs})
  --cpu              time by this process's CPU time instead of the wall clock (a shared, loaded machine);
                     cases on several threads (workers=N) keep the wall clock, and their records say so`;

/** The whole `bench` command. Returns the exit code. */
export async function benchMain(argv: string[]): Promise<number> {
  if (argv.includes('--help') || argv.includes('-h')) { console.log(BENCH_USAGE); return 0; }
  const o = parseBenchArgs(argv);
  if (typeof o === 'string') { console.error(`bench: ${o}\n\n${BENCH_USAGE}`); return 2; }
  const progress = o.json ? (s: string) => process.stderr.write(s + '\n') : (s: string) => console.log(s);
  const records: BenchRecord[] = [];
  const ctx: BenchContext = { quick: o.quick };
  if (!o.json) progress(`node ${process.version}, ${o.quick ? 'quick, ' : ''}${o.runs} runs per case${o.filter ? `, filter '${o.filter}'` : ''}${o.clock === 'cpu' ? ', CPU-time clock' : ''}`);
  for (const load of SUITES) {
    const suite = await load();
    const cases = suite.cases(ctx).filter((c) => o.filter === null || caseLabel(c).includes(o.filter) || suite.name.includes(o.filter));
    if (cases.length === 0) continue;
    if (!o.json) progress(`\n${suite.name}: ${suite.description}`);
    for (const c of cases) {
      const rec = await measureCase(c, suite.name, o);
      records.push(rec);
      const spread = rec.median > 0 ? ` (${formatValue(rec.min)}..${formatValue(rec.max)}, ${rec.runs} runs)` : '';
      progress(`  ${caseLabel(rec).padEnd(64)} ${formatValue(rec.median).padStart(10)} ${rec.unit}${spread}${rec.clock === 'wall' ? ', wall clock' : ''}`);
    }
  }
  if (records.length === 0) { console.error(`bench: no case matches '${o.filter}'`); return 1; }
  if (o.json) console.log(JSON.stringify(records));
  return 0;
}
