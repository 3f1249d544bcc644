// A/B of the deform step in one process (issue 14; src/core/deformer/deform.ts), the same reach as
// bench/suites/workload.ts (target moving every frame), interleaved frame by frame, CPU time per update.
// Default: the bone-space path (only what moved) against its world-space path (`deformJob.boneSpace =
// false`: the earlier design, everything skinned and every lattice not at rest deformed whenever something
// changed). `--tolerance A,B`: both on the bone path, `deformTolerance` A against B (ratios of the height).
//   npx tsx scripts/deform-ab.ts paper|million [--inertia 0] [--tolerance 0,1e-5]
import { BUILTIN_RIG, Character } from '../src/core/index.ts';
import { millionModel, paperModel, workloadTarget } from '../bench/suites/workload.ts';

const which = process.argv[2] === 'million' ? 'million' : 'paper';
const k = process.argv.indexOf('--inertia');
const extra = k > 0 ? { inertia: Number(process.argv[k + 1]) } : {};
const kt = process.argv.indexOf('--tolerance');
const tols = kt > 0 ? process.argv[kt + 1].split(',').map(Number) : null;
const model = which === 'paper' ? paperModel() : millionModel();
const chs = [0, 1].map((j) => {
  const c = new Character(model, BUILTIN_RIG, { kernel: 'wasm', ...extra, ...(tols ? { deformTolerance: tols[j] } : {}) });
  if (!tols) {
    c.deformJob.boneSpace = j === 0;
    c.deformJob.validate();
  }
  return c;
});
const root = chs[0].chainRoot(new Float64Array(3), 0);
const radius = 0.5 * (chs[0].restReach(0) + chs[0].maxReach(0));
const target = new Float64Array(3);
const warm = which === 'paper' ? 300 : 10, N = which === 'paper' ? 3000 : 40;
const cpu = [0, 0], ffd = [0, 0], skinned = [0, 0], full = [0, 0], written = [0, 0];
let t = 0;
for (let i = 0; i < warm + N; i++) {
  t += 1 / 60;
  workloadTarget(target, root, radius, t);
  // alternate which one runs first (the cache state the other left)
  for (let q = 0; q < 2; q++) {
    const j = (i + q) & 1, c = chs[j];
    c.reach(0, target);
    const t0 = process.cpuUsage();
    c.update(1 / 60);
    const u = process.cpuUsage(t0);
    if (i >= warm) {
      const d = c.deformJob;
      cpu[j] += u.user + u.system; ffd[j] += d.deformedLattices; skinned[j] += d.skinnedVertices; written[j] += d.writtenLattices;
      if (d.skinnedVertices === c.vertexCount) full[j]++;
    }
  }
}
const names = tols ? [`tolerance ${tols[0]}`, `tolerance ${tols[1]}`] : ['bone path', 'world path'];
const ms = (j: number): string => (cpu[j] / 1000 / N).toFixed(3);
console.log(`${which} (${chs[0].vertexCount} vertices${k > 0 ? `, inertia ${extra.inertia}` : ''}): CPU ms per update, ${names[0]} ${ms(0)}, ${names[1]} ${ms(1)} (ratio ${(cpu[0] / cpu[1]).toFixed(2)})`);
for (const j of [0, 1]) {
  console.log(`  ${names[j]}: lattice FFDs per frame ${(ffd[j] / N).toFixed(2)}, vertices skinned ${(skinned[j] / N).toFixed(0)}, whole-mesh frames ${(full[j] / N).toFixed(2)}, lattices written ${(written[j] / N).toFixed(2)}`);
}
