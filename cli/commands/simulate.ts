import { parseArgs } from 'node:util';
import { Character } from '../../src/core/character/index.ts';
import { readFileSync } from 'node:fs';
import { runScenario, SCENARIO_DEFAULTS, validateCarryPath, type CarryPoint, type ScenarioOptions } from '../../src/core/character/scenario.ts';
import { ElasticFFDError } from '../../src/core/errors.ts';
import { loadCharacterSource } from '../character-source.ts';
import { writeFileAtomic } from '../formats/atomic.ts';
import { lineChartSVG } from '../svg-plot.ts';

export const usage = `usage: elastic-ffd simulate [--builtin | model.glb] --reach x,y,z [options]

Runs the reach / hold / release scenario headless: the target is set at time 0,
held for --hold seconds, then released; the run lasts --duration seconds.

options:
  --builtin            the built-in character (default when no file is given)
  --rig rig.json       rig description for a glTF model (default: auto-rig)
  --reach x,y,z        target, world space (model units)
  --limb name          limb to reach with (default: chosen by the target: an arm, a leg near the floor, the neck at face height)
  --hold s             seconds the target is held (default ${SCENARIO_DEFAULTS.hold})
  --duration s         seconds in all (default ${SCENARIO_DEFAULTS.duration})
  --fps n              frames per second (default ${SCENARIO_DEFAULTS.fps})
  --integrator name    verlet (the paper's) or exact
  --clip name|index    layer the reach on this clip of the model (looping; default: none)
  --clip-time s        clip time at the start of the run (default 0)
  --carry path.json    grab and carry: once the hand has the target, carry it along
                       timed points {"points": [{"time": s, "target": [x, y, z]}, ...]}
  --trace out.json     write every frame: time, hand, target, stretch, energy
  --plot out.svg       draw stretch and hand distance over time
  --json               print the summary as JSON`;

export function parseVector(text: string | undefined, flag: string): [number, number, number] {
  if (text === undefined) throw new ElasticFFDError(flag, 'is required (three numbers x,y,z)');
  const parts = text.split(',').map((s) => s.trim());
  const v = parts.map(Number);
  if (parts.length !== 3 || parts.some((p) => p === '') || v.some((x) => !Number.isFinite(x))) {
    throw new ElasticFFDError(flag, `expected three finite numbers x,y,z, got '${text}'`);
  }
  return [v[0], v[1], v[2]];
}

export function parseNumber(text: string | undefined, flag: string, fallback: number): number {
  if (text === undefined) return fallback;
  const v = Number(text);
  if (text.trim() === '' || !Number.isFinite(v)) throw new ElasticFFDError(flag, `expected a number, got '${text}'`);
  return v;
}

export const SCENARIO_FLAGS = {
  builtin: { type: 'boolean' },
  rig: { type: 'string' },
  reach: { type: 'string' },
  limb: { type: 'string' },
  hold: { type: 'string' },
  duration: { type: 'string' },
  fps: { type: 'string' },
  integrator: { type: 'string' },
  clip: { type: 'string' },
  'clip-time': { type: 'string' },
  carry: { type: 'string' },
} as const;

/** Reads a carry path file ({"points": [...]} or a bare array), naming the file and the point at fault. */
export function readCarryPath(file: string): CarryPoint[] {
  let text: string;
  try { text = readFileSync(file, 'utf8'); } catch { throw new ElasticFFDError(file, 'cannot read the carry path file'); }
  let json: unknown;
  try { json = JSON.parse(text.replace(/^\uFEFF/, '')); } catch (e) { throw new ElasticFFDError(file, `not valid JSON (${(e as Error).message})`); }
  const points = Array.isArray(json) ? json : (json as { points?: unknown } | null)?.points;
  const where = Array.isArray(json) ? file : `${file}: points`;
  validateCarryPath(points, where);
  return points;
}

