/** The reach / hold / release scenario (runScenario; `simulate`, `bake`, the app's download). Errors name `scenario.<field>`. */
import type { NameSpec, NumberSpec, Vec3Spec } from './schema.ts';

export const SCENARIO_OPTIONS = {
  limb: { type: 'name', default: null, doc: 'limb name or index; null lets chooseLimb pick (arms by default, a leg near the floor, the neck at face height)' } as NameSpec,
  target: { type: 'vec3', default: undefined, flag: 'reach', doc: 'the target, world space (model units)' } as Vec3Spec,
  hold: { type: 'number', default: 1.5, min: 0, unit: 's', doc: 'seconds the target is held before release' } as NumberSpec,
  duration: { type: 'number', default: 4, min: 0, unit: 's', doc: 'seconds in all' } as NumberSpec,
  fps: { type: 'number', default: 60, min: 0, minOpen: true, max: 10000, unit: '1/s', doc: 'frames per second of the run (the springs sub-step at their own fixed step)' } as NumberSpec,
  maxFrames: { type: 'integer', default: 36000, min: 1, doc: 'most frames a run may ask for, round(duration x fps): every frame is kept (trace, plot, bake keys); 36000 is ten minutes at 60 fps' } as NumberSpec,
  clip: { type: 'name', default: null, doc: "clip (name or index in the model's clips) the reach is layered on, played looping for the whole run; null: none (the rest pose)" } as NameSpec,
  clipTime: { type: 'number', default: 0, unit: 's', doc: 'clip time at frame 0' } as NumberSpec,
} as const;
