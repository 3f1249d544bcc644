// `elastic-ffd simulate` through the CLI dispatcher (in-process): the summary
// agrees with the trace it writes, the trace has the documented shape, the plot
// is an SVG with both curves, and bad input gives a clear error, exit code 1
// and no file.
import { afterAll, beforeAll, describe, expect, it, vi } from 'vitest';
import { existsSync, mkdtempSync, readdirSync, readFileSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { captureCli } from '../helpers/cli.ts';

const capture = (argv: string[]) => captureCli(argv, { catchThrown: true });

let dir: string;
beforeAll(() => { dir = mkdtempSync(join(tmpdir(), 'effd-sim-')); });
afterAll(() => { rmSync(dir, { recursive: true, force: true }); });

describe('elastic-ffd simulate', () => {
  it('--clip layers the reach on a clip (by name or index); an unknown clip is refused with the valid ones', async () => {
    const trace = join(dir, 'walk-trace.json');
    const a = await capture(['simulate', '--builtin', '--reach', '0.9,1.2,0.4', '--duration', '2', '--fps', '30', '--clip', 'walk', '--clip-time', '0.25', '--trace', trace, '--json']);
    expect(a.code).toBe(0);
    const j = JSON.parse(a.out.trim().split('\n').pop()!);
    expect(j.clip).toBe('walk');
    expect(j.reached).toBe(true);
    expect(JSON.parse(readFileSync(trace, 'utf8')).clip).toBe('walk');
    const b = await capture(['simulate', '--builtin', '--reach', '0.9,1.2,0.4', '--duration', '2', '--fps', '30', '--clip', '1', '--clip-time', '0.25', '--json']);
    expect(JSON.parse(b.out.trim().split('\n').pop()!).closest).toBe(j.closest); // index 1 is "walk"
    const c = await capture(['simulate', '--builtin', '--reach', '0.9,1.2,0.4', '--clip', 'moonwalk']);
    expect(c.code).toBe(1);
    expect(c.err).toMatch(/--clip: no clip named "moonwalk" \(clips: 0 "idle", 1 "walk", 2 "wave"\)/);
  });

  it('runs the scenario and writes a trace and a plot that agree with the summary', async () => {
    const trace = join(dir, 'trace.json'), plot = join(dir, 'plot.svg');
    const { code, out } = await capture(['simulate', '--builtin', '--reach', '0.9,1.2,0.4', '--hold', '1.5', '--duration', '3', '--fps', '30', '--trace', trace, '--plot', plot, '--json']);
    expect(code).toBe(0);
    const summary = JSON.parse(out.trim().split('\n').pop()!);
    const t = JSON.parse(readFileSync(trace, 'utf8'));
    expect(t.frames.length).toBe(91); // frame 0 plus 3 s at 30 fps
    for (const f of t.frames) {
      expect(f.hand.every(Number.isFinite)).toBe(true);
      expect(f.stretch.length).toBe(1); // one elastic segment on each arm of the built-in rig
      expect(Number.isFinite(f.energy)).toBe(true);
    }
    // the target is given while held, null after release (1.5 s at 30 fps = frame 45)
    expect(t.frames[45].target).toEqual([0.9, 1.2, 0.4]);
    expect(t.frames[46].target).toBeNull();
    // the summary is what the frames say
    const peak = Math.max(...t.frames.map((f: { stretch: number[] }) => f.stretch[0]));
    expect(summary.peakStretch).toBeCloseTo(peak, 12);
    const closest = Math.min(...t.frames.slice(0, 46).map((f: { hand: number[] }) => Math.hypot(f.hand[0] - 0.9, f.hand[1] - 1.2, f.hand[2] - 0.4)));
    expect(summary.closest).toBeCloseTo(closest, 9);
    expect(summary.reached).toBe(true);
    expect(summary.peakStretch).toBeGreaterThan(1.05);
    expect(summary.limb).toBe('arm.L'); // the nearer arm: the target is on the character's left (+X)
    const svg = readFileSync(plot, 'utf8');
    expect(svg.startsWith('<svg')).toBe(true);
    expect((svg.match(/<polyline /g) ?? []).length).toBe(2);
    expect(svg).toContain('release');
  });

  it('prints a one-line summary by default', async () => {
    const { code, out } = await capture(['simulate', '--reach', '-0.9,1.2,0.4', '--duration', '1', '--hold', '0.5']);
    expect(code).toBe(0);
    expect(out).toMatch(/arm\.R: (reached|did not reach)/);
    expect(out).toMatch(/peak stretch \d/);
  });

  it.each([
    [['--reach', '1,nope,2'], /--reach: expected three finite numbers/],
    [['--reach', '1,2'], /--reach: expected three finite numbers/],
    [['--reach', '1,2,Infinity'], /--reach: expected three finite numbers/],
    [['--reach', '1,1,1', '--limb', 'tail'], /unknown limb "tail" \(limbs: arm\.L, arm\.R\)/],
    [['--reach', '1,1,1', '--duration=-1'], /--duration: expected a finite number >= 0 \(s\), got/],
    [['--reach', '1,1,1', '--hold=-2'], /--hold: expected a finite number >= 0 \(s\), got/],
    [['--reach', '1,1,1', '--hold', '-2'], /--hold: expected a finite number >= 0 \(s\), got/],
    [['--reach', '1,1,1', '--fps', '0'], /--fps: expected a finite number in \(0, 10000\] \(1\/s\), got/],
    [[], /--reach: is required/],
    // flags derived from the options schema, checked by it, errors named by flag
    [['--reach', '1,1,1', '--integrator', 'euler'], /--integrator: expected one of 'verlet', 'exact'/],
    [['--reach', '1,1,1', '--damping-ratio', '-1'], /--damping-ratio: expected a finite number >= 0/],
    [['--reach', '1,1,1', '--max-stretch', 'lots'], /--max-stretch: expected a finite number >= 1/],
    // a check in the library (options.frequency) reaches the user as the flag
    [['--reach', '1,1,1', '--frequency', '100'], /--frequency: Verlet is unstable/],
  ])('refuses %j with a clear error and writes nothing', async (args, message) => {
    const trace = join(dir, 'bad-trace.json'), plot = join(dir, 'bad-plot.svg');
    const { code, err } = await capture(['simulate', ...(args as string[]), '--trace', trace, '--plot', plot]);
    expect(code).toBe(1);
    expect(err).toMatch(message as RegExp);
    expect(existsSync(trace)).toBe(false);
    expect(existsSync(plot)).toBe(false);
    expect(readdirSync(dir).filter((f) => f.startsWith('bad-') || f.includes('.tmp'))).toEqual([]);
  });
});

describe('library fields map to CLI flags', () => {
  it('asFlagError renames the fields a flag sets and leaves the rest', async () => {
    const { asFlagError, FIELD_FLAGS } = await import('../../cli/options.ts');
    const { ElasticFFDError } = await import('../../src/core/errors.ts');
    expect(FIELD_FLAGS.get('scenario.target')).toBe('--reach');
    expect(FIELD_FLAGS.get('options.dampingRatio')).toBe('--damping-ratio');
    expect(FIELD_FLAGS.get('bake.maxMorphTargets')).toBe('--max-targets');
    const e = asFlagError(new ElasticFFDError('scenario.target', 'expected three finite numbers [x, y, z], got undefined')) as Error;
    expect(e.message).toBe('--reach: expected three finite numbers [x, y, z], got undefined');
    const other = new ElasticFFDError('rig.json: dynamics.frequency', 'x');
    expect(asFlagError(other)).toBe(other);
  });

  it('the simulate help lists the schema defaults', async () => {
    const { usage } = await import('../../cli/commands/simulate.ts');
    const { CHARACTER_DEFAULTS } = await import('../../src/core/character/options.ts');
    expect(usage).toMatch(new RegExp(`--damping-ratio f .*default ${CHARACTER_DEFAULTS.dampingRatio}\\)`));
    expect(usage).toMatch(/--integrator verlet\|exact /);
  });
});

