/**
 * Trivariate Bézier volumes (Sederberg & Parry 1986 FFD) over an oriented box.
 *
 * A volume lives in one space, "the volume's space" (for a bone lattice: that
 * bone's space, model units). The box has a corner `origin`, three orthonormal
 * `axes` and an extent `size` per axis. A point p has local coordinates
 *   (s,t,u)_a = ((p - origin) · axis_a) / size_a,
 * and maps to X(s,t,u) = Σ_i Σ_j Σ_k B(i,l,s) B(j,m,t) B(k,n,u) P[i][j][k].
 * Control points are in the volume's space, flat, index
 *   ((i*(m+1) + j)*(n+1) + k)*3 + axis.
 * The rest lattice is the regular grid P = origin + Σ_a (idx_a/deg_a) size_a axis_a;
 * by the linear precision of Bernstein polynomials the map is then the identity.
 *
 * Points outside the box are left unchanged (as in the paper). "Inside" is
 * -tol <= s,t,u <= 1 + tol with tol = FFD_INSIDE_TOLERANCE (1e-9 of the box
 * size), so points exactly on a face, or a rounding error away from it, ARE
 * deformed; local coordinates are never clamped (the polynomial is smooth
 * across the tolerance band). The map is discontinuous at the box faces unless
 * the boundary control points stay at rest; that is the user's choice.
 *
 * The functions here are the reference-grade float64 path: one point at a
 * time, Bernstein basis, factored tensor sums (sum over k, then j, then i),
 * allocation-free (module-owned scratch, single-threaded). Batches go through
 * `FFDJob` (job.ts), which has the fast kernels.
 */
import { ElasticFFDError, assertFiniteArray } from '../errors.ts';
import type { Vec3 } from '../math/index.ts';
import type { Degree3 } from '../rig/types.ts';
import { MAX_DEGREE, assertDegree, bernsteinBasisFrom, tripleSum } from './bernstein.ts';
import { cofactor as cofactor3 } from '../math/mat3.ts';

export type { Degree3 };

export interface BezierVolume {
  /** l, m, n: degree along axis 0, 1, 2, each 1..8 (control points per axis = degree + 1). */
  degree: Degree3;
  /** 3: box corner, in the volume's space. */
  origin: Float64Array;
  /** 9: three orthonormal axes as rows (axis0 xyz, axis1 xyz, axis2 xyz), volume's space. */
  axes: Float64Array;
  /** 3: box extent along each axis, > 0, volume's units. */
  size: Float64Array;
  /** 3 * (l+1)(m+1)(n+1), index ((i*(m+1)+j)*(n+1)+k)*3+a, in the volume's space. Float32Array for the GPU-shared fast path. */
  controlPoints: Float64Array | Float32Array;
}

export interface VolumeOptions {
  degree: Degree3;
  origin: ArrayLike<number>;
  size: ArrayLike<number>;
  /** 9 numbers, the axes as rows; default the coordinate axes. Must be orthonormal to 1e-6 (then re-orthonormalised exactly). */
  axes?: ArrayLike<number>;
  /** 3 * controlPointCount(degree) numbers; default the rest lattice. Copied. */
  controlPoints?: ArrayLike<number>;
  /** Element type of `controlPoints`: 'f64' (default) or 'f32'. */
  precision?: 'f64' | 'f32';
}

export const VOLUME_DEFAULTS = {
  axes: [1, 0, 0, 0, 1, 0, 0, 0, 1] as readonly number[],
  precision: 'f64' as 'f64' | 'f32',
};

/** Inside tolerance in local coordinates (a fraction of the box size along each axis). */
export const FFD_INSIDE_TOLERANCE = 1e-9;
/** How far from orthonormal (|a_i · a_j - δ_ij|) the axes of a volume may be. */
export const AXES_TOLERANCE = 1e-6;

/** (l+1)(m+1)(n+1). Does not validate. */
export function controlPointCount(degree: Degree3): number {
  return (degree[0] + 1) * (degree[1] + 1) * (degree[2] + 1);
}

