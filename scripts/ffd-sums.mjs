/**
 * Generator of src/core/wasm/ffd-sums.s: the control-point sums of the FFD
 * kernel's positions path (sumsFunction: ffd_sums_LMN, called by kernels.c's
 * ffdg) for the constant degree triples 4,2,2, 3,3,3, 3,2,2 and 2,2,2, the
 * whole plain 12-vertex positions step around them (stepFunction:
 * ffd_pos_LMN), the sums of its normals path (the sums and their three
 * partial derivatives) for the same triples (sumsNormalsFunction:
 * ffd_sumsn_LMN) and the whole normals step around them, without and with
 * bone matrices (normalsStepFunction: ffd_nrm_LMN, ffd_nrmi_LMN,
 * ffd_nrmt_LMN, ffd_nrmit_LMN; session 5),
 * as hand-scheduled WebAssembly text that clang's
 * integrated assembler turns into functions of the same module
 * (scripts/build-wasm.mjs writes the file from here and links it with
 * kernels.c; `--check` fails when the committed file differs).
 *
 * Why not C (measured numbers: docs/wasm.md). V8's TurboFan (Node 20) places
 * every memory access in WebAssembly order but each pure operation just
 * before its first use, and hoists the address of a `load offset=K` out of a
 * loop. C compiled by clang gave either a loop whose splat addresses V8
 * hoists (one register or spill slot per control point) or, fully unrolled,
 * a body where all 192 splat loads come first and their values are spilled.
 * Here every function is loop-free (nothing to hoist: offsets fold into the
 * addressing mode), and each row of the sum ends in a store of its partial
 * sums (to scratch slots of O), which pins the row's arithmetic between its
 * loads and the next row's: V8 allocates the whole function without a spill.
 * The displacements come pre-splatted (4 copies a float, `v128.load`: the
 * offset folds into the address, no lea per load as `load32_splat` needs).
 *
 * Function `ffd_sums_LMN(D4, B, O)` (i32 addresses in linear memory), G groups
 * of 4 vertices (G = FFD_GROUPS of kernels.c):
 *   D4: the innermost axis in power form, pre-splatted: v128 at
 *       ((i*(M+1)+j)*(N+1)+k)*3+axis;
 *   B:  u[G] (innermost coordinate), bs[G][L+1], bt[G][M+1] (Bernstein bases);
 *   O:  out dx[G], dy[G], dz[G]; then G scratch vectors (the row pins).
 * Per lane the same operations in the same order as ffd4's Horner path
 * (c = a_N; c = a_k + c u; e = bt_0 c | e + bt_j c; d = bs_0 e | d + bs_i e):
 * bit-identical results (scripts/wasm-ab.mjs prints max |dp| 0 against the
 * 4-vertex kernel).
 */

export const FFD_SUMS_TRIPLES = [[4, 2, 2], [3, 3, 3], [3, 2, 2], [2, 2, 2]];
export const FFD_SUMS_GROUPS = 3;

/** The text of one function (WebAssembly assembly as clang 16's assembler reads it). */
export function sumsFunction(L, M, N, G) {
  const name = `ffd_sums_${L}${M}${N}`;
  const out = [];
  const e = (s) => out.push('\t' + s);
  // locals after the 3 parameters (0 D4, 1 B, 2 O): u[G], a[N+1] (one row's coefficients), e[G], c (temporary)
  const U = (g) => 3 + g, A = (k) => 3 + G + k, E = (g) => 3 + G + (N + 1) + g, C = 3 + G + (N + 1) + G;
  const nlocals = G + (N + 1) + G + 1;
  // byte offsets
  const BS = (g, i) => 16 * (G + g * (L + 1) + i), BT = (g, j) => 16 * (G + G * (L + 1) + g * (M + 1) + j);
  const OUT = (a, g) => 16 * (a * G + g), PIN = (g) => 16 * (3 * G + g);
  out.push(`\t.section\t.text.${name},"",@`, `\t.hidden\t${name}`, `\t.globl\t${name}`, `\t.type\t${name},@function`, `${name}:`);
  e(`.functype\t${name} (i32, i32, i32) -> ()`);
  e(`.local\t${Array(nlocals).fill('v128').join(', ')}`);
  for (let g = 0; g < G; g++) { e('local.get\t1'); e(`v128.load\t${16 * g}`); e(`local.set\t${U(g)}`); }
  for (let a = 0; a < 3; a++) {
    for (let i = 0; i <= L; i++) {
      for (let j = 0; j <= M; j++) {
        const row = (i * (M + 1) + j) * (N + 1) * 3;
        for (let k = N; k >= 0; k--) { e('local.get\t0'); e(`v128.load\t${16 * (row + 3 * k + a)}`); e(`local.set\t${A(k)}`); }
        for (let g = 0; g < G; g++) {
          // Horner: a_0 + u (a_1 + u (... + u a_N)), i.e. c = a_k + c u from c = a_N
          for (let k = 0; k < N; k++) e(`local.get\t${A(k)}`);
          e(`local.get\t${A(N)}`);
          for (let k = N - 1; k >= 0; k--) { e(`local.get\t${U(g)}`); e('f32x4.mul'); e('f32x4.add'); }
          if (j === 0) { e('local.get\t1'); e(`v128.load\t${BT(g, j)}`); e('f32x4.mul'); e(`local.set\t${E(g)}`); }
          else {
            e(`local.set\t${C}`); e(`local.get\t${E(g)}`);
            e('local.get\t1'); e(`v128.load\t${BT(g, j)}`); e(`local.get\t${C}`); e('f32x4.mul'); e('f32x4.add');
            e(`local.set\t${E(g)}`);
          }
        }
        // the row's pins (the last row of an i-block is pinned by the store of d below)
        if (j < M) for (let g = 0; g < G; g++) { e('local.get\t2'); e(`local.get\t${E(g)}`); e(`v128.store\t${PIN(g)}`); }
      }
      // d = bs_0 e, or d + bs_i e, accumulated in O
      for (let g = 0; g < G; g++) {
        e('local.get\t2');
        if (i === 0) { e('local.get\t1'); e(`v128.load\t${BS(g, i)}`); e(`local.get\t${E(g)}`); e('f32x4.mul'); }
        else {
          e('local.get\t2'); e(`v128.load\t${OUT(a, g)}`);
          e('local.get\t1'); e(`v128.load\t${BS(g, i)}`); e(`local.get\t${E(g)}`); e('f32x4.mul'); e('f32x4.add');
        }
        e(`v128.store\t${OUT(a, g)}`);
      }
    }
  }
  e('end_function');
  return out.join('\n') + '\n';
}

