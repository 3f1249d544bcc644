// Issue 11, the CLI cases: argument errors in the project's words, write
// errors that name the user's path, and reports that agree with themselves
// (and with the trace they write). Each case checks its message.
import { afterAll, beforeAll, describe, expect, it, vi } from 'vitest';
import { existsSync, mkdtempSync, readdirSync, readFileSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { main } from '../../cli/main.ts';
import { suggestFlag } from '../../cli/args.ts';
import { editDistance } from '../../src/core/rig/rigfile.ts';
import { suggestTargets } from '../../cli/commands/inspect.ts';
import { loadCharacterSource } from '../../cli/character-source.ts';
import { Character, CHARACTER_DEFAULTS } from '../../src/core/character/index.ts';
import { runScenario } from '../../src/core/character/scenario.ts';
import { HAVE_MODELS, modelPath } from '../io/models.ts';

async function capture(argv: string[]): Promise<{ code: number; out: string; err: string }> {
  const out: string[] = [], err: string[] = [];
  const log = vi.spyOn(console, 'log').mockImplementation((...a) => { out.push(a.join(' ')); });
  const error = vi.spyOn(console, 'error').mockImplementation((...a) => { err.push(a.join(' ')); });
  vi.spyOn(process.stderr, 'write').mockImplementation(() => true); // the bake's progress bar
  try {
    let code: number;
    try { code = await main(argv); } catch (e) { err.push(`UNCAUGHT ${String((e as Error).message)}`); code = 99; }
    return { code, out: out.join('\n'), err: err.join('\n') };
  } finally {
    vi.restoreAllMocks();
  }
}

let dir: string;
beforeAll(() => { dir = mkdtempSync(join(tmpdir(), 'effd-msg-')); });
afterAll(() => { rmSync(dir, { recursive: true, force: true }); });

const SHORT = ['--duration', '1', '--hold', '0.5', '--fps', '10'];

describe('argument errors', () => {
  it('edit distance and the nearest flag', () => {
    expect(editDistance('reech', 'reach')).toBe(1);
    expect(editDistance('', 'abc')).toBe(3);
    const flags = { reach: { type: 'string' }, hold: { type: 'string' }, tolerance: { type: 'string' }, 'max-targets': { type: 'string' } } as const;
    expect(suggestFlag('--reech', flags)).toBe('--reach');
    expect(suggestFlag('--tolerence', flags)).toBe('--tolerance');
    expect(suggestFlag('--max-target', flags)).toBe('--max-targets');
    expect(suggestFlag('--zzzzzz', flags)).toBeNull();
  });

  const cases: [string, string[], number, string | RegExp][] = [
    ['simulate: a model file and --builtin', ['simulate', 'CesiumMan.glb', '--builtin', '--reach', '0.9,1.2,0.4'], 1,
      "elastic-ffd simulate: arguments: give a model file or --builtin, not both (got 'CesiumMan.glb' and --builtin)"],
    ['bake: a model file and --builtin', ['bake', '--builtin', 'CesiumMan.glb', '--reach', '0.9,1.2,0.4', '-o', 'OUT'], 1,
      "elastic-ffd bake: arguments: give a model file or --builtin, not both (got 'CesiumMan.glb' and --builtin)"],
    ['inspect: a model file and --builtin', ['inspect', '--builtin', 'CesiumMan.glb'], 2, /give either --builtin or a model file, not both/],
    ['simulate: a misspelt flag', ['simulate', '--reech', '0.9,1.2,0.4'], 1,
      /^elastic-ffd simulate: arguments: unknown option '--reech' \(did you mean '--reach'\?\); the options are --builtin, --rig, --reach, --limb, .*--trace, --plot, --json$/],
    ['bake: a misspelt flag', ['bake', '--reach', '0.9,1.2,0.4', '--tolerence', '0.01', '-o', 'OUT'], 1, /^elastic-ffd bake: arguments: unknown option '--tolerence' \(did you mean '--tolerance'\?\)/],
    ['inspect: a misspelt flag', ['inspect', '--jsn'], 2, /^elastic-ffd inspect: arguments: unknown option '--jsn' \(did you mean '--json'\?\)/],
    ['deform: a misspelt flag', ['deform', '--lattise', 'L.json'], 2, /^elastic-ffd deform: arguments: unknown option '--lattise' \(did you mean '--lattice'\?\)/],
    ['an unknown flag with nothing near', ['simulate', '--zzzzzz', '--reach', '1,1,1'], 1, /unknown option '--zzzzzz'; the options are --builtin/],
    ['--reach with spaces', ['simulate', '--reach', '0.9', '1.2', '0.4'], 1,
      'elastic-ffd simulate: --reach: expected x,y,z: three numbers separated by commas, no spaces (e.g. --reach 0.9,1.2,0.4), got the extra argument(s) 1.2 0.4'],
    ['--reach with spaces after a model file (bake)', ['bake', 'model.glb', '--reach', '0.9', '1.2', '0.4', '-o', 'OUT'], 1,
      /^elastic-ffd bake: --reach: expected x,y,z: three numbers separated by commas, no spaces \(e\.g\. --reach 0\.9,1\.2,0\.4\)/],
    ['--reach with one number', ['simulate', '--reach', '0.9'], 1, "elastic-ffd simulate: --reach: expected three finite numbers x,y,z, got '0.9'"],
    ['--reach without a value', ['simulate', '--reach'], 1, 'elastic-ffd simulate: --reach: needs a value'],
    ['a value given to a switch', ['simulate', '--reach', '1,1,1', '--json=yes'], 1, 'elastic-ffd simulate: --json: takes no value'],
    ['no --reach at all', ['simulate'], 1, 'elastic-ffd simulate: --reach: is required (three finite numbers x,y,z)'],
    // the core names the field the limb came from (scenario.limb), which the CLI maps to its flag
    ['simulate: an unknown --limb', ['simulate', '--builtin', '--reach', '0.9,1.2,0.4', '--limb', 'tail'], 1,
      'elastic-ffd simulate: --limb: unknown limb "tail" (limbs: arm.L, arm.R)'],
    ['bake: an unknown --limb', ['bake', '--builtin', '--reach', '0.9,1.2,0.4', '--limb', 'tail', '-o', 'OUT'], 1,
      'elastic-ffd bake: --limb: unknown limb "tail" (limbs: arm.L, arm.R)'],
  ];
  for (const [what, argv, code, message] of cases) {
    it(what, async () => {
      const out = join(dir, 'out.glb');
      const r = await capture(argv.map((a) => (a === 'OUT' ? out : a)));
      expect(r.code).toBe(code);
      if (typeof message === 'string') expect(r.err.split('\n')[0]).toBe(message);
      else expect(r.err).toMatch(message);
      expect(r.err).not.toMatch(/UNCAUGHT|ERR_PARSE_ARGS|TypeError/);
      expect(existsSync(out)).toBe(false);
    });
  }
});

describe('write errors name the path the user gave', () => {
  it('bake -o into a folder that does not exist', async () => {
    const out = join(dir, 'missing-dir', 'x.glb');
    const r = await capture(['bake', '--reach', '0.9,1.2,0.4', ...SHORT, '-o', out]);
    expect(r.code).toBe(1);
    expect(r.err).toBe(`elastic-ffd bake: ${out}: cannot write: the folder '${join(dir, 'missing-dir')}' does not exist`);
    expect(r.err).not.toMatch(/\.tmp/);
  });

  it('simulate --trace into a folder that does not exist', async () => {
    const trace = join(dir, 'nowhere', 't.json');
    const r = await capture(['simulate', '--reach', '0.9,1.2,0.4', ...SHORT, '--trace', trace]);
    expect(r.code).toBe(1);
    expect(r.err).toBe(`elastic-ffd simulate: ${trace}: cannot write: the folder '${join(dir, 'nowhere')}' does not exist`);
  });
});

describe('reports that agree with themselves', () => {
  it('simulate: the peak, the plan, the squash after release and the undershoot, as the trace has them', async () => {
    const trace = join(dir, 'trace.json');
    // the built-in character's suggested stretch target (inspect)
    const r = await capture(['simulate', '--builtin', '--reach', '0.674,1.142,0.549', '--hold', '1.5', '--duration', '3', '--fps', '30', '--trace', trace]);
    expect(r.code).toBe(0);
    const t = JSON.parse(readFileSync(trace, 'utf8'));
    const frames = t.frames as { stretch: number[]; planned: number }[];
    const after = frames.slice(46).map((f) => f.stretch[0]);
    const squash = Math.min(...after);
    expect(squash).toBeLessThan(0.95); // the spring-back squashes the forearm
    expect(t.summary.squash).toBeCloseTo(squash, 12);
    expect(t.summary.undershoot).toBeCloseTo(1 - squash, 12);
    const planned = Math.max(...frames.map((f) => f.planned));
    expect(t.summary.plannedStretch).toBeCloseTo(planned, 12);
    expect(planned).toBeLessThanOrEqual(CHARACTER_DEFAULTS.maxStretch);
    expect(frames[46].planned).toBe(1); // released: the plan is the rest length
    const f3 = (x: number) => x.toFixed(3);
    expect(r.out).toContain(`peak stretch ${f3(t.summary.peakStretch)} (measured; planned ${f3(planned)}, max stretch 2.5`);
    expect(r.out).toContain(`after release squash ${f3(squash)} (undershoot ${f3(1 - squash)} below rest length)`);
  });

  it('simulate out of reach: a peak above maxStretch is named the springs swinging past the plan, which is the max stretch', async () => {
    const r = await capture(['simulate', '--builtin', '--reach', '0.519,1.511,1.232', '--hold', '1.5', '--duration', '2', '--fps', '30', '--json']);
    const s = JSON.parse(r.out);
    expect(s.reached).toBe(false);
    expect(s.plannedStretch).toBeCloseTo(2.5, 9);
    expect(s.peakStretch).toBeGreaterThan(s.maxStretch); // the springs overshoot
    const text = await capture(['simulate', '--builtin', '--reach', '0.519,1.511,1.232', '--hold', '1.5', '--duration', '2', '--fps', '30']);
    expect(text.out).toContain(`peak stretch ${s.peakStretch.toFixed(3)} (measured; planned 2.500, the max stretch; the springs swing ${(s.peakStretch - 2.5).toFixed(3)} past the plan)`);
  });

  it('bake: the accuracy line states the measured error, then the tolerance, and which side of it the error is', async () => {
    const ok = await capture(['bake', '--reach', '0.674,1.142,0.549', ...SHORT, '-o', join(dir, 'ok.glb'), '--json']);
    const j = JSON.parse(ok.out);
    const fmt = (x: number) => x.toPrecision(2);
    const text = await capture(['bake', '--reach', '0.674,1.142,0.549', ...SHORT, '-o', join(dir, 'ok2.glb')]);
    expect(j.stats.morphError).toBeLessThanOrEqual(j.stats.morphTolerance);
    expect(text.out).toContain(`(morph error ${fmt(j.stats.morphError)}, within the tolerance ${fmt(j.stats.morphTolerance)})`);
    // one morph target is not enough: the warning and the line agree
    const capped = await capture(['bake', '--reach', '0.674,1.142,0.549', ...SHORT, '--max-targets', '1', '-o', join(dir, 'capped.glb'), '--json']);
    const c = JSON.parse(capped.out);
    expect(c.stats.morphError).toBeGreaterThan(c.stats.morphTolerance);
    const cappedText = await capture(['bake', '--reach', '0.674,1.142,0.549', ...SHORT, '--max-targets', '1', '-o', join(dir, 'capped2.glb')]);
    expect(cappedText.out).toContain(`warning: 1 morph targets (--max-targets) leave an error of ${fmt(c.stats.morphError)}, above the tolerance ${fmt(c.stats.morphTolerance)}`);
    expect(cappedText.out).toContain(`(morph error ${fmt(c.stats.morphError)}, above the tolerance ${fmt(c.stats.morphTolerance)})`);
    expect(cappedText.out).not.toMatch(/<=/);
    expect(readdirSync(dir).some((f) => f.endsWith('.tmp'))).toBe(false);
  });
});

describe('inspect suggests targets that do what they say', () => {
  const files: (string | null)[] = [null, ...(HAVE_MODELS ? ['CesiumMan.glb', 'RobotExpressive.glb', 'RiggedFigure.glb', 'RiggedSimple.glb', 'SimpleSkin.glb', 'BrainStem.glb'] : [])];
  if (!HAVE_MODELS) console.warn('[elastic-ffd tests] shared models absent: suggested targets checked on the built-in character only');
  for (const file of files) {
    it(`${file ?? 'built-in character'}: near reaches without stretching, stretch reaches stretched, out of reach misses at full stretch`, async () => {
      const src = await loadCharacterSource(file ? modelPath(file) : null, null);
      const targets = suggestTargets(src.model, src.rig, src.vertexLists);
      expect(targets.length).toBe(src.rig.limbs.length);
      const run = (limb: string, target: [number, number, number]) =>
        runScenario(new Character(src.model, src.rig, {}, src.vertexLists), { limb, target, hold: 1.5, duration: 1.5, fps: 30 }).summary;
      for (const t of targets) {
        const near = run(t.limb, t.near);
        expect(near.reached, `${t.limb} near`).toBe(true);
        expect(near.plannedStretch, `${t.limb} near`).toBeLessThan(1.06);
        const far = run(t.limb, t.outOfReach);
        expect(far.reached, `${t.limb} out of reach`).toBe(false);
        expect(far.plannedStretch).toBeCloseTo(CHARACTER_DEFAULTS.maxStretch, 6);
        const mid = run(t.limb, t.stretch);
        expect(mid.reached, `${t.limb} stretch`).toBe(t.stretchReached);
        if (t.stretchReached) expect(mid.plannedStretch, `${t.limb} stretch`).toBeGreaterThan(1.25);
      }
      // every arm of the characters with arms gets a stretch target it reaches (SimpleSkin's strip may not)
      if (file !== 'SimpleSkin.glb') expect(targets.every((t) => t.stretchReached)).toBe(true);
    }, 120_000);
  }

  it("the README's examples are the suggested stretch targets (built-in character, CesiumMan's arm.L)", async () => {
    const readme = readFileSync(join(import.meta.dirname, '..', '..', 'README.md'), 'utf8');
    const builtin = /simulate --builtin --reach ([-\d.,]+)/.exec(readme)![1];
    const b = await loadCharacterSource(null, null);
    expect(builtin).toBe(suggestTargets(b.model, b.rig).find((t) => t.limb === 'arm.L')!.stretch.join(','));
    expect(readme).toContain(`arm.L: near ${suggestTargets(b.model, b.rig)[0].near.join(',')}   stretch ${builtin}`);
    if (!HAVE_MODELS) return;
    const cesium = /simulate CesiumMan\.glb --reach ([-\d.,]+)/.exec(readme)![1];
    expect(/bake CesiumMan\.glb --reach ([-\d.,]+)/.exec(readme)![1]).toBe(cesium);
    const c = await loadCharacterSource(modelPath('CesiumMan.glb'), null);
    expect(cesium).toBe(suggestTargets(c.model, c.rig, c.vertexLists).find((t) => t.limb === 'arm.L')!.stretch.join(','));
  });

  it('prints them', async () => {
    const r = await capture(['inspect']);
    expect(r.out).toContain('suggested targets (world space; pass one to simulate or bake as --reach x,y,z):');
    expect(r.out).toMatch(/ {2}arm\.L: near [-\d.]+,[-\d.]+,[-\d.]+ {3}stretch [-\d.]+,[-\d.]+,[-\d.]+ {3}out of reach [-\d.]+,[-\d.]+,[-\d.]+/);
  });
});