/** Flat index (of the x coordinate) of control point [i][j][k]. */
export function controlPointIndex(degree: Degree3, i: number, j: number, k: number): number {
  return ((i * (degree[1] + 1) + j) * (degree[2] + 1) + k) * 3;
}

/**
 * Location of a field below `where`: 'volume' + 'size' -> 'volume.size'; a
 * file-style prefix ending in ':' gives 'lattice.json: size'.
 */
export function fieldAt(where: string, field: string): string {
  if (where === '') return field;
  return where.endsWith(':') ? `${where.slice(0, -1)}: ${field}` : `${where}.${field}`;
}

function checkDegree(where: string, degree: unknown): asserts degree is Degree3 {
  if (!Array.isArray(degree) || degree.length !== 3) {
    throw new ElasticFFDError(fieldAt(where, `degree`), `expected [l, m, n], three integers from 1 to ${MAX_DEGREE}, got ${JSON.stringify(degree)}`);
  }
  for (let a = 0; a < 3; a++) assertDegree(fieldAt(where, `degree[${a}]`), degree[a]);
}

function checkLength(where: string, a: ArrayLike<number> | undefined | null, n: number, what: string): void {
  if (a == null || typeof a !== 'object' || typeof a.length !== 'number') {
    throw new ElasticFFDError(where, `expected ${what} (${n} numbers)`);
  }
  if (a.length !== n) throw new ElasticFFDError(where, `expected ${what} (${n} numbers), got ${a.length}`);
}

function checkAxes(where: string, axes: ArrayLike<number>): void {
  for (let a = 0; a < 3; a++) {
    for (let b = a; b < 3; b++) {
      const d = axes[a * 3] * axes[b * 3] + axes[a * 3 + 1] * axes[b * 3 + 1] + axes[a * 3 + 2] * axes[b * 3 + 2];
      const want = a === b ? 1 : 0;
      if (!(Math.abs(d - want) <= AXES_TOLERANCE)) {
        const what = a === b ? `axis ${a} has length ${Math.sqrt(Math.max(d, 0))}` : `axes ${a} and ${b} have dot product ${d}`;
        throw new ElasticFFDError(where, `expected three orthonormal axes (to ${AXES_TOLERANCE}); ${what}`);
      }
    }
  }
}

function checkSize(where: string, size: ArrayLike<number>): void {
  for (let a = 0; a < 3; a++) {
    if (!(size[a] > 0)) throw new ElasticFFDError(`${where}[${a}]`, `expected a box size > 0, got ${size[a]}`);
  }
}

/** Gram–Schmidt in place, in the order axis0, axis1, axis2 (keeps handedness). */
function orthonormalize(ax: Float64Array): void {
  let l = Math.hypot(ax[0], ax[1], ax[2]);
  ax[0] /= l; ax[1] /= l; ax[2] /= l;
  let d = ax[3] * ax[0] + ax[4] * ax[1] + ax[5] * ax[2];
  ax[3] -= d * ax[0]; ax[4] -= d * ax[1]; ax[5] -= d * ax[2];
  l = Math.hypot(ax[3], ax[4], ax[5]);
  ax[3] /= l; ax[4] /= l; ax[5] /= l;
  d = ax[6] * ax[0] + ax[7] * ax[1] + ax[8] * ax[2];
  const e = ax[6] * ax[3] + ax[7] * ax[4] + ax[8] * ax[5];
  ax[6] -= d * ax[0] + e * ax[3]; ax[7] -= d * ax[1] + e * ax[4]; ax[8] -= d * ax[2] + e * ax[5];
  l = Math.hypot(ax[6], ax[7], ax[8]);
  ax[6] /= l; ax[7] /= l; ax[8] /= l;
}

/**
 * Validates the options and builds a volume (new arrays; nothing of `opts`
 * is kept). Without `controlPoints` the volume is at rest. `where` prefixes
 * error locations (default 'volume'). Throws ElasticFFDError.
 */
