// A/B of two source trees in one process, interleaved frame by frame (A then B on even frames, B then
// A on odd ones): the bench's `paper-workload` reach loop (bench/suites/workload.ts reachCase), CPU
// time of the whole update and of the part inside the IK (LimbPlanner run + correct), the positions
// compared bit for bit every frame, and the hand's distance to the IK target after the update.
// Usage: node --import tsx scripts/ik-ab.mjs <A src folder> [<B src folder>, default ./src] [frames, default 6000]
// An earlier revision as A:  mkdir -p /tmp/a && git archive <rev> src | tar -x -C /tmp/a &&
//   echo '{"type":"module"}' > /tmp/a/package.json   (then /tmp/a/src; the .ts load as ES modules).
// Env: K=js for the JS kernels, OPTS='{"ikFromRest":false}' for Character options.
import { resolve } from 'node:path';
import { pathToFileURL } from 'node:url';

const [A, B = 'src', frames = '6000'] = process.argv.slice(2);
if (!A) { console.error('usage: node --import tsx scripts/ik-ab.mjs <A src folder> [<B src folder>] [frames]'); process.exit(2); }
const kernel = process.env.K === 'js' ? 'js' : 'wasm';
const opts = JSON.parse(process.env.OPTS ?? '{}');
const mods = [await import(pathToFileURL(`${resolve(A)}/core/index.ts`).href), await import(pathToFileURL(`${resolve(B)}/core/index.ts`).href)];
const chs = mods.map((M) => new M.Character(M.createBuiltinCharacter({ forearmRings: 60, headRings: 5 }), M.BUILTIN_RIG, { kernel, ...opts }));
const ik = [0, 0];
chs.forEach((ch, j) => {
  const pl = ch['planner'];
  for (const name of ['run', 'correct']) {
    const fn = pl[name].bind(pl);
    pl[name] = (...a) => { const c = process.cpuUsage(); fn(...a); const d = process.cpuUsage(c); ik[j] += d.user + d.system; };
  }
});
const root = chs[0].chainRoot(new Float64Array(3), 0);
const radius = 0.5 * (chs[0].restReach(0) + chs[0].maxReach(0));
const target = new Float64Array(3), hand = new Float64Array(3);
const warm = 1000, N = Number(frames);
const cpu = [0, 0], dist = [0, 0], maxDist = [0, 0];
let t = 0, firstDiff = -1, maxPosDiff = 0;
for (let i = 0; i < warm + N; i++) {
  t += 1 / 60;
  target[0] = root[0] + radius * (0.8 + 0.1 * Math.cos(t)); target[1] = root[1] + 0.1 * Math.sin(2 * t); target[2] = root[2] + radius * 0.5;
  if (i === warm) ik[0] = ik[1] = 0;
  for (const j of i & 1 ? [1, 0] : [0, 1]) {
    const c = chs[j];
    c.reach(0, target);
    const t0 = process.cpuUsage();
    c.update(1 / 60);
    const u = process.cpuUsage(t0);
    if (i >= warm) {
      cpu[j] += u.user + u.system;
      const h = c.handPosition(hand, 0), g = c.limbs[0].ikTarget, d = Math.hypot(h[0] - g[0], h[1] - g[1], h[2] - g[2]);
      dist[j] += d; maxDist[j] = Math.max(maxDist[j], d);
    }
  }
  const pa = chs[0].positions, pb = chs[1].positions;
  for (let k = 0; k < pa.length; k++) if (pa[k] !== pb[k]) { if (firstDiff < 0) firstDiff = i; maxPosDiff = Math.max(maxPosDiff, Math.abs(pa[k] - pb[k])); }
}
const ms = (x) => (x / 1000 / N).toFixed(4), e = (x) => x.toExponential(2);
console.log(`${kernel}, ${N} frames: update ms A ${ms(cpu[0])} B ${ms(cpu[1])} (B/A ${(cpu[1] / cpu[0]).toFixed(3)}); IK ms A ${ms(ik[0])} B ${ms(ik[1])} (B/A ${(ik[1] / ik[0]).toFixed(3)}); the rest A ${ms(cpu[0] - ik[0])} B ${ms(cpu[1] - ik[1])}`);
console.log(`positions: ${firstDiff < 0 ? 'the same bits every frame' : `differ from frame ${firstDiff} on, max |dp| ${e(maxPosDiff)}`}; hand to IK target, mean A ${e(dist[0] / N)} B ${e(dist[1] / N)}, max A ${e(maxDist[0])} B ${e(maxDist[1])}`);
