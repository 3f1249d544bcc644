// A model made as the bench's `million` one is, at any size (bench/suites/workload.ts scatteredModel):
// the vertex order follows no part. Used by test/core/deformer/scattered.test.ts and the allocation test.
export { scatteredModel } from '../../bench/suites/workload.ts';
