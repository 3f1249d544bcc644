export { SkinningJob, normalizeSkinWeights, WEIGHT_SUM_TOLERANCE, SKINNING_DEFAULTS } from './skinning.ts';
export type { NormalizeSkinWeightsResult, SkinningOptions } from './skinning.ts';
export { SkinDirtyTracker } from './dirty.ts';