/** The triples with hand-scheduled normals sums (ffd_sumsn_LMN) and their group count. */
export const FFD_SUMSN_TRIPLES = [[4, 2, 2], [3, 3, 3], [3, 2, 2], [2, 2, 2]];
export const FFD_SUMSN_GROUPS = 1;
/** Normals sums with the middle axis (t) in power form too (Horner with its derivative) for middle degrees up to this (kernels.c HORNER_MAX_M). */
export const FFD_HT_MAX_M = 2;

/**
 * The sums of the normals path: `ffd_sumsn_LMN(D4, B, O)`, G groups of 4
 * vertices, the position sum and its three partial derivatives (called by
 * the normals steps, normalsStepFunction below: coordinates, inside test,
 * bases, Jacobian, cofactor, normalisation, blend weights, bone matrices).
 *   D4: as ffd_sums_LMN (the innermost axis in power form, pre-splatted);
 *   B:  u[G], bs[G][L+1], ds[G][L+1], bt[G][M+1], dt[G][M+1] (Bernstein
 *       bases and their derivatives);
 *   O:  out (q*3+axis)*G+g for q = 0 d, 1 d/ds, 2 d/dt, 3 d/du; then 3G
 *       scratch vectors (the row pins of e, e_t, e_u).
 * Per lane the same operations in the same order as ffd4's normals Horner
 * path: c = a_N, c_u = c; for k = N-1..0: (k < N-1) c_u = c + c_u u,
 * c = a_k + c u (the product a_N u of k = N-1 computed once: it is c_u u at
 * k = N-2 too); e = bt_0 c, e_t = dt_0 c, e_u = bt_0 c_u | e + bt_j c, ...;
 * d = bs_0 e, d_s = ds_0 e, d_t = bs_0 e_t, d_u = bs_0 e_u | d + bs_i e, ...
 * With `ht` (M <= FFD_HT_MAX_M, session 7) D4 is in power form along j too
 * (kernels.c power_mid) and B holds t (outside lanes 0) where bt would be:
 * rows j = M..0, e = e_t = c, e_u = c_u at j = M, then (j < M-1) e_t = e +
 * e_t t, e = c + e t, e_u = c_u + e_u t (the product c_M t shared likewise).
 */
