// scripts/ffd-sums.mjs's normals sums (ffd_sumsn_LMN) at more than one group of four vertices: each group's
// sums are the one-group function's on that group's inputs, bit for bit. The committed kernels use one group
// (FFD_SUMSN_GROUPS = 1; test/core/wasm/ffd.test.ts covers them), so this is the generator's own check, for
// whoever raises the group count: assembled with clang 16 where it is installed (skipped otherwise).
// Seen to fail (group 0's e_t off) with session 7's power form in t keeping one local for c_M t shared by
// the groups (it lives from row j = M-1 to row j = M-2, across the other groups' row M-1).
import { describe, expect, it } from 'vitest';
import { execFileSync } from 'node:child_process';
import { mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { pathToFileURL } from 'node:url';
import { rng } from '../bezier/textbook.ts';

const root = join(import.meta.dirname, '../../..');

function clang16(): string | null {
  for (const c of [process.env.CLANG, 'clang-16', 'clang']) {
    if (!c) continue;
    try { if (/clang version 16\./.test(execFileSync(c, ['--version'], { encoding: 'utf8', stdio: ['ignore', 'pipe', 'ignore'] }))) return c; } catch { /* absent */ }
  }
  return null;
}
const clang = clang16();
if (!clang) console.warn('[skip] test/core/wasm/ffd-sums.test.ts: clang 16 not installed (apt-get install clang-16 lld-16)');

type Gen = { sumsNormalsFunction: (L: number, M: number, N: number, G: number, ht?: boolean) => string };

describe.skipIf(!clang)('ffd-sums.mjs normals sums over several groups', () => {
  it('G = 2 and 3: each group gives the bits of G = 1 on its inputs (4,2,2 3,2,2 2,2,2 with t in power form; 3,3,3 with Bernstein in t)', async () => {
    const gen = (await import(pathToFileURL(join(root, 'scripts/ffd-sums.mjs')).href)) as Gen;
    const triples = [[4, 2, 2], [3, 2, 2], [2, 2, 2], [3, 3, 3]];
    const GS = [1, 2, 3];
    let asm = '\t.text\n';
    for (const [l, m, n] of triples) {
      for (const G of GS) asm += gen.sumsNormalsFunction(l, m, n, G).replaceAll(`ffd_sumsn_${l}${m}${n}`, `sn${l}${m}${n}_${G}`).replace(/^\t\.hidden.*\n/m, '');
    }
    asm += '\t.section\t.custom_section.target_features,"",@\n\t.int8\t1\n\t.int8\t43\n\t.int8\t7\n\t.ascii\t"simd128"\n';
    const dir = mkdtempSync(join(tmpdir(), 'elastic-ffd-sums-'));
    let bytes: Uint8Array<ArrayBuffer>;
    try {
      writeFileSync(join(dir, 's.s'), asm);
      const exports = triples.flatMap(([l, m, n]) => GS.map((G) => `-Wl,--export=sn${l}${m}${n}_${G}`));
      execFileSync(clang!, ['--target=wasm32', '-msimd128', '-nostdlib', '-Wl,--no-entry', ...exports, '-o', join(dir, 's.wasm'), join(dir, 's.s')], { stdio: ['ignore', 'ignore', 'inherit'] });
      bytes = new Uint8Array(readFileSync(join(dir, 's.wasm')));
    } finally {
      rmSync(dir, { recursive: true, force: true });
    }
    const inst = new WebAssembly.Instance(new WebAssembly.Module(bytes));
    const mem = inst.exports.memory as WebAssembly.Memory;
    const f32 = () => new Float32Array(mem.buffer);
    const D4 = 1 << 16, B = 1 << 17, O = 1 << 18;
    if (mem.buffer.byteLength < (1 << 18) + 4096) mem.grow(8);
    const r = rng(77);
    let compared = 0;
    for (const [L, M, N] of triples) {
      const ht = M <= 2;
      // the B block by group: u, bs[L+1], ds[L+1], then t (power form in t) or bt[M+1], dt[M+1] (16 bytes each)
      const per = 1 + 2 * (L + 1) + (ht ? 1 : 2 * (M + 1));
      const layout = (G: number, g: number, v: number): number => {
        // v: 0 u, 1.. bs, then ds, then t or bt, dt; as the generator lays them out (u[G], bs[G][L+1], ds[G][L+1], ...)
        if (v === 0) return g;
        if (v <= L + 1) return G + g * (L + 1) + (v - 1);
        if (v <= 2 * (L + 1)) return G + G * (L + 1) + g * (L + 1) + (v - 1 - (L + 1));
        if (ht) return G + 2 * G * (L + 1) + g;
        const w = v - 1 - 2 * (L + 1);
        return w <= M ? G + 2 * G * (L + 1) + g * (M + 1) + w : G + 2 * G * (L + 1) + G * (M + 1) + g * (M + 1) + (w - M - 1);
      };
      const nD = (L + 1) * (M + 1) * (N + 1) * 3 * 4;
      const d = Float32Array.from({ length: nD }, () => r() - 0.5);
      for (const G of [2, 3]) {
        const vals = Array.from({ length: G }, () => Float32Array.from({ length: per * 4 }, () => r()));
        const run = (g: number | null): Float32Array => {
          const Gn = g === null ? G : 1;
          const F = f32();
          F.set(d, D4 >> 2);
          F.fill(0, B >> 2, (B >> 2) + 4 * 64);
          for (let gg = 0; gg < Gn; gg++) for (let v = 0; v < per; v++) F.set(vals[g ?? gg].subarray(4 * v, 4 * v + 4), (B >> 2) + 4 * layout(Gn, gg, v));
          F.fill(0, O >> 2, (O >> 2) + 4 * 15 * Gn);
          (inst.exports[`sn${L}${M}${N}_${Gn}`] as (a: number, b: number, c: number) => void)(D4, B, O);
          return f32().slice(O >> 2, (O >> 2) + 4 * 12 * Gn);
        };
        const all = run(null);
        for (let g = 0; g < G; g++) {
          const one = run(g);
          // outputs OUT(q, a, g) = 16 ((3 q + a) G + g): d, d_s, d_t, d_u by axis
          const got: number[] = [], want: number[] = [];
          for (let qa = 0; qa < 12; qa++) for (let lane = 0; lane < 4; lane++) {
            got.push(all[4 * (qa * G + g) + lane]); want.push(one[4 * qa + lane]);
          }
          const bits = (a: number[]) => Array.from(new Uint32Array(Float32Array.from(a).buffer));
          expect(bits(got), `${L},${M},${N} G=${G} group ${g}`).toEqual(bits(want));
          expect(want.some((x) => x !== 0)).toBe(true);
          compared++;
        }
      }
    }
    expect(compared).toBe(4 * (2 + 3));
  });
});
