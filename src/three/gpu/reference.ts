/**
 * The CPU reference of the GPU deformation: `effdDeform()` of shader.ts in
 * TypeScript, line by line, the way three.js's `SkinnedMesh.applyBoneTransform`
 * mirrors its skinning chunk (the colliders' push included). Same inputs (the uploaded arrays, GPUDeformInputs),
 * same order of operations, same basis recurrence, and float32 arithmetic:
 * every operation is rounded with Math.fround, which is exact IEEE binary32
 * (a product or sum of two float32 values is exact or once-rounded in float64,
 * so rounding it again to float32 is the correctly rounded float32 result).
 * A GPU may still differ by an ulp here and there (fused multiply-add, its
 * own sqrt and division); the browser test measures how much.
 *
 * The tests use it twice: in Node against the core's CPU path
 * (`Character.positions` / `normals`), and in Chromium against what the
 * shader actually wrote. It is an oracle, not a fast path (~1-2 M vertices/s).
 * Allocation-free (module scratch; not re-entrant).
 */
import {
  F_AXES, F_COF_FROM, F_COF_TO, F_FROM, F_ORIGIN, F_SHIFT, F_TO, FRAME_TEXELS, GPU_INSIDE_HI, GPU_INSIDE_LO, MAX_DEGREE, GPU_MAX_LATTICES_PER_VERTEX,
  GPU_COLLIDE_PASSES, GPU_MAX_COLLIDERS, type GPUDeformInputs,
} from './layout.ts';

const f = Math.fround;
const W = MAX_DEGREE + 1;
// Float32Array scratch: a store rounds to float32, as a GLSL float variable holds it.
const BS = new Float32Array(W), DS = new Float32Array(W), BT = new Float32Array(W), DT = new Float32Array(W), BU = new Float32Array(W), DU = new Float32Array(W);
/** Skin matrix columns m0..m3 (xyz each), then the vertex state p (xyz) and n (xyz). */
const M = new Float32Array(12);
const PN = new Float32Array(6);

/** a.x*b.x + a.y*b.y + a.z*b.z in float32, left to right (GLSL's order). */
function dot3(ax: number, ay: number, az: number, bx: number, by: number, bz: number): number {
  return f(f(f(ax * bx) + f(ay * by)) + f(az * bz));
}

/**
 * effdBasis: B(i,n,x) into b, d/dx into d, i = 0..n. A deliberate mirror of
 * the core's one basis (bernsteinBasisFrom in src/core/bezier/bernstein.ts) in
 * float32 and with the shader's fixed loop bounds; reference.test.ts holds it
 * to the core's basis.
 */
export function gpuReferenceBasis(n: number, x: number, b: Float32Array, d: Float32Array): void {
  const y = f(1 - x);
  b.fill(0);
  d.fill(0);
  b[0] = 1;
  for (let j = 1; j < MAX_DEGREE; j++) {
    if (j >= n) break;
    let saved = 0;
    for (let i = 0; i < MAX_DEGREE; i++) {
      if (i >= j) break;
      const t = b[i];
      b[i] = f(saved + f(y * t));
      saved = f(x * t);
    }
    b[j] = saved;
  }
  const fn = n;
  d[0] = f(-fn * b[0]);
  for (let i = 1; i < MAX_DEGREE; i++) {
    if (i >= n) break;
    d[i] = f(fn * f(b[i - 1] - b[i]));
  }
  d[n] = f(fn * b[n - 1]);
  let saved = 0;
  for (let i = 0; i < MAX_DEGREE; i++) {
    if (i >= n) break;
    const t = b[i];
    b[i] = f(saved + f(y * t));
    saved = f(x * t);
  }
  b[n] = saved;
}

/** effdInfluence: adds w times the skin matrix columns of `joint` to M. */
function influence(skin: Float32Array, joint: number, w: number): boolean {
  if (w === 0) return false;
  const b = 4 * (joint * 4); // texel b = joint * 4, column c at texel b + c
  for (let c = 0; c < 4; c++) {
    for (let r = 0; r < 3; r++) M[3 * c + r] = f(M[3 * c + r] + f(w * skin[b + 4 * c + r]));
  }
  return true;
}