export function sumsNormalsFunction(L, M, N, G, ht = M <= FFD_HT_MAX_M) {
  const name = `ffd_sumsn_${L}${M}${N}`;
  const out = [];
  const e = (...s) => { for (const x of s) out.push('\t' + x); };
  // locals after the 3 parameters (0 D4, 1 B, 2 O): u[G], a[N+1], e[G][3] (e, e_t, e_u), c, c_u, a_N u, c_M t[G], t[G] (ht).
  // c_M t is one a group: it lives from row j = M-1 to row j = M-2, across the other groups' sums of row M-1
  // (a_N u lives within one group's row: one serves all)
  const U = (g) => 3 + g, A = (k) => 3 + G + k, E = (g, r) => 3 + G + (N + 1) + 3 * g + r;
  const C = 3 + G + (N + 1) + 3 * G, CU = C + 1, PR = C + 2, PT = (g) => C + 3 + g, T = (g) => C + 3 + G + g;
  const nlocals = G + (N + 1) + 3 * G + 3 + G + (ht ? G : 0);
  const BS = (g, i) => 16 * (G + g * (L + 1) + i), DS = (g, i) => 16 * (G + G * (L + 1) + g * (L + 1) + i);
  const BT = (g, j) => 16 * (G + 2 * G * (L + 1) + g * (M + 1) + j), DT = (g, j) => 16 * (G + 2 * G * (L + 1) + G * (M + 1) + g * (M + 1) + j);
  const TB = (g) => 16 * (G + 2 * G * (L + 1) + g);
  const OUT = (q, a, g) => 16 * ((3 * q + a) * G + g), PIN = (g, r) => 16 * (12 * G + 3 * g + r);
  out.push(`\t.section\t.text.${name},"",@`, `\t.hidden\t${name}`, `\t.globl\t${name}`, `\t.type\t${name},@function`, `${name}:`);
  e(`.functype\t${name} (i32, i32, i32) -> ()`);
  e(`.local\t${Array(nlocals).fill('v128').join(', ')}`);
  for (let g = 0; g < G; g++) e('local.get\t1', `v128.load\t${16 * g}`, `local.set\t${U(g)}`);
  if (ht) for (let g = 0; g < G; g++) e('local.get\t1', `v128.load\t${TB(g)}`, `local.set\t${T(g)}`);
  const ldB = (off) => ['local.get\t1', `v128.load\t${off}`];
  for (let a = 0; a < 3; a++) {
    for (let i = 0; i <= L; i++) {
      // Bernstein in t: rows j = 0..M; power form in t (ht): rows j = M..0 (Horner)
      for (let jj = 0; jj <= M; jj++) {
        const j = ht ? M - jj : jj;
        const row = (i * (M + 1) + j) * (N + 1) * 3;
        for (let k = N; k >= 0; k--) e('local.get\t0', `v128.load\t${16 * (row + 3 * k + a)}`, `local.set\t${A(k)}`);
        for (let g = 0; g < G; g++) {
          // Horner with the derivative (c_u before c at each step); a_N u, the first step's product, serves c_u's first step too
          e(`local.get\t${A(N)}`, `local.set\t${C}`, `local.get\t${A(N)}`, `local.set\t${CU}`);
          for (let k = N - 1; k >= 0; k--) {
            if (k === N - 2) e(`local.get\t${C}`, `local.get\t${PR}`, 'f32x4.add', `local.set\t${CU}`);
            else if (k !== N - 1) e(`local.get\t${C}`, `local.get\t${CU}`, `local.get\t${U(g)}`, 'f32x4.mul', 'f32x4.add', `local.set\t${CU}`);
            if (k === N - 1) e(`local.get\t${A(k)}`, `local.get\t${C}`, `local.get\t${U(g)}`, 'f32x4.mul', `local.tee\t${PR}`, 'f32x4.add', `local.set\t${C}`);
            else e(`local.get\t${A(k)}`, `local.get\t${C}`, `local.get\t${U(g)}`, 'f32x4.mul', 'f32x4.add', `local.set\t${C}`);
          }
          if (ht) {
            // Horner in t with the derivative: from j = M (e = e_t = c, e_u = c_u); then e_t = e + e_t t (j < M-1), e = c + e t, e_u = c_u + e_u t
            if (j === M) e(`local.get\t${C}`, `local.tee\t${E(g, 0)}`, `local.set\t${E(g, 1)}`, `local.get\t${CU}`, `local.set\t${E(g, 2)}`);
            else {
              if (j === M - 2) e(`local.get\t${E(g, 0)}`, `local.get\t${PT(g)}`, 'f32x4.add', `local.set\t${E(g, 1)}`);
              else if (j < M - 2) e(`local.get\t${E(g, 0)}`, `local.get\t${E(g, 1)}`, `local.get\t${T(g)}`, 'f32x4.mul', 'f32x4.add', `local.set\t${E(g, 1)}`);
              if (j === M - 1 && M >= 2) e(`local.get\t${C}`, `local.get\t${E(g, 0)}`, `local.get\t${T(g)}`, 'f32x4.mul', `local.tee\t${PT(g)}`, 'f32x4.add', `local.set\t${E(g, 0)}`);
              else e(`local.get\t${C}`, `local.get\t${E(g, 0)}`, `local.get\t${T(g)}`, 'f32x4.mul', 'f32x4.add', `local.set\t${E(g, 0)}`);
              e(`local.get\t${CU}`, `local.get\t${E(g, 2)}`, `local.get\t${T(g)}`, 'f32x4.mul', 'f32x4.add', `local.set\t${E(g, 2)}`);
            }
            continue;
          }
          // e (bt c), e_t (dt c), e_u (bt c_u)
          for (const [r, basis, v] of [[0, BT, C], [1, DT, C], [2, BT, CU]]) {
            if (j === 0) e(...ldB(basis(g, j)), `local.get\t${v}`, 'f32x4.mul', `local.set\t${E(g, r)}`);
            else e(`local.get\t${E(g, r)}`, ...ldB(basis(g, j)), `local.get\t${v}`, 'f32x4.mul', 'f32x4.add', `local.set\t${E(g, r)}`);
          }
        }
        // the row's pins (the last row of an i-block is pinned by the stores of the sums below)
        if (jj < M) for (let g = 0; g < G; g++) for (let r = 0; r < 3; r++) e('local.get\t2', `local.get\t${E(g, r)}`, `v128.store\t${PIN(g, r)}`);
      }
      // d = bs e, d_s = ds e, d_t = bs e_t, d_u = bs e_u (first product, then accumulated in O)
      for (let g = 0; g < G; g++) {
        for (const [q, basis, r] of [[0, BS, 0], [1, DS, 0], [2, BS, 1], [3, BS, 2]]) {
          e('local.get\t2');
          if (i === 0) e(...ldB(basis(g, i)), `local.get\t${E(g, r)}`, 'f32x4.mul');
          else e('local.get\t2', `v128.load\t${OUT(q, a, g)}`, ...ldB(basis(g, i)), `local.get\t${E(g, r)}`, 'f32x4.mul', 'f32x4.add');
          e(`v128.store\t${OUT(q, a, g)}`);
        }
      }
    }
  }
  e('end_function');
  return out.join('\n') + '\n';
}

/** The whole file. */
export function ffdSumsAssembly() {
  let s = '# Generated by scripts/ffd-sums.mjs (npm run build:wasm). Do not edit.\n\t.text\n\t.file\t"ffd-sums.s"\n';
  for (const [l, m, n] of FFD_SUMS_TRIPLES) s += sumsFunction(l, m, n, FFD_SUMS_GROUPS) + stepFunction(l, m, n, FFD_SUMS_GROUPS);
  for (const [l, m, n] of FFD_SUMSN_TRIPLES) {
    s += sumsNormalsFunction(l, m, n, FFD_SUMSN_GROUPS);
    for (const transform of [false, true]) s += normalsStepFunction(l, m, n, true, transform) + normalsStepFunction(l, m, n, false, transform);
  }
  // the features the object uses, as clang writes them for C (the linker checks them)
  s += '\t.section\t.custom_section.target_features,"",@\n\t.int8\t1\n\t.int8\t43\n\t.int8\t7\n\t.ascii\t"simd128"\n';
  return s;
}

/** i8x16.shuffle operand for a 4-lane shuffle (lanes 0..3 of the first operand, 4..7 of the second). */
const shuf = (...lanes) => 'i8x16.shuffle\t' + lanes.flatMap((l) => [4 * l, 4 * l + 1, 4 * l + 2, 4 * l + 3]).join(', ');

/** Offsets (bytes) in the pre-splatted parameter block P4 (kernels.c fills it from P). */
export const P4 = { ORIGIN: 0, AXES: 3, INVSIZE: 12, LO: 15, HI: 16, S: 17, SIGN: 26, TO: 27, FROM: 39, COF_TO: 51, COF_FROM: 60, LENGTH: 69 };

/** Size (vectors) of the scratch block a step function needs. */
export const stepScratch = (L, M, G) => G * (3 + L + M) + 4 * G + 3 * G + G + 3;

/**
 * The whole 12-vertex positions step for contiguous vertices, no bone
 * matrices, no blend weights (the plain case; kernels.c's ffdg, C, serves
 * the others): `ffd_pos_LMN(P4, D4, pin, pout, S) -> inside count`. The
 * same operations per lane as ffdg (bit-identical); loop-free, each
 * group's values pinned by stores into the scratch block S as in the sums;
 * transposes built from two-operand shuffles of two lanes each (one shufps
 * each in V8, where clang's shuffles of ld3/st3 become two or three
 * instructions each).
 */
