/*
 * elastic-ffd WebAssembly SIMD128 kernels: Bézier FFD (float32, every degree
 * 1..8 per axis, optional normals), linear blend skinning (1..8
 * influences, optional normals), and the deform step's write of kept results
 * to world space (world_f32) and its hierarchy-offset shift and face margin
 * (shift_out, shift_back, face_margin; float64 from float32 values), each
 * with its note below. Built by scripts/build-wasm.mjs
 * (`npm run build:wasm`) with clang-16:
 *   clang-16 --target=wasm32 -msimd128 -O3 -nostdlib -Wl,--no-entry ...
 * The JavaScript side (runtime.ts) owns the memory layout: it copies the
 * per-frame inputs into linear memory, calls a kernel, copies the outputs back
 * (except what a job keeps resident there: the skinning's bind-space inputs,
 * the deform step's FFD inputs and kept results; docs/wasm.md "Memory").
 *
 * Design note (numbers: docs/wasm.md, `npm run bench -- --filter path=`;
 * kernel-only A/B of two binaries: scripts/wasm-ab.mjs).
 * - FFD: four vertices per call of the core, one per SIMD lane (structure of
 *   arrays after a 3x4 transpose of the xyz stream). Each control point's
 *   displacement is splatted from memory and multiply-added into the four
 *   lanes. Bernstein on the outermost axis everywhere and on the middle one
 *   but for the normals path at middle degree <= 2 ("Session 7" below)
 *   (stable in float32 at every degree: Horner on monomials in all three
 *   axes loses ~5e-4 of the box at degree 5, shared/notes/performance.md);
 *   one algorithm serves all 512 degree triples. See "Specialisations" below
 *   for which degrees get constant-degree code, and the power form of their
 *   innermost axis.
 * - What the time goes to, measured (session 3, kernel alone, 100k
 *   vertices, tricubic positions, AMD EPYC): the innermost sum (3 splat
 *   loads and 3 multiply-adds per control point, 192 of each per 4 vertices,
 *   no FMA in SIMD128 without relaxed SIMD) is most of it. What paid:
 *   sums that start from their first product instead of 0 (+10%), bases
 *   from powers for constant degrees (+5%), the innermost axis in power
 *   form by Horner (+13%), each specialisation its own function (inlined
 *   together they slowed each other by up to 30%). What did not (slower,
 *   kept out): 8 vertices an iteration sharing the splats before the
 *   innermost axis was in power form (16 vector registers on x64: spills;
 *   21-26 against 29-35 M/s; with Horner it pays, see ffd8), full unrolling
 *   (clang hoists ~200 addresses out of the vertex loop into locals: 14-20
 *   M/s), displacements stored pre-splatted as 4 floats (no gain: V8 does
 *   not fold the load into the multiply), contracting the largest axis
 *   first for 4,2,2 (fewer multiply-adds, slower: 44 against 49 M/s).
 * - What bounds it in V8 (Node 20.20, read with `node --print-wasm-code
 *   scripts/wasm-ab.mjs src/core/wasm/kernels.wasm -- 3 3 3 pos 20000`):
 *   TurboFan lowers `v128.load32_splat offset=K` as a load from (memory
 *   start + K) + index and hoists that pure (start + K) out of the loop, so
 *   each distinct offset is one more loop-invariant address held in a
 *   register or spilled. The 3,3,3 kernel keeps its i and j loops rolled
 *   (clang's choice; D is the constant power-form buffer there) and V8
 *   unrolls the j loop: a lea, a splat load, a multiply and an add per
 *   control point and coordinate, few spills. Every way of exposing all 192
 *   splats as offsets from one base lost (kernel alone, 3,3,3 positions,
 *   100k, M verts/s against the kept binary in the same run): full unrolling
 *   with an opaque base (an empty asm barrier on the pointer: clean wasm,
 *   V8 hoists the 192 start + K) 14 against 39; the base read through a
 *   volatile each group (V8 then schedules the splats far ahead: 1,800
 *   spill slots touched) 16 against 41; row loads with lane shuffles kept
 *   past LLVM by an asm barrier on the vector 37.5 against 39.5; clang's
 *   -mllvm -disable-lsr 39 against 44; -O2 36 against 39. What paid: eight
 *   vertices per iteration on the specialised positions path (ffd8: two
 *   groups of four share each splat and its address, one coordinate at a
 *   time): tricubic 42-45 -> 47-50 M verts/s, 3,2,2 +6%, 2,2,2 +4%
 *   (docs/wasm.md, Measured). Not for 1,1,1 (+1-3%, its normals maybe
 *   -2% in noise) nor 4,2,2: its positions gained 5-9%
 *   but its normals, compiled into the same function, lost 3% (21.7
 *   against 22.3, three interleaved rounds), and the Character runs 4,2,2
 *   with normals; split into two functions, every path lost 5-10%.
 * - Session 4 (what replaced ffd8): twelve vertices per step (ffdg), the
 *   sums over the control points, and for the plain case (contiguous, no
 *   bone matrices, no blend) the whole step, in hand-scheduled WebAssembly
 *   (ffd-sums.s from scripts/ffd-sums.mjs: loop-free functions, each row's
 *   partial sums stored to pin its arithmetic, pre-splatted operands):
 *   no spill in V8's code; bit-identical. Kernel alone, same runs as the
 *   session-3 binary: tricubic 43 -> 52-54 M verts/s, 4,2,2 (its plain
 *   positions now take the same step; normals unchanged) 40-42 -> 53-61,
 *   3,2,2 54 -> 84, 2,2,2 59 -> 97 (docs/wasm.md, "Hand-scheduled
 *   WebAssembly").
 * - Session 4, normals (ffdgn): the sums of 4,2,2, 3,3,3, 3,2,2, 2,2,2 with normals
 *   (position and the three partial derivatives) in hand-scheduled
 *   WebAssembly too (ffd_sumsn_LMN), one group of four vertices per call
 *   (two or three groups sharing the loads were slower: 16 vector
 *   registers), C around them; bit-identical. Kernel alone at 4,2,2 with
 *   the Character's configuration (listed, blend, normals) +12-31% median
 *   (docs/wasm.md, "Normals, session 4").
 * - Session 5, the normals step: the C around those sums (coordinates,
 *   bases, Jacobian, cofactor, normalisation; session 4's ffdgn) is
 *   hand-scheduled WebAssembly too (ffd_nrmi_LMN listed, ffd_nrm_LMN
 *   contiguous, ffd_nrmit_LMN / ffd_nrmt_LMN with bone matrices): in C, V8
 *   hoisted the addresses of the 27 splatted parameters out of the vertex
 *   loop and spilled their values (~330 stack accesses in the two normals
 *   loops). Bit-identical; kernel alone, listed with blend and normals
 *   (the Character's lattices), 4,2,2 1,500 vertices 24.4 -> 27.7 M
 *   verts/s, with bone matrices 23.6 -> 25.2, the paper workload ~0.96 of
 *   its update (docs/wasm.md, "The normals step, session 5").
 * - Session 7, normals: the middle axis (t) in power form too where its
 *   degree is at most 2 (HORNER_MAX_M; 4,2,2 3,2,2 2,2,2 and the generic
 *   triples with m <= 2, n <= 3): power_mid converts powerD along j once per
 *   call, and ffd4's normals path and ffd_sumsn_LMN sum t by Horner with its
 *   derivative (e_t = e + e_t t before e = c + e t, the first step's product
 *   c_M t shared; likewise a_N u in the innermost axis) instead of two
 *   Bernstein sums and their bases: 4,2,2 603 -> 468 arithmetic operations
 *   per four vertices in the sums, no basis of t. Kernel alone (100k,
 *   `node scripts/wasm-ab.mjs <main's binary> src/core/wasm/kernels.wasm --
 *   4 2 2 rnrm 100000`, AMD EPYC, load ~8): listed with blend and normals
 *   (the Character's configuration) 24.9-26.0 -> 29.9-30.0 M verts/s
 *   (+15-20%), 3,2,2 normals 28.4 -> 34.8, 2,2,2 34.6 -> 39.9; 3,3,3
 *   unchanged (its middle degree 3 keeps Bernstein: the power-form
 *   coefficients grow as sum_q C(m,q) 2^q, 27 at m = 3 on top of the
 *   innermost axis's 27, against 9 at m = 2). Not bit-identical to the
 *   session-6 binary (a float32 summation order): against the JS kernel the
 *   worst error is the session-6 binary's (ffd.test.ts "both sides of the
 *   power form": every l, m 1..3, n 1..4, normals path, positions at full
 *   amplitude 1.2e-7 of the box, fold-free normals 1.8e-7; on folded
 *   lattices the normals' difference moved by up to 2.5x, docs/wasm.md); the
 *   steps and ffd4 still give the same bits (test/core/wasm/ffd.test.ts).
 *   Listed groups whose four (twelve) vertex numbers are consecutive
 *   (run_of: of the Character's lattice lists, selection.indices, in fours
 *   every group of the million's and all but one of the paper's, 395 of its
 *   neck's 396) run through the contiguous step instead of
 *   gathering and scattering by lane, the same bits: +3% (rnrm) on top.
 *   Tried and not kept: the Jacobian and the box coordinates specialised for
 *   axis-aligned boxes (one product per J entry): +5% on identity axes, but
 *   the Character's boxes have permuted axes (s along the bone's y): it
 *   needs a step per permutation or dynamic offsets; not done.
 * - Like the JS kernels, the lattice is evaluated as its displacement from
 *   rest (D = P - R): at rest a point comes back bit-for-bit and the sums
 *   stay small.
 * - Skinning: the skin matrix columns as vectors (M = Σ w S_j is four vector
 *   multiply-adds per influence), normals by the cofactor matrix (c1×c2,
 *   c2×c0, c0×c1) as the JS SkinningJob; single-influence vertices from a
 *   per-run bone table, normals finished four at a time (design note at
 *   "Linear blend skinning" below).
 */
#include <wasm_simd128.h>
#include <stdint.h>

typedef v128_t f4;

#define EXPORT(name) __attribute__((export_name(#name)))
#define INLINE static inline __attribute__((always_inline))

/* ---- FFD parameters (float32, written by runtime.ts; offsets in floats) ---- */
enum {
  F_TO = 0,        /* 12: toVolume columns 0..2 (xyz each) and translation */
  F_FROM = 12,     /* 12: fromVolume, same layout */
  F_ORIGIN = 24,   /* 3 */
  F_AXES = 27,     /* 9: rows (axis a = F_AXES + 3a) */
  F_INVSIZE = 36,  /* 3: 1 / size */
  F_S = 39,        /* 9: S[a][c] = axes[a][c] / size[a] */
  F_COF_TO = 48,   /* 9: cofactor of toVolume's 3x3, column-major */
  F_COF_FROM = 57, /* 9 */
  F_SIGN = 66,     /* sign(det to * det from) */
  F_LO = 67, F_HI = 68,
  F_LENGTH = 72
};

enum { FLAG_TRANSFORM = 1, FLAG_BLEND = 2 };

#define MAXD 8

INLINE f4 splat(float x) { return wasm_f32x4_splat(x); }
INLINE f4 lds(const float *p) { return wasm_v128_load32_splat(p); }
INLINE f4 add(f4 a, f4 b) { return wasm_f32x4_add(a, b); }
INLINE f4 sub(f4 a, f4 b) { return wasm_f32x4_sub(a, b); }
INLINE f4 mul(f4 a, f4 b) { return wasm_f32x4_mul(a, b); }
INLINE f4 madd(f4 acc, f4 a, f4 b) { return wasm_f32x4_add(acc, wasm_f32x4_mul(a, b)); }

/* xyz of 4 consecutive vertices (12 floats) -> x, y, z vectors, and back, by
 * shuffles of the form (two lanes of u, then two of v): one x64 shufps each in
 * V8 (session 6; the former transposes' shuffles were mostly a pshufd and a
 * pblendw each: world_f32 2.9 -> 2.2 ns a vertex, the C FFD paths: docs/wasm.md
 * "One-shuffle transposes"). Shuffles move bits: the outputs are the same. */
