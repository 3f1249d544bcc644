// The write of kept lattice results to world space alone (docs/wasm.md, "Bone space to world"):
// lattice-space.ts toWorldRange (JS) against kernels.c world_f32 through src/core/wasm/world.ts (the
// kept results resident in linear memory, world output copied to JS arrays), the kernel call alone,
// and the kernel with the kept results copied in first (what a non-resident design would pay);
// a rotation W (the similarity shortcut) and a shear (per-vertex renormalisation). Rounds interleaved,
// CPU time, medians, ns a vertex.
//   npx tsx scripts/world-bench.ts [vertices=1488]
import { toWorldRange, WORLD_PARAMS, worldParams } from '../src/core/deformer/lattice-space.ts';
import { mat4 } from '../src/core/math/index.ts';
import { wasmKernels } from '../src/core/wasm/runtime.ts';
import { WasmWorldRunner } from '../src/core/wasm/world.ts';
import { seededRandom } from '../bench/suite.ts';

const k = wasmKernels();
if (k === null) throw new Error('no WebAssembly SIMD here');
const n = Number(process.argv[2] ?? 1488);
const r = seededRandom(5);
const bp = new Float32Array(3 * n), bn = new Float32Array(3 * n);
for (let i = 0; i < 3 * n; i++) { bp[i] = r() - 0.5; bn[i] = r() - 0.5; }
const P = new Float32Array(3 * n), N = new Float32Array(3 * n);
const blk = k.alloc(24 * n), srcN = blk + 12 * n;
k.f32.set(bp, blk >> 2); k.f32.set(bn, srcN >> 2);
const runs = Uint32Array.from([0, n]);
const q = [0.1, 0.7, -0.2, 0.68], ql = Math.hypot(...q);
const rot = new Float64Array(16);
mat4.fromRotationTranslationScale(rot, Float64Array.from(q.map((x) => x / ql)), [1, 2, 3], [1, 1, 1]);
const shear = Float64Array.from([1.2, 0.3, 0, 0, 0.1, 0.8, 0.2, 0, 0, -0.4, 1.5, 0, 5, -1, 2, 1]);
const M = new Float64Array(WORLD_PARAMS), runner = new WasmWorldRunner();
const out = k.alloc(24 * n + 256);
const fns: Record<string, (W: Float64Array) => void> = {
  'js toWorldRange': (W) => toWorldRange(W, 0, n, bp, bn, P, N),
  'wasm (resident, copy out)': (W) => runner.run(k, M, worldParams(W, M), runs, 2, blk, srcN, 0, P, N),
  'wasm kernel alone': (W) => {
    const sim = worldParams(W, M);
    k.f32.set(M, out >> 2); // the kernel reads float32 parameters (world.ts)
    k.exports.world_f32(out, sim ? 1 : 0, blk, srcN, out + 256, out + 256 + 12 * n, n);
  },
  'wasm, copy in + out': (W) => { k.f32.set(bp, blk >> 2); k.f32.set(bn, srcN >> 2); runner.run(k, M, worldParams(W, M), runs, 2, blk, srcN, 0, P, N); },
};
const ROUNDS = 15, reps = Math.max(1, Math.round(2e6 / n));
for (const [name, W] of [['rotation', rot], ['shear', shear]] as const) {
  const t: Record<string, number[]> = {};
  for (let round = 0; round < ROUNDS; round++) for (const [f, fn] of Object.entries(fns)) {
    const t0 = process.cpuUsage();
    for (let i = 0; i < reps; i++) fn(W);
    const u = process.cpuUsage(t0);
    (t[f] ??= []).push((u.user + u.system) * 1000 / (reps * n));
  }
  const med = (a: number[]): number => a.slice().sort((x, y) => x - y)[a.length >> 1];
  console.log(`${n} vertices, ${name}: ${Object.entries(t).map(([f, v]) => `${f} ${med(v).toFixed(2)}`).join(', ')} ns a vertex`);
}
