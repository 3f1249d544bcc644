import { defineConfig } from 'vitest/config';

export default defineConfig({
  test: {
    include: ['test/**/*.test.ts'],
    testTimeout: 60_000,
    hookTimeout: 120_000,
    // Browser tests share the two CPU cores with SwiftShader: keep files from
    // fighting each other for them.
    fileParallelism: true,
    maxWorkers: 2,
  },
});