INLINE void load3x4(const float *p, f4 *x, f4 *y, f4 *z) {
  f4 a = wasm_v128_load(p), b = wasm_v128_load(p + 4), c = wasm_v128_load(p + 8);
  /* a = x0 y0 z0 x1, b = y1 z1 x2 y2, c = z2 x3 y3 z3 */
  f4 t = wasm_i32x4_shuffle(b, c, 2, 2, 5, 5);            /* x2 x2 x3 x3 */
  *x = wasm_i32x4_shuffle(a, t, 0, 3, 4, 6);
  f4 u = wasm_i32x4_shuffle(a, b, 1, 1, 4, 4);            /* y0 y0 y1 y1 */
  f4 v = wasm_i32x4_shuffle(b, c, 3, 3, 6, 6);            /* y2 y2 y3 y3 */
  *y = wasm_i32x4_shuffle(u, v, 0, 2, 4, 6);
  f4 w = wasm_i32x4_shuffle(a, b, 2, 2, 5, 5);            /* z0 z0 z1 z1 */
  *z = wasm_i32x4_shuffle(w, c, 0, 2, 4, 7);
}
INLINE void store3x4(float *p, f4 x, f4 y, f4 z) {
  f4 p0 = wasm_i32x4_shuffle(x, y, 0, 0, 4, 4), q0 = wasm_i32x4_shuffle(z, x, 0, 0, 5, 5); /* x0 x0 y0 y0, z0 z0 x1 x1 */
  wasm_v128_store(p, wasm_i32x4_shuffle(p0, q0, 0, 2, 4, 6));
  f4 p1 = wasm_i32x4_shuffle(y, z, 1, 1, 5, 5), q1 = wasm_i32x4_shuffle(x, y, 2, 2, 6, 6); /* y1 y1 z1 z1, x2 x2 y2 y2 */
  wasm_v128_store(p + 4, wasm_i32x4_shuffle(p1, q1, 0, 2, 4, 6));
  f4 p2 = wasm_i32x4_shuffle(z, x, 2, 2, 7, 7), q2 = wasm_i32x4_shuffle(y, z, 3, 3, 7, 7); /* z2 z2 x3 x3, y3 y3 z3 z3 */
  wasm_v128_store(p + 8, wasm_i32x4_shuffle(p2, q2, 0, 2, 4, 6));
}

/* The same for 4 vertices listed by ix (float offsets of their x; gather / scatter by lane). */
INLINE void load3x4i(const float *p, const uint32_t *ix, f4 *x, f4 *y, f4 *z) {
  const float *a = p + ix[0], *b = p + ix[1], *c = p + ix[2], *d = p + ix[3];
  *x = wasm_f32x4_make(a[0], b[0], c[0], d[0]);
  *y = wasm_f32x4_make(a[1], b[1], c[1], d[1]);
  *z = wasm_f32x4_make(a[2], b[2], c[2], d[2]);
}
INLINE void store3x4i(float *p, const uint32_t *ix, f4 x, f4 y, f4 z) {
  float *a = p + ix[0], *b = p + ix[1], *c = p + ix[2], *d = p + ix[3];
  a[0] = wasm_f32x4_extract_lane(x, 0); a[1] = wasm_f32x4_extract_lane(y, 0); a[2] = wasm_f32x4_extract_lane(z, 0);
  b[0] = wasm_f32x4_extract_lane(x, 1); b[1] = wasm_f32x4_extract_lane(y, 1); b[2] = wasm_f32x4_extract_lane(z, 1);
  c[0] = wasm_f32x4_extract_lane(x, 2); c[1] = wasm_f32x4_extract_lane(y, 2); c[2] = wasm_f32x4_extract_lane(z, 2);
  d[0] = wasm_f32x4_extract_lane(x, 3); d[1] = wasm_f32x4_extract_lane(y, 3); d[2] = wasm_f32x4_extract_lane(z, 3);
}
/* The former transposes (V8: mostly a pshufd and a pblendw per shuffle), kept
 * for ffdg only: there the one-shuffle forms in its contiguous instance slowed
 * the listed instance compiled into the same function (kernel alone, listed
 * positions with blend, 100k: 3,3,3 47.8 against 45.3 M verts/s, 3,2,2 61.4
 * against 58.7; with these there 47.7 and 61.5: scripts/wasm-ab.mjs, session 6). */
INLINE void load3x4b(const float *p, f4 *x, f4 *y, f4 *z) {
  f4 a = wasm_v128_load(p), b = wasm_v128_load(p + 4), c = wasm_v128_load(p + 8);
  f4 xab = wasm_i32x4_shuffle(a, b, 0, 3, 6, 7);
  f4 yab = wasm_i32x4_shuffle(a, b, 1, 4, 7, 7);
  f4 zab = wasm_i32x4_shuffle(a, b, 2, 5, 5, 5);
  *x = wasm_i32x4_shuffle(xab, c, 0, 1, 2, 5);
  *y = wasm_i32x4_shuffle(yab, c, 0, 1, 2, 6);
  *z = wasm_i32x4_shuffle(zab, c, 0, 1, 4, 7);
}
INLINE void store3x4b(float *p, f4 x, f4 y, f4 z) {
  f4 xy = wasm_i32x4_shuffle(x, y, 0, 4, 1, 5);
  f4 a = wasm_i32x4_shuffle(xy, z, 0, 1, 4, 2);
  f4 yz = wasm_i32x4_shuffle(y, z, 1, 5, 2, 6);
  f4 b = wasm_i32x4_shuffle(yz, x, 0, 1, 6, 2);
  f4 t = wasm_i32x4_shuffle(x, y, 3, 7, 3, 7);
  f4 c = wasm_i32x4_shuffle(z, t, 2, 4, 5, 3);
  wasm_v128_store(p, a); wasm_v128_store(p + 4, b); wasm_v128_store(p + 8, c);
}
INLINE void ld3b(const float *p, const uint32_t *ix, f4 *x, f4 *y, f4 *z) { if (ix) load3x4i(p, ix, x, y, z); else load3x4b(p, x, y, z); }
INLINE void st3b(float *p, const uint32_t *ix, f4 x, f4 y, f4 z) { if (ix) store3x4i(p, ix, x, y, z); else store3x4b(p, x, y, z); }
INLINE void ld3(const float *p, const uint32_t *ix, f4 *x, f4 *y, f4 *z) { if (ix) load3x4i(p, ix, x, y, z); else load3x4(p, x, y, z); }
INLINE void st3(float *p, const uint32_t *ix, f4 x, f4 y, f4 z) { if (ix) store3x4i(p, ix, x, y, z); else store3x4(p, x, y, z); }

/* Bernstein basis of degree d at x (4 lanes): B[0..d]; triangular recurrence. */
INLINE void basis(f4 *B, int d, f4 x) {
  f4 x1 = sub(splat(1.0f), x);
  B[0] = splat(1.0f);
  for (int k = 1; k <= d; k++) {
    f4 prev = wasm_f32x4_const_splat(0.0f);
    for (int i = 0; i < k; i++) {
      f4 b = B[i];
      B[i] = madd(mul(x1, b), x, prev);
      prev = b;
    }
    B[k] = mul(x, prev);
  }
}

/* Basis and derivative: dB_i = d (B^{d-1}_{i-1} - B^{d-1}_i). */
INLINE void basisd(f4 *B, f4 *dB, int d, f4 x) {
  f4 x1 = sub(splat(1.0f), x);
  B[0] = splat(1.0f);
  for (int k = 1; k < d; k++) {
    f4 prev = wasm_f32x4_const_splat(0.0f);
    for (int i = 0; i < k; i++) {
      f4 b = B[i];
      B[i] = madd(mul(x1, b), x, prev);
      prev = b;
    }
    B[k] = mul(x, prev);
  }
  f4 dd = splat((float)d);
  dB[0] = mul(dd, sub(wasm_f32x4_const_splat(0.0f), B[0]));
  for (int i = 1; i < d; i++) dB[i] = mul(dd, sub(B[i - 1], B[i]));
  dB[d] = mul(dd, B[d - 1]);
  /* elevate B to degree d */
  f4 prev = wasm_f32x4_const_splat(0.0f);
  for (int i = 0; i < d; i++) {
    f4 b = B[i];
    B[i] = madd(mul(x1, b), x, prev);
    prev = b;
  }
  B[d] = mul(x, prev);
}

/* C(n, k); constant-folded where n and k are constants. */
INLINE int binom(int n, int k) {
  int c = 1;
  for (int i = 0; i < k; i++) c = c * (n - i) / (i + 1);
  return c;
}

/* x^i (1-x)^(d-i) from the powers xp, yp (index 0 is 1: no multiply). */
INLINE f4 bterm(const int d, const int i, const f4 *xp, const f4 *yp) {
  if (d == 0) return splat(1.0f);
  if (i == 0) return yp[d];
  if (i == d) return xp[d];
  return mul(xp[i], yp[d - i]);
}
INLINE f4 scale(const int c, f4 v) { return c == 1 ? v : mul(v, splat((float)c)); }

/*
 * Constant-degree bases from powers: B_i = C(d,i) x^i (1-x)^(d-i), and
 * dB_i = d (B^{d-1}_{i-1} - B^{d-1}_i). About 4d operations against the
 * triangular recurrence's 1.5 d^2 (d = 3: 9 against 21); as accurate in
 * float32 (products of positive factors). Only where d is a compile-time
 * constant (the binomials fold).
 */
INLINE void powers(const int d, f4 x, f4 *xp, f4 *yp) {
  f4 x1 = sub(splat(1.0f), x);
  xp[1] = x; yp[1] = x1;
  for (int i = 2; i <= d; i++) { xp[i] = mul(xp[i - 1], x); yp[i] = mul(yp[i - 1], x1); }
}
INLINE void basisp(f4 *B, const int d, f4 x) {
  f4 xp[MAXD + 1], yp[MAXD + 1];
  powers(d, x, xp, yp);
  for (int i = 0; i <= d; i++) B[i] = scale(binom(d, i), bterm(d, i, xp, yp));
}
INLINE void basispd(f4 *B, f4 *dB, const int d, f4 x) {
  f4 xp[MAXD + 1], yp[MAXD + 1];
  powers(d, x, xp, yp);
  for (int i = 0; i <= d; i++) B[i] = scale(binom(d, i), bterm(d, i, xp, yp));
  f4 E[MAXD + 1]; /* E_j = d C(d-1, j) x^j (1-x)^(d-1-j) */
  for (int j = 0; j < d; j++) E[j] = scale(d * binom(d - 1, j), bterm(d - 1, j, xp, yp));
  dB[0] = wasm_f32x4_neg(E[0]);
  for (int i = 1; i < d; i++) dB[i] = sub(E[i - 1], E[i]);
  dB[d] = E[d - 1];
}

INLINE f4 inside_mask(f4 s, f4 t, f4 u, f4 lo, f4 hi) {
  f4 m = wasm_v128_and(wasm_f32x4_ge(s, lo), wasm_f32x4_le(s, hi));
  m = wasm_v128_and(m, wasm_v128_and(wasm_f32x4_ge(t, lo), wasm_f32x4_le(t, hi)));
  return wasm_v128_and(m, wasm_v128_and(wasm_f32x4_ge(u, lo), wasm_f32x4_le(u, hi)));
}

/*
 * Four vertices in: loads p (from p, or at ix; bt: by ld3b), applies the F_TO bone matrix
 * when `transform`, and writes the point used (q), the volume coordinates
 * (s, t, u) and the inside mask; returns the mask's 4-bit number. The one
 * prologue of ffd4 and ffdg (inlined: the same instructions in each).
 */
INLINE int ffd_coords(const int bt, const int transform, const float *P, const float *p, const uint32_t *ix,
                      f4 *x, f4 *y, f4 *z, f4 *qx, f4 *qy, f4 *qz, f4 *s, f4 *t, f4 *u, f4 *in) {
  if (bt) ld3b(p, ix, x, y, z); else ld3(p, ix, x, y, z);
  *qx = *x; *qy = *y; *qz = *z;
  if (transform) {
    *qx = madd(madd(madd(lds(P + F_TO + 9), lds(P + F_TO + 0), *x), lds(P + F_TO + 3), *y), lds(P + F_TO + 6), *z);
    *qy = madd(madd(madd(lds(P + F_TO + 10), lds(P + F_TO + 1), *x), lds(P + F_TO + 4), *y), lds(P + F_TO + 7), *z);
    *qz = madd(madd(madd(lds(P + F_TO + 11), lds(P + F_TO + 2), *x), lds(P + F_TO + 5), *y), lds(P + F_TO + 8), *z);
  }
  f4 rx = sub(*qx, lds(P + F_ORIGIN)), ry = sub(*qy, lds(P + F_ORIGIN + 1)), rz = sub(*qz, lds(P + F_ORIGIN + 2));
  *s = mul(madd(madd(mul(rx, lds(P + F_AXES + 0)), ry, lds(P + F_AXES + 1)), rz, lds(P + F_AXES + 2)), lds(P + F_INVSIZE + 0));
  *t = mul(madd(madd(mul(rx, lds(P + F_AXES + 3)), ry, lds(P + F_AXES + 4)), rz, lds(P + F_AXES + 5)), lds(P + F_INVSIZE + 1));
  *u = mul(madd(madd(mul(rx, lds(P + F_AXES + 6)), ry, lds(P + F_AXES + 7)), rz, lds(P + F_AXES + 8)), lds(P + F_INVSIZE + 2));
  *in = inside_mask(*s, *t, *u, lds(P + F_LO), lds(P + F_HI));
  return wasm_i32x4_bitmask(*in);
}

/*
 * The end of one group of four vertices: the position (q + w d, bone
 * matrices, kept only inside) and with normals the blended Jacobian's
 * cofactor applied to the normal, normalised (ffd4).
 */
