// A/B of two source trees' Character in one process, interleaved frame by frame (the order alternating
// each frame), on the reach of bench/suites/workload.ts (paper-workload and million models, kernel
// 'wasm'): CPU time per update (process.cpuUsage around each update), totals and the median of
// per-block ratios; checks that both trees' outputs (positions and normals) are the same bits at the first and
// last measured frames.
// Written for the WebAssembly write of the kept lattice results to world space (docs/wasm.md, "Bone
// space to world").
//   mkdir -p /tmp/old && git archive <commit> src | tar -x -C /tmp/old && cp package.json tsconfig.json /tmp/old/
//   (the package.json beside it makes tsx load the old tree as ES modules; without it, as CommonJS, the old
//   tree measured ~1.4x slower than itself)
//   A=/tmp/old/src/core/index.ts B=$PWD/src/core/index.ts npx tsx scripts/world-ab.ts [paper,million]
//   (WARM: frames before the measured ones, default 10 million / 300 paper: the million's frames 10-70 are its
//   reach onset, 2.4-2.7 lattice FFDs a frame; WARM=130 measures its steady reach)
// then again with A and B swapped (the tree imported first is measured a few % differently). KERNEL=js: the
// Character's 'js' kernel (the JS toWorldRange on both sides). Where the trees' arithmetic differs on
// purpose (session 6: the write in float32 instead of float64), the outputs are not the same bits: the
// line also gives the largest difference, positions and normals, absolute and in units u = 2^-24 of the
// vertex's largest coordinate (positions) or of 1 (normals); DIFF=all compares every measured frame
// (outside the timed update) instead of the first and last.
import { millionModel, paperModel, workloadTarget } from '../bench/suites/workload.ts';

const A = process.env.A, B = process.env.B ?? new URL('../src/core/index.ts', import.meta.url).pathname;
if (!A) throw new Error('set A (and B) to the src/core/index.ts of the two trees');
const cases = (process.argv[2] ?? 'paper,million').split(',');
const CA = await import(A), CB = await import(B);

for (const which of cases) {
  const model = which === 'million' ? millionModel() : paperModel();
  const chs = [CA, CB].map((C) => new C.Character(model, C.BUILTIN_RIG, { kernel: process.env.KERNEL === 'js' ? 'js' : 'wasm' }));
  const root = chs[0].chainRoot(new Float64Array(3), 0);
  const radius = 0.5 * (chs[0].restReach(0) + chs[0].maxReach(0));
  const target = new Float64Array(3);
  const warm = Number(process.env.WARM ?? (which === 'million' ? 10 : 300)), N = Number(process.env.FRAMES ?? (which === 'million' ? 60 : 4000));
  const block = which === 'million' ? 6 : 200;
  const cpu = [0, 0], blk = [0, 0], ratios: number[] = [];
  let diff = 0, t = 0;
  const most = { positions: 0, normals: 0 }, mostU = { positions: 0, normals: 0 }, every = process.env.DIFF === 'all';
  for (let i = 0; i < warm + N; i++) {
    t += 1 / 60;
    workloadTarget(target, root, radius, t);
    for (let q = 0; q < 2; q++) {
      const j = (i + q) & 1, c = chs[j];
      c.reach(0, target);
      const t0 = process.cpuUsage();
      c.update(1 / 60);
      const u = process.cpuUsage(t0);
      if (i >= warm) { cpu[j] += u.user + u.system; blk[j] += u.user + u.system; }
    }
    if (i >= warm && (i - warm + 1) % block === 0) { ratios.push(blk[1] / blk[0]); blk[0] = 0; blk[1] = 0; }
    if (i === warm || i === warm + N - 1 || (every && i > warm)) {
      for (const key of ['positions', 'normals'] as const) {
        const a = chs[0][key] as Float32Array, b = chs[1][key] as Float32Array;
        for (let k = 0; k < a.length; k++) {
          if (Object.is(a[k], b[k])) continue;
          diff++;
          const v = k - (k % 3), d = Math.abs(a[k] - b[k]);
          const scale = key === 'normals' ? 1 : Math.max(Math.abs(a[v]), Math.abs(a[v + 1]), Math.abs(a[v + 2]));
          most[key] = Math.max(most[key], d); mostU[key] = Math.max(mostU[key], d / (2 ** -24 * scale));
        }
      }
    }
  }
  ratios.sort((x, y) => x - y);
  const ms = (j: number): string => (cpu[j] / 1000 / N).toFixed(4);
  console.log(`${which} (${chs[0].vertexCount} vertices, ${N} frames): CPU ms per update A ${ms(0)} B ${ms(1)}, B/A ${(cpu[1] / cpu[0]).toFixed(3)}`
    + ` (median of ${ratios.length} blocks ${ratios[ratios.length >> 1].toFixed(3)}, quartiles ${ratios[ratios.length >> 2].toFixed(3)}-${ratios[(3 * ratios.length) >> 2].toFixed(3)}); output floats differing: ${diff}`
    + (diff > 0 ? ` (${every ? 'every measured frame' : 'first and last frames'}; largest: positions ${most.positions.toExponential(2)} = ${mostU.positions.toFixed(1)} u, normals ${most.normals.toExponential(2)} = ${mostU.normals.toFixed(1)} u)` : ''));
}
