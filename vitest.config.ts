import { defineConfig } from 'vitest/config';
import SlowestFirst from './test/helpers/sequencer.ts';

export default defineConfig({
  test: {
    include: ['test/**/*.test.ts'],
    // The CLI built once (tests spawn bin/elastic-ffd.mjs); one Chromium and one
    // app server for all browser test files, started on first use.
    globalSetup: ['test/helpers/cli-global.ts', 'test/helpers/browser-global.ts'],
    testTimeout: 60_000,
    hookTimeout: 120_000,
    // Browser tests share the two CPU cores with SwiftShader: keep files from
    // fighting each other for them.
    fileParallelism: true,
    maxWorkers: 2,
    // The two workers (child processes) each run many files and keep the
    // modules they imported (src/, three.js, glTF-Transform) instead of a fresh
    // process and module graph per file: no test mocks a module or relies on a
    // fresh one, and those that patch a global (console spies) restore it.
    // Measured on the 44 core/io/three unit files (CPU of `npx vitest run`,
    // /usr/bin/time): 46.2 s isolated, 25.6 s not, the same 611 tests passing.
    isolate: false,
    // The slowest files first (test/helpers/sequencer.ts): a long file that
    // starts last runs alone at the end, on one core.
    sequence: { sequencer: SlowestFirst },
  },
});
