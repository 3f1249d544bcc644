import { readFileSync } from 'node:fs';
import { Character, type CharacterOptions, runScenario, SCENARIO_DEFAULTS, validateCarryPath, validateScenario, type CarryPoint, type ScenarioFrame, type ScenarioOptions, type ScenarioSummary, ElasticFFDError } from 'elastic-ffd/core';
import { fsReason, parseJsonInput, GLTF_LIMITS } from 'elastic-ffd/io';
import { modelFileArg, parseCommandArgs } from '../args.ts';
import { loadCharacterSource } from '../character-source.ts';
import { writeFilesAtomic } from '../formats/atomic.ts';
import { lineChartSVG } from '../svg-plot.ts';
import { CHARACTER_FLAGS, SCENARIO_FLAG_GROUP, helpLines, parseArgsOptions, readFlags } from '../options.ts';
import { MOTION_FLAGS, MOTION_USAGE, motionOptionsFromFlags } from '../motion-flags.ts';

export const usage = `usage: elastic-ffd simulate [--builtin | model.glb] --reach x,y,z [options]

Runs the reach / hold / release scenario headless: the target is set at time 0,
held for --hold seconds, then released; the run lasts --duration seconds.

options:
  --builtin            the built-in character (default when no file is given)
  --rig rig.json       rig description for a glTF model (default: auto-rig)
${helpLines(SCENARIO_FLAG_GROUP)}
${helpLines(CHARACTER_FLAGS)}
  --max-vertices n     most vertices of a glTF model (default ${GLTF_LIMITS.maxVertices})
  --carry path.json    grab and carry: once the hand has the target, carry it along
                       timed points {"points": [{"time": s, "target": [x, y, z]}, ...]}
${MOTION_USAGE}
  --trace out.json     write every frame: time, hand, target, stretch, energy, penetration
  --plot out.svg       draw stretch and hand distance over time
  --json               print the summary as JSON`;

/** The flags of a scenario command: the scenario's and the Character's (from the options schema), and the character source. */
export const SCENARIO_FLAGS = {
  builtin: { type: 'boolean' },
  rig: { type: 'string' },
  ...parseArgsOptions(SCENARIO_FLAG_GROUP, CHARACTER_FLAGS),
  'max-vertices': { type: 'string' },
  carry: { type: 'string' },
  ...MOTION_FLAGS, // --gravity, --wind, --colliders (motion-flags.ts)
} as const;

/** Reads a carry path file ({"points": [...]} or a bare array), naming the file and the point at fault. */
export function readCarryPath(file: string): CarryPoint[] {
  let text: string;
  try { text = readFileSync(file, 'utf8'); } catch (err) { throw new ElasticFFDError(file, `cannot read the carry path file: ${fsReason(err, file)}`); }
  const json = parseJsonInput(text, file); // BOM, depth and finite numbers checked
  const points = Array.isArray(json) ? json : (json as { points?: unknown } | null)?.points;
  const where = Array.isArray(json) ? file : `${file}: points`;
  validateCarryPath(points, where);
  return points;
}

export function scenarioFromFlags(values: Record<string, string | boolean | undefined>): ScenarioOptions {
  return {
    ...SCENARIO_DEFAULTS,
    ...readFlags(SCENARIO_FLAG_GROUP, values),
    ...(typeof values.carry === 'string' ? { path: readCarryPath(values.carry) } : {}),
  } as ScenarioOptions;
}

/** The Character options the command line gives (absent flags: the rig's or the library's defaults). */
export function characterFromFlags(values: Record<string, string | boolean | undefined>): Partial<CharacterOptions> {
  return readFlags(CHARACTER_FLAGS, values) as Partial<CharacterOptions>;
}

/**
 * The stretch figures of a summary, each named for what it is: the measured
 * peak, the largest stretch the IK planned (bounded by maxStretch) and, when
 * the peak is above the plan, that the springs swung past it; the squash after
 * release and how far below rest length it went.
 */
export function describeStretch(s: ScenarioSummary, released: boolean): string {
  const f = (x: number) => x.toFixed(3);
  const plan = s.plannedStretch >= s.maxStretch - 5e-4 ? `planned ${f(s.plannedStretch)}, the max stretch` : `planned ${f(s.plannedStretch)}, max stretch ${s.maxStretch}`;
  const swing = s.peakStretch > s.plannedStretch + 5e-4 ? `; the springs swing ${f(s.peakStretch - s.plannedStretch)} past the plan` : '';
  let text = `peak stretch ${f(s.peakStretch)} (measured; ${plan}${swing})`;
  if (released) {
    text += s.undershoot >= 5e-4
      ? `; after release squash ${f(s.squash)} (undershoot ${f(s.undershoot)} below rest length)`
      : '; after release no squash below rest length';
  }
  return text;
}

