/**
 * The GPU deformation in GLSL ES 3.00 (WebGL2): linear blend skinning and the
 * bone-lattice Bézier FFD of positions and normals, per vertex, in the vertex
 * shader. It is the CPU path of the core written again for the GPU:
 *   - skinning as SkinningJob (src/core/skinning): M = Σ w_j S_j over the
 *     non-zero weights, p = M p_bind, n = normalize(cof(M) n_bind) * sign(det M);
 *   - then each lattice the vertex belongs to, in the core's order, as
 *     FFDJob with toVolume/fromVolume and a blend weight (src/core/bezier):
 *     q = T^-1 p (bone space), local (s,t,u) = ((q - origin) · axis_a) / size_a,
 *     inside test, X = Σ B_i(s) B_j(t) B_k(u) P_ijk (factored sums over k,
 *     then j, then i, the basis by the triangular recurrence of bernstein.ts),
 *     q' = q + w (X - q), p' = T q'; normals by the blended Jacobian
 *     J_w = I + w (dX/dq - I): n' = normalize(cof(T) cof(J_w) cof(T^-1) n),
 *     times the sign of det J_w (and of det T det T^-1).
 *   - then, for a vertex of a limb that is reaching (or settling back), the
 *     body colliders' push (issue 10) as projectLimbRange in
 *     src/core/collide/limb.ts: up to GPU_COLLIDE_PASSES rounds over the
 *     colliders it does not ignore, each moving it to the margin outside the
 *     capsule it is inside. The CPU first culls colliders by the whole
 *     limb's box and its segments, and adds a second round with every
 *     collider when anything moved; a vertex shader sees one vertex, so here
 *     every collider is looked at (the box cull never leaves out a collider a
 *     vertex is in; the segment cull may, and the CPU's second round then
 *     takes it: the same result except when nothing else moved).
 * `gpuReferenceVertex` (reference.ts) is this code in TypeScript, line by
 * line, in float32; the tests compare the two (Chromium, SwiftShader) and the
 * reference with the core (Node).
 *
 * Why Bernstein and not the core's power-basis (Horner) form: in float32
 * Horner on monomials loses ~5e-4 of the box at degree 5 (team notes,
 * performance.md); the recurrence is stable at every degree, and needs no
 * per-frame basis change on the CPU. Why Σ B P and not the core's
 * displacement Σ B (P - R): the shader reads the control points as the core
 * stores them (one buffer for both paths); the rest grid would have to be
 * rebuilt per point. The price is float32 rounding of |P| (~1e-7 of the
 * bone's size) where the core is exact at rest; a lattice exactly at rest is
 * skipped, as the core skips it, so an idle character is exact.
 * Loops have constant bounds (MAX_DEGREE) and break early.
 */
import { ElasticFFDError } from '../../core/errors.ts';
import {
  F_AXES, F_COF_FROM, F_COF_TO, F_FROM, F_ORIGIN, F_SHIFT, F_TO, FRAME_TEXELS, GPU_INSIDE_HI, GPU_INSIDE_LO, MAX_DEGREE, GPU_MAX_LATTICES_PER_VERTEX,
  GPU_COLLIDE_PASSES, GPU_MAX_COLLIDERS,
} from './layout.ts';

export interface DeformChunkOptions {
  /** Skin influences read per vertex: 4 (effdJoints0/effdWeights0) or 8 (also effdJoints1/effdWeights1). */
  influences: 4 | 8;
  /** Compute normals (false for depth-only materials: shadows). */
  normals: boolean;
}

/** GLSL float literal of a JS number (always with a decimal point or exponent). */
function glslFloat(x: number): string {
  const s = String(x);
  return /[.eE]/.test(s) ? s : `${s}.0`;
}

/**
 * The deformation chunk: uniforms, attributes, globals `effdPosition` and
 * `effdNormal` (world space, model units) and `void effdDeform()`, which sets
 * them. It reads the attributes `position` and `normal` (bind space) and
 * expects the includer to declare them (three.js does). Insert it before
 * `void main()` and call `effdDeform()` first thing in main.
 */