export function stepFunction(L, M, N, G) {
  const name = `ffd_pos_${L}${M}${N}`;
  const out = [];
  const e = (...s) => { for (const x of s) out.push('\t' + x); };
  // params: 0 P4, 1 D4, 2 pin, 3 pout, 4 S. locals: i32 any, i32 count, i32 bits; v128 a, b, c, x, y, z, rx, ry, rz, s, t, u, m, t1, t2, X, Y, Z
  const ANY = 5, CNT = 6, BITS = 7;
  const V = { a: 8, b: 9, c: 10, x: 11, y: 12, z: 13, rx: 14, ry: 15, rz: 16, s: 17, t: 18, u: 19, m: 20, t1: 21, t2: 22, X: 23, Y: 24, Z: 25 };
  const nB = G * (3 + L + M);
  const BOFF = 0, OOFF = 16 * nB, XOFF = OOFF + 16 * 4 * G, MOFF = XOFF + 16 * 3 * G, TOFF = MOFF + 16 * G;
  const BS = (g, i) => BOFF + 16 * (G + g * (L + 1) + i), BT = (g, j) => BOFF + 16 * (G + G * (L + 1) + g * (M + 1) + j);
  const P = (k) => 16 * k;
  const get = (v) => `local.get\t${typeof v === 'number' ? v : V[v]}`, set = (v) => `local.set\t${V[v]}`;
  const ldP = (k) => ['local.get\t0', `v128.load\t${P(k)}`];
  const stS = (off, v) => ['local.get\t4', get(v), `v128.store\t${off}`];
  const ONE = 'v128.const\t0x1p0, 0x1p0, 0x1p0, 0x1p0';
  const konst = (c) => `v128.const\t${Array(4).fill(c === 2 ? '0x1p1' : c === 3 ? '0x1.8p1' : c === 4 ? '0x1p2' : c === 6 ? '0x1.8p2' : String(c)).join(', ')}`;
  const binom = (n, k) => { let c = 1; for (let i = 0; i < k; i++) c = c * (n - i) / (i + 1); return c; };
  /* Bernstein basis of degree d at local v (kernels.c basisp), stored at off(i) */
  const bases = (d, v, off) => {
    // xp[1] = v, yp[1] = 1 - v, xp[i] = xp[i-1] v, yp[i] = yp[i-1] (1 - v); B_i = C(d,i) xp[i] yp[d-i]
    const xp = (i) => { const r = [get(v)]; for (let k = 2; k <= i; k++) r.push(get(v), 'f32x4.mul'); return r; };
    const y1 = [ONE, get(v), 'f32x4.sub'];
    const yp = (i) => { const r = [...y1]; for (let k = 2; k <= i; k++) r.push(...y1, 'f32x4.mul'); return r; };
    for (let i = 0; i <= d; i++) {
      let term;
      if (i === 0) term = yp(d);
      else if (i === d) term = xp(d);
      else term = [...xp(i), ...yp(d - i), 'f32x4.mul'];
      const c = binom(d, i);
      if (c !== 1) term = [...term, konst(c), 'f32x4.mul'];
      e('local.get\t4', ...term, `v128.store\t${off(i)}`);
    }
  };
  out.push(`\t.section\t.text.${name},"",@`, `\t.hidden\t${name}`, `\t.globl\t${name}`, `\t.type\t${name},@function`, `${name}:`);
  e(`.functype\t${name} (i32, i32, i32, i32, i32) -> (i32)`);
  e(`.local\ti32, i32, i32, ${Array(Object.keys(V).length).fill('v128').join(', ')}`);
  for (let g = 0; g < G; g++) {
    // xyz of 4 vertices: a = x0 y0 z0 x1, b = y1 z1 x2 y2, c = z2 x3 y3 z3
    for (const [k, v] of [[0, 'a'], [1, 'b'], [2, 'c']]) e('local.get\t2', `v128.load\t${48 * g + 16 * k}`, set(v));
    e(get('a'), get('b'), get('c'), shuf(2, 2, 5, 5), shuf(0, 3, 4, 6), set('x'));           // a0 a3 b2 c1
    e(get('a'), get('b'), shuf(1, 1, 4, 4), get('b'), get('c'), shuf(3, 3, 6, 6), shuf(0, 2, 4, 6), set('y')); // a1 b0 b3 c2
    e(get('a'), get('b'), shuf(2, 2, 5, 5), get('c'), shuf(0, 2, 4, 7), set('z'));           // a2 b1 c0 c3
    e(...stS(XOFF + 16 * (3 * g), 'x'), ...stS(XOFF + 16 * (3 * g + 1), 'y'), ...stS(XOFF + 16 * (3 * g + 2), 'z'));
    // r = q - origin; s = ((rx A0 + ry A1) + rz A2) / size, t, u the same with the other axes
    e(get('x'), ...ldP(P4.ORIGIN), 'f32x4.sub', set('rx'), get('y'), ...ldP(P4.ORIGIN + 1), 'f32x4.sub', set('ry'), get('z'), ...ldP(P4.ORIGIN + 2), 'f32x4.sub', set('rz'));
    for (const [a, v] of [[0, 's'], [1, 't'], [2, 'u']]) {
      e(get('rx'), ...ldP(P4.AXES + 3 * a), 'f32x4.mul', get('ry'), ...ldP(P4.AXES + 3 * a + 1), 'f32x4.mul', 'f32x4.add',
        get('rz'), ...ldP(P4.AXES + 3 * a + 2), 'f32x4.mul', 'f32x4.add', ...ldP(P4.INVSIZE + a), 'f32x4.mul', set(v));
      e(...stS(TOFF + 16 * a, v));
    }
    // inside: lo <= s, t, u <= hi (kernels.c inside_mask)
    const within = (v) => [get(v), ...ldP(P4.LO), 'f32x4.ge', get(v), ...ldP(P4.HI), 'f32x4.le', 'v128.and'];
    e(...within('s'), ...within('t'), 'v128.and', ...within('u'), 'v128.and', set('m'));
    e(...stS(MOFF + 16 * g, 'm'));
    e(get('m'), 'i32x4.bitmask', `local.set\t${BITS}`);
    e(`local.get\t${ANY}`, `local.get\t${BITS}`, 'i32.or', `local.set\t${ANY}`);
    e(`local.get\t${CNT}`, `local.get\t${BITS}`, 'i32.popcnt', 'i32.add', `local.set\t${CNT}`);
    // outside lanes evaluate at 0: s & m etc.; u to B, the bases of s and t to B
    for (const v of ['s', 't', 'u']) e(get(v), get('m'), 'v128.and', set(v));
    e(...stS(BOFF + 16 * g, 'u'));
    bases(L, 's', (i) => BS(g, i));
    bases(M, 't', (j) => BT(g, j));
  }
  // every vertex outside: unchanged (copied when not in place)
  e('block', `local.get\t${ANY}`, 'br_if\t0');
  e('block', 'local.get\t2', 'local.get\t3', 'i32.eq', 'br_if\t0');
  for (let k = 0; k < 3 * G; k++) e('local.get\t3', 'local.get\t2', `v128.load\t${16 * k}`, `v128.store\t${16 * k}`);
  e('end_block', 'i32.const\t0', 'return', 'end_block');
  e('local.get\t1', 'local.get\t4', 'local.get\t4', `i32.const\t${OOFF}`, 'i32.add', `call\tffd_sums_${L}${M}${N}`);
  for (let g = 0; g < G; g++) {
    // X = q + 1 d (the weight 1 of ffdg: 1 d is d), kept only inside: bitselect(X, x, m)
    for (const [a, v, W] of [[0, 'x', 'X'], [1, 'y', 'Y'], [2, 'z', 'Z']]) {
      e('local.get\t4', `v128.load\t${XOFF + 16 * (3 * g + a)}`, set(v));
      e(get(v), 'local.get\t4', `v128.load\t${OOFF + 16 * (a * G + g)}`, 'f32x4.add', get(v), 'local.get\t4', `v128.load\t${MOFF + 16 * g}`, 'v128.bitselect', set(W));
    }
    // back to xyz: x0 y0 z0 x1 | y1 z1 x2 y2 | z2 x3 y3 z3
    e('local.get\t3', get('X'), get('Y'), shuf(0, 0, 4, 4), get('Z'), get('X'), shuf(0, 0, 5, 5), shuf(0, 2, 4, 6), `v128.store\t${48 * g}`);
    e('local.get\t3', get('Y'), get('Z'), shuf(1, 1, 5, 5), get('X'), get('Y'), shuf(2, 2, 6, 6), shuf(0, 2, 4, 6), `v128.store\t${48 * g + 16}`);
    e('local.get\t3', get('Z'), get('X'), shuf(2, 2, 7, 7), get('Y'), get('Z'), shuf(3, 3, 7, 7), shuf(0, 2, 4, 6), `v128.store\t${48 * g + 32}`);
  }
  e(`local.get\t${CNT}`, 'end_function');
  return out.join('\n') + '\n';
}

