#!/usr/bin/env node
/**
 * Kernel-only A/B timing of kernels.c builds: ffd_f32 of each binary on the
 * same data in its own linear memory, rounds interleaved in one process
 * (a shared, loaded machine: compare the binaries of one run, not runs),
 * CPU time (process.cpuUsage), median of ROUNDS rounds (default 7). Prints the largest output
 * difference of each binary against the first.
 *
 *   git show HEAD~1:src/core/wasm/kernels.wasm > /tmp/old.wasm
 *   node scripts/wasm-ab.mjs /tmp/old.wasm src/core/wasm/kernels.wasm -- 3 3 3 pos 100000
 *
 * degrees l m n; mode: pos (positions), nrm (with normals), ipos (listed
 * vertices with blend weights), inrm (listed, blend weights, normals: the
 * Character's bone-space configuration), def (the deformers' configuration: listed
 * third of 3x the vertices, blend weights, bone matrices, normals), rpos / rnrm (ipos / inrm with
 * the listed vertices one run of consecutive numbers, as the Character's lattice lists); count:
 * processed vertices. Control points moved by up to 0.15 of the box size 2;
 * every vertex inside.
 */
import { readFileSync } from 'node:fs';
const argv = process.argv.slice(2); const sep = argv.indexOf('--');
const files = argv.slice(0, sep); const [l, m, n] = argv.slice(sep + 1, sep + 4).map(Number);
const mode = argv[sep + 4] ?? 'pos'; const count = Number(argv[sep + 5] ?? 100000);
let seed = 1; const r = () => ((seed = (seed * 1103515245 + 12345) >>> 0) / 4294967296);
const ncp3 = (l + 1) * (m + 1) * (n + 1) * 3;
const D = Float32Array.from({ length: ncp3 }, () => (r() - 0.5) * 0.3);
const total = mode === 'def' || mode === 'inrm' || mode === 'rnrm' ? count * 3 : mode === 'rpos' ? count * 3 : count;
const pos = Float32Array.from({ length: total * 3 }, () => r());
const idx = Uint32Array.from({ length: count }, (_, q) => q * 3 + Math.floor(r() * 3));
if (mode === 'rpos' || mode === 'rnrm') for (let q = 0; q < count; q++) idx[q] = count + q;
const blend = Float32Array.from({ length: count }, () => 0.5 + 0.5 * r());
function setup(file) {
  const mod = new WebAssembly.Module(readFileSync(file));
  const ex = new WebAssembly.Instance(mod, {}).exports;
  let top = (ex.__heap_base.value + 63) & ~63;
  const al = (b) => { const p = top; top += (b + 63) & ~63; const need = top - ex.memory.buffer.byteLength; if (need > 0) ex.memory.grow(Math.ceil(need / 65536)); return p; };
  const pP = al(72 * 4), pD = al(ncp3 * 4), pin = al(total * 12 + 16), pout = al(total * 12 + 16), nin = al(total * 12 + 16), nout = al(total * 12 + 16), pb = al(count * 4), pi = al(count * 4);
  const F = new Float32Array(ex.memory.buffer);
  const P = pP >> 2;
  const c = Math.cos(0.5), s = Math.sin(0.5);
  // to: rotation about z + translation; from: its inverse
  const to = [c, s, 0, -s, c, 0, 0, 0, 1, 0.1, -0.2, 0.05];
  const fr = [c, -s, 0, s, c, 0, 0, 0, 1, 0, 0, 0];
  for (let i = 0; i < 12; i++) { F[P + i] = mode === 'def' ? to[i] : (i % 4 === 0 && i < 9 ? 1 : 0); F[P + 12 + i] = mode === 'def' ? fr[i] : (i % 4 === 0 && i < 9 ? 1 : 0); }
  for (let i = 0; i < 3; i++) { F[P + 24 + i] = -0.5; F[P + 36 + i] = 0.5; }
  for (let i = 0; i < 9; i++) { F[P + 27 + i] = i % 4 === 0 ? 1 : 0; F[P + 39 + i] = i % 4 === 0 ? 0.5 : 0; F[P + 48 + i] = F[P + 57 + i] = i % 4 === 0 ? 1 : 0; }
  F[P + 66] = 1; F[P + 67] = -1e-5; F[P + 68] = 1 + 1e-5;
  F.set(D, pD >> 2); F.set(pos, pin >> 2); F.set(pos, pout >> 2);
  for (let q = 0; q < total; q++) F[(nin >> 2) + q * 3 + 1] = 1;
  F.set(blend, pb >> 2); new Uint32Array(ex.memory.buffer).set(idx, pi >> 2);
  let call;
  if (mode === 'pos') call = () => ex.ffd_f32(l, m, n, 0, pP, pD, pin, pout, 0, 0, 0, count, 0, 0);
  else if (mode === 'nrm') call = () => ex.ffd_f32(l, m, n, 0, pP, pD, pin, pout, nin, nout, 0, count, 0, 0);
  else if (mode === 'inrm' || mode === 'rnrm') call = () => ex.ffd_f32(l, m, n, 2, pP, pD, pin, pout, nin, nout, pb, count, pi, 0);
  else if (mode === 'ipos' || mode === 'rpos') call = () => ex.ffd_f32(l, m, n, 2, pP, pD, pin, pout, 0, 0, pb, count, pi, 0);
  else call = () => ex.ffd_f32(l, m, n, 3, pP, pD, pin, pout, nin, nout, pb, count, pi, 0);
  return { call, F, pout, nout };
}
const S = files.map(setup);
for (const s of S) for (let i = 0; i < 20; i++) s.call();
// check equal outputs vs first
const o0 = S[0].F.subarray(S[0].pout >> 2, (S[0].pout >> 2) + total * 3), n0 = S[0].F.subarray(S[0].nout >> 2, (S[0].nout >> 2) + total * 3);
for (let k = 1; k < S.length; k++) {
  let e = 0, en = 0; const o = S[k].F.subarray(S[k].pout >> 2), nn = S[k].F.subarray(S[k].nout >> 2);
  for (let i = 0; i < total * 3; i++) { e = Math.max(e, Math.abs(o[i] - o0[i])); en = Math.max(en, Math.abs(nn[i] - n0[i])); }
  console.log(`${files[k]} vs ${files[0]}: max |dp| ${e.toExponential(2)} |dn| ${en.toExponential(2)}`);
}
const best = S.map(() => []);
const reps = Math.max(3, Math.round(3e6 / count));
const ROUNDS = Number(process.env.ROUNDS ?? 7);
for (let round = 0; round < ROUNDS; round++) for (let k = 0; k < S.length; k++) {
  const t0 = process.cpuUsage(); for (let i = 0; i < reps; i++) S[k].call(); const t = process.cpuUsage(t0);
  best[k].push(count * reps / ((t.user + t.system) * 1e-6) / 1e6);
}
// rates: the median, the p90 of the rates (the 90th percentile, a fast round) and the max
const at = (b, f) => b[Math.min(b.length - 1, Math.floor(f * b.length))];
for (let k = 0; k < S.length; k++) { const b = best[k].sort((a, b) => a - b); console.log(`${files[k].padEnd(16)} ${l},${m},${n} ${mode} ${count}: median ${at(b, 0.5).toFixed(1)} M/s (p90 ${at(b, 0.9).toFixed(1)}, max ${b[b.length - 1].toFixed(1)})`); }
