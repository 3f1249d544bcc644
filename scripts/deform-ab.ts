// A/B of the deform step in one process (issue 14; src/core/deformer/deform.ts): the default bone-space
// path (only what moved) against its world-space path (`deformJob.boneSpace = false`: the earlier design,
// everything skinned and every lattice not at rest deformed whenever something changed), the same reach as
// bench/suites/workload.ts (target moving every frame), interleaved frame by frame, CPU time per update.
//   npx tsx scripts/deform-ab.ts paper|million [--inertia 0]
import { BUILTIN_RIG, Character } from '../src/core/index.ts';
import { millionModel, paperModel } from '../bench/suites/workload.ts';

const which = process.argv[2] === 'million' ? 'million' : 'paper';
const k = process.argv.indexOf('--inertia');
const extra = k > 0 ? { inertia: Number(process.argv[k + 1]) } : {};
const model = which === 'paper' ? paperModel() : millionModel();
const chs = [true, false].map((bone) => {
  const c = new Character(model, BUILTIN_RIG, { kernel: 'wasm', ...extra });
  c.deformJob.boneSpace = bone;
  c.deformJob.validate();
  return c;
});
const root = chs[0].chainRoot(new Float64Array(3), 0);
const radius = 0.5 * (chs[0].restReach(0) + chs[0].maxReach(0));
const target = new Float64Array(3);
const warm = which === 'paper' ? 300 : 10, N = which === 'paper' ? 3000 : 40;
const cpu = [0, 0], ffd = [0, 0];
let t = 0;
for (let i = 0; i < warm + N; i++) {
  t += 1 / 60;
  target[0] = root[0] + radius * (0.8 + 0.1 * Math.cos(t)); target[1] = root[1] + 0.1 * Math.sin(2 * t); target[2] = root[2] + radius * 0.5;
  chs.forEach((c, j) => {
    c.reach(0, target);
    const t0 = process.cpuUsage();
    c.update(1 / 60);
    const u = process.cpuUsage(t0);
    if (i >= warm) { cpu[j] += u.user + u.system; ffd[j] += c.deformJob.deformedLattices; }
  });
}
console.log(`${which} (${chs[0].vertexCount} vertices${k > 0 ? `, inertia ${extra.inertia}` : ''}): CPU ms per update, bone path ${(cpu[0] / 1000 / N).toFixed(3)}, world path ${(cpu[1] / 1000 / N).toFixed(3)} (ratio ${(cpu[0] / cpu[1]).toFixed(2)}); lattice FFDs per frame ${(ffd[0] / N).toFixed(2)} vs ${(ffd[1] / N).toFixed(2)}`);