export function deformChunk(options: DeformChunkOptions): string {
  const D = MAX_DEGREE;
  return /* glsl */ `
// ---- elastic-ffd GPU deformation (src/three/gpu/shader.ts) ----
#define EFFD_MAX_DEGREE ${D}
#define EFFD_INFLUENCES ${options.influences}
${options.normals ? '' : '#define EFFD_NO_NORMALS'}
uniform highp sampler2D effdSkin;   // 4 texels per bone: skin matrix columns, bind space -> world space
uniform highp sampler2D effdFrames; // ${FRAME_TEXELS} texels per lattice (src/three/gpu/layout.ts)
uniform highp sampler2D effdPoints; // LatticePack: headers [first texel, l, m, n], then control points, bone space
in vec4 effdJoints0;
in vec4 effdWeights0;
#if EFFD_INFLUENCES > 4
in vec4 effdJoints1;
in vec4 effdWeights1;
#endif
in vec4 effdLattices;     // lattice ids, ascending (the core's order); -1 after the last
in vec4 effdLatticeBlend; // w per lattice: p' = p + w (F(p) - p)
in vec4 effdLatticeShift; // W_d per lattice: weight on the lattice bone's descendants
#define EFFD_MAX_COLLIDERS ${GPU_MAX_COLLIDERS}
uniform vec4 effdColliderA[EFFD_MAX_COLLIDERS]; // body colliders: world end a (xyz), world radius (w)
uniform vec4 effdColliderB[EFFD_MAX_COLLIDERS]; // world end b (xyz)
uniform int effdColliderCount;                  // 0: no push
uniform float effdCollideMargin;                // world units
uniform int effdLimbsOn;                        // bit k: limb k is pushed this frame
in vec2 effdCollide; // x: 1 + the limb of the vertex (0: none), y: the colliders it ignores (bit c)

vec3 effdPosition; // world space, model units
vec3 effdNormal;   // world space, unit

vec4 effdTexel(highp sampler2D tex, int i) {
  int w = textureSize(tex, 0).x;
  return texelFetch(tex, ivec2(i % w, i / w), 0);
}

// Skin matrix columns of one influence, added with weight w (SkinningJob: zero weights skipped).
void effdInfluence(inout vec3 m0, inout vec3 m1, inout vec3 m2, inout vec3 m3, inout bool bound, float joint, float w) {
  if (w == 0.0) return;
  bound = true;
  int b = int(joint) * 4;
  m0 += w * effdTexel(effdSkin, b).xyz;
  m1 += w * effdTexel(effdSkin, b + 1).xyz;
  m2 += w * effdTexel(effdSkin, b + 2).xyz;
  m3 += w * effdTexel(effdSkin, b + 3).xyz;
}

// Bernstein basis B(i,n,x) and its derivative, i = 0..n, by the triangular recurrence
// (bernsteinBasisFrom in src/core/bezier/bernstein.ts): rows 0..n-1, the derivative
// from row n-1, one more step for row n.
void effdBasis(int n, float x, out float b[EFFD_MAX_DEGREE + 1], out float d[EFFD_MAX_DEGREE + 1]) {
  float y = 1.0 - x;
  for (int i = 0; i <= EFFD_MAX_DEGREE; i++) { b[i] = 0.0; d[i] = 0.0; }
  b[0] = 1.0;
  for (int j = 1; j < EFFD_MAX_DEGREE; j++) {
    if (j >= n) break;
    float saved = 0.0;
    for (int i = 0; i < EFFD_MAX_DEGREE; i++) {
      if (i >= j) break;
      float t = b[i];
      b[i] = saved + y * t;
      saved = x * t;
    }
    b[j] = saved;
  }
  float fn = float(n);
  d[0] = -fn * b[0];
  for (int i = 1; i < EFFD_MAX_DEGREE; i++) {
    if (i >= n) break;
    d[i] = fn * (b[i - 1] - b[i]);
  }
  d[n] = fn * b[n - 1];
  float saved = 0.0;
  for (int i = 0; i < EFFD_MAX_DEGREE; i++) {
    if (i >= n) break;
    float t = b[i];
    b[i] = saved + y * t;
    saved = x * t;
  }
  b[n] = saved;
}

// Lattice L with blend weight w: p (world space) and n (world space, unit) in place.
void effdLattice(int L, float w, float wd, inout vec3 p, inout vec3 n) {
  int f = L * ${FRAME_TEXELS};
  vec4 o = effdTexel(effdFrames, f + ${F_ORIGIN}); // box corner (bone space); w: 0 = lattice at rest
  if (o.w == 0.0) return;
  vec3 t0 = effdTexel(effdFrames, f + ${F_TO}).xyz, t1 = effdTexel(effdFrames, f + ${F_TO + 1}).xyz;
  vec3 t2 = effdTexel(effdFrames, f + ${F_TO + 2}).xyz, t3 = effdTexel(effdFrames, f + ${F_TO + 3}).xyz;
  vec3 sh = wd * effdTexel(effdFrames, f + ${F_SHIFT}).xyz; // the children's offset this vertex carries
  vec3 q = (t0 * p.x + t1 * p.y + t2 * p.z + t3) - sh; // world -> bone space, where the lattice was fitted
  vec4 a0 = effdTexel(effdFrames, f + ${F_AXES}), a1 = effdTexel(effdFrames, f + ${F_AXES + 1}), a2 = effdTexel(effdFrames, f + ${F_AXES + 2});
  vec3 r = q - o.xyz;
  float s = (r.x * a0.x + r.y * a0.y + r.z * a0.z) * a0.w;
  float t = (r.x * a1.x + r.y * a1.y + r.z * a1.z) * a1.w;
  float u = (r.x * a2.x + r.y * a2.y + r.z * a2.z) * a2.w;
  if (!(s >= ${glslFloat(GPU_INSIDE_LO)} && s <= ${glslFloat(GPU_INSIDE_HI)} && t >= ${glslFloat(GPU_INSIDE_LO)} && t <= ${glslFloat(GPU_INSIDE_HI)} && u >= ${glslFloat(GPU_INSIDE_LO)} && u <= ${glslFloat(GPU_INSIDE_HI)})) return;
  vec4 head = effdTexel(effdPoints, L);
  int l = int(head.y), m = int(head.z), nk = int(head.w);
  float bs[EFFD_MAX_DEGREE + 1], ds[EFFD_MAX_DEGREE + 1], bt[EFFD_MAX_DEGREE + 1], dt[EFFD_MAX_DEGREE + 1], bu[EFFD_MAX_DEGREE + 1], du[EFFD_MAX_DEGREE + 1];
  effdBasis(l, s, bs, ds);
  effdBasis(m, t, bt, dt);
  effdBasis(nk, u, bu, du);
  vec3 X = vec3(0.0), Xs = vec3(0.0), Xt = vec3(0.0), Xu = vec3(0.0);
  int idx = int(head.x);
  for (int i = 0; i <= EFFD_MAX_DEGREE; i++) {
    if (i > l) break;
    vec3 e = vec3(0.0), et = vec3(0.0), eu = vec3(0.0);
    for (int j = 0; j <= EFFD_MAX_DEGREE; j++) {
      if (j > m) break;
      vec3 c = vec3(0.0), cu = vec3(0.0);
      for (int k = 0; k <= EFFD_MAX_DEGREE; k++) {
        if (k > nk) break;
        vec3 P = effdTexel(effdPoints, idx).xyz;
        idx++;
        c += bu[k] * P;
        cu += du[k] * P;
      }
      e += bt[j] * c;
      et += dt[j] * c;
      eu += bt[j] * cu;
    }
    X += bs[i] * e;
    Xs += ds[i] * e;
    Xt += bs[i] * et;
    Xu += bs[i] * eu;
  }
  vec3 Q = q + w * (X - q) + sh; // the offset back on: the skeleton's translation, unchanged
  vec3 f0 = effdTexel(effdFrames, f + ${F_FROM}).xyz, f1 = effdTexel(effdFrames, f + ${F_FROM + 1}).xyz;
  vec3 f2 = effdTexel(effdFrames, f + ${F_FROM + 2}).xyz, f3 = effdTexel(effdFrames, f + ${F_FROM + 3}).xyz;
  p = f0 * Q.x + f1 * Q.y + f2 * Q.z + f3; // bone -> world space
#ifndef EFFD_NO_NORMALS
  // dX/dq = Xs S0^T + Xt S1^T + Xu S2^T with S_a = axis_a / size_a; blended: Jw = I + w (dX/dq - I). Jrc: row r, column c.
  vec3 S0 = a0.xyz * a0.w, S1 = a1.xyz * a1.w, S2 = a2.xyz * a2.w;
  float J00 = 1.0 + w * ((Xs.x * S0.x + Xt.x * S1.x + Xu.x * S2.x) - 1.0);
  float J01 = w * (Xs.x * S0.y + Xt.x * S1.y + Xu.x * S2.y);
  float J02 = w * (Xs.x * S0.z + Xt.x * S1.z + Xu.x * S2.z);
  float J10 = w * (Xs.y * S0.x + Xt.y * S1.x + Xu.y * S2.x);
  float J11 = 1.0 + w * ((Xs.y * S0.y + Xt.y * S1.y + Xu.y * S2.y) - 1.0);
  float J12 = w * (Xs.y * S0.z + Xt.y * S1.z + Xu.y * S2.z);
  float J20 = w * (Xs.z * S0.x + Xt.z * S1.x + Xu.z * S2.x);
  float J21 = w * (Xs.z * S0.y + Xt.z * S1.y + Xu.z * S2.y);
  float J22 = 1.0 + w * ((Xs.z * S0.z + Xt.z * S1.z + Xu.z * S2.z) - 1.0);
  // cofactor matrix K = det(Jw) Jw^-T (as the core's kernels)
  float K00 = J11 * J22 - J12 * J21, K01 = J12 * J20 - J10 * J22, K02 = J10 * J21 - J11 * J20;
  float K10 = J02 * J21 - J01 * J22, K11 = J00 * J22 - J02 * J20, K12 = J01 * J20 - J00 * J21;
  float K20 = J01 * J12 - J02 * J11, K21 = J02 * J10 - J00 * J12, K22 = J00 * J11 - J01 * J10;
  float det = J00 * K00 + J01 * K01 + J02 * K02;
  vec4 A0 = effdTexel(effdFrames, f + ${F_COF_TO}); // w: sign(det(to) det(from))
  vec3 A1 = effdTexel(effdFrames, f + ${F_COF_TO + 1}).xyz, A2 = effdTexel(effdFrames, f + ${F_COF_TO + 2}).xyz;
  vec3 n1 = A0.xyz * n.x + A1 * n.y + A2 * n.z; // world -> bone space (normals)
  vec3 n2 = vec3(K00 * n1.x + K01 * n1.y + K02 * n1.z, K10 * n1.x + K11 * n1.y + K12 * n1.z, K20 * n1.x + K21 * n1.y + K22 * n1.z);
  vec3 B0 = effdTexel(effdFrames, f + ${F_COF_FROM}).xyz, B1 = effdTexel(effdFrames, f + ${F_COF_FROM + 1}).xyz, B2 = effdTexel(effdFrames, f + ${F_COF_FROM + 2}).xyz;
  vec3 n3 = B0 * n2.x + B1 * n2.y + B2 * n2.z; // bone -> world space (normals)
  float len = sqrt(n3.x * n3.x + n3.y * n3.y + n3.z * n3.z);
  if (len > 0.0) n = n3 * ((det < 0.0 ? -A0.w : A0.w) / len);
#endif
}

// A unit vector perpendicular to the axis e (Colliders.distanceAt, a point on the axis: fixed, so repeatable).
vec3 effdAxisPerp(vec3 e) {
  vec3 q;
  if (abs(e.x) < 0.9 * sqrt(e.x * e.x + e.y * e.y + e.z * e.z) || (e.x == 0.0 && e.y == 0.0 && e.z == 0.0)) {
    q = vec3(0.0, e.z, -e.y);
    if (q.y == 0.0 && q.z == 0.0) q = vec3(1.0, 0.0, 0.0);
  } else q = vec3(-e.z, 0.0, e.x);
  float l = sqrt(q.x * q.x + q.y * q.y + q.z * q.z);
  return q / l;
}

// The body colliders' push of a reaching limb's vertex p (world space), in place (projectLimbRange).
void effdPush(inout vec3 p) {
  int limb = int(effdCollide.x + 0.5) - 1;
  if (limb < 0 || effdColliderCount == 0 || ((effdLimbsOn >> limb) & 1) == 0) return;
  int skip = int(effdCollide.y + 0.5);
  float m = effdCollideMargin;
  for (int pass = 0; pass < ${GPU_COLLIDE_PASSES}; pass++) {
    bool again = false;
    for (int c = 0; c < EFFD_MAX_COLLIDERS; c++) {
      if (c >= effdColliderCount) break;
      if (((skip >> c) & 1) != 0) continue;
      vec4 A = effdColliderA[c];
      vec3 e = effdColliderB[c].xyz - A.xyz;
      float ee = e.x * e.x + e.y * e.y + e.z * e.z;
      vec3 r = p - A.xyz;
      float t = ee > 0.0 ? (r.x * e.x + r.y * e.y + r.z * e.z) / ee : 0.0;
      t = t < 0.0 ? 0.0 : t > 1.0 ? 1.0 : t;
      vec3 d = p - (A.xyz + t * e);
      float len = sqrt(d.x * d.x + d.y * d.y + d.z * d.z);
      float dist = len - A.w; // signed distance to the capsule, < 0 inside
      if (dist < 0.0) {
        vec3 nrm = len > 1e-12 ? d / len : effdAxisPerp(e);
        p += (m - dist) * nrm;
        again = true;
      }
    }
    if (!again) break;
  }
}

void effdDeform() {
  vec3 pos = vec3(position); // bind space
  vec3 m0 = vec3(0.0), m1 = vec3(0.0), m2 = vec3(0.0), m3 = vec3(0.0);
  bool bound = false; // some weight non-zero (always, after normalizeSkinWeights)
  effdInfluence(m0, m1, m2, m3, bound, effdJoints0.x, effdWeights0.x);
  effdInfluence(m0, m1, m2, m3, bound, effdJoints0.y, effdWeights0.y);
  effdInfluence(m0, m1, m2, m3, bound, effdJoints0.z, effdWeights0.z);
  effdInfluence(m0, m1, m2, m3, bound, effdJoints0.w, effdWeights0.w);
#if EFFD_INFLUENCES > 4
  effdInfluence(m0, m1, m2, m3, bound, effdJoints1.x, effdWeights1.x);
  effdInfluence(m0, m1, m2, m3, bound, effdJoints1.y, effdWeights1.y);
  effdInfluence(m0, m1, m2, m3, bound, effdJoints1.z, effdWeights1.z);
  effdInfluence(m0, m1, m2, m3, bound, effdJoints1.w, effdWeights1.w);
#endif
  vec3 p = pos;
  vec3 n = vec3(normal);
  if (bound) {
    p = m0 * pos.x + m1 * pos.y + m2 * pos.z + m3; // bind -> world space
#ifndef EFFD_NO_NORMALS
    // cofactor columns c1 x c2, c2 x c0, c0 x c1 (= det(M) M^-T), as SkinningJob
    vec3 ca = vec3(m1.y * m2.z - m1.z * m2.y, m1.z * m2.x - m1.x * m2.z, m1.x * m2.y - m1.y * m2.x);
    vec3 cb = vec3(m2.y * m0.z - m2.z * m0.y, m2.z * m0.x - m2.x * m0.z, m2.x * m0.y - m2.y * m0.x);
    vec3 cc = vec3(m0.y * m1.z - m0.z * m1.y, m0.z * m1.x - m0.x * m1.z, m0.x * m1.y - m0.y * m1.x);
    float det = m0.x * ca.x + m0.y * ca.y + m0.z * ca.z;
    vec3 r = vec3(ca.x * n.x + cb.x * n.y + cc.x * n.z, ca.y * n.x + cb.y * n.y + cc.y * n.z, ca.z * n.x + cb.z * n.y + cc.z * n.z);
    float len = sqrt(r.x * r.x + r.y * r.y + r.z * r.z);
    if (len > 0.0 && det != 0.0) n = r * ((det < 0.0 ? -1.0 : 1.0) / len);
#endif
  }
  for (int k = 0; k < ${GPU_MAX_LATTICES_PER_VERTEX}; k++) {
    float id = effdLattices[k];
    if (id < 0.0) break;
    effdLattice(int(id), effdLatticeBlend[k], effdLatticeShift[k], p, n);
  }
  effdPush(p);
  effdPosition = p;
  effdNormal = n;
}
// ---- end of elastic-ffd GPU deformation ----
`;
}