export function createVolume(opts: VolumeOptions, where = 'volume'): BezierVolume {
  if (opts == null || typeof opts !== 'object') throw new ElasticFFDError(where, 'expected volume options {degree, origin, size, axes?, controlPoints?}');
  checkDegree(where, opts.degree);
  const degree: Degree3 = [opts.degree[0], opts.degree[1], opts.degree[2]];
  checkLength(fieldAt(where, `origin`), opts.origin, 3, 'a box corner [x, y, z]');
  assertFiniteArray(fieldAt(where, `origin`), opts.origin);
  checkLength(fieldAt(where, `size`), opts.size, 3, 'a box size [sx, sy, sz]');
  assertFiniteArray(fieldAt(where, `size`), opts.size);
  checkSize(fieldAt(where, `size`), opts.size);
  const axesIn = opts.axes ?? VOLUME_DEFAULTS.axes;
  checkLength(fieldAt(where, `axes`), axesIn, 9, 'three axes as rows');
  assertFiniteArray(fieldAt(where, `axes`), axesIn, 3);
  checkAxes(fieldAt(where, `axes`), axesIn);
  const precision = opts.precision ?? VOLUME_DEFAULTS.precision;
  if (precision !== 'f64' && precision !== 'f32') throw new ElasticFFDError(fieldAt(where, `precision`), `expected 'f64' or 'f32', got ${JSON.stringify(precision)}`);
  const count = controlPointCount(degree);
  if (opts.controlPoints != null) {
    const cp = opts.controlPoints;
    if (typeof cp !== 'object' || typeof cp.length !== 'number') throw new ElasticFFDError(fieldAt(where, `controlPoints`), `expected ${count * 3} numbers`);
    if (cp.length !== count * 3) {
      throw new ElasticFFDError(fieldAt(where, `controlPoints`), `expected ${count} control points (${count * 3} numbers) for degree [${degree.join(', ')}], (l+1)(m+1)(n+1) = ${degree.map((d) => d + 1).join('·')}; got ${cp.length} numbers`);
    }
    assertFiniteArray(fieldAt(where, `controlPoints`), cp, 3);
  }
  const axes = new Float64Array(9);
  for (let i = 0; i < 9; i++) axes[i] = axesIn[i];
  orthonormalize(axes);
  const volume: BezierVolume = {
    degree,
    origin: Float64Array.from({ length: 3 }, (_, i) => opts.origin[i]),
    axes,
    size: Float64Array.from({ length: 3 }, (_, i) => opts.size[i]),
    controlPoints: precision === 'f32' ? new Float32Array(count * 3) : new Float64Array(count * 3),
  };
  if (opts.controlPoints != null) volume.controlPoints.set(opts.controlPoints);
  else restControlPoints(volume.controlPoints, volume);
  return volume;
}

/**
 * Checks a volume built or changed by hand: degrees, array lengths, finite
 * values, sizes > 0, orthonormal axes (to AXES_TOLERANCE). O(control points).
 */
export function validateVolume(volume: BezierVolume, where = 'volume'): void {
  if (volume == null || typeof volume !== 'object') throw new ElasticFFDError(where, 'expected a BezierVolume');
  checkDegree(where, volume.degree);
  checkLength(fieldAt(where, `origin`), volume.origin, 3, 'a box corner');
  assertFiniteArray(fieldAt(where, `origin`), volume.origin);
  checkLength(fieldAt(where, `size`), volume.size, 3, 'a box size');
  assertFiniteArray(fieldAt(where, `size`), volume.size);
  checkSize(fieldAt(where, `size`), volume.size);
  checkLength(fieldAt(where, `axes`), volume.axes, 9, 'three axes as rows');
  assertFiniteArray(fieldAt(where, `axes`), volume.axes, 3);
  checkAxes(fieldAt(where, `axes`), volume.axes);
  const count = controlPointCount(volume.degree);
  checkLength(fieldAt(where, `controlPoints`), volume.controlPoints, count * 3, `${count} control points for degree [${volume.degree.join(', ')}]`);
  assertFiniteArray(fieldAt(where, `controlPoints`), volume.controlPoints, 3);
}

/**
 * Writes the rest lattice of `volume` (regular grid over its box, volume's
 * space) into `out` (3 * controlPointCount numbers) and returns it. `out` may
 * be volume.controlPoints itself.
 */