/** A float constant as WebAssembly text (hexadecimal: exact). */
const hexf = (c) => {
  if (c === 1) return '0x1p0';
  let e = Math.floor(Math.log2(c)); const f = c / 2 ** e - 1;
  const digits = Math.round(f * 16 ** 6).toString(16).padStart(6, '0').replace(/0+$/, '');
  return `0x1${digits ? '.' + digits : ''}p${e}`;
};
const vconst = (c) => `v128.const\t${Array(4).fill(hexf(c)).join(', ')}`;

/** Size (vectors) of the scratch block a normals step needs (B, O with the sums' pins, x y z, mask, J, the cofactor rows' pins, s t u det, q and n0 with bone matrices). */
export const normalsStepScratch = (L, M) => 1 + 2 * (L + 1) + 2 * (M + 1) + 15 + 4 + 9 + 3 + 4 + 6;

/**
 * The whole normals step of four vertices (the Character's lattices: bone
 * space, listed vertices, blend weights; with `transform` the bone matrices
 * too, ffd_nrmit_LMN and ffd_nrmt_LMN: F_TO applied to the point, F_FROM to
 * the result, their cofactors to the normal):
 * `ffd_nrmi_LMN(P4, D4, pin, pout, nin, nout, W, IX, base, S) -> inside count`
 * (listed: vertex IX[i] - base of the arrays, i < 4, gathered and scattered
 * by lane) and `ffd_nrm_LMN(P4, D4, pin, pout, nin, nout, W, S)` (four
 * consecutive vertices). W: the four blend weights (ones without blend). The
 * coordinates, inside test, Bernstein bases and derivatives, the call of
 * ffd_sumsn_LMN, the Jacobian's cofactor applied to the normal and the
 * normalisation: the same operations per lane in the same order as kernels.c
 * (ffd4's ffd_coords, basispd and ffd_finish), so bit-identical
 * (test/core/wasm/ffd.test.ts compares with ffd4 vertex by vertex); every
 * lane is evaluated (outside lanes at 0, their input kept by the masks: what
 * the C's early return for four outside vertices stores too). Why: the C
 * version (session 4's ffdgn in kernels.c, now removed) kept ~27 splatted
 * parameters and their hoisted addresses live across its vertex loop,
 * spilled; here nothing is live across groups, the parameters are
 * pre-splatted loads with folded offsets, values are reloaded from memory
 * where keeping them live would exceed the 16 vector registers (the sums
 * and the Jacobian are stored, then read by each use).
 */