INLINE void ffd_finish(const int normals, const int transform, const float *P, f4 x, f4 y, f4 z, f4 qx, f4 qy, f4 qz, f4 in, f4 w,
                       f4 dx, f4 dy, f4 dz, f4 sx, f4 sy, f4 sz, f4 tx, f4 ty, f4 tz, f4 ux, f4 uy, f4 uz,
                       const float *nin, float *nout, float *pout, const uint32_t *ix) {
  f4 zero = wasm_f32x4_const_splat(0.0f);
  f4 X = madd(qx, w, dx), Y = madd(qy, w, dy), Z = madd(qz, w, dz);
  if (transform) {
    f4 ox = madd(madd(madd(lds(P + F_FROM + 9), lds(P + F_FROM + 0), X), lds(P + F_FROM + 3), Y), lds(P + F_FROM + 6), Z);
    f4 oy = madd(madd(madd(lds(P + F_FROM + 10), lds(P + F_FROM + 1), X), lds(P + F_FROM + 4), Y), lds(P + F_FROM + 7), Z);
    f4 oz = madd(madd(madd(lds(P + F_FROM + 11), lds(P + F_FROM + 2), X), lds(P + F_FROM + 5), Y), lds(P + F_FROM + 8), Z);
    X = ox; Y = oy; Z = oz;
  }
  X = wasm_v128_bitselect(X, x, in);
  Y = wasm_v128_bitselect(Y, y, in);
  Z = wasm_v128_bitselect(Z, z, in);
  st3(pout, ix, X, Y, Z);
  if (normals) {
    f4 one = splat(1.0f);
    f4 S0 = lds(P + F_S + 0), S1 = lds(P + F_S + 1), S2 = lds(P + F_S + 2);
    f4 S3 = lds(P + F_S + 3), S4 = lds(P + F_S + 4), S5 = lds(P + F_S + 5);
    f4 S6 = lds(P + F_S + 6), S7 = lds(P + F_S + 7), S8 = lds(P + F_S + 8);
    /* Jw = I + w [dD/ds dD/dt dD/du] S (volume space) */
    f4 J00 = madd(one, w, madd(madd(mul(sx, S0), tx, S3), ux, S6));
    f4 J01 = mul(w, madd(madd(mul(sx, S1), tx, S4), ux, S7));
    f4 J02 = mul(w, madd(madd(mul(sx, S2), tx, S5), ux, S8));
    f4 J10 = mul(w, madd(madd(mul(sy, S0), ty, S3), uy, S6));
    f4 J11 = madd(one, w, madd(madd(mul(sy, S1), ty, S4), uy, S7));
    f4 J12 = mul(w, madd(madd(mul(sy, S2), ty, S5), uy, S8));
    f4 J20 = mul(w, madd(madd(mul(sz, S0), tz, S3), uz, S6));
    f4 J21 = mul(w, madd(madd(mul(sz, S1), tz, S4), uz, S7));
    f4 J22 = madd(one, w, madd(madd(mul(sz, S2), tz, S5), uz, S8));
    f4 K00 = sub(mul(J11, J22), mul(J12, J21)), K01 = sub(mul(J12, J20), mul(J10, J22)), K02 = sub(mul(J10, J21), mul(J11, J20));
    f4 K10 = sub(mul(J02, J21), mul(J01, J22)), K11 = sub(mul(J00, J22), mul(J02, J20)), K12 = sub(mul(J01, J20), mul(J00, J21));
    f4 K20 = sub(mul(J01, J12), mul(J02, J11)), K21 = sub(mul(J02, J10), mul(J00, J12)), K22 = sub(mul(J00, J11), mul(J01, J10));
    f4 det = madd(madd(mul(J00, K00), J01, K01), J02, K02);
    f4 nx0, ny0, nz0;
    ld3(nin, ix, &nx0, &ny0, &nz0);
    f4 n1x = nx0, n1y = ny0, n1z = nz0;
    if (transform) {
      const float *A = P + F_COF_TO;
      n1x = madd(madd(mul(lds(A + 0), nx0), lds(A + 3), ny0), lds(A + 6), nz0);
      n1y = madd(madd(mul(lds(A + 1), nx0), lds(A + 4), ny0), lds(A + 7), nz0);
      n1z = madd(madd(mul(lds(A + 2), nx0), lds(A + 5), ny0), lds(A + 8), nz0);
    }
    f4 n2x = madd(madd(mul(K00, n1x), K01, n1y), K02, n1z);
    f4 n2y = madd(madd(mul(K10, n1x), K11, n1y), K12, n1z);
    f4 n2z = madd(madd(mul(K20, n1x), K21, n1y), K22, n1z);
    if (transform) {
      const float *B = P + F_COF_FROM;
      f4 mx = madd(madd(mul(lds(B + 0), n2x), lds(B + 3), n2y), lds(B + 6), n2z);
      f4 my = madd(madd(mul(lds(B + 1), n2x), lds(B + 4), n2y), lds(B + 7), n2z);
      f4 mz = madd(madd(mul(lds(B + 2), n2x), lds(B + 5), n2y), lds(B + 8), n2z);
      n2x = mx; n2y = my; n2z = mz;
    }
    f4 len = wasm_f32x4_sqrt(madd(madd(mul(n2x, n2x), n2y, n2y), n2z, n2z));
    f4 sgn = lds(P + F_SIGN);
    f4 sg = wasm_v128_bitselect(wasm_f32x4_neg(sgn), sgn, wasm_f32x4_lt(det, zero));
    f4 k = wasm_f32x4_div(sg, len);
    f4 ok = wasm_v128_and(in, wasm_v128_and(wasm_f32x4_gt(len, zero), wasm_f32x4_lt(len, splat(__builtin_inff()))));
    f4 ox = wasm_v128_bitselect(mul(n2x, k), nx0, ok);
    f4 oy = wasm_v128_bitselect(mul(n2y, k), ny0, ok);
    f4 oz = wasm_v128_bitselect(mul(n2z, k), nz0, ok);
    st3(nout, ix, ox, oy, oz);
  }
}

#define HORNER_MAX_N 3
#define HORNER_MAX_M 2

/*
 * Four vertices: p (12 floats in, 12 out), optional n (12 in, 12 out), w (4 blend weights or null).
 * Returns the inside mask as a 4-bit number.
 */
INLINE int ffd4(const int L, const int M, const int N, const int normals, const int SPEC, const int H, int flags,
                const float *P, const float *D,
                const float *pin, float *pout, const float *nin, float *nout, const float *wq, const uint32_t *ix) {
  f4 x, y, z, qx, qy, qz, s, t, u, in;
  const int transform = flags & FLAG_TRANSFORM;
  int bits = ffd_coords(0, transform, P, pin, ix, &x, &y, &z, &qx, &qy, &qz, &s, &t, &u, &in);
  if (bits == 0) {
    if (pout != pin) st3(pout, ix, x, y, z);
    if (normals && nout != nin) {
      f4 a, b, c;
      ld3(nin, ix, &a, &b, &c);
      st3(nout, ix, a, b, c);
    }
    return 0;
  }
  /* outside lanes evaluate at 0 (finite; their result is discarded) */
  f4 zero = wasm_f32x4_const_splat(0.0f);
  s = wasm_v128_bitselect(s, zero, in);
  t = wasm_v128_bitselect(t, zero, in);
  u = wasm_v128_bitselect(u, zero, in);
  f4 bs[MAXD + 1], bt[MAXD + 1], bu[MAXD + 1];
  f4 ds[MAXD + 1], dt[MAXD + 1], du[MAXD + 1];
  f4 dx, dy, dz, sx, sy, sz, tx, ty, tz, ux, uy, uz;
  /*
   * Sums start from their first product (an add of 0 is not free in IEEE
   * arithmetic: the compiler keeps it). With H the innermost axis is in power
   * form (ffd_f32 converted D along k): Horner in u, no basis for u.
   */
  if (!normals) {
    if (SPEC) { basisp(bs, L, s); basisp(bt, M, t); if (!H) basisp(bu, N, u); }
    else { basis(bs, L, s); basis(bt, M, t); basis(bu, N, u); }
    const float *p = D;
    for (int i = 0; i <= L; i++) {
      f4 ex, ey, ez;
      for (int j = 0; j <= M; j++) {
        f4 cx, cy, cz;
        if (H) {
          const float *h = p + 3 * N;
          cx = lds(h); cy = lds(h + 1); cz = lds(h + 2);
          for (int k = N - 1; k >= 0; k--) {
            h -= 3;
            cx = madd(lds(h), cx, u); cy = madd(lds(h + 1), cy, u); cz = madd(lds(h + 2), cz, u);
          }
        } else {
          f4 b = bu[0];
          cx = mul(b, lds(p)); cy = mul(b, lds(p + 1)); cz = mul(b, lds(p + 2));
          for (int k = 1; k <= N; k++) {
            b = bu[k];
            cx = madd(cx, b, lds(p + 3 * k)); cy = madd(cy, b, lds(p + 3 * k + 1)); cz = madd(cz, b, lds(p + 3 * k + 2));
          }
        }
        p += 3 * (N + 1);
        f4 b = bt[j];
        if (j == 0) { ex = mul(b, cx); ey = mul(b, cy); ez = mul(b, cz); }
        else { ex = madd(ex, b, cx); ey = madd(ey, b, cy); ez = madd(ez, b, cz); }
      }
      f4 b = bs[i];
      if (i == 0) { dx = mul(b, ex); dy = mul(b, ey); dz = mul(b, ez); }
      else { dx = madd(dx, b, ex); dy = madd(dy, b, ey); dz = madd(dz, b, ez); }
    }
  } else {
    if (SPEC) { basispd(bs, ds, L, s); if (!(H && M <= HORNER_MAX_M)) basispd(bt, dt, M, t); if (!H) basispd(bu, du, N, u); }
    else { basisd(bs, ds, L, s); if (!(H && M <= HORNER_MAX_M)) basisd(bt, dt, M, t); if (!H) basisd(bu, du, N, u); }
    /* HT: the middle axis in power form too (D from power_mid): Horner in t with its derivative, rows j = M..0 */
    const int HT = H && M <= HORNER_MAX_M;
    for (int i = 0; i <= L; i++) {
      f4 ex, ey, ez, etx, ety, etz, eux, euy, euz;
      for (int jj = 0; jj <= M; jj++) {
        const int j = HT ? M - jj : jj;
        const float *p = D + (i * (M + 1) + j) * 3 * (N + 1);
        f4 cx, cy, cz, cux, cuy, cuz;
        if (H) {
          /* Horner with the derivative: c' = c' u + c (before c = c u + a_k) */
          const float *h = p + 3 * N;
          cx = lds(h); cy = lds(h + 1); cz = lds(h + 2);
          cux = cx; cuy = cy; cuz = cz;
          for (int k = N - 1; k >= 0; k--) {
            h -= 3;
            if (k != N - 1) { cux = madd(cx, cux, u); cuy = madd(cy, cuy, u); cuz = madd(cz, cuz, u); }
            cx = madd(lds(h), cx, u); cy = madd(lds(h + 1), cy, u); cz = madd(lds(h + 2), cz, u);
          }
        } else {
          f4 b = bu[0], d = du[0];
          f4 px = lds(p), py = lds(p + 1), pz = lds(p + 2);
          cx = mul(b, px); cy = mul(b, py); cz = mul(b, pz);
          cux = mul(d, px); cuy = mul(d, py); cuz = mul(d, pz);
          for (int k = 1; k <= N; k++) {
            b = bu[k]; d = du[k];
            px = lds(p + 3 * k); py = lds(p + 3 * k + 1); pz = lds(p + 3 * k + 2);
            cx = madd(cx, b, px); cy = madd(cy, b, py); cz = madd(cz, b, pz);
            cux = madd(cux, d, px); cuy = madd(cuy, d, py); cuz = madd(cuz, d, pz);
          }
        }
        if (HT) {
          /* e = c_M, e_t = c_M, e_u = c_u,M; then e_t = e + e_t t (j < M-1), e = c_j + e t, e_u = c_u,j + e_u t */
          if (j == M) { ex = cx; ey = cy; ez = cz; etx = cx; ety = cy; etz = cz; eux = cux; euy = cuy; euz = cuz; }
          else {
            if (j < M - 1) { etx = madd(ex, etx, t); ety = madd(ey, ety, t); etz = madd(ez, etz, t); }
            ex = madd(cx, ex, t); ey = madd(cy, ey, t); ez = madd(cz, ez, t);
            eux = madd(cux, eux, t); euy = madd(cuy, euy, t); euz = madd(cuz, euz, t);
          }
          continue;
        }
        f4 b = bt[j], d = dt[j];
        if (j == 0) {
          ex = mul(b, cx); ey = mul(b, cy); ez = mul(b, cz);
          etx = mul(d, cx); ety = mul(d, cy); etz = mul(d, cz);
          eux = mul(b, cux); euy = mul(b, cuy); euz = mul(b, cuz);
        } else {
          ex = madd(ex, b, cx); ey = madd(ey, b, cy); ez = madd(ez, b, cz);
          etx = madd(etx, d, cx); ety = madd(ety, d, cy); etz = madd(etz, d, cz);
          eux = madd(eux, b, cux); euy = madd(euy, b, cuy); euz = madd(euz, b, cuz);
        }
      }
      f4 b = bs[i], d = ds[i];
      if (i == 0) {
        dx = mul(b, ex); dy = mul(b, ey); dz = mul(b, ez);
        sx = mul(d, ex); sy = mul(d, ey); sz = mul(d, ez);
        tx = mul(b, etx); ty = mul(b, ety); tz = mul(b, etz);
        ux = mul(b, eux); uy = mul(b, euy); uz = mul(b, euz);
      } else {
        dx = madd(dx, b, ex); dy = madd(dy, b, ey); dz = madd(dz, b, ez);
        sx = madd(sx, d, ex); sy = madd(sy, d, ey); sz = madd(sz, d, ez);
        tx = madd(tx, b, etx); ty = madd(ty, b, ety); tz = madd(tz, b, etz);
        ux = madd(ux, b, eux); uy = madd(uy, b, euy); uz = madd(uz, b, euz);
      }
    }
  }
  f4 w = (flags & FLAG_BLEND) ? wasm_v128_load(wq) : splat(1.0f);
  ffd_finish(normals, transform, P, x, y, z, qx, qy, qz, in, w, dx, dy, dz, sx, sy, sz, tx, ty, tz, ux, uy, uz, nin, nout, pout, ix);
  return bits;
}