/** effdLattice: lattice L with blend w and descendant weight wd on the state PN (world space), in place. */
function lattice(inp: GPUDeformInputs, L: number, w: number, wd: number): void {
  const F = inp.frames, P = inp.points;
  const fb = 4 * (L * FRAME_TEXELS); // float offset of the lattice's first frame texel
  const o = fb + 4 * F_ORIGIN;
  if (F[o + 3] === 0) return; // at rest
  const px = PN[0], py = PN[1], pz = PN[2];
  const t = fb + 4 * F_TO;
  // q = t0 * p.x + t1 * p.y + t2 * p.z + t3 (world -> bone space)
  // minus wd times the children's offset: the lattice sees the vertex where it was fitted
  const sh = fb + 4 * F_SHIFT, shx = f(wd * F[sh]), shy = f(wd * F[sh + 1]), shz = f(wd * F[sh + 2]);
  const qx = f(f(dot3(F[t], F[t + 4], F[t + 8], px, py, pz) + F[t + 12]) - shx);
  const qy = f(f(dot3(F[t + 1], F[t + 5], F[t + 9], px, py, pz) + F[t + 13]) - shy);
  const qz = f(f(dot3(F[t + 2], F[t + 6], F[t + 10], px, py, pz) + F[t + 14]) - shz);
  const a = fb + 4 * F_AXES; // a0 at a, a1 at a + 4, a2 at a + 8; w = 1/size
  const rx = f(qx - F[o]), ry = f(qy - F[o + 1]), rz = f(qz - F[o + 2]);
  const s = f(dot3(rx, ry, rz, F[a], F[a + 1], F[a + 2]) * F[a + 3]);
  const tt = f(dot3(rx, ry, rz, F[a + 4], F[a + 5], F[a + 6]) * F[a + 7]);
  const u = f(dot3(rx, ry, rz, F[a + 8], F[a + 9], F[a + 10]) * F[a + 11]);
  const lo = GPU_INSIDE_LO, hi = GPU_INSIDE_HI;
  if (!(s >= lo && s <= hi && tt >= lo && tt <= hi && u >= lo && u <= hi)) return;
  const h = 4 * L; // LatticePack header texel L: [first, l, m, n]
  const l = P[h + 1], m = P[h + 2], nk = P[h + 3];
  gpuReferenceBasis(l, s, BS, DS);
  gpuReferenceBasis(m, tt, BT, DT);
  gpuReferenceBasis(nk, u, BU, DU);
  let Xx = 0, Xy = 0, Xz = 0, Xsx = 0, Xsy = 0, Xsz = 0, Xtx = 0, Xty = 0, Xtz = 0, Xux = 0, Xuy = 0, Xuz = 0;
  let idx = P[h];
  for (let i = 0; i <= MAX_DEGREE; i++) {
    if (i > l) break;
    let ex = 0, ey = 0, ez = 0, etx = 0, ety = 0, etz = 0, eux = 0, euy = 0, euz = 0;
    for (let j = 0; j <= MAX_DEGREE; j++) {
      if (j > m) break;
      let cx = 0, cy = 0, cz = 0, cux = 0, cuy = 0, cuz = 0;
      for (let k = 0; k <= MAX_DEGREE; k++) {
        if (k > nk) break;
        const pp = 4 * idx;
        const Px = P[pp], Py = P[pp + 1], Pz = P[pp + 2];
        idx++;
        const b = BU[k], d = DU[k];
        cx = f(cx + f(b * Px)); cy = f(cy + f(b * Py)); cz = f(cz + f(b * Pz));
        cux = f(cux + f(d * Px)); cuy = f(cuy + f(d * Py)); cuz = f(cuz + f(d * Pz));
      }
      const b = BT[j], d = DT[j];
      ex = f(ex + f(b * cx)); ey = f(ey + f(b * cy)); ez = f(ez + f(b * cz));
      etx = f(etx + f(d * cx)); ety = f(ety + f(d * cy)); etz = f(etz + f(d * cz));
      eux = f(eux + f(b * cux)); euy = f(euy + f(b * cuy)); euz = f(euz + f(b * cuz));
    }
    const b = BS[i], d = DS[i];
    Xx = f(Xx + f(b * ex)); Xy = f(Xy + f(b * ey)); Xz = f(Xz + f(b * ez));
    Xsx = f(Xsx + f(d * ex)); Xsy = f(Xsy + f(d * ey)); Xsz = f(Xsz + f(d * ez));
    Xtx = f(Xtx + f(b * etx)); Xty = f(Xty + f(b * ety)); Xtz = f(Xtz + f(b * etz));
    Xux = f(Xux + f(b * eux)); Xuy = f(Xuy + f(b * euy)); Xuz = f(Xuz + f(b * euz));
  }
  // Q = q + w (X - q), then p = f0 * Q.x + f1 * Q.y + f2 * Q.z + f3 (bone -> world space)
  const Qx = f(f(qx + f(w * f(Xx - qx))) + shx), Qy = f(f(qy + f(w * f(Xy - qy))) + shy), Qz = f(f(qz + f(w * f(Xz - qz))) + shz);
  const fr = fb + 4 * F_FROM;
  PN[0] = f(dot3(F[fr], F[fr + 4], F[fr + 8], Qx, Qy, Qz) + F[fr + 12]);
  PN[1] = f(dot3(F[fr + 1], F[fr + 5], F[fr + 9], Qx, Qy, Qz) + F[fr + 13]);
  PN[2] = f(dot3(F[fr + 2], F[fr + 6], F[fr + 10], Qx, Qy, Qz) + F[fr + 14]);

  // normals: Jw = I + w (dX/dq - I), dX/dq = Xs S0^T + Xt S1^T + Xu S2^T, S_a = axis_a / size_a
  const S0x = f(F[a] * F[a + 3]), S0y = f(F[a + 1] * F[a + 3]), S0z = f(F[a + 2] * F[a + 3]);
  const S1x = f(F[a + 4] * F[a + 7]), S1y = f(F[a + 5] * F[a + 7]), S1z = f(F[a + 6] * F[a + 7]);
  const S2x = f(F[a + 8] * F[a + 11]), S2y = f(F[a + 9] * F[a + 11]), S2z = f(F[a + 10] * F[a + 11]);
  const J00 = f(1 + f(w * f(dot3(Xsx, Xtx, Xux, S0x, S1x, S2x) - 1)));
  const J01 = f(w * dot3(Xsx, Xtx, Xux, S0y, S1y, S2y));
  const J02 = f(w * dot3(Xsx, Xtx, Xux, S0z, S1z, S2z));
  const J10 = f(w * dot3(Xsy, Xty, Xuy, S0x, S1x, S2x));
  const J11 = f(1 + f(w * f(dot3(Xsy, Xty, Xuy, S0y, S1y, S2y) - 1)));
  const J12 = f(w * dot3(Xsy, Xty, Xuy, S0z, S1z, S2z));
  const J20 = f(w * dot3(Xsz, Xtz, Xuz, S0x, S1x, S2x));
  const J21 = f(w * dot3(Xsz, Xtz, Xuz, S0y, S1y, S2y));
  const J22 = f(1 + f(w * f(dot3(Xsz, Xtz, Xuz, S0z, S1z, S2z) - 1)));
  const K00 = f(f(J11 * J22) - f(J12 * J21)), K01 = f(f(J12 * J20) - f(J10 * J22)), K02 = f(f(J10 * J21) - f(J11 * J20));
  const K10 = f(f(J02 * J21) - f(J01 * J22)), K11 = f(f(J00 * J22) - f(J02 * J20)), K12 = f(f(J01 * J20) - f(J00 * J21));
  const K20 = f(f(J01 * J12) - f(J02 * J11)), K21 = f(f(J02 * J10) - f(J00 * J12)), K22 = f(f(J00 * J11) - f(J01 * J10));
  const det = dot3(J00, J01, J02, K00, K01, K02);
  const A = fb + 4 * F_COF_TO, B = fb + 4 * F_COF_FROM;
  const nx = PN[3], ny = PN[4], nz = PN[5];
  const n1x = dot3(F[A], F[A + 4], F[A + 8], nx, ny, nz);
  const n1y = dot3(F[A + 1], F[A + 5], F[A + 9], nx, ny, nz);
  const n1z = dot3(F[A + 2], F[A + 6], F[A + 10], nx, ny, nz);
  const n2x = dot3(K00, K01, K02, n1x, n1y, n1z), n2y = dot3(K10, K11, K12, n1x, n1y, n1z), n2z = dot3(K20, K21, K22, n1x, n1y, n1z);
  const n3x = dot3(F[B], F[B + 4], F[B + 8], n2x, n2y, n2z);
  const n3y = dot3(F[B + 1], F[B + 5], F[B + 9], n2x, n2y, n2z);
  const n3z = dot3(F[B + 2], F[B + 6], F[B + 10], n2x, n2y, n2z);
  const len = f(Math.sqrt(dot3(n3x, n3y, n3z, n3x, n3y, n3z)));
  if (len > 0) {
    const k = f((det < 0 ? -F[A + 3] : F[A + 3]) / len);
    PN[3] = f(n3x * k); PN[4] = f(n3y * k); PN[5] = f(n3z * k);
  }
}