const MAIN = 'void main() {';

function replaceInclude(src: string, chunk: string, by: string): string {
  const inc = `#include <${chunk}>`;
  return src.split(inc).join(by);
}

/**
 * Patches a three.js built-in material's vertex shader source (what
 * `onBeforeCompile` receives): the deformation chunk before main, a call to
 * `effdDeform()` first in main, `begin_vertex` (the object-space position
 * three transforms) and `beginnormal_vertex` (the object-space normal) read
 * its results. The mesh's matrixWorld must be the identity (the results are
 * world space). three's skinning chunks stay and do nothing on a plain Mesh.
 * Normals are computed only if the shader uses `beginnormal_vertex` (or as
 * `normals` says: false for depth-only shaders).
 */
export function patchVertexShader(src: string, influences: 4 | 8, where = 'material', normals = src.includes('#include <beginnormal_vertex>')): string {
  if (!src.includes(MAIN)) throw new ElasticFFDError(`${where}.vertexShader`, `expected a three.js vertex shader with "${MAIN}" to patch`);
  if (!src.includes('#include <begin_vertex>')) throw new ElasticFFDError(`${where}.vertexShader`, 'expected a three.js vertex shader that includes <begin_vertex> (a built-in mesh material)');
  let out = src.replace(MAIN, `${deformChunk({ influences, normals })}\n${MAIN}\n\teffdDeform();\n`);
  out = replaceInclude(out, 'beginnormal_vertex', 'vec3 objectNormal = effdNormal;\n#ifdef USE_TANGENT\n\tvec3 objectTangent = vec3( tangent.xyz );\n#endif');
  out = replaceInclude(out, 'begin_vertex', 'vec3 transformed = effdPosition;\n#ifdef USE_ALPHAHASH\n\tvPosition = vec3( position );\n#endif');
  return out;
}