/*
 * FFD_GROUPS groups of four vertices (12 vertices) sharing each control
 * point's load: positions only, constant degrees with the innermost axis in
 * power form (3,3,3, 3,2,2, 2,2,2: G2 in FFD_SPECIAL; ffd_batch runs full
 * groups here and the rest through ffd4). The vertices' coordinates, the
 * inside test and the bases are C; the sums over the control points are
 * hand-scheduled WebAssembly (ffd_sums_LMN in ffd-sums.s, generated by
 * scripts/ffd-sums.mjs; its header says why not C), which reads the bases
 * from B and the pre-splatted power-form displacements from powerD4 and
 * writes the displacement of each group to O. The same arithmetic in the
 * same order per lane as ffd4: bit-identical results (scripts/wasm-ab.mjs
 * prints max |dp| 0 against the 4-vertex binary). History: two groups
 * sharing the splats in C (session 3, "ffd8") took tricubic 42-45 -> 47-50 M
 * verts/s; the sums in WebAssembly at two groups no faster than that, at
 * three groups +10% (3,3,3), +18% (3,2,2), +25% (2,2,2); four or five groups
 * slower (docs/wasm.md, Measured). Returns the inside count.
 */
#define FFD_GROUPS 3
void ffd_sums_333(const f4 *D4, const f4 *B, f4 *O);
void ffd_sums_322(const f4 *D4, const f4 *B, f4 *O);
void ffd_sums_222(const f4 *D4, const f4 *B, f4 *O);
/* the power-form displacements (powerD, below) with each float splatted to 4 lanes (3,3,3 at most) */
static f4 powerD4[4 * 4 * 4 * 3]; /* 3,3,3 and 4,2,2 (135) at most */
/*
 * The plain case (contiguous, no bone matrices, no blend weights) of ffdg as
 * a whole in hand-scheduled WebAssembly (ffd-sums.s): ffd_pos_LMN(P4, powerD4,
 * pin, pout, scratch), P4 the parameters it reads, pre-splatted (origin 3,
 * axes 9, 1/size 3, lo, hi), scratch (B, O, pins) as ffd-sums.mjs lays it out.
 */
int ffd_pos_422(const f4 *P4, const f4 *D4, const float *pin, float *pout, f4 *S);
int ffd_pos_333(const f4 *P4, const f4 *D4, const float *pin, float *pout, f4 *S);
int ffd_pos_322(const f4 *P4, const f4 *D4, const float *pin, float *pout, f4 *S);
int ffd_pos_222(const f4 *P4, const f4 *D4, const float *pin, float *pout, f4 *S);
enum { P4_LENGTH = 69, POS_SCRATCH = FFD_GROUPS * (3 + 3 + 3) + 8 * FFD_GROUPS + 3 };
static f4 paramP4[P4_LENGTH];
static f4 posScratch[POS_SCRATCH];

INLINE int ffdg(const int L, const int M, const int N, int flags, const float *P,
                const float *pin, float *pout, const float *wq, const uint32_t *ix) {
  enum { G = FFD_GROUPS };
  f4 x[G], y[G], z[G], qx[G], qy[G], qz[G], s[G], t[G], u[G], in[G];
  int bits[G];
  const int transform = flags & FLAG_TRANSFORM;
  int any = 0;
#pragma clang loop unroll(full)
  for (int g = 0; g < G; g++) {
    bits[g] = ffd_coords(1, transform, P, ix ? pin : pin + 12 * g, ix ? ix + 4 * g : 0,
                         &x[g], &y[g], &z[g], &qx[g], &qy[g], &qz[g], &s[g], &t[g], &u[g], &in[g]);
    any |= bits[g];
  }
  if (any == 0) {
    if (pout != pin) for (int g = 0; g < G; g++) st3b(ix ? pout : pout + 12 * g, ix ? ix + 4 * g : 0, x[g], y[g], z[g]);
    return 0;
  }
  /* B = u[G], bs[G][L+1], bt[G][M+1]; O = dx[G], dy[G], dz[G] and G scratch vectors (see ffd-sums.mjs) */
  f4 B[G * (3 + L + M)], O[4 * G];
#pragma clang loop unroll(full)
  for (int g = 0; g < G; g++) {
    /* outside lanes evaluate at 0 (finite; their result is discarded): bitselect(s, 0, in) is s & in */
    s[g] = wasm_v128_and(s[g], in[g]);
    t[g] = wasm_v128_and(t[g], in[g]);
    B[g] = wasm_v128_and(u[g], in[g]);
    basisp(B + G + g * (L + 1), L, s[g]);
    basisp(B + G + G * (L + 1) + g * (M + 1), M, t[g]);
  }
  if (L == 3 && M == 3 && N == 3) ffd_sums_333(powerD4, B, O);
  else if (L == 3 && M == 2 && N == 2) ffd_sums_322(powerD4, B, O);
  else ffd_sums_222(powerD4, B, O);
  int count = 0;
#pragma clang loop unroll(full)
  for (int g = 0; g < G; g++) {
    f4 w = (flags & FLAG_BLEND) ? wasm_v128_load(wq + 4 * g) : splat(1.0f);
    f4 X = madd(qx[g], w, O[g]), Y = madd(qy[g], w, O[G + g]), Z = madd(qz[g], w, O[2 * G + g]);
    if (transform) {
      f4 ox = madd(madd(madd(lds(P + F_FROM + 9), lds(P + F_FROM + 0), X), lds(P + F_FROM + 3), Y), lds(P + F_FROM + 6), Z);
      f4 oy = madd(madd(madd(lds(P + F_FROM + 10), lds(P + F_FROM + 1), X), lds(P + F_FROM + 4), Y), lds(P + F_FROM + 7), Z);
      f4 oz = madd(madd(madd(lds(P + F_FROM + 11), lds(P + F_FROM + 2), X), lds(P + F_FROM + 5), Y), lds(P + F_FROM + 8), Z);
      X = ox; Y = oy; Z = oz;
    }
    X = wasm_v128_bitselect(X, x[g], in[g]);
    Y = wasm_v128_bitselect(Y, y[g], in[g]);
    Z = wasm_v128_bitselect(Z, z[g], in[g]);
    st3b(ix ? pout : pout + 12 * g, ix ? ix + 4 * g : 0, X, Y, Z);
    count += __builtin_popcount((unsigned)bits[g]);
  }
  return count;
}

/*
 * The sums of the normals path of 4,2,2, 3,3,3, 3,2,2 and 2,2,2 (position and
 * the three partial derivatives) in hand-scheduled WebAssembly (ffd_sumsn_LMN
 * in ffd-sums.s; the same arithmetic in the same order per lane as ffd4's
 * Horner path), called only by the normals steps below (in ffd-sums.s too:
 * nothing here calls them, so nothing here declares them; likewise
 * ffd_sums_422, which only ffd_pos_422 calls).
 */

/*
 * The whole normals step of four vertices in hand-scheduled WebAssembly
 * (ffd-sums.s, ffd-sums.mjs normalsStepFunction; session 5): coordinates,
 * inside test, bases and derivatives, the sums (ffd_sumsn_LMN), position,
 * Jacobian, cofactor, normalisation. ffd_nrmi_LMN(paramP4, powerD4, pin,
 * pout, nin, nout, W, IX, base, S) for vertices IX[0..3] - base, ffd_nrm_LMN
 * (..., W, S) for four consecutive ones; W the four blend weights (ones4
 * without blend); ffd_nrmit_LMN and ffd_nrmt_LMN the same with the bone
 * matrices (F_TO, F_FROM and their cofactors). The same operations per lane
 * as ffd4 (ffd_coords, basispd, ffd_finish): bit-identical
 * (test/core/wasm/ffd.test.ts checks it against ffd4 vertex by vertex). The
 * C version (session 4's ffdgn: ffd_coords, basispd, ffd_finish around the
 * same sums) spilled: V8 hoisted the addresses of the ~27 (~69 with bone
 * matrices) splatted parameters out of the vertex loop and kept their values
 * on the stack (docs/wasm.md, "The normals step, session 5").
 */
#define NRM_DECL(L, M, N) \
  int ffd_nrmi_##L##M##N(const f4 *P4, const f4 *D4, const float *pin, float *pout, const float *nin, float *nout, const float *W, const uint32_t *IX, uint32_t base, f4 *S); \
  int ffd_nrm_##L##M##N(const f4 *P4, const f4 *D4, const float *pin, float *pout, const float *nin, float *nout, const float *W, f4 *S); \
  int ffd_nrmit_##L##M##N(const f4 *P4, const f4 *D4, const float *pin, float *pout, const float *nin, float *nout, const float *W, const uint32_t *IX, uint32_t base, f4 *S); \
  int ffd_nrmt_##L##M##N(const f4 *P4, const f4 *D4, const float *pin, float *pout, const float *nin, float *nout, const float *W, f4 *S);
