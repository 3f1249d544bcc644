// The benchmark harness: argument parsing, what a record holds, and one real
// (quick, filtered) run of the FFD suite printing JSON. Nothing here asserts
// a speed: numbers are measured in bench/, never tested.
import { afterEach, describe, expect, it, vi } from 'vitest';
import { benchMain, caseLabel, measureCase, parseBenchArgs, seededRandom, BENCH_DEFAULTS, type BenchCase } from '../../bench/harness.ts';
import { SUITES } from '../../bench/suites/index.ts';

afterEach(() => vi.restoreAllMocks());

describe('bench harness', () => {
  it('parses --json, --filter, --quick and --runs, and refuses the unknown', () => {
    const o = parseBenchArgs(['--json', '--filter', '4x4x4', '--quick']);
    expect(o).toMatchObject({ json: true, filter: '4x4x4', quick: true, runs: 3 });
    expect(parseBenchArgs(['--filter=ffd', '--runs', '5'])).toMatchObject({ filter: 'ffd', runs: 5, quick: false });
    expect(parseBenchArgs([])).toEqual({ ...BENCH_DEFAULTS });
    expect(parseBenchArgs(['--fast'])).toMatch(/unknown option '--fast'/);
    expect(parseBenchArgs(['--runs', '0'])).toMatch(/positive integer/);
    expect(parseBenchArgs(['--filter'])).toMatch(/needs a substring/);
    expect(parseBenchArgs(['--cpu'])).toMatchObject({ clock: 'cpu' });
    expect(BENCH_DEFAULTS.clock).toBe('wall');
  });

  it('--cpu: records say their clock was CPU time, and are positive', async () => {
    const c: BenchCase = { name: 'toy', params: {}, unit: 'ops/s', work: 1, run() { let x = 0; for (let i = 0; i < 20000; i++) x += Math.sqrt(i); if (x < 0) throw new Error(); } };
    const rec = await measureCase(c, 'toys', { ...BENCH_DEFAULTS, runs: 3, minRunMs: 2, warmupMs: 1, clock: 'cpu' });
    expect(rec.clock).toBe('cpu');
    expect(rec.median).toBeGreaterThan(0);
    const wall = await measureCase(c, 'toys', { ...BENCH_DEFAULTS, runs: 3, minRunMs: 2, warmupMs: 1 });
    expect('clock' in wall).toBe(false);
  });

  it("--cpu: a case on several threads (clock: 'wall') keeps the wall clock, and its record says so", async () => {
    // run() blocks 3 ms in Atomics.wait: 3 ms or more of wall time, next to no CPU time
    const cell = new Int32Array(new SharedArrayBuffer(4));
    const c: BenchCase = { name: 'toy', params: {}, unit: 'ms', measure: 'time', clock: 'wall', run() { Atomics.wait(cell, 0, 0, 3); } };
    const rec = await measureCase(c, 'toys', { ...BENCH_DEFAULTS, runs: 3, minRunMs: 3, warmupMs: 1, clock: 'cpu' });
    expect(rec.clock).toBe('wall');
    expect(rec.median).toBeGreaterThanOrEqual(3); // a lower bound only: the wall clock can run longer, never shorter
    const plain = await measureCase({ ...c, clock: undefined }, 'toys', { ...BENCH_DEFAULTS, runs: 3, minRunMs: 1, warmupMs: 1, clock: 'cpu' });
    expect(plain.clock).toBe('cpu');
  });

  it('measures a case: setup once, warm-up, runs, teardown; median between min and max', async () => {
    const calls = { setup: 0, run: 0, teardown: 0 };
    const c: BenchCase = {
      name: 'toy', params: { n: 3 }, unit: 'ops/s', work: 10,
      setup() { calls.setup++; c.params.extra = 'yes'; },
      run() { calls.run++; let x = 0; for (let i = 0; i < 1000; i++) x += Math.sqrt(i); if (x < 0) throw new Error(); },
      teardown() { calls.teardown++; },
    };
    const rec = await measureCase(c, 'toys', { ...BENCH_DEFAULTS, runs: 4, minRunMs: 1, warmupMs: 1 });
    expect(calls.setup).toBe(1);
    expect(calls.teardown).toBe(1);
    expect(calls.run).toBeGreaterThanOrEqual(2 + 4);
    expect(rec).toMatchObject({ name: 'toy', unit: 'ops/s', runs: 4, suite: 'toys', params: { n: 3, extra: 'yes' } });
    expect(rec.min).toBeLessThanOrEqual(rec.median);
    expect(rec.median).toBeLessThanOrEqual(rec.max);
    expect(caseLabel(rec)).toBe('toy n=3 extra=yes');
  });

  it('tears a case down even when it throws', async () => {
    let down = false;
    const c: BenchCase = { name: 'bad', params: {}, unit: 'ms', measure: 'time', run() { throw new Error('boom'); }, teardown() { down = true; } };
    await expect(measureCase(c, 's', { ...BENCH_DEFAULTS, minRunMs: 1, warmupMs: 1 })).rejects.toThrow('boom');
    expect(down).toBe(true);
  });

  it('seededRandom repeats its sequence and stays in [0, 1)', () => {
    const a = seededRandom(5), b = seededRandom(5);
    const xs = Array.from({ length: 100 }, () => a());
    expect(xs).toEqual(Array.from({ length: 100 }, () => b()));
    expect(xs.every((x) => x >= 0 && x < 1)).toBe(true);
    expect(new Set(xs).size).toBe(100);
  });

  it('lists the FFD suite with the required lattices, sizes and precisions', async () => {
    const suites = await Promise.all(SUITES.map((load) => load()));
    const ffd = suites.find((s) => s.name === 'ffd')!;
    const labels = ffd.cases({ quick: false }).map(caseLabel);
    for (const lattice of ['2x2x2', '4x4x4', '6x6x6']) for (const vertices of [100000, 1000000]) for (const precision of ['f32', 'f64']) {
      for (const path of precision === 'f32' ? ['js', 'wasm'] : ['js']) expect(labels).toContain(`ffd lattice=${lattice} precision=${precision} vertices=${vertices} path=${path}`);
    }
    expect(ffd.cases({ quick: true }).every((c) => c.params.vertices === 100000)).toBe(true);
  });

  it('prints one JSON array of records with --json (a real quick, filtered run)', async () => {
    const out: string[] = [];
    vi.spyOn(console, 'log').mockImplementation((s) => { out.push(String(s)); });
    vi.spyOn(process.stderr, 'write').mockImplementation(() => true);
    const code = await benchMain(['--json', '--quick', '--runs', '2', '--filter', 'lattice=2x2x2 precision=f32 vertices=100000 path=js']);
    expect(code).toBe(0);
    expect(out).toHaveLength(1);
    const recs = JSON.parse(out[0]);
    expect(recs).toHaveLength(1);
    expect(recs[0]).toMatchObject({ name: 'ffd', unit: 'verts/s', runs: 2, params: { lattice: '2x2x2', precision: 'f32', vertices: 100000, path: 'js', jsKernel: 'generated' } });
    expect(recs[0].median).toBeGreaterThan(0);
  });

  it('exits 1 when the filter matches nothing, 2 on a bad option', async () => {
    vi.spyOn(console, 'error').mockImplementation(() => undefined);
    vi.spyOn(console, 'log').mockImplementation(() => undefined);
    expect(await benchMain(['--filter', 'no-such-case'])).toBe(1);
    expect(await benchMain(['--bogus'])).toBe(2);
  });
});