export function restControlPoints<T extends Float64Array | Float32Array>(out: T, volume: BezierVolume): T {
  const count = controlPointCount(volume.degree);
  if (out.length !== count * 3) throw new ElasticFFDError('restControlPoints.out', `expected ${count * 3} numbers for degree [${volume.degree.join(', ')}], got ${out.length}`);
  return restGrid(out, volume.degree, volume.origin, volume.axes, volume.size);
}

/**
 * The one rest grid: node (i, j, k) at origin + (i/l) size[0] axis0 + (j/m)
 * size[1] axis1 + (k/n) size[2] axis2 (axes: 9 numbers, three axes as rows),
 * written at ((i*(m+1) + j)*(n+1) + k)*3 into out (which needs at least that
 * many numbers; nothing is checked: restControlPoints is the checked form).
 * Used by restControlPoints, FFDJob's displacements and the lattice fit.
 */
export function restGrid<T extends { [i: number]: number }>(out: T, degree: ArrayLike<number>, o: ArrayLike<number>, ax: ArrayLike<number>, sz: ArrayLike<number>): T {
  const l = degree[0], m = degree[1], n = degree[2];
  let p = 0;
  for (let i = 0; i <= l; i++) {
    const fi = (i / l) * sz[0];
    for (let j = 0; j <= m; j++) {
      const fj = (j / m) * sz[1];
      for (let k = 0; k <= n; k++) {
        const fk = (k / n) * sz[2];
        out[p] = o[0] + fi * ax[0] + fj * ax[3] + fk * ax[6];
        out[p + 1] = o[1] + fi * ax[1] + fj * ax[4] + fk * ax[7];
        out[p + 2] = o[2] + fi * ax[2] + fj * ax[5] + fk * ax[8];
        p += 3;
      }
    }
  }
  return out;
}

/** out = (s, t, u), the local coordinates of p (volume's space). out may alias p. */
export function toLocal(out: Vec3, volume: BezierVolume, p: Vec3): Vec3 {
  const o = volume.origin, ax = volume.axes, sz = volume.size;
  const rx = p[0] - o[0], ry = p[1] - o[1], rz = p[2] - o[2];
  // multiply by 1/size, exactly as the batch kernels do (same inside decisions)
  const s = (rx * ax[0] + ry * ax[1] + rz * ax[2]) * (1 / sz[0]);
  const t = (rx * ax[3] + ry * ax[4] + rz * ax[5]) * (1 / sz[1]);
  const u = (rx * ax[6] + ry * ax[7] + rz * ax[8]) * (1 / sz[2]);
  out[0] = s; out[1] = t; out[2] = u;
  return out;
}

/** Whether local coordinates (s, t, u) are inside the box, within `tolerance`. NaN is outside. */
export function isInsideLocal(s: number, t: number, u: number, tolerance = FFD_INSIDE_TOLERANCE): boolean {
  const lo = -tolerance, hi = 1 + tolerance;
  return s >= lo && s <= hi && t >= lo && t <= hi && u >= lo && u <= hi;
}

const LOCAL = new Float64Array(3);

/** Whether point p (volume's space) is inside the box (within `tolerance`, local units). */
export function isInside(volume: BezierVolume, p: Vec3, tolerance = FFD_INSIDE_TOLERANCE): boolean {
  toLocal(LOCAL, volume, p);
  return isInsideLocal(LOCAL[0], LOCAL[1], LOCAL[2], tolerance);
}

// Module scratch (single-threaded; no function here re-enters another).
const BS = new Float64Array(MAX_DEGREE + 1);
const BT = new Float64Array(MAX_DEGREE + 1);
const BU = new Float64Array(MAX_DEGREE + 1);
const DS = new Float64Array(MAX_DEGREE + 1);
const DT = new Float64Array(MAX_DEGREE + 1);
const DU = new Float64Array(MAX_DEGREE + 1);
const XD = new Float64Array(12); // X, dX/ds, dX/dt, dX/du
const J = new Float64Array(9);
const COF = new Float64Array(9);

/**
 * X(s,t,u) without the inside test (the polynomial itself, any s,t,u), in the
 * volume's space. Returns out.
 */
