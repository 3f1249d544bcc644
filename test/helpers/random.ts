// The one seeded PRNG (mulberry32, uniform in [0, 1)) of the project lives
// with the benchmarks (bench/suite.ts); the tests use the same one.
export { seededRandom as rng } from '../../bench/suite.ts';