export async function run(args: string[]): Promise<number> {
  const { values, positionals } = parseCommandArgs(args, { ...SCENARIO_FLAGS, trace: { type: 'string' }, plot: { type: 'string' }, json: { type: 'boolean' } } as const);
  const modelFile = modelFileArg(positionals, values.builtin as boolean | undefined, args);
  const scenario = scenarioFromFlags(values);
  validateScenario(scenario); // the work cap and the ranges, before the model is read
  const options = { ...characterFromFlags(values), ...motionOptionsFromFlags(values) }; // + --gravity, --wind, --colliders
  const file = modelFile;
  const src = await loadCharacterSource(file, values.rig ?? null, maxVerticesFromFlags(values));
  const character = new Character(src.model, src.rig, options, src.vertexLists);
  if (scenario.limb !== null) character.limbIndex(scenario.limb, 'scenario.limb'); // unknown limb: error before running (shown as --limb)
  if (scenario.clip != null) scenario.clip = character.findClip(scenario.clip, '--clip'); // unknown clip: refused, listing the valid ones
  const t0 = performance.now();
  const { frames, summary } = runScenario(character, scenario);
  const ms = performance.now() - t0;

  // outputs: every value checked finite, then all files written together (none on failure)
  checkFiniteFrames(frames);
  const outputs: { path: string; data: string }[] = [];
  if (values.trace) {
    const trace = { source: src.label, limb: summary.limb, clip: character.clip, fps: scenario.fps, hold: scenario.hold, summary, frames };
    outputs.push({ path: values.trace, data: JSON.stringify(trace) + '\n' });
  }
  if (values.plot) {
    const svg = lineChartSVG({
      title: `${src.label}: ${summary.limb} reaching [${scenario.target.join(', ')}]`,
      times: frames.map((f) => f.time),
      series: [
        { label: 'stretch (largest segment ratio)', color: '#d62728', axis: 'left', values: frames.map((f) => (f.stretch.length ? Math.max(...f.stretch) : 1)) },
        { label: 'hand to target distance', color: '#1f77b4', axis: 'right', values: frames.map((f) => f.distance) },
      ],
      markers: [{ time: scenario.hold, label: 'release' }],
    });
    if (/NaN|Infinity/.test(svg)) throw new ElasticFFDError(values.plot, 'internal error: the plot holds a non-finite coordinate; nothing written (please report this with the command line)');
    outputs.push({ path: values.plot, data: svg });
  }
  await writeFilesAtomic(outputs);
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
    const released = scenario.duration > scenario.hold;
    console.log(`${src.label}, ${summary.limb}${on}: ${reached}; ${describeStretch(summary, released)}; overshoot ${summary.overshoot.toFixed(3)} above the stretch at release${carried}; ${settle}; ${summary.frames} frames in ${ms.toFixed(0)} ms`);
  }
  return 0;
}

/** --max-vertices: the glTF vertex cap (src/io/gltf-check.ts), or undefined for the default. */
export function maxVerticesFromFlags(values: Record<string, string | boolean | undefined>): number | undefined {
  const v = values['max-vertices'];
  if (v === undefined) return undefined;
  const t = String(v).trim();
  const n = /^[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$/.test(t) ? Number(t) : NaN;
  if (!Number.isSafeInteger(n) || n < 1) throw new ElasticFFDError('--max-vertices', `expected an integer >= 1, got '${v}'`);
  return n;
}

/**
 * Every number a trace or plot would hold must be finite (JSON would write
 * NaN as null). A failure here is the simulation's fault, not the input's.
 */
export function checkFiniteFrames(frames: readonly ScenarioFrame[]): void {
  for (let i = 0; i < frames.length; i++) {
    const f = frames[i];
    const bad = !Number.isFinite(f.time) || !Number.isFinite(f.energy) || !Number.isFinite(f.distance)
      || f.hand.some((x) => !Number.isFinite(x)) || f.stretch.some((x) => !Number.isFinite(x));
    if (bad) throw new ElasticFFDError(`frame ${i}`, 'internal error: the simulation produced a non-finite value; nothing written (please report this with the command line and input files)');
  }
}
