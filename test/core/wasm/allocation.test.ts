// The WebAssembly paths allocate nothing per frame in steady state: FFDJob
// (tricubic, normals; and the deformer configuration with indices, blend and
// matrices; both in several chunks) and SkinningJob (4 influences, normals; full and subset mode with
// SkinDirtyTracker, lists of changing length; a full run with 100 skipped ranges), windows of 5,000 frames in a child Node process whose young
// generation is large enough that no garbage collection happens during the
// measurement, so every allocated byte shows in heapUsed (as
// test/core/character/allocation.test.ts).
import { describe, expect, it } from 'vitest';
import { execFileSync } from 'node:child_process';
import { join } from 'node:path';

const root = join(import.meta.dirname, '../../..');

describe('WebAssembly paths: allocation per frame', () => {
  it('heap grows by less than 64 bytes per frame over 5,000 frames, best of three windows (FFD and skinning, WASM kernels)', () => {
    const script = `
      import { FFDJob, createVolume } from './src/core/bezier/index.ts';
      import { SkinningJob, SkinDirtyTracker } from './src/core/skinning/index.ts';
      const N = 1000, B = 10;
      const vol = createVolume({ degree: [3, 3, 3], origin: [0, 0, 0], size: [1, 1, 1], precision: 'f32' });
      for (let i = 0; i < vol.controlPoints.length; i++) vol.controlPoints[i] += 0.01 * Math.sin(i);
      const pos = new Float32Array(N * 3).map((_, i) => (i % 7) / 7), nrm = new Float32Array(N * 3).fill(0.577);
      const f = new FFDJob({ kernel: 'wasm' });
      f.volume = vol; f.count = N; f.positionsIn = pos; f.positionsOut = new Float32Array(N * 3);
      f.normalsIn = nrm; f.normalsOut = new Float32Array(N * 3); f.validate();
      const g = new FFDJob({ kernel: 'wasm' });
      g.volume = vol; g.count = N; g.positionsIn = pos.slice(); g.positionsOut = g.positionsIn;
      g.normalsIn = nrm.slice(); g.normalsOut = g.normalsIn;
      g.indices = new Uint32Array(N / 2).map((_, i) => 2 * i); g.blend = new Float32Array(N / 2).fill(0.5);
      const M = new Float64Array(16).fill(0); M[0] = M[5] = M[10] = M[15] = 1;
      const inv = M.slice(); g.toVolume = inv; g.fromVolume = M; g.validate();
      const skin = new Float64Array(B * 16);
      for (let b = 0; b < B; b++) { skin[b * 16] = skin[b * 16 + 5] = skin[b * 16 + 10] = skin[b * 16 + 15] = 1; }
      const J = new Uint16Array(N * 8), W = new Float32Array(N * 8);
      for (let v = 0; v < N; v++) for (let s = 0; s < 4; s++) { J[v * 8 + s] = (v + s) % B; W[v * 8 + s] = 0.25; }
      const s = new SkinningJob({ kernel: 'wasm' });
      s.skinMatrices = skin; s.positionsIn = pos; s.normalsIn = nrm; s.joints = J; s.weights = W;
      s.positionsOut = new Float32Array(N * 3); s.normalsOut = new Float32Array(N * 3); s.count = N; s.validate();
      const t = new SkinDirtyTracker(J, W, N, B);
      const s2 = new SkinningJob({ kernel: 'wasm' });
      s2.skinMatrices = skin; s2.positionsIn = pos; s2.normalsIn = nrm; s2.joints = J; s2.weights = W;
      s2.positionsOut = new Float32Array(N * 3); s2.normalsOut = new Float32Array(N * 3); s2.count = N;
      s2.indices = t.vertices; s2.validate();
      // a full run with 100 skipped ranges (SkinningJob.skip, the deform step's kept lattices): more gaps copied out
      // a frame than the runner keeps views of (MemViews); seen to fail (~290 B a frame) when they were dropped and
      // made again once full
      const s3 = new SkinningJob({ kernel: 'wasm' });
      s3.skinMatrices = skin; s3.positionsIn = pos; s3.normalsIn = nrm; s3.joints = J; s3.weights = W;
      s3.positionsOut = new Float32Array(N * 3); s3.normalsOut = new Float32Array(N * 3); s3.count = N; s3.validate();
      s3.skip = new Uint32Array(200).map((_, i) => 10 * (i >> 1) + (i % 2 === 0 ? 0 : 5)); s3.skipCount = 100;
      // several chunks per run (copy in, deform, copy out each: src/core/wasm/ffd.ts), contiguous and listed
      f.run(); g.run(); f.wasm.chunk = 256; g.wasm.chunk = 128;
      let frame = 0;
      const step = () => {
        frame++;
        vol.controlPoints[5] = 0.01 * Math.sin(frame);
        skin[(frame % B) * 16 + 12] = 0.01 * Math.cos(frame);
        // every other frame a second bone: the subset's list changes length (block views must not move with it)
        if (frame % 2 === 0) skin[((frame + 3) % B) * 16 + 13] = 0.01 * Math.sin(frame);
        f.run(); g.run(); s.run(); s3.run();
        t.markChangedMatrices(skin); s2.indexCount = t.collect(); s2.run();
      };
      for (let i = 0; i < 3000; i++) step();
      const paths = [f.lastPath, g.lastPath, s.lastPath, s2.lastPath, s3.lastPath].join(',') + ' chunks ' + f.wasm.lastChunks + ',' + g.wasm.lastChunks;
      // three windows, the smallest growth counts: a background compile of a
      // late tier-up that lands in one window (seen on a loaded machine) is a
      // one-time event, an allocation per frame shows in all three
      const growths = [];
      for (let w = 0; w < 3; w++) {
        globalThis.gc();
        const before = process.memoryUsage().heapUsed;
        for (let i = 0; i < 5000; i++) step();
        growths.push(process.memoryUsage().heapUsed - before);
      }
      console.log(JSON.stringify({ growth: Math.min(...growths), growths, paths }));
    `;
    const out = execFileSync(process.execPath, ['--expose-gc', '--max-semi-space-size=512', '--import', 'tsx', '--input-type=module', '-e', script], { cwd: root, encoding: 'utf8' });
    const { growth, growths, paths } = JSON.parse(out.trim().split('\n').pop()!);
    expect(paths).toBe('wasm,wasm,wasm,wasm,wasm chunks 4,4');
    expect(growth / 5000, `heap growth per window of 5,000 frames: ${growths.join(', ')} bytes`).toBeLessThan(64);
  }, 180_000);
});
