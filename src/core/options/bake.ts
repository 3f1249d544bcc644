/** The bake's own options (bakeScenario in src/bake/bake.ts; `elastic-ffd bake`, the app's download). Errors name `bake.<field>`. */
import type { BooleanSpec, NumberSpec } from './schema.ts';

export const BAKE_OPTIONS = {
  tolerance: { type: 'number', default: 1e-4, min: 0, minOpen: true, unit: 'fraction of the model height', doc: 'largest morph error' } as NumberSpec,
  maxMorphTargets: { type: 'integer', default: 32, min: 0, max: 256, unit: '', flag: 'max-targets', doc: 'most morph targets' } as NumberSpec,
  normals: { type: 'boolean', default: true, flag: false, doc: 'bake normal morphs too' } as BooleanSpec,
  normalTolerance: { type: 'number', default: 2, min: 0, minOpen: true, max: 90, unit: 'degrees', flag: false, doc: 'largest normal error' } as NumberSpec,
} as const;
