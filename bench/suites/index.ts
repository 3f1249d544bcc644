// The benchmark suites, one line each (see bench/harness.ts for the interface).
// Loaded lazily, in this order.
import type { BenchSuite } from '../suite.ts';

export const SUITES: Array<() => Promise<BenchSuite>> = [
  () => import('./ffd.ts').then((m) => m.suite),
  () => import('./character.ts').then((m) => m.suite),
  () => import('./workload.ts').then((m) => m.suite),
  () => import('./anim.ts').then((m) => m.suite),
];