export function normalsStepFunction(L, M, N, listed, transform = false) {
  const name = `ffd_nrm${listed ? 'i' : ''}${transform ? 't' : ''}_${L}${M}${N}`;
  const out = [];
  const e = (...s) => { for (const x of s) out.push('\t' + x); };
  // params: 0 P4, 1 D4, 2 pin, 3 pout, 4 nin, 5 nout, 6 W, listed: 7 IX, 8 base, then S
  const SP = listed ? 9 : 7;
  const nParams = SP + 1;
  // i32 locals: the four vertices' byte offsets (listed), bits; v128 locals
  const OFF = (i) => nParams + i, BITS = nParams + 4;
  const vnames = ['a', 'b', 'c', 'x', 'y', 'z', 'rx', 'ry', 'rz', 's', 't', 'u', 'm', 'w', 'p1', 'p2', 'p3', 'p4', 'p5', 'q1', 'q2', 'q3', 'q4', 'q5',
    'nx', 'ny', 'nz', 'k0', 'k1', 'k2', 'det', 'mx', 'my', 'mz', 'len', 'X', 'Y', 'Z', ...(transform ? ['qx', 'qy', 'qz'] : [])];
  const V = {}; vnames.forEach((v, i) => { V[v] = nParams + 5 + i; });
  const get = (v) => `local.get\t${typeof v === 'number' ? v : V[v]}`, set = (v) => `local.set\t${V[v]}`;
  const ldP = (k) => ['local.get\t0', `v128.load\t${16 * k}`];
  const S = `local.get\t${SP}`;
  const nB = 1 + 2 * (L + 1) + 2 * (M + 1);
  const BS = (i) => 16 * (1 + i), DS = (i) => 16 * (1 + (L + 1) + i);
  const BT = (j) => 16 * (1 + 2 * (L + 1) + j), DT = (j) => 16 * (1 + 2 * (L + 1) + (M + 1) + j);
  const OOFF = 16 * nB, SUM = (q, a) => OOFF + 16 * (3 * q + a);
  const XOFF = OOFF + 16 * 15, MOFF = XOFF + 16 * 3, JOFF = MOFF + 16, PINS = JOFF + 16 * 12, QOFF = PINS + 16 * 4, NOFF = QOFF + 16 * 3;
  // the point used: q = x, or with bone matrices q = F_TO x (kept at QOFF)
  const Q = transform ? ['qx', 'qy', 'qz'] : ['x', 'y', 'z'], QMEM = transform ? QOFF : XOFF;
  // an affine or linear map of three locals, kernels.c's order: ((c + m0 a) + m3 b) + m6 c | (m0 a + m3 b) + m6 c
  const affine = (base, k, [a, b, c]) => [...ldP(base + 9 + k), ...ldP(base + k), get(a), 'f32x4.mul', 'f32x4.add', ...ldP(base + 3 + k), get(b), 'f32x4.mul', 'f32x4.add', ...ldP(base + 6 + k), get(c), 'f32x4.mul', 'f32x4.add'];
  const linear = (base, k, [a, b, c]) => [...ldP(base + k), get(a), 'f32x4.mul', ...ldP(base + 3 + k), get(b), 'f32x4.mul', 'f32x4.add', ...ldP(base + 6 + k), get(c), 'f32x4.mul', 'f32x4.add'];
  const ONE = vconst(1);
  const binom = (n, k) => { let c = 1; for (let i = 0; i < k; i++) c = c * (n - i) / (i + 1); return c; };
  out.push(`\t.section\t.text.${name},"",@`, `\t.hidden\t${name}`, `\t.globl\t${name}`, `\t.type\t${name},@function`, `${name}:`);
  e(`.functype\t${name} (${Array(nParams).fill('i32').join(', ')}) -> (i32)`);
  e(`.local\ti32, i32, i32, i32, i32, ${Array(vnames.length).fill('v128').join(', ')}`);
  // gather (listed: offset_i = 12 (IX[i] - base)) or load and transpose (contiguous)
  const gather = (arr, vx, vy, vz) => {
    if (listed) {
      [vx, vy, vz].forEach((v, a) => {
        for (let i = 0; i < 4; i++) {
          e(`local.get\t${OFF(i)}`, `local.get\t${arr}`, 'i32.add');
          if (i === 0) e(`v128.load32_zero\t${4 * a}:p2align=2`);
          else e(get(v), `v128.load32_lane\t${4 * a}:p2align=2, ${i}`);
          e(set(v));
        }
      });
    } else {
      for (const [k, v] of [[0, 'a'], [1, 'b'], [2, 'c']]) e(`local.get\t${arr}`, `v128.load\t${16 * k}:p2align=2`, set(v));
      e(get('a'), get('b'), get('c'), shuf(2, 2, 5, 5), shuf(0, 3, 4, 6), set(vx));
      e(get('a'), get('b'), shuf(1, 1, 4, 4), get('b'), get('c'), shuf(3, 3, 6, 6), shuf(0, 2, 4, 6), set(vy));
      e(get('a'), get('b'), shuf(2, 2, 5, 5), get('c'), shuf(0, 2, 4, 7), set(vz));
    }
  };
  const scatter = (arr, vx, vy, vz) => {
    if (listed) {
      for (let i = 0; i < 4; i++) [vx, vy, vz].forEach((v, a) => e(`local.get\t${OFF(i)}`, `local.get\t${arr}`, 'i32.add', get(v), `v128.store32_lane\t${4 * a}:p2align=2, ${i}`));
    } else {
      const [X, Y, Z] = [vx, vy, vz];
      e(`local.get\t${arr}`, get(X), get(Y), shuf(0, 0, 4, 4), get(Z), get(X), shuf(0, 0, 5, 5), shuf(0, 2, 4, 6), 'v128.store\t0:p2align=2');
      e(`local.get\t${arr}`, get(Y), get(Z), shuf(1, 1, 5, 5), get(X), get(Y), shuf(2, 2, 6, 6), shuf(0, 2, 4, 6), 'v128.store\t16:p2align=2');
      e(`local.get\t${arr}`, get(Z), get(X), shuf(2, 2, 7, 7), get(Y), get(Z), shuf(3, 3, 7, 7), shuf(0, 2, 4, 6), 'v128.store\t32:p2align=2');
    }
  };
  if (listed) {
    for (let i = 0; i < 4; i++) e('local.get\t7', `i32.load\t${4 * i}`, 'local.get\t8', 'i32.sub', 'i32.const\t12', 'i32.mul', `local.set\t${OFF(i)}`);
  }
  gather(2, 'x', 'y', 'z');
  e(S, get('x'), `v128.store\t${XOFF}`, S, get('y'), `v128.store\t${XOFF + 16}`, S, get('z'), `v128.store\t${XOFF + 32}`);
  if (transform) for (let a = 0; a < 3; a++) e(...affine(P4.TO, a, ['x', 'y', 'z']), set(Q[a]), S, get(Q[a]), `v128.store\t${QOFF + 16 * a}`);
  // ffd_coords: r = q - origin; s = ((rx A0 + ry A1) + rz A2) / size (times 1/size), t, u likewise; inside mask
  e(get(Q[0]), ...ldP(P4.ORIGIN), 'f32x4.sub', set('rx'), get(Q[1]), ...ldP(P4.ORIGIN + 1), 'f32x4.sub', set('ry'), get(Q[2]), ...ldP(P4.ORIGIN + 2), 'f32x4.sub', set('rz'));
  for (const [a, v] of [[0, 's'], [1, 't'], [2, 'u']]) {
    e(get('rx'), ...ldP(P4.AXES + 3 * a), 'f32x4.mul', get('ry'), ...ldP(P4.AXES + 3 * a + 1), 'f32x4.mul', 'f32x4.add',
      get('rz'), ...ldP(P4.AXES + 3 * a + 2), 'f32x4.mul', 'f32x4.add', ...ldP(P4.INVSIZE + a), 'f32x4.mul', set(v));
    e(S, get(v), `v128.store\t${PINS + 16 * a}`); // pins (the parameters' loads would otherwise all come first)
  }
  const within = (v) => [get(v), ...ldP(P4.LO), 'f32x4.ge', get(v), ...ldP(P4.HI), 'f32x4.le', 'v128.and'];
  e(...within('s'), ...within('t'), 'v128.and', ...within('u'), 'v128.and', set('m'));
  e(S, get('m'), `v128.store\t${MOFF}`);
  e(get('m'), 'i32x4.bitmask', `local.set\t${BITS}`);
  // outside lanes evaluate at 0 (s & m); u to B
  e(S, get('u'), get('m'), 'v128.and', 'v128.store\t0');
  // basispd: powers xp[i] = xp[i-1] x, yp[i] = yp[i-1] (1 - x); B_i = C(d,i) xp[i] yp[d-i]; E_j = d C(d-1,j) xp[j] yp[d-1-j]; dB = (-E_0, E_{i-1} - E_i, E_{d-1})
  const basesd = (d, v, bOff, dOff) => {
    e(get(v), get('m'), 'v128.and', set(v));
    const xp = ['p1', 'p2', 'p3', 'p4', 'p5'], yp = ['q1', 'q2', 'q3', 'q4', 'q5'];
    const X = (i) => xp[i - 1], Y = (i) => yp[i - 1];
    e(get(v), set(X(1)), ONE, get(v), 'f32x4.sub', set(Y(1)));
    for (let i = 2; i <= d; i++) e(get(X(i - 1)), get(v), 'f32x4.mul', set(X(i)), get(Y(i - 1)), get(Y(1)), 'f32x4.mul', set(Y(i)));
    const term = (dd, i) => {
      if (dd === 0) return [ONE];
      if (i === 0) return [get(Y(dd))];
      if (i === dd) return [get(X(dd))];
      return [get(X(i)), get(Y(dd - i)), 'f32x4.mul'];
    };
    const scaled = (c, t) => (c === 1 ? t : [...t, vconst(c), 'f32x4.mul']);
    for (let i = 0; i <= d; i++) e(S, ...scaled(binom(d, i), term(d, i)), `v128.store\t${bOff(i)}`);
    // E_j into a, b, c, ... (d <= 4: at most 4 of them: a b c and w as temporaries)
    const ev = ['a', 'b', 'c', 'w'];
    for (let j = 0; j < d; j++) e(...scaled(d * binom(d - 1, j), term(d - 1, j)), set(ev[j]));
    e(S, get(ev[0]), 'f32x4.neg', `v128.store\t${dOff(0)}`);
    for (let i = 1; i < d; i++) e(S, get(ev[i - 1]), get(ev[i]), 'f32x4.sub', `v128.store\t${dOff(i)}`);
    e(S, get(ev[d - 1]), `v128.store\t${dOff(d)}`);
  };
  if (L > 4 || M > 4) throw new Error('normalsStepFunction: degrees up to 4');
  basesd(L, 's', BS, DS);
  // power form in t (M <= FFD_HT_MAX_M): t itself (outside lanes at 0) where its bases would be; else its bases
  if (M <= FFD_HT_MAX_M) e(S, get('t'), get('m'), 'v128.and', `v128.store\t${BT(0)}`);
  else basesd(M, 't', BT, DT);
  e('local.get\t1', S, S, `i32.const\t${OOFF}`, 'i32.add', `call\tffd_sumsn_${L}${M}${N}`);
  // ffd_finish (no transform): X = q + w d, kept only inside
  e('local.get\t6', 'v128.load\t0:p2align=2', set('w'));
  e(S, `v128.load\t${MOFF}`, set('m'));
  if (!transform) {
    for (const [a, v, W] of [[0, 'x', 'X'], [1, 'y', 'Y'], [2, 'z', 'Z']]) {
      e(S, `v128.load\t${XOFF + 16 * a}`, set(v));
      e(get(v), get('w'), S, `v128.load\t${SUM(0, a)}`, 'f32x4.mul', 'f32x4.add', get(v), get('m'), 'v128.bitselect', set(W));
    }
  } else {
    // X = q + w d, then F_FROM X, kept only inside
    for (const [a, W] of [[0, 'X'], [1, 'Y'], [2, 'Z']]) e(S, `v128.load\t${QOFF + 16 * a}`, get('w'), S, `v128.load\t${SUM(0, a)}`, 'f32x4.mul', 'f32x4.add', set(W));
    for (const [a, v] of [[0, 'qx'], [1, 'qy'], [2, 'qz']]) e(...affine(P4.FROM, a, ['X', 'Y', 'Z']), set(v));
    for (const [a, v, W] of [[0, 'qx', 'X'], [1, 'qy', 'Y'], [2, 'qz', 'Z']]) e(get(v), S, `v128.load\t${XOFF + 16 * a}`, get('m'), 'v128.bitselect', set(W));
  }
  scatter(3, 'X', 'Y', 'Z');
  // Jw = I + w [d_s d_t d_u] S: J_rc = (r == c ? 1 + : ) w ((s_r S_c + t_r S_{3+c}) + u_r S_{6+c}), stored
  const J = (r, c) => JOFF + 16 * (3 * r + c);
  for (let r = 0; r < 3; r++) for (let c = 0; c < 3; c++) {
    // row r's three sums loaded once (a, b, c), its three J from them
    if (c === 0) e(S, `v128.load\t${SUM(1, r)}`, set('a'), S, `v128.load\t${SUM(2, r)}`, set('b'), S, `v128.load\t${SUM(3, r)}`, set('c'));
    const inner = [get('a'), ...ldP(P4.S + c), 'f32x4.mul', get('b'), ...ldP(P4.S + 3 + c), 'f32x4.mul', 'f32x4.add',
      get('c'), ...ldP(P4.S + 6 + c), 'f32x4.mul', 'f32x4.add'];
    if (r === c) e(S, ONE, get('w'), ...inner, 'f32x4.mul', 'f32x4.add', `v128.store\t${J(r, c)}`);
    else e(S, get('w'), ...inner, 'f32x4.mul', `v128.store\t${J(r, c)}`);
  }
  gather(4, 'nx', 'ny', 'nz');
  if (transform) {
    // n1 = cofactor(F_TO) n0 (n0 kept at NOFF for the outside lanes)
    e(S, get('nx'), `v128.store\t${NOFF}`, S, get('ny'), `v128.store\t${NOFF + 16}`, S, get('nz'), `v128.store\t${NOFF + 32}`);
    for (const [a, v] of [[0, 'X'], [1, 'Y'], [2, 'Z']]) e(...linear(P4.COF_TO, a, ['nx', 'ny', 'nz']), set(v));
    e(get('X'), set('nx'), get('Y'), set('ny'), get('Z'), set('nz'));
  }
  // cofactor rows K_r0..K_r2 (kernels.c ffd_finish's order), n2_r = (K_r0 n_x + K_r1 n_y) + K_r2 n_z; det from row 0
  const ldJ = (r, c) => [S, `v128.load\t${J(r, c)}`];
  const K = [
    [[1, 1, 2, 2, 1, 2, 2, 1], [1, 2, 2, 0, 1, 0, 2, 2], [1, 0, 2, 1, 1, 1, 2, 0]],
    [[0, 2, 2, 1, 0, 1, 2, 2], [0, 0, 2, 2, 0, 2, 2, 0], [0, 1, 2, 0, 0, 0, 2, 1]],
    [[0, 1, 1, 2, 0, 2, 1, 1], [0, 2, 1, 0, 0, 0, 1, 2], [0, 0, 1, 1, 0, 1, 1, 0]],
  ];
  const mv = ['mx', 'my', 'mz'];
  for (let r = 0; r < 3; r++) {
    // the two other rows of J loaded once (p1..p3, q1..q3)
    const [ra, rb] = [0, 1, 2].filter((x) => x !== r);
    for (let c = 0; c < 3; c++) e(...ldJ(ra, c), set(`p${c + 1}`));
    for (let c = 0; c < 3; c++) e(...ldJ(rb, c), set(`q${c + 1}`));
    const gJ = (row, c) => get(`${row === ra ? 'p' : 'q'}${c + 1}`);
    K[r].forEach(([a, b, c, d, f, g, h, k], col) => e(gJ(a, b), gJ(c, d), 'f32x4.mul', gJ(f, g), gJ(h, k), 'f32x4.mul', 'f32x4.sub', set(`k${col}`)));
    if (r === 0) {
      e(...ldJ(0, 0), get('k0'), 'f32x4.mul', ...ldJ(0, 1), get('k1'), 'f32x4.mul', 'f32x4.add', ...ldJ(0, 2), get('k2'), 'f32x4.mul', 'f32x4.add', set('det'));
      e(S, get('det'), `v128.store\t${PINS + 48}`);
    }
    e(get('k0'), get('nx'), 'f32x4.mul', get('k1'), get('ny'), 'f32x4.mul', 'f32x4.add', get('k2'), get('nz'), 'f32x4.mul', 'f32x4.add', set(mv[r]));
    // pin the row (its loads would otherwise all come first, spilled)
    e(S, get(mv[r]), `v128.store\t${JOFF + 16 * (9 + r)}`);
  }
  if (transform) {
    // m = cofactor(F_FROM) n2
    for (const [a, v] of [[0, 'X'], [1, 'Y'], [2, 'Z']]) e(...linear(P4.COF_FROM, a, ['mx', 'my', 'mz']), set(v));
    e(get('X'), set('mx'), get('Y'), set('my'), get('Z'), set('mz'));
    e(S, `v128.load\t${NOFF}`, set('nx'), S, `v128.load\t${NOFF + 16}`, set('ny'), S, `v128.load\t${NOFF + 32}`, set('nz'));
  }
  // len = sqrt((x x + y y) + z z); k = sign / len (sign negated where det < 0); ok = inside, 0 < len < inf
  e(get('mx'), get('mx'), 'f32x4.mul', get('my'), get('my'), 'f32x4.mul', 'f32x4.add', get('mz'), get('mz'), 'f32x4.mul', 'f32x4.add', 'f32x4.sqrt', set('len'));
  e(...ldP(P4.SIGN), 'f32x4.neg', ...ldP(P4.SIGN), S, `v128.load\t${PINS + 48}`, 'v128.const\t0, 0, 0, 0', 'f32x4.lt', 'v128.bitselect', get('len'), 'f32x4.div', set('a'));
  e(get('m'), get('len'), 'v128.const\t0, 0, 0, 0', 'f32x4.gt', get('len'), 'v128.const\tinfinity, infinity, infinity, infinity', 'f32x4.lt', 'v128.and', 'v128.and', set('m'));
  for (const [v, n] of [['mx', 'nx'], ['my', 'ny'], ['mz', 'nz']]) e(get(v), get('a'), 'f32x4.mul', get(n), get('m'), 'v128.bitselect', set(v));
  scatter(5, 'mx', 'my', 'mz');
  e(`local.get\t${BITS}`, 'i32.popcnt', 'end_function');
  return out.join('\n') + '\n';
}