const TINY = f(1e-12), NINE_TENTHS = f(0.9);

/** effdAxisPerp: a unit vector perpendicular to the axis (ex, ey, ez), into PUSH[0..2]. */
function axisPerp(ex: number, ey: number, ez: number): void {
  let qx: number, qy: number, qz: number;
  if (Math.abs(ex) < f(NINE_TENTHS * f(Math.sqrt(dot3(ex, ey, ez, ex, ey, ez)))) || (ex === 0 && ey === 0 && ez === 0)) {
    qx = 0; qy = ez; qz = f(-ey);
    if (qy === 0 && qz === 0) { qx = 1; qy = 0; qz = 0; }
  } else { qx = f(-ez); qy = 0; qz = ex; }
  const l = f(Math.sqrt(dot3(qx, qy, qz, qx, qy, qz)));
  PUSH[0] = f(qx / l); PUSH[1] = f(qy / l); PUSH[2] = f(qz / l);
}
const PUSH = new Float32Array(3);

/** effdPush: the body colliders' push of vertex v's position PN[0..2] (world space), in place. */
function push(inp: GPUDeformInputs, v: number): void {
  const col = inp.collide, A = inp.colliderA, B = inp.colliderB;
  if (!col || !A || !B) return;
  const limb = col[2 * v] - 1, count = inp.colliderCount ?? 0;
  if (limb < 0 || count === 0 || (((inp.limbsOn ?? 0) >> limb) & 1) === 0) return;
  const skip = col[2 * v + 1], m = f(inp.collideMargin ?? 0);
  let px = PN[0], py = PN[1], pz = PN[2];
  for (let pass = 0; pass < GPU_COLLIDE_PASSES; pass++) {
    let again = false;
    for (let c = 0; c < GPU_MAX_COLLIDERS; c++) {
      if (c >= count) break;
      if (((skip >> c) & 1) !== 0) continue;
      const ax = A[4 * c], ay = A[4 * c + 1], az = A[4 * c + 2], radius = A[4 * c + 3];
      const ex = f(B[4 * c] - ax), ey = f(B[4 * c + 1] - ay), ez = f(B[4 * c + 2] - az);
      const ee = dot3(ex, ey, ez, ex, ey, ez);
      const rx = f(px - ax), ry = f(py - ay), rz = f(pz - az);
      let t = ee > 0 ? f(dot3(rx, ry, rz, ex, ey, ez) / ee) : 0;
      t = t < 0 ? 0 : t > 1 ? 1 : t;
      const dx = f(px - f(ax + f(t * ex))), dy = f(py - f(ay + f(t * ey))), dz = f(pz - f(az + f(t * ez)));
      const len = f(Math.sqrt(dot3(dx, dy, dz, dx, dy, dz)));
      const dist = f(len - radius);
      if (dist < 0) {
        if (len > TINY) { PUSH[0] = f(dx / len); PUSH[1] = f(dy / len); PUSH[2] = f(dz / len); } else axisPerp(ex, ey, ez);
        const k = f(m - dist);
        px = f(px + f(k * PUSH[0])); py = f(py + f(k * PUSH[1])); pz = f(pz + f(k * PUSH[2]));
        again = true;
      }
    }
    if (!again) break;
  }
  PN[0] = px; PN[1] = py; PN[2] = pz;
}

