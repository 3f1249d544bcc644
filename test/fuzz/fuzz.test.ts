// The seeded fuzz sample of issue 15, in `npm test`: a few hundred generated
// inputs of every kind through the real CLI (in-process), and the simulation
// side through the Character API. The long run is `npm run fuzz -- --cases N`.
// Each case is judged by test/fuzz/harness.ts against the promise: accepted
// with finite outputs, or refused naming the file and a field or line, with
// no exception text, no stack trace and no output left behind.
import { describe, expect, it } from 'vitest';
import { mkdtempSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { BUILTIN_RIG } from '../../src/core/builtin/index.ts';
import { JS_TEXT, failures, jsonFinite, newSimStats, runCase, runFuzz, simulationRun, stretchBound, table } from './harness.ts';
import { rng } from '../helpers/random.ts';
import { HAVE_MODELS } from '../io/models.ts';

describe('fuzz harness: its judges see a planted violation', () => {
  it('JSON with NaN written as null, or Infinity, is not finite; clean JSON is', () => {
    expect(jsonFinite('{"frames":[{"hand":[0,1,2],"stretch":[1.2]}],"settleTime":null}')).toBe(true);
    expect(jsonFinite('{"frames":[{"hand":[0,null,2]}]}')).toBe(false);
    expect(jsonFinite('{"x":1e999}')).toBe(false);
  });
  it('exception text is recognised, the project\'s own messages are not', () => {
    expect(JS_TEXT.test("not a valid glTF 2.0 file: Cannot read properties of undefined (reading 'buffer')")).toBe(true);
    expect(JS_TEXT.test('RangeError: Maximum call stack size exceeded')).toBe(true);
    expect(JS_TEXT.test("m.glb: nodes[12].children[3]: expected an index into nodes (0..20), got null")).toBe(false);
  });
});

describe('fuzz sample (seeded)', () => {
  it('250 CLI cases: every one accepted with finite output or refused cleanly', { timeout: 120_000 }, async () => {
    const results = await runFuzz(250, 15);
    const bad = failures(results, { timed: false }); // refusal times: npm run fuzz (no timed tests)
    if (bad.length) console.log(table(results), '\n', bad.slice(0, 10));
    expect(bad.map((b) => `${b.outcome} ${b.ms.toFixed(0)} ms [${b.kind}] ${b.label}: ${b.message}`)).toEqual([]);
    if (HAVE_MODELS) expect(results.filter((r) => r.kind.startsWith('shared models')).map((r) => r.outcome)).toEqual(Array(7).fill('accepted'));
    // every kind was exercised, with refusals and acceptances
    const kinds = new Set(results.map((r) => r.kind));
    for (const k of ['lattice / points -> deform', 'rig / vertex lists -> inspect, simulate']) expect(kinds.has(k)).toBe(true);
    if (HAVE_MODELS) expect(kinds.has('mutated glTF/GLB -> inspect')).toBe(true);
  });

  it('simulation: random targets and steps, reach/release toggled, a 5,000-step soak: never NaN, stretch within its bound', { timeout: 120_000 }, () => {
    const stats = newSimStats();
    const r = rng(15);
    for (let i = 0; i < 12; i++) simulationRun(r, 150, stats);
    simulationRun(rng(16), 5_000, stats, true);
    expect(stats.failures).toEqual([]);
    expect(stats.nan).toBe(0);
    expect(stats.refused).toBeGreaterThan(0); // NaN targets and negative steps were tried, and refused
    expect(stats.worstStretch).toBeGreaterThan(1.2); // limbs did stretch
    expect(stats.worstStretch).toBeLessThanOrEqual(stats.bound);
    expect(stretchBound(2.5, 1)).toEqual([1 - 0.03, 2.5 + 0.03]); // no overshoot at critical damping
    expect(stretchBound(2.5, 0.4)[1]).toBeCloseTo(1 + 1.5 / (1 - Math.exp(-Math.PI * 0.4 / Math.sqrt(0.84))) + 0.03, 12);
  });
});

// Inputs that long runs (`npm run fuzz`) found breaking the promise, each kept here as the harness judges
// it (outcome 'refused': named, no exception text, no output). Session 7, seeds 1407, 90210 and 31337
// (1,530 + 8,078 + 4,040 CLI cases and 231 simulation runs): one case.
describe('fuzz regressions (found by long runs)', () => {
  it("seed 1407: a rig whose lattices[0].selection.file names a file that is not there ('a'): refused naming rig.json and the field (it named only the missing path)", async () => {
    const rig = structuredClone(BUILTIN_RIG) as unknown as { lattices: { bone: string; selection: unknown }[] };
    rig.lattices[0].selection = { mode: 'list', file: 'a' };
    const list = { bone: rig.lattices[0].bone, vertices: [0, 7, 14] };
    const root = mkdtempSync(join(tmpdir(), 'elastic-ffd-fuzz-regress-'));
    try {
      for (const sim of [false, true]) {
        const res = await runCase({
          kind: 'rig / vertex lists -> inspect, simulate', label: `selection.file "a" (${sim ? 'simulate' : 'inspect'})`,
          files: { 'rig.json': JSON.stringify(rig), 'list.json': JSON.stringify(list) },
          argv: (d) => sim
            ? ['simulate', '--builtin', '--rig', join(d, 'rig.json'), '--reach', '0.5,1.4,0.3', '--duration', '0.5', '--fps', '30', '--trace', join(d, 'out', 't.json'), '--json']
            : ['inspect', '--builtin', '--rig', join(d, 'rig.json'), '--json'],
          outputs: (d) => (sim ? [join(d, 'out', 't.json')] : []),
          names: (d) => [join(d, 'rig.json'), join(d, 'list.json'), 'options.', '--limb'],
        }, root);
        expect(res.outcome, res.message).toBe('refused');
        expect(res.message).toMatch(/rig\.json: lattices\[0\]\.selection\.file: cannot read the vertex-list file 'a' \(.*\): no such file or folder/);
      }
    } finally {
      rmSync(root, { recursive: true, force: true });
    }
  });
});
