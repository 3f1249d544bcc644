export { SkinningJob, normalizeSkinWeights, WEIGHT_SUM_TOLERANCE } from './skinning.ts';
export type { NormalizeSkinWeightsResult } from './skinning.ts';
