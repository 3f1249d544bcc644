// `npm run bench` (tsx bench/run.ts): see bench/harness.ts for the options
// and for how to write a suite (bench/suites/, listed in bench/suites/index.ts).
import { benchMain } from './harness.ts';

process.exitCode = await benchMain(process.argv.slice(2));
