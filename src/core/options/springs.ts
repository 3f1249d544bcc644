/**
 * The spring dynamics options (SpringSystem, and through it every lattice of a
 * Character, the rig file's `dynamics` and the CLI's flags). Adding an
 * integrator: add it to INTEGRATORS (and its step to springs/springs.ts);
 * the type, the validation, the CLI, the panel and the docs follow.
 */
import type { EnumSpec, NumberSpec } from './schema.ts';

/** The integrators, in the order the panel and the docs list them. */
export const INTEGRATORS = ['verlet', 'exact'] as const;
export type Integrator = (typeof INTEGRATORS)[number];

export const SPRING_OPTIONS = {
  frequency: {
    type: 'number', default: 2.5, min: 0, minOpen: true, unit: 'Hz', label: 'frequency (Hz)', ui: { min: 0.2, max: 10, step: 0.05 },
    doc: 'spring natural frequency; stiffness k = (2π f)²',
  } as NumberSpec,
  dampingRatio: {
    type: 'number', default: 0.4, min: 0, unit: '', label: 'damping ratio', ui: { min: 0, max: 2, step: 0.01 },
    doc: 'ζ: 0 wobbles forever, 1 is critical; 0.4 overshoots about 25% and settles within a second or two',
  } as NumberSpec,
  integrator: {
    type: 'enum', default: 'verlet', values: INTEGRATORS, labels: ['paper Verlet', 'exact'], label: 'integrator',
    doc: "'verlet': the paper's position Verlet (stable while 2π·frequency·fixedStep < 2); 'exact': closed-form step, stable at any step",
  } as EnumSpec<Integrator>,
  fixedStep: {
    type: 'number', default: 1 / 240, min: 0, minOpen: true, unit: 's', flag: 'fixed-step',
    doc: 'internal fixed step of the springs',
  } as NumberSpec,
  maxSubSteps: {
    type: 'integer', default: 16, min: 1, unit: '', flag: false,
    doc: 'most sub-steps per update; the rest of a longer frame is dropped (no explosion, no teleport)',
  } as NumberSpec,
  sleepEnergy: {
    type: 'number', default: 1e-6, min: 0, unit: '1/s²', flag: false,
    doc: 'the springs sleep when their energy (unit mass) falls below this times lengthScale² (a lattice: its bone length²); 0 never sleeps',
  } as NumberSpec,
} as const;