export function evaluateLocal(out: Vec3, volume: BezierVolume, s: number, t: number, u: number): Vec3 {
  LOCAL[0] = s; LOCAL[1] = t; LOCAL[2] = u;
  return evaluateAtLocal(out, volume);
}

/** X at the local coordinates in LOCAL (kept in memory so that no double crosses a call, see bernsteinBasisFrom). */
function evaluateAtLocal(out: Vec3, volume: BezierVolume): Vec3 {
  const deg = volume.degree, l = deg[0], m = deg[1], n = deg[2];
  const cp = volume.controlPoints;
  bernsteinBasisFrom(BS, null, l, LOCAL, 0);
  bernsteinBasisFrom(BT, null, m, LOCAL, 1);
  bernsteinBasisFrom(BU, null, n, LOCAL, 2);
  tripleSum(SUM, cp, l, m, n, BS, BT, BU);
  out[0] = SUM[0]; out[1] = SUM[1]; out[2] = SUM[2];
  return out;
}
const SUM = new Float64Array(3);

/** Whether LOCAL is inside the box (inline form of isInsideLocal, default tolerance). */
function localInside(): boolean {
  const lo = -FFD_INSIDE_TOLERANCE, hi = 1 + FFD_INSIDE_TOLERANCE;
  const s = LOCAL[0], t = LOCAL[1], u = LOCAL[2];
  return s >= lo && s <= hi && t >= lo && t <= hi && u >= lo && u <= hi;
}

/**
 * XD = [X, dX/ds, dX/dt, dX/du] at the local coordinates in LOCAL, one pass:
 * tripleSum (bernstein.ts) extended with the three derivative sums, so the
 * basis is evaluated once (a deliberate mirror of tripleSum's loop nest).
 */
function evaluateWithPartials(volume: BezierVolume): void {
  const deg = volume.degree, l = deg[0], m = deg[1], n = deg[2];
  const cp = volume.controlPoints;
  bernsteinBasisFrom(BS, DS, l, LOCAL, 0);
  bernsteinBasisFrom(BT, DT, m, LOCAL, 1);
  bernsteinBasisFrom(BU, DU, n, LOCAL, 2);
  XD.fill(0);
  let p = 0;
  for (let i = 0; i <= l; i++) {
    let ex = 0, ey = 0, ez = 0; // Σ_j Bt Σ_k Bu P
    let tx = 0, ty = 0, tz = 0; // Σ_j Bt' Σ_k Bu P
    let ux = 0, uy = 0, uz = 0; // Σ_j Bt Σ_k Bu' P
    for (let j = 0; j <= m; j++) {
      let cx = 0, cy = 0, cz = 0, dx = 0, dy = 0, dz = 0;
      for (let k = 0; k <= n; k++) {
        const b = BU[k], d = DU[k];
        const px = cp[p], py = cp[p + 1], pz = cp[p + 2];
        cx += b * px; cy += b * py; cz += b * pz;
        dx += d * px; dy += d * py; dz += d * pz;
        p += 3;
      }
      const b = BT[j], d = DT[j];
      ex += b * cx; ey += b * cy; ez += b * cz;
      tx += d * cx; ty += d * cy; tz += d * cz;
      ux += b * dx; uy += b * dy; uz += b * dz;
    }
    const b = BS[i], d = DS[i];
    XD[0] += b * ex; XD[1] += b * ey; XD[2] += b * ez;
    XD[3] += d * ex; XD[4] += d * ey; XD[5] += d * ez;
    XD[6] += b * tx; XD[7] += b * ty; XD[8] += b * tz;
    XD[9] += b * ux; XD[10] += b * uy; XD[11] += b * uz;
  }
}

/**
 * The deformed position of p (both in the volume's space). Outside the box
 * (see FFD_INSIDE_TOLERANCE) out = p. out may alias p.
 */
export function evaluatePoint(out: Vec3, volume: BezierVolume, p: Vec3): Vec3 {
  toLocal(LOCAL, volume, p);
  if (!localInside()) {
    out[0] = p[0]; out[1] = p[1]; out[2] = p[2];
    return out;
  }
  return evaluateAtLocal(out, volume);
}