/**
 * The GPU's result for one vertex: out[0..2] = world-space position (model
 * units), out[3..5] = world-space unit normal. Returns out.
 */
export function gpuReferenceVertex<T extends Float32Array | Float64Array | number[]>(out: T, inputs: GPUDeformInputs, vertex: number): T {
  const pos = inputs.bindPositions, nrm = inputs.bindNormals, J = inputs.joints, Wt = inputs.weights, skin = inputs.skin;
  const o3 = 3 * vertex, o8 = 8 * vertex;
  const x = pos[o3], y = pos[o3 + 1], z = pos[o3 + 2];
  M.fill(0);
  let bound = false;
  const slots = inputs.influences;
  for (let s = 0; s < slots; s++) if (influence(skin, J[o8 + s], Wt[o8 + s])) bound = true;
  PN[0] = x; PN[1] = y; PN[2] = z;
  PN[3] = nrm[o3]; PN[4] = nrm[o3 + 1]; PN[5] = nrm[o3 + 2];
  if (bound) {
    const nx = PN[3], ny = PN[4], nz = PN[5];
    // p = m0 * pos.x + m1 * pos.y + m2 * pos.z + m3 (bind -> world space)
    for (let r = 0; r < 3; r++) PN[r] = f(dot3(M[r], M[3 + r], M[6 + r], x, y, z) + M[9 + r]);
    const m0x = M[0], m0y = M[1], m0z = M[2], m1x = M[3], m1y = M[4], m1z = M[5], m2x = M[6], m2y = M[7], m2z = M[8];
    const cax = f(f(m1y * m2z) - f(m1z * m2y)), cay = f(f(m1z * m2x) - f(m1x * m2z)), caz = f(f(m1x * m2y) - f(m1y * m2x));
    const cbx = f(f(m2y * m0z) - f(m2z * m0y)), cby = f(f(m2z * m0x) - f(m2x * m0z)), cbz = f(f(m2x * m0y) - f(m2y * m0x));
    const ccx = f(f(m0y * m1z) - f(m0z * m1y)), ccy = f(f(m0z * m1x) - f(m0x * m1z)), ccz = f(f(m0x * m1y) - f(m0y * m1x));
    const det = dot3(m0x, m0y, m0z, cax, cay, caz);
    const rx = dot3(cax, cbx, ccx, nx, ny, nz), ry = dot3(cay, cby, ccy, nx, ny, nz), rz = dot3(caz, cbz, ccz, nx, ny, nz);
    const len = f(Math.sqrt(dot3(rx, ry, rz, rx, ry, rz)));
    if (len > 0 && det !== 0) {
      const k = f((det < 0 ? -1 : 1) / len);
      PN[3] = f(rx * k); PN[4] = f(ry * k); PN[5] = f(rz * k);
    }
  }
  const ids = inputs.latticeIds, bl = inputs.latticeBlend, sw = inputs.latticeShift, K = GPU_MAX_LATTICES_PER_VERTEX;
  for (let k = 0; k < K; k++) {
    const id = ids[K * vertex + k];
    if (id < 0) break;
    lattice(inputs, id, bl[K * vertex + k], sw[K * vertex + k]);
  }
  push(inputs, vertex);
  for (let i = 0; i < 6; i++) out[i] = PN[i];
  return out;
}

const ONE = new Float32Array(6);

/** gpuReferenceVertex for every vertex: positions and normals, 3 per vertex (world space). */
export function gpuReferenceDeform(positions: Float32Array, normals: Float32Array, inputs: GPUDeformInputs): void {
  const n = inputs.bindPositions.length / 3;
  for (let v = 0; v < n; v++) {
    gpuReferenceVertex(ONE, inputs, v);
    positions[3 * v] = ONE[0]; positions[3 * v + 1] = ONE[1]; positions[3 * v + 2] = ONE[2];
    normals[3 * v] = ONE[3]; normals[3 * v + 1] = ONE[4]; normals[3 * v + 2] = ONE[5];
  }
}