/** A stand-alone vertex shader around the chunk: the shader the compile check and the tests build. */
export function standaloneVertexShader(options: DeformChunkOptions, body = 'gl_Position = vec4(effdPosition + effdNormal, 1.0);', chunk = deformChunk(options)): string {
  return `#version 300 es
precision highp float;
precision highp int;
precision highp sampler2D;
in vec3 position;
in vec3 normal;
${chunk}
void main() {
  effdDeform();
  ${body}
}
`;
}

const TRIVIAL_FRAGMENT = `#version 300 es
precision highp float;
out vec4 color;
void main() { color = vec4(1.0); }
`;

/** The info log with each reported line number followed by that source line. */
function explainLog(log: string, source: string): string {
  const lines = source.split('\n');
  const out: string[] = [];
  for (const entry of log.split('\n')) {
    if (!entry.trim()) continue;
    out.push(entry.trim());
    const m = /(?:ERROR|WARNING):\s*\d+:(\d+)/.exec(entry);
    if (m) {
      const n = Number(m[1]);
      if (n >= 1 && n <= lines.length) out.push(`    line ${n}: ${lines[n - 1].trim()}`);
    }
  }
  return out.join('\n');
}

/**
 * Compiles and links `vertexSource` (default: the deformation chunk in a
 * stand-alone shader) with a trivial fragment shader on a WebGL2 context and
 * throws an ElasticFFDError naming the shader, with the driver's log and the
 * offending source lines, if it fails. Deletes what it created.
 */
