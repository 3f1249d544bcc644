/**
 * `elastic-ffd bench [--json] [--filter S] [--quick] [--runs N]`: the
 * benchmark suites, the same as `npm run bench` (bench/harness.ts).
 */
import { BENCH_USAGE, benchMain } from '../../bench/harness.ts';

export const usage = BENCH_USAGE;

export function run(args: string[]): Promise<number> {
  return benchMain(args);
}
