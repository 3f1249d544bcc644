// A/B of two source trees' Character in one process, interleaved frame by frame (the order alternating each
// frame), on the paper workload's reach (the built-in, forearmRings 60, headRings 5, a target moving beyond
// reach; kernel 'wasm'): CPU time per update (process.cpuUsage around each update), the total ratio and the
// median of per-block ratios; and a bit-for-bit comparison of the deformed positions and normals, every
// lattice's packed control points, its springs' positions, previous, velocities, targets and simTargets, and
// its sleeping / changed / atRest flags. Written for the springs' and lattice targets' per-frame work
// (docs/design.md, "The springs' and lattice targets' cost").
//   mkdir -p /tmp/old && git archive <commit> src | tar -x -C /tmp/old && cp package.json tsconfig.json /tmp/old/
//   (the package.json next to it, else tsx loads the old tree as CommonJS: measured 1.4x slower than itself)
//   A=/tmp/old/src/core/index.ts B=$PWD/src/core/index.ts npx tsx scripts/springs-ab.ts [variant]
// then again with A and B swapped. Variants (what the bit check covers): default, exact (the 'exact'
// integrator), gravity (gravity, gusty wind), profile (a stiffness profile: per-particle springs), fps
// (frames of 1/60, 1/144, 1/30 and 0.25 s: the sub-step cap), poke, collide (colliders 'auto'); all but
// default also release the reach now and then. Env: FRAMES (default 4000), CHECK (compare every CHECK frames, 1).
const A = process.env.A, B = process.env.B ?? new URL('../src/core/index.ts', import.meta.url).pathname;
if (!A) throw new Error('set A (and B) to the src/core/index.ts of the two trees');
const variant = process.argv[2] ?? 'default';
const opts: Record<string, unknown> = { kernel: 'wasm' };
if (variant === 'exact') opts.integrator = 'exact';
if (variant === 'gravity') { opts.gravity = [0, -9.8, 0]; opts.wind = [2, 0, 1]; opts.windGust = 0.5; }
if (variant === 'profile') opts.stiffnessProfile = [0.5, 2];
if (variant === 'collide') opts.colliders = 'auto';
const CA = await import(A), CB = await import(B);
const chs = [CA, CB].map((C) => new C.Character(C.createBuiltinCharacter({ forearmRings: 60, headRings: 5 }), C.BUILTIN_RIG, opts));
const root = chs[0].chainRoot(new Float64Array(3), 0);
const radius = 0.5 * (chs[0].restReach(0) + chs[0].maxReach(0));
const target = new Float64Array(3), hand = new Float64Array(3);
const warm = 300, N = Number(process.env.FRAMES ?? 4000), CHECK = Number(process.env.CHECK ?? 1), block = 200;
const cpu = [0, 0], blk = [0, 0], ratios: number[] = [];
let diff = 0, checked = 0, t = 0;
const cmp = (a: ArrayLike<number>, b: ArrayLike<number>): void => { for (let k = 0; k < a.length; k++) if (!Object.is(a[k], b[k])) diff++; };
for (let i = 0; i < warm + N; i++) {
  const dt = variant === 'fps' ? (i % 7 === 3 ? 0.25 : [1 / 60, 1 / 144, 1 / 30][i % 3]) : 1 / 60;
  t += dt;
  target[0] = root[0] + radius * (0.8 + 0.1 * Math.cos(t)); target[1] = root[1] + 0.1 * Math.sin(2 * t); target[2] = root[2] + radius * 0.5;
  const release = variant !== 'default' && i % 500 > 420;
  for (let q = 0; q < 2; q++) {
    const j = (i + q) & 1, c = chs[j];
    c.reach(0, release ? null : target);
    if (variant === 'poke' && i % 97 === 0) c.poke(c.handPosition(hand, 1), [0.5, 0.2, 0]);
    const t0 = process.cpuUsage();
    c.update(dt);
    const u = process.cpuUsage(t0);
    if (i >= warm) { cpu[j] += u.user + u.system; blk[j] += u.user + u.system; }
  }
  if (i >= warm && (i - warm + 1) % block === 0) { ratios.push(blk[1] / blk[0]); blk[0] = 0; blk[1] = 0; }
  if (i % CHECK === 0 || i === warm + N - 1) {
    checked++;
    cmp(chs[0].positions, chs[1].positions); cmp(chs[0].normals, chs[1].normals);
    for (let l = 0; l < chs[0].lattices.length; l++) {
      const la = chs[0].lattices[l], lb = chs[1].lattices[l];
      cmp(la.volume.controlPoints, lb.volume.controlPoints);
      for (const k of ['positions', 'previous', 'velocities', 'targets', 'simTargets'] as const) cmp(la.springs[k], lb.springs[k]);
      if (la.springs.sleeping !== lb.springs.sleeping || la.changed !== lb.changed || la.atRest !== lb.atRest) diff++;
    }
  }
}
ratios.sort((x, y) => x - y);
const ms = (j: number): string => (cpu[j] / 1000 / N).toFixed(4);
console.log(`${variant}: ${N} frames, CPU ms per update A ${ms(0)} B ${ms(1)}, B/A ${(cpu[1] / cpu[0]).toFixed(3)}`
  + ` (median of ${ratios.length} blocks ${ratios[ratios.length >> 1]?.toFixed(3)}, quartiles ${ratios[ratios.length >> 2]?.toFixed(3)}-${ratios[(3 * ratios.length) >> 2]?.toFixed(3)});`
  + ` compared ${checked} frames, values differing: ${diff}`);
