#!/usr/bin/env node
/**
 * Kernel-only A/B timing of the skinning kernels of kernels.c builds:
 * skin_f32 of each binary on the same data in its own linear memory, rounds
 * interleaved in one process (a shared, loaded machine: compare the binaries
 * of one run, not runs), CPU time (process.cpuUsage), median of 7 rounds.
 * Prints the largest output difference of each binary against the first
 * (0 where bit-identical).
 *
 *   git show HEAD~1:src/core/wasm/kernels.wasm > /tmp/old.wasm
 *   node scripts/skin-ab.mjs /tmp/old.wasm src/core/wasm/kernels.wasm -- rig nrm random 100000
 *
 * mesh: rig (the built-in rig's mix: 67% of the vertices one influence of
 * weight 1, 33% two; 2 slots; 77 matrices, the Character's palette of 4 x 19
 * bones and the identity) or four (4 influences on every vertex, as the
 * bench's random mesh); mode: pos (positions) or nrm (with normals); order:
 * runs (the kinds in runs of ~100 vertices, as the built-in mesh: 33 runs in
 * 5,802 vertices) or random (as the million bench's mesh); count: vertices.
 * A binary with a skin_prep export gets the single-influence table and the
 * kind array (computed by this script as runtime.ts's pack() does); an older
 * one ignores the extra arguments.
 */
import { readFileSync } from 'node:fs';
const argv = process.argv.slice(2); const sep = argv.indexOf('--');
const files = argv.slice(0, sep);
const [meshKind = 'rig', mode = 'nrm', order = 'random', countArg = '100000'] = argv.slice(sep + 1);
const count = Number(countArg);
let seed = 1; const r = () => ((seed = (seed * 1103515245 + 12345) >>> 0) / 4294967296);
const bones = meshKind === 'rig' ? 76 : 19, S = meshKind === 'rig' ? 2 : 4;
const mats = new Float32Array((bones + 1) * 16);
for (let b = 0; b < bones; b++) {
  for (let c = 0; c < 3; c++) for (let rr = 0; rr < 3; rr++) mats[b * 16 + c * 4 + rr] = (c === rr ? 0.8 + 0.4 * r() : 0) + 0.3 * (r() - 0.5);
  for (let rr = 0; rr < 3; rr++) mats[b * 16 + 12 + rr] = 2 * (r() - 0.5);
  mats[b * 16 + 15] = 1;
}
for (let i = 0; i < 16; i++) mats[bones * 16 + i] = i % 5 === 0 ? 1 : 0;
// packed joints/weights (S per vertex), kind (1: single, joint in slot 0, weight 1)
const J = new Uint16Array(count * S), W = new Float32Array(count * S), kind = new Uint8Array(count);
let run = 0, single = true;
for (let v = 0; v < count; v++) {
  if (meshKind === 'rig') {
    if (order === 'random') single = r() < 0.67;
    else if (run-- <= 0) { single = !single; run = Math.floor((single ? 134 : 66) * (0.5 + r())); }
    const b = Math.floor(r() * bones);
    if (single) { J[S * v] = b; W[S * v] = 1; J[S * v + 1] = bones; W[S * v + 1] = 0; kind[v] = 1; }
    else { const w = 0.1 + 0.8 * r(); J[S * v] = b; W[S * v] = w; J[S * v + 1] = (b + 1) % bones; W[S * v + 1] = 1 - w; }
  } else {
    let sum = 0;
    for (let s = 0; s < S; s++) { J[S * v + s] = Math.floor(r() * bones); W[S * v + s] = r() + 0.01; sum += W[S * v + s]; }
    for (let s = 0; s < S; s++) W[S * v + s] /= sum;
  }
}
const pos = Float32Array.from({ length: count * 3 }, () => 4 * r() - 2);
const nrm = new Float32Array(count * 3);
for (let v = 0; v < count; v++) {
  const x = r() - 0.5, y = r() - 0.5, z = r() - 0.5, l = Math.hypot(x, y, z);
  nrm[3 * v] = x / l; nrm[3 * v + 1] = y / l; nrm[3 * v + 2] = z / l;
}
function setup(file) {
  const ex = new WebAssembly.Instance(new WebAssembly.Module(readFileSync(file)), {}).exports;
  let top = (ex.__heap_base.value + 63) & ~63;
  const al = (b) => { const p = top; top += (b + 63) & ~63; const need = top - ex.memory.buffer.byteLength; if (need > 0) ex.memory.grow(Math.ceil(need / 65536)); return p; };
  const pM = al(mats.byteLength), pT = al((bones + 1) * 128), pJ = al(J.byteLength + 16), pW = al(W.byteLength + 16), pK = al(count + 16);
  const pin = al(count * 12 + 16), pout = al(count * 12 + 16), nin = al(count * 12 + 16), nout = al(count * 12 + 16);
  const buf = ex.memory.buffer;
  new Float32Array(buf).set(mats, pM >> 2); new Uint16Array(buf).set(J, pJ >> 1); new Float32Array(buf).set(W, pW >> 2);
  new Uint8Array(buf).set(kind, pK); new Float32Array(buf).set(pos, pin >> 2); new Float32Array(buf).set(nrm, nin >> 2);
  const prep = ex.skin_prep;
  const N = mode === 'nrm';
  const call = prep
    ? () => { prep(pM, bones + 1, pT); ex.skin_f32(S, pM, pJ, pW, pin, pout, N ? nin : 0, N ? nout : 0, 0, count, process.env.NOTABLE ? 0 : pT, pK, 0); }
    : () => ex.skin_f32(S, pM, pJ, pW, pin, pout, N ? nin : 0, N ? nout : 0, 0, count);
  return { call, ex, pout, nout };
}
const B = files.map(setup);
for (const b of B) for (let i = 0; i < 10; i++) b.call();
const out = (b, p) => new Float32Array(b.ex.memory.buffer, p, count * 3);
for (let k = 1; k < B.length; k++) {
  let e = 0, en = 0; const o0 = out(B[0], B[0].pout), o = out(B[k], B[k].pout), n0 = out(B[0], B[0].nout), n = out(B[k], B[k].nout);
  let bits = 0;
  for (let i = 0; i < count * 3; i++) {
    e = Math.max(e, Math.abs(o[i] - o0[i])); en = Math.max(en, Math.abs(n[i] - n0[i]));
    if (!Object.is(o[i], o0[i]) || !Object.is(n[i], n0[i])) bits++;
  }
  console.log(`${files[k]} vs ${files[0]}: max |dp| ${e.toExponential(2)} |dn| ${en.toExponential(2)}, ${bits} floats not bit-identical`);
}
const rate = B.map(() => []);
const reps = Math.max(3, Math.round(2e6 / count));
for (let round = 0; round < 7; round++) for (let k = 0; k < B.length; k++) {
  const t0 = process.cpuUsage(); for (let i = 0; i < reps; i++) B[k].call(); const t = process.cpuUsage(t0);
  rate[k].push(count * reps / ((t.user + t.system) * 1e-6) / 1e6);
}
for (let k = 0; k < B.length; k++) {
  const x = rate[k].sort((a, b) => a - b);
  console.log(`${files[k].padEnd(28)} ${meshKind} ${mode} ${order} ${count}: median ${x[3].toFixed(1)} M verts/s (max ${x[6].toFixed(1)})`);
}