/**
 * The Jacobian dX/dp of the map at p, column-major 3x3 (out[col*3+row] =
 * dX_row/dp_col), volume's space. Outside the box the map is the identity and
 * so is its Jacobian. Returns out (9 numbers).
 */
export function jacobian(out: Float64Array, volume: BezierVolume, p: Vec3): Float64Array {
  toLocal(LOCAL, volume, p);
  if (!localInside()) {
    out.fill(0); out[0] = out[4] = out[8] = 1;
    return out;
  }
  evaluateWithPartials(volume);
  // dX/dp = [Xs Xt Xu] * S, S row a = axis_a / size_a
  const ax = volume.axes, sz = volume.size;
  for (let c = 0; c < 3; c++) {
    const s0 = ax[c] / sz[0], s1 = ax[3 + c] / sz[1], s2 = ax[6 + c] / sz[2];
    for (let r = 0; r < 3; r++) out[c * 3 + r] = XD[3 + r] * s0 + XD[6 + r] * s1 + XD[9 + r] * s2;
  }
  return out;
}

/**
 * The deformed normal at p: n' = J^-T n, normalised (J = jacobian(p)), volume's
 * space. Outside the box, n normalised. Where J^-T n is zero or not finite
 * (a degenerate lattice), out = n unchanged. out may alias p or n.
 */
export function deformNormal(out: Vec3, volume: BezierVolume, p: Vec3, n: Vec3): Vec3 {
  jacobian(J, volume, p);
  cofactor3(COF, J); // = det(J) J^-T
  const sign = J[0] * COF[0] + J[1] * COF[1] + J[2] * COF[2] < 0 ? -1 : 1; // det(J), inline
  const nx = n[0], ny = n[1], nz = n[2];
  const x = COF[0] * nx + COF[3] * ny + COF[6] * nz;
  const y = COF[1] * nx + COF[4] * ny + COF[7] * nz;
  const z = COF[2] * nx + COF[5] * ny + COF[8] * nz;
  const len = Math.sqrt(x * x + y * y + z * z); // not Math.hypot: V8 boxes its arguments
  if (!(len > 0) || !Number.isFinite(len)) {
    out[0] = nx; out[1] = ny; out[2] = nz;
    return out;
  }
  const k = sign / len;
  out[0] = x * k; out[1] = y * k; out[2] = z * k;
  return out;
}

/**
 * A new volume of degree + 1 along `axis` (0, 1 or 2) describing exactly the
 * same map (Bézier degree elevation: Q_i = (i/(d+1)) P_{i-1} + (1 - i/(d+1)) P_i).
 * Same control point element type. Throws when the degree is already MAX_DEGREE.
 */
export function elevateDegree(volume: BezierVolume, axis: 0 | 1 | 2): BezierVolume {
  const d = volume.degree[axis];
  if (d >= MAX_DEGREE) throw new ElasticFFDError(`elevateDegree.degree[${axis}]`, `expected a degree below ${MAX_DEGREE}, got ${d}`);
  const degree: Degree3 = [volume.degree[0], volume.degree[1], volume.degree[2]];
  degree[axis] = d + 1;
  const src = volume.controlPoints;
  const dst = src instanceof Float32Array ? new Float32Array(controlPointCount(degree) * 3) : new Float64Array(controlPointCount(degree) * 3);
  const [l, m, n] = degree;
  for (let i = 0; i <= l; i++) {
    for (let j = 0; j <= m; j++) {
      for (let k = 0; k <= n; k++) {
        const idx = [i, j, k];
        const q = idx[axis];
        const f = q / (d + 1);
        const o = controlPointIndex(degree, i, j, k);
        for (let a = 0; a < 3; a++) {
          let v = 0;
          if (q >= 1) { idx[axis] = q - 1; v += f * src[controlPointIndex(volume.degree, idx[0], idx[1], idx[2]) + a]; }
          if (q <= d) { idx[axis] = q; v += (1 - f) * src[controlPointIndex(volume.degree, idx[0], idx[1], idx[2]) + a]; }
          idx[axis] = q;
          dst[o + a] = v;
        }
      }
    }
  }
  return { degree, origin: volume.origin.slice(), axes: volume.axes.slice(), size: volume.size.slice(), controlPoints: dst };
}