export function scenarioFromFlags(values: Record<string, string | boolean | undefined>): ScenarioOptions {
  return {
    target: parseVector(values.reach as string | undefined, '--reach'),
    limb: (values.limb as string | undefined) ?? null,
    hold: parseNumber(values.hold as string | undefined, '--hold', SCENARIO_DEFAULTS.hold),
    duration: parseNumber(values.duration as string | undefined, '--duration', SCENARIO_DEFAULTS.duration),
    fps: parseNumber(values.fps as string | undefined, '--fps', SCENARIO_DEFAULTS.fps),
    clip: (values.clip as string | undefined) ?? null,
    clipTime: parseNumber(values['clip-time'] as string | undefined, '--clip-time', 0),
    ...(typeof values.carry === 'string' ? { path: readCarryPath(values.carry) } : {}),
  };
}

export async function run(args: string[]): Promise<number> {
  const { values, positionals } = parseArgs({
    args, allowPositionals: true,
    options: { ...SCENARIO_FLAGS, trace: { type: 'string' }, plot: { type: 'string' }, json: { type: 'boolean' } },
  });
  if (positionals.length > 1) throw new ElasticFFDError('arguments', `expected at most one model file, got ${positionals.join(' ')}`);
  const scenario = scenarioFromFlags(values);
  const file = values.builtin ? null : (positionals[0] ?? null);
  const src = await loadCharacterSource(file, values.rig ?? null);
  const character = new Character(src.model, src.rig, values.integrator ? { integrator: values.integrator as 'verlet' | 'exact' } : {}, src.vertexLists);
  if (scenario.limb !== null) character.limbIndex(scenario.limb); // unknown limb: error before running
  if (scenario.clip != null) scenario.clip = character.findClip(scenario.clip, '--clip'); // unknown clip: refused, listing the valid ones
  const t0 = performance.now();
  const { frames, summary } = runScenario(character, scenario);
  const ms = performance.now() - t0;

  if (values.trace) {
    const trace = { source: src.label, limb: summary.limb, clip: character.clip, fps: scenario.fps, hold: scenario.hold, summary, frames };
    await writeFileAtomic(values.trace, JSON.stringify(trace) + '\n');
  }
  if (values.plot) {
    const svg = lineChartSVG({
      title: `${src.label}: ${summary.limb} reaching [${scenario.target.join(', ')}]`,
      times: frames.map((f) => f.time),
      series: [
        { label: 'stretch (largest segment ratio)', color: '#d62728', axis: 'left', values: frames.map((f) => Math.max(...f.stretch)) },
        { label: 'hand to target distance', color: '#1f77b4', axis: 'right', values: frames.map((f) => f.distance) },
      ],
      markers: [{ time: scenario.hold, label: 'release' }],
    });
    await writeFileAtomic(values.plot, svg);
  }
  if (values.json) {
    console.log(JSON.stringify({ source: src.label, clip: character.clip, ...summary, wallMs: ms }));
  } else {
    for (const n of src.notes) console.log(n);
    const reached = summary.reached
      ? `reached the target (closest ${summary.closest.toPrecision(3)}, at release ${summary.distanceAtRelease.toPrecision(3)})`
      : `did not reach the target (closest ${summary.closest.toPrecision(3)})`;
    const carried = summary.carryDistance === null ? '' : `; carried it, hand within ${summary.carryDistance.toPrecision(3)} of it`;
    const settle = summary.settleTime === null ? 'not settled within the run' : `settled ${summary.settleTime.toFixed(2)} s after release`;
    const on = character.clip === null ? '' : ` on clip "${character.clip}"`;
    console.log(`${src.label}, ${summary.limb}${on}: ${reached}; peak stretch ${summary.peakStretch.toFixed(3)}, overshoot ${summary.overshoot.toFixed(3)}${carried}; ${settle}; ${summary.frames} frames in ${ms.toFixed(0)} ms`);
  }
  return 0;
}