export function checkDeformShader(gl: WebGL2RenderingContext, vertexSource: string = standaloneVertexShader({ influences: 8, normals: true })): void {
  const where = 'elastic-ffd GPU deformation shader';
  const vs = gl.createShader(gl.VERTEX_SHADER), fs = gl.createShader(gl.FRAGMENT_SHADER), prog = gl.createProgram();
  if (!vs || !fs || !prog) throw new ElasticFFDError(where, 'could not create a shader or program (is the WebGL context lost?)');
  try {
    gl.shaderSource(vs, vertexSource);
    gl.compileShader(vs);
    if (!gl.getShaderParameter(vs, gl.COMPILE_STATUS)) {
      throw new ElasticFFDError(where, `vertex shader does not compile:\n${explainLog(gl.getShaderInfoLog(vs) ?? '', vertexSource)}`);
    }
    gl.shaderSource(fs, TRIVIAL_FRAGMENT);
    gl.compileShader(fs);
    gl.attachShader(prog, vs);
    gl.attachShader(prog, fs);
    gl.linkProgram(prog);
    if (!gl.getProgramParameter(prog, gl.LINK_STATUS)) {
      throw new ElasticFFDError(where, `program does not link:\n${gl.getProgramInfoLog(prog) ?? ''}`);
    }
  } finally {
    gl.deleteProgram(prog);
    gl.deleteShader(vs);
    gl.deleteShader(fs);
  }
}
