/**
 * A/B of kernels.wasm builds through the FFD job's WebAssembly path
 * (WasmFFDRunner of src/core/wasm/ffd.ts: chunks copied into linear memory,
 * deformed, copied out), plain positions as the bench's `ffd` case (a box
 * 1 x 2 x 1, control points moved by up to 15% of it, every vertex inside),
 * and the kernel call alone (one chunk, replayed). Rounds interleaved in one
 * process, CPU time; prints the largest output difference against the first
 * binary and median / p90 / max per binary (a shared machine: compare the
 * binaries of one run).
 *
 *   git show HEAD~1:src/core/wasm/kernels.wasm > /tmp/old.wasm
 *   npx tsx scripts/wasm-job-ab.ts 100000 3,3,3 /tmp/old.wasm src/core/wasm/kernels.wasm
 *   ROUNDS=25 (default 21)
 *   MODE=nrm: with normals (the cofactor path); MODE=char: the Character's
 *   configuration (deform.ts's FFDJob in bone space: N listed vertices of
 *   2N, sorted, blend weights, normals, no bone matrices); default pos.
 *   The difference printed is then positions and normals.
 */
import { readFileSync } from 'node:fs';
import { FFDJob, createVolume } from '../src/core/index.ts';
import { WasmKernels } from '../src/core/wasm/runtime.ts';
import { WasmFFDRunner } from '../src/core/wasm/ffd.ts';
import type { WasmKernelExports } from '../src/core/wasm/webassembly.d.ts';

const [countArg, degArg, ...files] = process.argv.slice(2);
if (!countArg || !degArg || files.length === 0) {
  console.error('usage: npx tsx scripts/wasm-job-ab.ts COUNT l,m,n A.wasm [B.wasm ...]');
  process.exit(2);
}
const N = Number(countArg);
const [l, m, n] = degArg.split(',').map(Number) as [number, number, number];
let seed = 1003;
const r = (): number => ((seed = (seed * 1103515245 + 12345) >>> 0) / 4294967296);
const volume = createVolume({ degree: [l, m, n], origin: [-0.5, 0, -0.5], size: [1, 2, 1], precision: 'f32' });
for (let i = 0; i < volume.controlPoints.length; i++) volume.controlPoints[i] += (r() - 0.5) * 0.3;
const MODE = process.env.MODE ?? 'pos';
const T = MODE === 'char' ? 2 * N : N; // vertices in the arrays
const pos = new Float32Array(T * 3), nrm = new Float32Array(T * 3);
for (let q = 0; q < T; q++) {
  pos[q * 3] = -0.5 + r(); pos[q * 3 + 1] = 2 * r(); pos[q * 3 + 2] = -0.5 + r();
  const a = r() - 0.5, b = r() + 0.5, c = r() - 0.5, k = 1 / Math.hypot(a, b, c);
  nrm[q * 3] = a * k; nrm[q * 3 + 1] = b * k; nrm[q * 3 + 2] = c * k;
}
const idx = MODE === 'char' ? Uint32Array.from({ length: N }, (_, q) => 2 * q + (r() < 0.5 ? 0 : 1)) : null;
const blend = MODE === 'char' ? Float32Array.from({ length: N }, () => 0.5 + 0.5 * r()) : null;
const normals = MODE !== 'pos';
// the job prepares the parameter block and the displacements the runner takes
const job = new FFDJob({ precision: 'f32', kernel: 'wasm' });
job.volume = volume; job.count = T; job.positionsIn = pos; job.positionsOut = new Float32Array(T * 3);
job.validate(); job.run();
const prepared = job as unknown as { params: Float64Array; disp: Float64Array };
const P = prepared.params, D = prepared.disp;

interface Case { file: string; out: Float32Array; nout: Float32Array; job(): void; kernel(): void }
const cases: Case[] = files.map((file) => {
  const inst = new WebAssembly.Instance(new WebAssembly.Module(readFileSync(file)), {});
  const k = new WasmKernels(inst.exports as unknown as WasmKernelExports);
  const runner = new WasmFFDRunner(), out = new Float32Array(T * 3), nout = new Float32Array(T * 3);
  const alone = new WasmFFDRunner(); alone.chunk = T;
  alone.run(k, l, m, n, P, D, pos, new Float32Array(T * 3), N, idx, blend, normals ? nrm : null, normals ? new Float32Array(T * 3) : null, false);
  return {
    file, out, nout,
    job: () => { runner.run(k, l, m, n, P, D, pos, out, N, idx, blend, normals ? nrm : null, normals ? nout : null, false); },
    kernel: () => { alone.replayKernel(); },
  };
});
for (const c of cases) for (let i = 0; i < 10; i++) { c.job(); c.kernel(); }
for (const c of cases.slice(1)) {
  let e = 0, en = 0;
  for (let i = 0; i < T * 3; i++) { e = Math.max(e, Math.abs(c.out[i] - cases[0].out[i])); en = Math.max(en, Math.abs(c.nout[i] - cases[0].nout[i])); }
  console.log(`${c.file} vs ${cases[0].file} (${MODE}): max |dp| ${e}${normals ? ` |dn| ${en}` : ''}`);
}
const ROUNDS = Number(process.env.ROUNDS ?? 21), reps = Math.max(2, Math.round(1.5e6 / N));
const res = cases.map(() => ({ job: [] as number[], kernel: [] as number[] }));
for (let round = 0; round < ROUNDS; round++) {
  cases.forEach((c, k) => {
    for (const which of ['job', 'kernel'] as const) {
      const t0 = process.cpuUsage();
      for (let i = 0; i < reps; i++) c[which]();
      const t = process.cpuUsage(t0);
      res[k][which].push(N * reps / ((t.user + t.system) * 1e-6) / 1e6);
    }
  });
}
const q = (a: number[], p: number): string => { const b = [...a].sort((x, y) => x - y); return b[Math.min(b.length - 1, Math.floor(b.length * p))].toFixed(1); };
cases.forEach((c, k) => {
  const j = res[k].job, kk = res[k].kernel;
  console.log(`${c.file.padEnd(28)} ${l},${m},${n} ${MODE} ${N}: job median ${q(j, 0.5)} p90 ${q(j, 0.9)} max ${q(j, 1)} | kernel alone median ${q(kk, 0.5)} p90 ${q(kk, 0.9)} max ${q(kk, 1)} M verts/s`);
});
