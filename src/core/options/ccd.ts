/** The CCD solver's options (solveCCD); the Character's ikIterations takes its default from here. */
import type { NumberSpec } from './schema.ts';

export const CCD_OPTIONS = {
  iterations: { type: 'integer', default: 12, min: 0, unit: '', doc: 'most sweeps effector -> root per solve' } as NumberSpec,
  tolerance: { type: 'number', default: 1e-4, min: 0, unit: 'model units', doc: 'stop when the effector is this close to the target' } as NumberSpec,
} as const;