NRM_DECL(4, 2, 2) NRM_DECL(3, 3, 3) NRM_DECL(3, 2, 2) NRM_DECL(2, 2, 2)
enum { NRM_SCRATCH = 1 + 2 * 5 + 2 * 4 + 15 + 4 + 9 + 3 + 4 + 6 }; /* normalsStepScratch of ffd-sums.mjs at the largest L + M (4,2,2 and 3,3,3) */
static f4 nrmScratch[NRM_SCRATCH];
static const float ones4[4] = {1.0f, 1.0f, 1.0f, 1.0f};
#define NRM_STEP(L, M, N, ...) \
  ((L) == 4 && (M) == 2 && (N) == 2 ? ffd_nrm##__VA_ARGS__##_422 : (L) == 3 && (M) == 3 && (N) == 3 ? ffd_nrm##__VA_ARGS__##_333 \
   : (L) == 3 && (M) == 2 && (N) == 2 ? ffd_nrm##__VA_ARGS__##_322 : ffd_nrm##__VA_ARGS__##_222)

INLINE int popcount4(int bits) { return __builtin_popcount((unsigned)bits); }

/*
 * Whether listed vertices ix[0..n-1] are n consecutive vertex numbers
 * (ix[i] = ix[0] + i): then a group runs through the contiguous step at
 * vertex ix[0] (the same operations per lane as the listed one, no gather
 * or scatter by lane). The Character's lattice lists are such runs (one run
 * per lattice in the paper and million models, 3 in the paper's neck).
 */
INLINE int run_of(const uint32_t *ix, int n) {
  int ok = 1;
  for (int i = 1; i < n; i++) ok &= ix[i] == ix[0] + (uint32_t)i;
  return ok;
}

/*
 * Batch driver. Contiguous (idx 0): full groups of 4 straight from the
 * arrays, the tail through a padded copy. Listed (idx): vertex idx[q] - base
 * of the arrays, gathered and scattered by lane; the tail repeats lane 0
 * (which then stores the same result to the same place).
 */
INLINE int ffd_batch(const int L, const int M, const int N, const int normals, const int SPEC, const int H, const int G2, int flags,
                     const float *P, const float *D,
                     const float *pin, float *pout, const float *nin, float *nout, const float *blend, int count,
                     const uint32_t *idx, uint32_t base) {
  int inside = 0;
  int q0 = 0;
  if (G2 && !normals) {
    /* full groups of 4 * FFD_GROUPS (sharing the control points' loads); the rest below */
    enum { V = 4 * FFD_GROUPS };
    uint32_t ixg[V];
    float twg[V];
    if (!idx && !(flags & (FLAG_TRANSFORM | FLAG_BLEND))) {
      for (; q0 + V <= count; q0 += V) {
        if (L == 4 && M == 2 && N == 2) inside += ffd_pos_422(paramP4, powerD4, pin + 3 * q0, pout + 3 * q0, posScratch);
        else if (L == 3 && M == 3 && N == 3) inside += ffd_pos_333(paramP4, powerD4, pin + 3 * q0, pout + 3 * q0, posScratch);
        else if (L == 3 && M == 2 && N == 2) inside += ffd_pos_322(paramP4, powerD4, pin + 3 * q0, pout + 3 * q0, posScratch);
        else inside += ffd_pos_222(paramP4, powerD4, pin + 3 * q0, pout + 3 * q0, posScratch);
      }
    }
    for (; G2 == 1 && q0 + V <= count; q0 += V) {
      if (idx && !run_of(idx + q0, V)) {
        for (int i = 0; i < V; i++) { ixg[i] = 3 * (idx[q0 + i] - base); twg[i] = blend ? blend[q0 + i] : 1.0f; }
        inside += ffdg(L, M, N, flags, P, pin, pout, twg, ixg);
      } else if (idx) {
        /* listed, consecutive vertices: as contiguous (the same operations per lane) */
        const uint32_t o = 3 * (idx[q0] - base);
        inside += ffdg(L, M, N, flags, P, pin + o, pout + o, blend ? blend + q0 : 0, 0);
      } else {
        inside += ffdg(L, M, N, flags, P, pin + 3 * q0, pout + 3 * q0, blend ? blend + q0 : 0, 0);
      }
    }
  }
  if (G2 && normals) {
    /* full groups of 4 through the normals steps; the rest below */
    const float *w1 = blend ? blend : ones4;
    const int wstep = blend ? 1 : 0;
    if (!(flags & FLAG_TRANSFORM)) {
      if (idx) {
        for (; q0 + 4 <= count; q0 += 4) {
          if (run_of(idx + q0, 4)) {
            const uint32_t o = 3 * (idx[q0] - base);
            inside += NRM_STEP(L, M, N)(paramP4, powerD4, pin + o, pout + o, nin + o, nout + o, w1 + wstep * q0, nrmScratch);
          } else inside += NRM_STEP(L, M, N, i)(paramP4, powerD4, pin, pout, nin, nout, w1 + wstep * q0, idx + q0, base, nrmScratch);
        }
      } else {
        for (; q0 + 4 <= count; q0 += 4)
          inside += NRM_STEP(L, M, N)(paramP4, powerD4, pin + 3 * q0, pout + 3 * q0, nin + 3 * q0, nout + 3 * q0, w1 + wstep * q0, nrmScratch);
      }
    } else {
      if (idx) {
        for (; q0 + 4 <= count; q0 += 4) {
          if (run_of(idx + q0, 4)) {
            const uint32_t o = 3 * (idx[q0] - base);
            inside += NRM_STEP(L, M, N, t)(paramP4, powerD4, pin + o, pout + o, nin + o, nout + o, w1 + wstep * q0, nrmScratch);
          } else inside += NRM_STEP(L, M, N, it)(paramP4, powerD4, pin, pout, nin, nout, w1 + wstep * q0, idx + q0, base, nrmScratch);
        }
      } else {
        for (; q0 + 4 <= count; q0 += 4)
          inside += NRM_STEP(L, M, N, t)(paramP4, powerD4, pin + 3 * q0, pout + 3 * q0, nin + 3 * q0, nout + 3 * q0, w1 + wstep * q0, nrmScratch);
      }
    }
  }
  uint32_t ix[4];
  float tp[12], tn[12], tw[4];
  /* one call site of ffd4 (inlined once per instantiation: half the code of one per mode) */
  for (int q = q0; q < count; q += 4) {
    int n = count - q < 4 ? count - q : 4;
    const float *a = pin, *c = nin, *w = 0;
    float *b = pout, *d = nout;
    const uint32_t *x = 0;
    int tail = 0;
    if (idx) {
      for (int i = 0; i < 4; i++) {
        int k = i < n ? q + i : q;
        ix[i] = 3 * (idx[k] - base);
        tw[i] = blend ? blend[k] : 1.0f;
      }
      x = ix; w = tw;
    } else if (n == 4) {
      a = pin + 3 * q; b = pout + 3 * q;
      if (normals) { c = nin + 3 * q; d = nout + 3 * q; }
      w = blend ? blend + q : 0;
    } else {
      /* the tail through a padded copy; padding lanes repeat lane 0 */
      tail = 1;
      for (int i = 0; i < 12; i++) {
        int e = i < 3 * n ? i : i % 3;
        tp[i] = pin[3 * q + e];
        tn[i] = normals ? nin[3 * q + e] : 0.0f;
      }
      for (int i = 0; i < 4; i++) tw[i] = blend && i < n ? blend[q + i] : (blend ? blend[q] : 1.0f);
      a = tp; b = tp; c = tn; d = tn; w = tw;
    }
    inside += popcount4(ffd4(L, M, N, normals, SPEC, H, flags, P, D, a, b, c, d, w, x) & ((1 << n) - 1));
    if (tail) {
      for (int i = 0; i < 3 * n; i++) { pout[3 * q + i] = tp[i]; if (normals) nout[3 * q + i] = tn[i]; }
    }
  }
  return inside;
}

/*
 * The innermost axis in power form, for every triple whose innermost degree
 * is at most HORNER_MAX_N (specialised or not): the coefficients along k of
 * each (i, j, axis) row, a_p = C(n,p) sum_{k<=p} (-1)^(p-k) C(p,k) D_k, into
 * a static buffer once per call ((l+1)(m+1) rows, a few hundred flops). The
 * kernel then sums the innermost axis by Horner: n multiply-adds per row and
 * coordinate instead of n+1 products and n adds, no basis for u and four
 * fewer live vectors. Measured (scripts/wasm-ab.mjs, 100k vertices, AMD
 * EPYC, against the session-2 binary / without Horner): specialised
 * tricubic positions 39 -> 44 M verts/s, 4,2,2 47 -> 53; generic 5,3,3
 * 22.5 -> 25.2 (normals 9.6 -> 12.8), 6,2,3 22.9 -> 27.9 (9.5 -> 13.8). The
 * coefficients are at most C(n,p) 2^p times the largest displacement (12x
 * at n = 3): float32 rounding stays at 1.2e-7 of the box against the JS
 * kernel over all 512 triples at displacements of 0.25 of the box (the
 * test's bound is 1e-6); higher innermost degrees keep Bernstein.
 */
static float powerD[(MAXD + 1) * (MAXD + 1) * (HORNER_MAX_N + 1) * 3];

static const float *power_inner(int l, int m, int n, const float *D) {
  int rows = (l + 1) * (m + 1), stride = 3 * (n + 1);
  for (int r = 0; r < rows; r++) {
    for (int a = 0; a < 3; a++) {
      const float *d = D + r * stride + a;
      float *h = powerD + r * stride + a;
      for (int p = 0; p <= n; p++) {
        float acc = 0.0f;
        for (int k = 0; k <= p; k++) {
          float c = (float)binom(p, k);
          acc += ((p - k) & 1) ? -c * d[3 * k] : c * d[3 * k];
        }
        h[3 * p] = (float)binom(n, p) * acc;
      }
    }
  }
  return powerD;
}

/*
 * The normals path's middle axis in power form too, for middle degrees up to
 * HORNER_MAX_M: powerD converted along j as power_inner converts along k
 * (coefficient of t^q u^p). ffd4's normals path and the normals steps
 * (ffd_sumsn_LMN) then sum t by Horner with its derivative (e_t from the
 * same recurrence, the first product shared) instead of two Bernstein sums
 * and their bases. Why only there and only to degree 2: see the design note
 * on top ("Session 7"); the coefficients grow by at most sum_q C(m,q) 2^q
 * (9 at m = 2) on top of the innermost axis's.
 */
static float powerDt[(MAXD + 1) * (HORNER_MAX_M + 1) * (HORNER_MAX_N + 1) * 3];
static const float *power_mid(int l, int m, int n) {
  int stride = 3 * (n + 1);
  for (int i = 0; i <= l; i++) {
    for (int c = 0; c < stride; c++) {
      const float *d = powerD + i * (m + 1) * stride + c;
      float *h = powerDt + i * (m + 1) * stride + c;
      for (int q = 0; q <= m; q++) {
        float acc = 0.0f;
        for (int j = 0; j <= q; j++) {
          float b = (float)binom(q, j);
          acc += ((q - j) & 1) ? -b * d[stride * j] : b * d[stride * j];
        }
        h[stride * q] = (float)binom(m, q) * acc;
      }
    }
  }
  return powerDt;
}

/* powerD4 from D (powerD, or powerDt for the normals path; ffdg's sums load whole vectors: no lea per load, see ffd-sums.mjs) */
static void power_splat(int l, int m, int n, const float *P, const float *D) {
  for (int i = 0, e = (l + 1) * (m + 1) * (n + 1) * 3; i < e; i++) powerD4[i] = wasm_v128_load32_splat(D + i);
  static const int from[P4_LENGTH] = {
    F_ORIGIN, F_ORIGIN + 1, F_ORIGIN + 2, F_AXES, F_AXES + 1, F_AXES + 2, F_AXES + 3, F_AXES + 4, F_AXES + 5,
    F_AXES + 6, F_AXES + 7, F_AXES + 8, F_INVSIZE, F_INVSIZE + 1, F_INVSIZE + 2, F_LO, F_HI,
    F_S, F_S + 1, F_S + 2, F_S + 3, F_S + 4, F_S + 5, F_S + 6, F_S + 7, F_S + 8, F_SIGN,
    F_TO, F_TO + 1, F_TO + 2, F_TO + 3, F_TO + 4, F_TO + 5, F_TO + 6, F_TO + 7, F_TO + 8, F_TO + 9, F_TO + 10, F_TO + 11,
    F_FROM, F_FROM + 1, F_FROM + 2, F_FROM + 3, F_FROM + 4, F_FROM + 5, F_FROM + 6, F_FROM + 7, F_FROM + 8, F_FROM + 9, F_FROM + 10, F_FROM + 11,
    F_COF_TO, F_COF_TO + 1, F_COF_TO + 2, F_COF_TO + 3, F_COF_TO + 4, F_COF_TO + 5, F_COF_TO + 6, F_COF_TO + 7, F_COF_TO + 8,
    F_COF_FROM, F_COF_FROM + 1, F_COF_FROM + 2, F_COF_FROM + 3, F_COF_FROM + 4, F_COF_FROM + 5, F_COF_FROM + 6, F_COF_FROM + 7, F_COF_FROM + 8,
  };
  for (int i = 0; i < P4_LENGTH; i++) paramP4[i] = wasm_v128_load32_splat(P + from[i]);
}

/*
 * Specialisations. Fully constant degrees for the common lattices (4,2,2,
 * the default since issue 11; 3,3,3; 3,2,2; 2,2,2; 1,1,1): constant-degree
 * bases from powers, unrolled sums (measured against the generic path on
 * the same triple: 4,2,2 56 against 41 M verts/s, normals 22 against 17;
 * 3,3,3 46 against 33, normals 22 against 13). Otherwise the innermost
 * degree n is a constant (8 instantiations: the innermost sum, 3
 * multiply-adds per control point, is unrolled with its basis in registers)
 * and l, m are loop bounds. Each is its own WebAssembly function (noinline):
 * inlined into one function, the engine's register allocation of the
 * largest function slowed every path (measured 39 -> 27 M verts/s tricubic
 * when a fifth specialisation was inlined next to the others).
 */
#define FFD_SPECIAL(L, M, N, G2, GN) \
  __attribute__((noinline)) static int ffd_##L##M##N(int normals, int flags, const float *P, const float *D, const float *pin, float *pout, const float *nin, float *nout, const float *blend, int count, const uint32_t *idx, uint32_t base) { \
    return normals ? ffd_batch(L, M, N, 1, 1, N <= HORNER_MAX_N, GN, flags, P, D, pin, pout, nin, nout, blend, count, idx, base) \
                   : ffd_batch(L, M, N, 0, 1, N <= HORNER_MAX_N, G2, flags, P, D, pin, pout, nin, nout, blend, count, idx, base); \
  }
FFD_SPECIAL(4, 2, 2, 2, 1)
FFD_SPECIAL(3, 3, 3, 1, 1)
FFD_SPECIAL(3, 2, 2, 1, 1)
FFD_SPECIAL(2, 2, 2, 1, 1)
FFD_SPECIAL(1, 1, 1, 0, 0)

#define FFD_INNER(N) \
  __attribute__((noinline)) static int ffd_n##N(int l, int m, int normals, int flags, const float *P, const float *D, const float *pin, float *pout, const float *nin, float *nout, const float *blend, int count, const uint32_t *idx, uint32_t base) { \
    return normals ? ffd_batch(l, m, N, 1, 0, N <= HORNER_MAX_N, 0, flags, P, D, pin, pout, nin, nout, blend, count, idx, base) \
                   : ffd_batch(l, m, N, 0, 0, N <= HORNER_MAX_N, 0, flags, P, D, pin, pout, nin, nout, blend, count, idx, base); \
  }
FFD_INNER(1) FFD_INNER(2) FFD_INNER(3) FFD_INNER(4) FFD_INNER(5) FFD_INNER(6) FFD_INNER(7) FFD_INNER(8)

/*
 * FFD of `count` vertices: 0..count-1 of the arrays, or with idx the
 * vertices idx[q] - base (q < count; each listed once). P: F_LENGTH floats;
 * D: (l+1)(m+1)(n+1)*3 floats, layout ((i*(m+1)+j)*(n+1)+k)*3+axis. nin/nout
 * 0 for no normals, blend (one per q) 0 for weight 1. pout may equal pin, nout
 * may equal nin. Returns the inside count.
 */
