// What a benchmark suite is (bench/harness.ts describes how to write one and
// how it is measured), and the seeded PRNG the suites and the tests use. Its
// own module so that the suites need not import the harness that loads them.

export type ParamValue = string | number | boolean;

export interface BenchContext {
  /** --quick: fewer and smaller cases, shorter runs. */
  quick: boolean;
}

export interface BenchCase {
  /** Record name, e.g. 'ffd'. */
  name: string;
  /** What distinguishes this case; printed and matched by --filter. setup() may add entries. */
  params: Record<string, ParamValue>;
  /** 'verts/s' and the like for throughput, 'ms' for time. */
  unit: string;
  /** Default 'throughput'. */
  measure?: 'throughput' | 'time';
  /**
   * 'wall': timed by the wall clock even under --cpu. For a case whose work runs on several threads
   * (the deform pool's workers): CPU time would add the threads' times up.
   */
  clock?: 'wall';
  /** Work units per run() call (throughput only), e.g. vertices. */
  work?: number;
  setup?(): void | Promise<void>;
  run(): void;
  teardown?(): void | Promise<void>;
}

export interface BenchSuite {
  name: string;
  description: string;
  cases(ctx: BenchContext): BenchCase[];
}

/** Seeded PRNG (mulberry32), uniform in [0, 1): the same inputs on every run and machine. */
export function seededRandom(seed: number): () => number {
  let a = seed >>> 0;
  return () => {
    a = (a + 0x6d2b79f5) >>> 0;
    let t = a;
    t = Math.imul(t ^ (t >>> 15), t | 1);
    t ^= t + Math.imul(t ^ (t >>> 7), t | 61);
    return ((t ^ (t >>> 14)) >>> 0) / 4294967296;
  };
}
