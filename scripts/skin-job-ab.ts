// A/B of two source trees' cores in one process (issue 14, skinning; docs/wasm.md "Skinning, session 4"):
// each tree's own SkinningJob / Character on the same workloads as bench/suites/workload.ts, rounds
// interleaved (order alternating), CPU time per run, medians; prints how many output floats differ (0: bit-identical).
//   git archive main src | tar -x -C /tmp/base && cp package.json tsconfig.json /tmp/base/   # the tree to compare against
//   (without the package.json beside it tsx loads that tree as CommonJS: ~1.4x slower than itself)
//   A=/tmp/base/src/core/index.ts B=$PWD/src/core/index.ts ROUNDS=11 npx tsx scripts/skin-job-ab.ts
// CASES (comma-separated): skin-paper (SkinningJob, all 5,802 vertices of the paper model), skin-million (all 1M),
// reach-paper, reach-million (the Character's reach update). Run it twice with A and B swapped: the first
// tree imported is measured a few % differently on the loaded shared machine.
const A = process.env.A, B = process.env.B ?? new URL("../src/core/index.ts", import.meta.url).pathname;
if (!A) throw new Error("set A (and B) to the src/core/index.ts of the two trees");
const which = (process.env.CASES ?? 'skin-paper,reach-paper,skin-million,reach-million').split(',');
const ROUNDS = Number(process.env.ROUNDS ?? 7);
function seededRandom(seed: number): () => number {
  let a = seed >>> 0;
  return () => { a = (a + 0x6d2b79f5) >>> 0; let t = a; t = Math.imul(t ^ (t >>> 15), t | 1); t ^= t + Math.imul(t ^ (t >>> 7), t | 61); return ((t ^ (t >>> 14)) >>> 0) / 4294967296; };
}
function millionModel(C: any) {
  const base = C.createBuiltinCharacter();
  const probe = new C.Character(base, C.BUILTIN_RIG);
  const sets = probe.lattices.map((l: any) => Array.from(l.selection.indices as Uint32Array));
  const inAny = new Uint8Array(probe.vertexCount);
  for (const s of sets) for (const v of s) inAny[v] = 1;
  const rest: number[] = [];
  for (let v = 0; v < probe.vertexCount; v++) if (!inAny[v]) rest.push(v);
  const plan: Array<[number[], number]> = [...sets.map((s: number[]) => [s, 100_000] as [number[], number]), [rest, 1_000_000 - 100_000 * sets.length]];
  const N = plan.reduce((a, [, n]) => a + n, 0);
  const m = base.mesh;
  const positions = new Float32Array(N * 3), normals = new Float32Array(N * 3), joints = new Uint16Array(N * 8), weights = new Float32Array(N * 8);
  const r = seededRandom(11);
  let o = 0;
  for (const [src, n] of plan) for (let q = 0; q < n; q++, o++) {
    const v = src[Math.floor(r() * src.length)];
    for (let a = 0; a < 3; a++) { positions[o * 3 + a] = m.positions[v * 3 + a] + 0.002 * (r() - 0.5); normals[o * 3 + a] = m.normals[v * 3 + a]; }
    joints.set(m.joints.subarray(v * 8, v * 8 + 8), o * 8); weights.set(m.weights.subarray(v * 8, v * 8 + 8), o * 8);
  }
  return { name: 'million', skeleton: base.skeleton, mesh: { positions, normals, joints, weights, indices: new Uint32Array(0) } };
}
function make(C: any, name: string): { run: () => void; out: () => Float32Array } {
  const model = name.endsWith('million') ? millionModel(C) : C.createBuiltinCharacter({ forearmRings: 60, headRings: 5 });
  const ch = new C.Character(model, C.BUILTIN_RIG, { kernel: 'wasm' });
  if (name.startsWith('skin')) {
    const n = ch.vertexCount;
    const job = new C.SkinningJob({ kernel: 'wasm' });
    job.skinMatrices = ch.skeleton.skinMatrices; job.positionsIn = model.mesh.positions; job.normalsIn = model.mesh.normals;
    job.joints = ch.skinJoints; job.weights = ch.skinWeights; job.positionsOut = new Float32Array(3 * n); job.normalsOut = new Float32Array(3 * n); job.count = n;
    job.validate();
    return { run: () => job.run(), out: () => job.positionsOut };
  }
  const root = ch.chainRoot(new Float64Array(3), 0), radius = 0.5 * (ch.restReach(0) + ch.maxReach(0)), target = new Float64Array(3);
  let t = 0;
  return { run: () => { t += 1 / 60; target[0] = root[0] + radius * (0.8 + 0.1 * Math.cos(t)); target[1] = root[1] + 0.1 * Math.sin(2 * t); target[2] = root[2] + radius * 0.5; ch.reach(0, target); ch.update(1 / 60); }, out: () => ch.positions };
}
const CA = await import(A), CB = await import(B);
for (const name of which) {
  const a = make(CA, name), b = make(CB, name);
  const reps = name.endsWith('million') ? 4 : 400;
  for (let i = 0; i < 3; i++) { a.run(); b.run(); }
  for (let i = 0; i < reps; i++) { a.run(); b.run(); }
  const oa = a.out(), ob = b.out();
  let diff = 0; for (let i = 0; i < oa.length; i++) if (!Object.is(oa[i], ob[i])) diff++;
  const ta: number[] = [], tb: number[] = [];
  for (let r = 0; r < ROUNDS; r++) for (const [x, arr] of (r % 2 ? [[b, tb], [a, ta]] : [[a, ta], [b, tb]]) as Array<[typeof a, number[]]>) {
    const t0 = process.cpuUsage(); for (let i = 0; i < reps; i++) x.run(); const t = process.cpuUsage(t0);
    arr.push((t.user + t.system) / 1000 / reps);
  }
  const med = (v: number[]) => v.slice().sort((p, q) => p - q)[v.length >> 1];
  console.log(`${name.padEnd(14)} A ${med(ta).toFixed(4)} ms  B ${med(tb).toFixed(4)} ms  B/A ${(med(tb) / med(ta)).toFixed(3)}  (min A ${Math.min(...ta).toFixed(4)} B ${Math.min(...tb).toFixed(4)}; outputs differing: ${diff} floats)`);
}