EXPORT(ffd_f32)
int ffd_f32(int l, int m, int n, int flags, const float *P, const float *D,
            const float *pin, float *pout, const float *nin, float *nout, const float *blend, int count,
            const uint32_t *idx, uint32_t base) {
  int normals = nin != 0 && nout != 0;
  if (flags & FLAG_BLEND) { if (!blend) flags &= ~FLAG_BLEND; } else blend = 0;
  if (count <= 0) return 0;
  if (n <= HORNER_MAX_N) D = power_inner(l, m, n, D);
  if (normals && n <= HORNER_MAX_N && m <= HORNER_MAX_M) D = power_mid(l, m, n);
  /* the 12-vertex positions path (ffdg, ffd_pos_LMN) and the normals steps (ffd_nrm*_LMN) read powerD4, splatted from powerD, and paramP4 */
  if ((l == 4 && m == 2 && n == 2) || (l == 3 && m == 3 && n == 3) || (l == 3 && m == 2 && n == 2) || (l == 2 && m == 2 && n == 2)) power_splat(l, m, n, P, D);
  if (l == 4 && m == 2 && n == 2) return ffd_422(normals, flags, P, D, pin, pout, nin, nout, blend, count, idx, base);
  if (l == 3 && m == 3 && n == 3) return ffd_333(normals, flags, P, D, pin, pout, nin, nout, blend, count, idx, base);
  if (l == 3 && m == 2 && n == 2) return ffd_322(normals, flags, P, D, pin, pout, nin, nout, blend, count, idx, base);
  if (l == 2 && m == 2 && n == 2) return ffd_222(normals, flags, P, D, pin, pout, nin, nout, blend, count, idx, base);
  if (l == 1 && m == 1 && n == 1) return ffd_111(normals, flags, P, D, pin, pout, nin, nout, blend, count, idx, base);
  switch (n) {
    case 1: return ffd_n1(l, m, normals, flags, P, D, pin, pout, nin, nout, blend, count, idx, base);
    case 2: return ffd_n2(l, m, normals, flags, P, D, pin, pout, nin, nout, blend, count, idx, base);
    case 3: return ffd_n3(l, m, normals, flags, P, D, pin, pout, nin, nout, blend, count, idx, base);
    case 4: return ffd_n4(l, m, normals, flags, P, D, pin, pout, nin, nout, blend, count, idx, base);
    case 5: return ffd_n5(l, m, normals, flags, P, D, pin, pout, nin, nout, blend, count, idx, base);
    case 6: return ffd_n6(l, m, normals, flags, P, D, pin, pout, nin, nout, blend, count, idx, base);
    case 7: return ffd_n7(l, m, normals, flags, P, D, pin, pout, nin, nout, blend, count, idx, base);
    default: return ffd_n8(l, m, normals, flags, P, D, pin, pout, nin, nout, blend, count, idx, base);
  }
}

/* ---- Linear blend skinning ----
 *
 * Design note (session 4; numbers: docs/wasm.md "Skinning", measured with
 * scripts/skin-ab.mjs, kernel alone, two binaries interleaved in one process).
 * - Blend: the four columns of M = sum_s w_s S_j(s) as vectors, four vector
 *   multiply-adds per slot from c = 0; transform by M; normals by the
 *   cofactor columns (c1 x c2, c2 x c0, c0 x c1), det, sqrt, divide (as the
 *   JS SkinningJob).
 * - Single-influence fast path: per run, skin_prep computes for every matrix
 *   (bones + the identity) the columns as the blend makes them for weight 1
 *   (0 + 1 * col = 0 + col: exact, a -0 becomes +0 as in the blend), their
 *   cofactor columns and det with the same operations, into a table; a
 *   vertex that pack() marked single (one nonzero weight, exactly 1; its
 *   joint in slot 0) reads its bone's entry instead of blending and crossing.
 *   Bit-identical to the blend: with the other slots at weight 0 on the
 *   identity, c + 0 * I = c (c holds no -0). 67% of the built-in rig's
 *   vertices.
 * - The kind is a per-vertex branch (front()). A split of each chunk into
 *   its single and blended vertices, each list run without a branch, was
 *   tried and dropped (the list indirection cost more than the mispredicts
 *   on the million bench's random mix; docs/wasm.md "Tried and dropped"; an
 *   earlier version of this note described the split as if it were kept).
 *   Measured session 6 (`node scripts/skin-ab.mjs <wasm> -- rig nrm random
 *   100000` against `runs`): 108.8 against 112-113 M verts/s, so the
 *   mispredicts cost ~4% there. Each output mode (all vertices; a compact
 *   list; 256-vertex blocks) is its own function (OFF below).
 * - Normals four vertices at a time: |r|^2 of four vertices by a 4x4
 *   transpose and two vector adds, one vector sqrt and one vector divide for
 *   four (each correctly rounded IEEE, the same operations per lane as the
 *   scalar (x + y) + z, sqrtf and divide: bit-identical), the
 *   "l > 0 && det != 0" test per lane by a mask. The four dets by the same
 *   transpose (sum3x4, shufps-able shuffles only; session 6: before, 3 lane
 *   extracts and 2 scalar adds a vertex and an f32x4_make; 4 influences,
 *   normals, 100k: 62.6 -> 65.3 M verts/s, the rig mix unchanged; docs/wasm.md
 *   "One-shuffle transposes").
 * - Where the time goes (session 7, kernel alone, `node scripts/skin-ab.mjs
 *   <binaries> -- rig nrm random 1000000`, binaries with parts removed,
 *   wrong outputs, for the measurement only): 10.0 ns a vertex in all; every
 *   vertex through the table 7.5, every vertex blended 13.7 (so the branch
 *   on the kind costs ~0.5); without finish4 (no normalisation) 7.0; without
 *   its sqrt and divide ~9. 10k vertices (in cache) run as fast as 1M: bound
 *   by instructions, not memory (~61 bytes a vertex, ~5 ns at 12 GB/s).
 *   Tried and not kept (no gain, same bits): finish4 without the selects
 *   when every lane is ok; the input normals reloaded at finish4 instead of
 *   kept live across the group. Not tried: the normals in SoA (the cofactor
 *   of four vertices after a transpose of their columns): it costs more
 *   shuffles than it saves for the 67% of single vertices, whose cofactors
 *   come from the table.
 */

INLINE f4 cross3(f4 a, f4 b) {
  f4 a_yzx = wasm_i32x4_shuffle(a, a, 1, 2, 0, 3), a_zxy = wasm_i32x4_shuffle(a, a, 2, 0, 1, 3);
  f4 b_yzx = wasm_i32x4_shuffle(b, b, 1, 2, 0, 3), b_zxy = wasm_i32x4_shuffle(b, b, 2, 0, 1, 3);
  return sub(mul(a_yzx, b_zxy), mul(a_zxy, b_yzx));
}
INLINE float hsum3(f4 a) {
  return wasm_f32x4_extract_lane(a, 0) + wasm_f32x4_extract_lane(a, 1) + wasm_f32x4_extract_lane(a, 2);
}
INLINE void store3(float *p, f4 v) {
  wasm_v128_store64_lane(p, v, 0);
  wasm_v128_store32_lane(p + 2, v, 2);
}
INLINE f4 load3(const float *p) {
  return wasm_v128_load32_lane(p + 2, wasm_v128_load64_zero(p), 2);
}
INLINE f4 lane(f4 v, int i) {
  switch (i) {
    case 0: return wasm_i32x4_shuffle(v, v, 0, 0, 0, 0);
    case 1: return wasm_i32x4_shuffle(v, v, 1, 1, 1, 1);
    case 2: return wasm_i32x4_shuffle(v, v, 2, 2, 2, 2);
    default: return wasm_i32x4_shuffle(v, v, 3, 3, 3, 3);
  }
}

/* Table entry of one matrix: c0..c3 (as blended with weight 1), cofactor columns a, b, c, det (lane 0 of the 8th vector). */
enum { SKIN_ENTRY = 32 };

EXPORT(skin_prep)
void skin_prep(const float *mats, int count, float *table) {
  const f4 z = wasm_f32x4_const_splat(0.0f);
  for (int j = 0; j < count; j++) {
    const float *b = mats + 16 * j;
    float *e = table + SKIN_ENTRY * j;
    f4 c0 = add(z, wasm_v128_load(b)), c1 = add(z, wasm_v128_load(b + 4));
    f4 c2 = add(z, wasm_v128_load(b + 8)), c3 = add(z, wasm_v128_load(b + 12));
    f4 a = cross3(c1, c2), bb = cross3(c2, c0), c = cross3(c0, c1);
    wasm_v128_store(e, c0); wasm_v128_store(e + 4, c1); wasm_v128_store(e + 8, c2); wasm_v128_store(e + 12, c3);
    wasm_v128_store(e + 16, a); wasm_v128_store(e + 20, bb); wasm_v128_store(e + 24, c);
    wasm_v128_store(e + 28, splat(hsum3(mul(c0, a))));
  }
}

INLINE void transform(f4 c0, f4 c1, f4 c2, f4 c3, const float *pin, float *pout) {
  f4 p = load3(pin);
  store3(pout, madd(madd(madd(c3, c0, lane(p, 0)), c1, lane(p, 1)), c2, lane(p, 2)));
}
/* r = a nx + b ny + c nz (SkinningJob: rx = a0 nx + b0 ny + c0 nz); n: the input normal */
INLINE f4 cofn(f4 a, f4 b, f4 c, f4 n) {
  return madd(madd(mul(a, lane(n, 0)), b, lane(n, 1)), c, lane(n, 2));
}
INLINE void finish1(f4 r, float det, f4 n, float *nout) {
  float l = __builtin_sqrtf(hsum3(mul(r, r)));
  if (l > 0.0f && det != 0.0f) store3(nout, mul(r, splat((det < 0.0f ? -1.0f : 1.0f) / l)));
  else store3(nout, n);
}
/* (x + y) + z of four vectors s0..s3, one per lane (hsum3 of each: the same
 * operations per lane), by a transpose of shufps-able shuffles (one
 * instruction each in V8) */
INLINE f4 sum3x4(f4 s0, f4 s1, f4 s2, f4 s3) {
  f4 t0 = wasm_i32x4_shuffle(s0, s1, 0, 4, 1, 5), t1 = wasm_i32x4_shuffle(s2, s3, 0, 4, 1, 5);
  f4 t2 = wasm_i32x4_shuffle(s0, s1, 2, 2, 6, 6), t3 = wasm_i32x4_shuffle(s2, s3, 2, 2, 6, 6);
  f4 x = wasm_i32x4_shuffle(t0, t1, 0, 1, 4, 5), y = wasm_i32x4_shuffle(t0, t1, 2, 3, 6, 7);
  f4 zz = wasm_i32x4_shuffle(t2, t3, 0, 2, 4, 6);
  return add(add(x, y), zz);
}
/* finish1 for four vertices: the same operations per lane; g0..g3: each
 * vertex's det as the vector whose hsum3 it is (c0 * a blended, (det, 0, 0)
 * single: det + 0 + 0 is det but for a -0, which compares as det does) */
INLINE void finish4(f4 g0, f4 g1, f4 g2, f4 g3, f4 r0, f4 r1, f4 r2, f4 r3, f4 n0, f4 n1, f4 n2, f4 n3,
                    float *o0, float *o1, float *o2, float *o3) {
  f4 det = sum3x4(g0, g1, g2, g3);
  f4 l = wasm_f32x4_sqrt(sum3x4(mul(r0, r0), mul(r1, r1), mul(r2, r2), mul(r3, r3)));
  const f4 z = wasm_f32x4_const_splat(0.0f);
  f4 sg = wasm_v128_bitselect(wasm_f32x4_const_splat(-1.0f), wasm_f32x4_const_splat(1.0f), wasm_f32x4_lt(det, z));
  f4 k = wasm_f32x4_div(sg, l);
  f4 ok = wasm_v128_and(wasm_f32x4_gt(l, z), wasm_f32x4_ne(det, z));
  store3(o0, wasm_v128_bitselect(mul(r0, lane(k, 0)), n0, lane(ok, 0)));
  store3(o1, wasm_v128_bitselect(mul(r1, lane(k, 1)), n1, lane(ok, 1)));
  store3(o2, wasm_v128_bitselect(mul(r2, lane(k, 2)), n2, lane(ok, 2)));
  store3(o3, wasm_v128_bitselect(mul(r3, lane(k, 3)), n3, lane(ok, 3)));
}

