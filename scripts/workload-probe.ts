// The bench's workload reach (bench/suites/workload.ts: a moving target beyond plain reach) as a plain
// loop, for CPU profiles and counters: CPU ms per update and the DeformJob's counters per frame.
//   npx tsx scripts/workload-probe.ts paper          # the paper-workload model: 2,000 frames, then N (20,000)
//   npx tsx scripts/workload-probe.ts million        # the 1M-vertex model: 30 frames, then N (100)
//   node --cpu-prof --cpu-prof-dir=/tmp/prof --import tsx scripts/workload-probe.ts paper   # a CPU profile
// Env: K=js (the JS kernels), N (frames measured), WARM (frames before), WT=<tree> (another checkout's src).
import { millionModel, paperModel, workloadTarget } from '../bench/suites/workload.ts';

const which = process.argv[2] === 'million' ? 'million' : 'paper';
const core = await import((process.env.WT ?? new URL('..', import.meta.url).pathname) + '/src/core/index.ts');
const kernel = process.env.K === 'js' ? 'js' : 'wasm';
const ch = new core.Character(which === 'million' ? millionModel() : paperModel(), core.BUILTIN_RIG, { kernel });
const root = ch.chainRoot(new Float64Array(3), 0);
const radius = 0.5 * (ch.restReach(0) + ch.maxReach(0));
const target = new Float64Array(3);
let t = 0;
const step = (): void => {
  t += 1 / 60;
  workloadTarget(target, root, radius, t);
  ch.reach(0, target);
  ch.update(1 / 60);
};
const warm = Number(process.env.WARM ?? (which === 'million' ? 30 : 2000)), N = Number(process.env.N ?? (which === 'million' ? 100 : 20000));
for (let i = 0; i < warm; i++) step();
let skinned = 0, ffd = 0, written = 0;
const t0 = process.cpuUsage();
for (let i = 0; i < N; i++) { step(); const d = ch.deformJob; skinned += d.skinnedVertices; ffd += d.deformedLattices; written += d.writtenLattices; }
const u = process.cpuUsage(t0);
console.log(`${which} ${kernel}: ${((u.user + u.system) / 1000 / N).toFixed(4)} ms/update CPU over frames ${warm}-${warm + N}; per frame: ${(skinned / N).toFixed(0)} vertices skinned, ${(ffd / N).toFixed(2)} lattice FFDs, ${(written / N).toFixed(2)} lattices written`);
