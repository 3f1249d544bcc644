import { defineConfig } from 'vitest/config';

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
  },
});