/* One vertex's front half: position written; with normals, r, det (as a vector g, det = hsum3(g): finish4) and n returned. */
INLINE void front_blend(const int S, const float *mats, const uint16_t *J, const float *W, const float *pin, float *pout,
                        const float *nin, f4 *r, f4 *det, f4 *n) {
  f4 c0 = wasm_f32x4_const_splat(0.0f), c1 = c0, c2 = c0, c3 = c0;
  for (int s = 0; s < S; s++) {
    const float *b = mats + 16 * J[s];
    f4 w = lds(W + s);
    c0 = madd(c0, w, wasm_v128_load(b));
    c1 = madd(c1, w, wasm_v128_load(b + 4));
    c2 = madd(c2, w, wasm_v128_load(b + 8));
    c3 = madd(c3, w, wasm_v128_load(b + 12));
  }
  transform(c0, c1, c2, c3, pin, pout);
  if (nin) {
    f4 a = cross3(c1, c2), b = cross3(c2, c0), c = cross3(c0, c1);
    *det = mul(c0, a);
    *n = load3(nin);
    *r = cofn(a, b, c, *n);
  }
}
INLINE void front_single(const float *e, const float *pin, float *pout, const float *nin, f4 *r, f4 *det, f4 *n) {
  transform(wasm_v128_load(e), wasm_v128_load(e + 4), wasm_v128_load(e + 8), wasm_v128_load(e + 12), pin, pout);
  if (nin) {
    *det = wasm_v128_load32_zero(e + 28);
    *n = load3(nin);
    *r = cofn(wasm_v128_load(e + 16), wasm_v128_load(e + 20), wasm_v128_load(e + 24), *n);
  }
}

/* Vertex q of a run: v = idx ? idx[q] : q; its input at pin + IN(q), output at pout + OUT(q) (floats). */
#define OFF(mode, q, v) ((mode) == 0 ? 3 * (v) : (mode) == 1 ? 3 * (q) : 3 * ((btab[(v) >> shift] << shift) | ((v) & mask)))

INLINE void front(const int S, const float *mats, const float *table, const uint8_t *kind, const uint16_t *J, const float *W,
                  uint32_t v, const float *pin, float *pout, const float *nin, f4 *r, f4 *det, f4 *n) {
  if (table && kind[v]) front_single(table + SKIN_ENTRY * J[S * v], pin, pout, nin, r, det, n);
  else front_blend(S, mats, J + S * v, W + S * v, pin, pout, nin, r, det, n);
}

/*
 * Skins `count` vertices: q = 0..count-1 is vertex v = idx ? idx[q] : q;
 * outputs by mode om: 0 by vertex number (3v), 1 compact (3q), 2 blocks
 * (vertex v & mask of block slot btab[v >> shift]); inputs by vertex number
 * where inFull, else as the outputs.
 */
INLINE void skin_all(const int S, const int inFull, const int om, const float *mats, const float *table, const uint8_t *kind,
                     const uint16_t *J, const float *W, const float *pin, float *pout, const float *nin, float *nout,
                     const uint32_t *idx, int count, const uint32_t *btab, int shift) {
  const uint32_t mask = (1u << shift) - 1;
  int q = 0;
#define V(q) (idx ? idx[q] : (uint32_t)(q))
#define FRONT(q, R, D, N) do { uint32_t q_ = (q), v_ = V(q_), o_ = OFF(om, q_, v_), i_ = inFull ? 3 * v_ : o_; \
    front(S, mats, table, kind, J, W, v_, pin + i_, pout + o_, nin ? nin + i_ : 0, R, D, N); } while (0)
  if (nin) {
    for (; q + 4 <= count; q += 4) {
      f4 r0, r1, r2, r3, n0, n1, n2, n3, d0, d1, d2, d3;
      FRONT(q, &r0, &d0, &n0); FRONT(q + 1, &r1, &d1, &n1); FRONT(q + 2, &r2, &d2, &n2); FRONT(q + 3, &r3, &d3, &n3);
      uint32_t v0 = V(q), v1 = V(q + 1), v2 = V(q + 2), v3 = V(q + 3);
      finish4(d0, d1, d2, d3, r0, r1, r2, r3, n0, n1, n2, n3,
              nout + OFF(om, q, v0), nout + OFF(om, q + 1, v1), nout + OFF(om, q + 2, v2), nout + OFF(om, q + 3, v3));
    }
    for (; q < count; q++) { f4 r, nn, d; FRONT(q, &r, &d, &nn); uint32_t v = V(q); finish1(r, hsum3(d), nn, nout + OFF(om, q, v)); }
  } else {
    for (; q < count; q++) { f4 r, nn, d; FRONT(q, &r, &d, &nn); }
  }
#undef FRONT
#undef V
}

/*
 * One WebAssembly function per slot count and output mode (as the FFD
 * specialisations: inlined into one export, V8's register allocation of the
 * huge function slowed every path; measured here too: positions only, all
 * vertices, 135 against 170-180 M verts/s). Constant slot counts 1..4 (the
 * loops unrolled); 5..8 share one loop over `slots` (rare meshes).
 */
#define NOINLINE static __attribute__((noinline))
#define SKIN_ARGS const float *mats, const float *table, const uint8_t *kind, const uint16_t *J, const float *W, \
    const float *pin, float *pout, const float *nin, float *nout, const uint32_t *idx, int count, const uint32_t *btab, int shift, int inFull
#define SKIN_PASS mats, table, kind, J, W, pin, pout, nin, nout, idx, count, btab, shift, inFull
#define SKIN_VARIANTS(NAME, OM) \
  NOINLINE void NAME##1(SKIN_ARGS) { skin_all(1, OM == 0 ? 0 : inFull, OM, mats, table, kind, J, W, pin, pout, nin, nout, OM == 0 ? 0 : idx, count, btab, shift); } \
  NOINLINE void NAME##2(SKIN_ARGS) { skin_all(2, OM == 0 ? 0 : inFull, OM, mats, table, kind, J, W, pin, pout, nin, nout, OM == 0 ? 0 : idx, count, btab, shift); } \
  NOINLINE void NAME##3(SKIN_ARGS) { skin_all(3, OM == 0 ? 0 : inFull, OM, mats, table, kind, J, W, pin, pout, nin, nout, OM == 0 ? 0 : idx, count, btab, shift); } \
  NOINLINE void NAME##4(SKIN_ARGS) { skin_all(4, OM == 0 ? 0 : inFull, OM, mats, table, kind, J, W, pin, pout, nin, nout, OM == 0 ? 0 : idx, count, btab, shift); } \
  NOINLINE void NAME##n(int slots, SKIN_ARGS) { skin_all(slots, OM == 0 ? 0 : inFull, OM, mats, table, kind, J, W, pin, pout, nin, nout, OM == 0 ? 0 : idx, count, btab, shift); } \
  static void NAME(int slots, SKIN_ARGS) { switch (slots) { \
    case 1: NAME##1(SKIN_PASS); break; case 2: NAME##2(SKIN_PASS); break; case 3: NAME##3(SKIN_PASS); break; \
    case 4: NAME##4(SKIN_PASS); break; default: NAME##n(slots, SKIN_PASS); break; } }
SKIN_VARIANTS(skin_full, 0)
SKIN_VARIANTS(skin_list, 1)
SKIN_VARIANTS(skin_blk, 2)

/*
 * Skins `count` vertices. mats: 16 floats per bone (column-major 4x4, 16-byte
 * aligned). J, W: `slots` joints (u16) and weights (f32) per vertex, zero
 * weights pointing at a valid bone (runtime.ts packs them so). idx: vertex
 * numbers of the processed vertices (for J and W), or 0 for 0..count-1.
 * pin/nin: 3 floats per vertex, by vertex number when inFull or idx is 0,
 * else per processed vertex (compact); pout/nout: compact when idx is set,
 * else by vertex number. nin 0: no normals. table: skin_prep's table of the
 * matrices and kind: 1 per single-influence vertex (its joint in slot 0,
 * weight 1), 0 otherwise; table 0: every vertex blended.
 */
EXPORT(skin_f32)
void skin_f32(int slots, const float *mats, const uint16_t *J, const float *W,
              const float *pin, float *pout, const float *nin, float *nout, const uint32_t *idx, int count,
              const float *table, const uint8_t *kind, int inFull) {
  if (!kind) table = 0;
  if (!idx) skin_full(slots, mats, table, kind, J, W, pin, pout, nin, nout, 0, count, 0, 0, 0);
  else skin_list(slots, mats, table, kind, J, W, pin, pout, nin, nout, idx, count, 0, 0, inFull);
}

/*
 * skin_f32 for the listed vertices idx[0..count-1] (joints and weights by
 * vertex number as there) whose outputs (and inputs, unless inFull: then by
 * vertex number) are blocks of 2^shift vertices copied into linear memory:
 * vertex v is vertex v & (2^shift - 1) of block slot btab[v >> shift]
 * (runtime: SkinningJob's subset mode, wasm/skinning.ts). Outputs are
 * written in place there.
 */
EXPORT(skin_f32_blocks)
void skin_f32_blocks(int slots, const float *mats, const uint16_t *J, const float *W,
                     const float *pin, float *pout, const float *nin, float *nout, const uint32_t *idx, int count,
                     const uint32_t *btab, int shift, const float *table, const uint8_t *kind, int inFull) {
  if (!kind) table = 0;
  skin_blk(slots, mats, table, kind, J, W, pin, pout, nin, nout, idx, count, btab, shift, inFull);
}

/* ---- Bone space to world (the deform step's kept lattice results) ----
 *
 * world_f32: lattice-space.ts toWorldRange in WebAssembly, bit for bit.
 * For `count` consecutive vertices: P = W p (positions, the lattice bone's
 * space -> world) and N = C n (normals through the normal matrix C), in
 * float32 arithmetic, each row summed as the JS does,
 * ((m_x x + m_y y) + m_z z) + t, every product, sum, sqrt and quotient
 * rounded to float32 (the JS rounds each with Math.fround). M: 22 float32, W's 3x3 columns and
 * translation (m0 m1 m2 m4 m5 m6 m8 m9 m10 m12 m13 m14) then
 * normalMatrix()'s output (a0 a1 a2 b0 b1 b2 c0 c1 c2 sign), worldParams'
 * float64 numbers rounded to float32 (world.ts writes them through a
 * Float32Array, as Math.fround). similar != 0: N = C n (C already
 * normalised); else N = r k with r = C n, l = sqrt((rx rx + ry ry) + rz rz),
 * k = l > 0 ? sign / l : 1 (a NaN l gives 1, as in JS).
 * Why the same bits: WebAssembly has no fused multiply-add, and f32x4.mul,
 * add, div and sqrt are each correctly rounded to float32; so is the JS's
 * Math.fround of the float64 result of +, *, / or sqrt of float32 inputs
 * (float64 has at least 2 * 24 + 2 bits: rounding twice gives the
 * once-rounded result);
 * contraction is off below (clang would otherwise be allowed to fuse).
 * Four vertices per step, one per f32x4 lane; a last 1-3 by the scalar
 * float code.
 * Why float32 (session 6; before, f64x2: float64 arithmetic from the
 * float32 inputs, one rounding at the store): twice the vertices per
 * operation and no promote/demote; kernel alone 4.6 -> 2.2 ns a vertex
 * (rotation W), 7.2 -> 3.3 (renormalised normals; the old and the new
 * binary interleaved in one process, docs/wasm.md "Bone space to world in
 * float32"). What it costs: several float32 roundings instead of one, up to
 * ~2 ulps of the output's magnitude (same place). What did not pay: f64x2
 * four vertices a step through these transposes (4.67 against 4.56 ns:
 * the float64 arithmetic bounds it), the FFD's former transposes here
 * (load3x4b/store3x4b now; 2.9 against 2.2 ns: V8 lowers most of their
 * shuffles to a vpshufd and a vpblendw each; load3x4/store3x4 take two lanes
 * of one input then two of the other, one vshufps each; read with
 * `node --print-wasm-code`), one loop for positions and normals (similarity
 * W: 2.37 against 2.22 ns; 21 constant vectors for 16 registers).
 */
#pragma clang fp contract(off)
/* the transposes: load3x4 / store3x4 (one shufps per shuffle in V8) */
/* ((cx x + cy y) + cz z) per lane, float32 */
INLINE f4 row3(f4 cx, f4 cy, f4 cz, f4 x, f4 y, f4 z) {
  return add(add(mul(cx, x), mul(cy, y)), mul(cz, z));
}

EXPORT(world_f32)
void world_f32(const float *M, int similar, const float *pin, const float *nin, float *pout, float *nout, int count) {
  const float m0 = M[0], m1 = M[1], m2 = M[2], m4 = M[3], m5 = M[4], m6 = M[5], m8 = M[6], m9 = M[7], m10 = M[8];
  const float m12 = M[9], m13 = M[10], m14 = M[11];
  const float a0 = M[12], a1 = M[13], a2 = M[14], b0 = M[15], b1 = M[16], b2 = M[17], c0 = M[18], c1 = M[19], c2 = M[20], sign = M[21];
  const int quads = count >> 2;
  {
    const f4 M0 = splat(m0), M1 = splat(m1), M2 = splat(m2), M4 = splat(m4), M5 = splat(m5), M6 = splat(m6);
    const f4 M8 = splat(m8), M9 = splat(m9), M10 = splat(m10), M12 = splat(m12), M13 = splat(m13), M14 = splat(m14);
    for (int i = 0; i < quads; i++) {
      f4 x, y, z;
      load3x4(pin + 12 * i, &x, &y, &z);
      store3x4(pout + 12 * i, add(row3(M0, M4, M8, x, y, z), M12), add(row3(M1, M5, M9, x, y, z), M13),
                add(row3(M2, M6, M10, x, y, z), M14));
    }
  }
  for (int v = 4 * quads; v < count; v++) {
    const float *p = pin + 3 * v;
    float *o = pout + 3 * v;
    const float x = p[0], y = p[1], z = p[2];
    o[0] = m0 * x + m4 * y + m8 * z + m12;
    o[1] = m1 * x + m5 * y + m9 * z + m13;
    o[2] = m2 * x + m6 * y + m10 * z + m14;
  }
  const f4 A0 = splat(a0), A1 = splat(a1), A2 = splat(a2), B0 = splat(b0), B1 = splat(b1), B2 = splat(b2);
  const f4 C0 = splat(c0), C1 = splat(c1), C2 = splat(c2);
  if (similar) {
    for (int i = 0; i < quads; i++) {
      f4 x, y, z;
      load3x4(nin + 12 * i, &x, &y, &z);
      store3x4(nout + 12 * i, row3(A0, B0, C0, x, y, z), row3(A1, B1, C1, x, y, z), row3(A2, B2, C2, x, y, z));
    }
  } else {
    const f4 S = splat(sign), ONE = splat(1.0f), ZERO = splat(0.0f);
    for (int i = 0; i < quads; i++) {
      f4 x, y, z;
      load3x4(nin + 12 * i, &x, &y, &z);
      const f4 rx = row3(A0, B0, C0, x, y, z), ry = row3(A1, B1, C1, x, y, z), rz = row3(A2, B2, C2, x, y, z);
      const f4 l = wasm_f32x4_sqrt(row3(rx, ry, rz, rx, ry, rz));
      const f4 k = wasm_v128_bitselect(wasm_f32x4_div(S, l), ONE, wasm_f32x4_gt(l, ZERO));
      store3x4(nout + 12 * i, mul(rx, k), mul(ry, k), mul(rz, k));
    }
  }
  for (int v = 4 * quads; v < count; v++) {
    const float *p = nin + 3 * v;
    float *o = nout + 3 * v;
    const float nx = p[0], ny = p[1], nz = p[2];
    const float rx = a0 * nx + b0 * ny + c0 * nz, ry = a1 * nx + b1 * ny + c1 * nz, rz = a2 * nx + b2 * ny + c2 * nz;
    if (similar) { o[0] = rx; o[1] = ry; o[2] = rz; continue; }
    const float l = __builtin_sqrtf(rx * rx + ry * ry + rz * rz);
    const float k = l > 0 ? sign / l : 1;
    o[0] = rx * k; o[1] = ry * k; o[2] = rz * k;
  }
}

/* ---- The hierarchy-offset shift and the face margin (the deform step's FFD inputs) ----
 *
 * lattice-space.ts shiftOut / shiftBack and offset-bound.ts faceMargin in
 * WebAssembly, bit for bit, on a lattice's FFD inputs and kept results when
 * both live in linear memory (DeformJob on the 'wasm' kernel: the inputs are
 * copied there once, FFDJob.wasmInput). float64 arithmetic from the float32
 * values in the JS's order, one rounding to float32 at each store (fp
 * contract is off above: no fusing). Index lists are float offsets (3 v) into
 * the block, as the JS's `at`; `keep` holds 6 floats per shifted vertex (the
 * value before and after the shift, both float32 numbers: the JS keeps them
 * in a Float64Array, the same numbers).
 * Why: in the million case's onset (three lattices re-deformed a frame,
 * 107k shifted vertices) the three JS loops cost 3.5 ms a frame (12, 9 and
 * 12 ns a vertex on the loaded AMD EPYC), about 12% of the update.
 */
/* P[at] -= w d (d: shift[0..3)), keeping the values before and after */
EXPORT(shift_out)
void shift_out(float *P, const uint32_t *at, const float *w, float *keep, int count, const double *shift) {
  const double dx = shift[0], dy = shift[1], dz = shift[2];
  for (int i = 0; i < count; i++) {
    float *p = P + at[i], *k = keep + 6 * i;
    const double x = p[0], y = p[1], z = p[2], wi = w[i];
    const float sx = (float)(x - wi * dx), sy = (float)(y - wi * dy), sz = (float)(z - wi * dz);
    k[0] = p[0]; k[1] = p[1]; k[2] = p[2];
    p[0] = sx; p[1] = sy; p[2] = sz;
    k[3] = sx; k[4] = sy; k[5] = sz;
  }
}
/* P[at] = before + (P[at] - after) (the FFD's displacement added to the unshifted position) */
EXPORT(shift_back)
void shift_back(float *P, const uint32_t *at, const float *keep, int count) {
  for (int i = 0; i < count; i++) {
    float *p = P + at[i];
    const float *k = keep + 6 * i;
    p[0] = (float)((double)k[0] + ((double)p[0] - (double)k[3]));
    p[1] = (float)((double)k[1] + ((double)p[1] - (double)k[4]));
    p[2] = (float)((double)k[2] + ((double)p[2] - (double)k[5]));
  }
}
/* out[0]: the least distance of P[at] to the box's six face planes (V: origin 3, axes 9, size 3), out[1]: the largest |P| */
NOINLINE void face_margin_seq(double *out, const float *P, const uint32_t *at, int count, const double *V) {
  const double ox = V[0], oy = V[1], oz = V[2];
  const double a0 = V[3], a1 = V[4], a2 = V[5], a3 = V[6], a4 = V[7], a5 = V[8], a6 = V[9], a7 = V[10], a8 = V[11];
  const double s0 = V[12], s1 = V[13], s2 = V[14];
  double m = __builtin_inf(), r2 = 0;
  for (int i = 0; i < count; i++) {
    const float *p = P + at[i];
    const double x = p[0], y = p[1], z = p[2];
    const double rx = x - ox, ry = y - oy, rz = z - oz;
    const double c0 = rx * a0 + ry * a1 + rz * a2, c1 = rx * a3 + ry * a4 + rz * a5, c2 = rx * a6 + ry * a7 + rz * a8;
    const double e0 = c0 < 0 ? -c0 : c0, f0 = c0 < s0 ? s0 - c0 : c0 - s0, e1 = c1 < 0 ? -c1 : c1, f1 = c1 < s1 ? s1 - c1 : c1 - s1;
    const double e2 = c2 < 0 ? -c2 : c2, f2 = c2 < s2 ? s2 - c2 : c2 - s2;
    if (!(e0 >= m)) m = e0;
    if (!(f0 >= m)) m = f0;
    if (!(e1 >= m)) m = e1;
    if (!(f1 >= m)) m = f1;
    if (!(e2 >= m)) m = e2;
    if (!(f2 >= m)) m = f2;
    /* faceMargin's NaN rule: a NaN distance (each is in [0, inf] or NaN, so their sum tells) makes both outputs NaN */
    const double d = e0 + f0 + e1 + f1 + e2 + f2;
    if (d != d) { out[0] = d; out[1] = d; return; }
    const double q = x * x + y * y + z * z;
    if (q > r2) r2 = q;
  }
  out[0] = m; out[1] = __builtin_sqrt(r2);
}
/* float64 pairs for face_margin (f64x2: one vertex a lane) */
typedef v128_t dv2;
INLINE dv2 dvsplat(double x) { return wasm_f64x2_splat(x); }
/* ((cx x + cy y) + cz z) per lane, float64 */
INLINE dv2 dvrow3(dv2 cx, dv2 cy, dv2 cz, dv2 x, dv2 y, dv2 z) {
  return wasm_f64x2_add(wasm_f64x2_add(wasm_f64x2_mul(cx, x), wasm_f64x2_mul(cy, y)), wasm_f64x2_mul(cz, z));
}
/*
 * face_margin_seq's chain (`if (!(e >= m)) m = e`, six a vertex, each waiting for the last) measured
 * 5.9 ns a vertex. The same numbers, two vertices a step in f64x2 lanes: per vertex the least of its
 * six distances (pmin, no wait on m), then one select per lane against that lane's m, the two lanes
 * joined at the end. Equal numbers have equal bits but for +0 and -0, and pmin passes over a NaN
 * (the chain makes both outputs NaN: faceMargin's NaN rule), so where a coordinate in the box's
 * frame was NaN (or a size is not finite) or the least distance is 0 the sequential loop runs
 * again (its result stands). The largest |P|^2 likewise per lane.
 */
EXPORT(face_margin)
void face_margin(double *out, const float *P, const uint32_t *at, int count, const double *V) {
  /* a NaN or infinite size could make a distance NaN with the coordinates not (inf - inf): the chain decides */
  if (!(V[12] - V[12] == 0) || !(V[13] - V[13] == 0) || !(V[14] - V[14] == 0)) { face_margin_seq(out, P, at, count, V); return; }
  const dv2 OX = dvsplat(V[0]), OY = dvsplat(V[1]), OZ = dvsplat(V[2]);
  const dv2 A0 = dvsplat(V[3]), A1 = dvsplat(V[4]), A2 = dvsplat(V[5]), A3 = dvsplat(V[6]), A4 = dvsplat(V[7]), A5 = dvsplat(V[8]);
  const dv2 A6 = dvsplat(V[9]), A7 = dvsplat(V[10]), A8 = dvsplat(V[11]), S0 = dvsplat(V[12]), S1 = dvsplat(V[13]), S2 = dvsplat(V[14]);
  const dv2 Z = dvsplat(0.0);
  dv2 m = dvsplat(__builtin_inf()), r2 = Z, nan = wasm_i64x2_splat(0);
  int i = 0;
  for (; i + 2 <= count; i += 2) {
    const float *p = P + at[i], *q = P + at[i + 1];
    const dv2 x = wasm_f64x2_make(p[0], q[0]), y = wasm_f64x2_make(p[1], q[1]), z = wasm_f64x2_make(p[2], q[2]);
    const dv2 rx = wasm_f64x2_sub(x, OX), ry = wasm_f64x2_sub(y, OY), rz = wasm_f64x2_sub(z, OZ);
    const dv2 c0 = dvrow3(A0, A1, A2, rx, ry, rz), c1 = dvrow3(A3, A4, A5, rx, ry, rz), c2 = dvrow3(A6, A7, A8, rx, ry, rz);
    nan = wasm_v128_or(nan, wasm_v128_or(wasm_f64x2_ne(c0, c0), wasm_v128_or(wasm_f64x2_ne(c1, c1), wasm_f64x2_ne(c2, c2))));
    /* |c| and |s - c| (the scalar code's two-sided forms give these numbers, up to the sign of a zero) */
    const dv2 e0 = wasm_f64x2_abs(c0), f0 = wasm_f64x2_abs(wasm_f64x2_sub(S0, c0));
    const dv2 e1 = wasm_f64x2_abs(c1), f1 = wasm_f64x2_abs(wasm_f64x2_sub(S1, c1));
    const dv2 e2 = wasm_f64x2_abs(c2), f2 = wasm_f64x2_abs(wasm_f64x2_sub(S2, c2));
    const dv2 d = wasm_f64x2_pmin(wasm_f64x2_pmin(wasm_f64x2_pmin(e0, f0), wasm_f64x2_pmin(e1, f1)), wasm_f64x2_pmin(e2, f2));
    m = wasm_f64x2_pmin(m, d);
    const dv2 qq = wasm_f64x2_add(wasm_f64x2_add(wasm_f64x2_mul(x, x), wasm_f64x2_mul(y, y)), wasm_f64x2_mul(z, z));
    r2 = wasm_v128_bitselect(qq, r2, wasm_f64x2_gt(qq, r2));
  }
  double mm = wasm_f64x2_extract_lane(m, 0), m1 = wasm_f64x2_extract_lane(m, 1);
  double rr = wasm_f64x2_extract_lane(r2, 0), r1 = wasm_f64x2_extract_lane(r2, 1);
  if (m1 < mm) mm = m1;
  if (r1 > rr) rr = r1;
  int bad = wasm_v128_any_true(nan);
  for (; i < count; i++) {
    const float *p = P + at[i];
    const double x = p[0], y = p[1], z = p[2];
    const double rx = x - V[0], ry = y - V[1], rz = z - V[2];
    const double c0 = rx * V[3] + ry * V[4] + rz * V[5], c1 = rx * V[6] + ry * V[7] + rz * V[8], c2 = rx * V[9] + ry * V[10] + rz * V[11];
    if (c0 != c0 || c1 != c1 || c2 != c2) bad = 1;
    const double e0 = __builtin_fabs(c0), f0 = __builtin_fabs(V[12] - c0), e1 = __builtin_fabs(c1), f1 = __builtin_fabs(V[13] - c1);
    const double e2 = __builtin_fabs(c2), f2 = __builtin_fabs(V[14] - c2);
    double d = e0 < f0 ? e0 : f0;
    if (e1 < d) d = e1;
    if (f1 < d) d = f1;
    if (e2 < d) d = e2;
    if (f2 < d) d = f2;
    if (d < mm) mm = d;
    const double q = x * x + y * y + z * z;
    if (q > rr) rr = q;
  }
  if (bad || mm == 0) { face_margin_seq(out, P, at, count, V); return; }
  out[0] = mm; out[1] = __builtin_sqrt(rr);
}
