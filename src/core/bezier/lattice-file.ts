/**
 * The JSON lattice file (docs/lattice-format.md), pure: takes the value
 * JSON.parse produced and the file name for messages; cli/ reads the file.
 *
 *   { "degree": [l, m, n], "origin": [x, y, z], "size": [sx, sy, sz],
 *     "axes": [[..], [..], [..]] (optional, orthonormal rows),
 *     "controlPoints": [[x, y, z], ...] (optional; world space, index order
 *       ((i*(m+1) + j)*(n+1) + k); missing = the rest lattice),
 *     "name": "...", "comment": "..." (optional, ignored) }
 *
 * Every error names the file and the field or index at fault
 * (`L.json: controlPoints[12][1]: expected a finite number, got "a"`).
 * Unknown keys are rejected, so that a misspelt "controlPoints" cannot
 * silently mean the rest lattice.
 */
import { ElasticFFDError } from '../errors.ts';
import { MAX_DEGREE } from './bernstein.ts';
import { controlPointCount, createVolume, type BezierVolume, type Degree3 } from './volume.ts';

export interface LatticeFileJSON {
  degree: [number, number, number];
  origin: [number, number, number];
  size: [number, number, number];
  axes?: [[number, number, number], [number, number, number], [number, number, number]];
  controlPoints?: [number, number, number][];
  name?: string;
  comment?: string;
}

const KEYS = new Set(['degree', 'origin', 'size', 'axes', 'controlPoints', 'name', 'comment']);

function describe(v: unknown): string {
  if (v === undefined) return 'nothing';
  if (typeof v === 'number') return String(v); // Infinity from 1e999
  const s = JSON.stringify(v);
  return s.length > 40 ? `${s.slice(0, 37)}...` : s;
}

/**
 * Largest |coordinate| of a lattice file (origin, size, axes, control points),
 * model units. The Bézier sums take differences and products of control
 * points; in float32 (`--precision f32`, the runtime's path) a value past
 * about 1e19 squares to infinity, so the bound leaves a wide margin; no
 * real model is near it.
 */
export const LATTICE_MAX_COORDINATE = 1e9;
/** Smallest box size, model units: local coordinates divide by it. */
export const LATTICE_MIN_SIZE = 1e-9;

function numberAt(file: string, field: string, v: unknown): number {
  if (typeof v !== 'number' || !Number.isFinite(v)) throw new ElasticFFDError(`${file}: ${field}`, `expected a finite number, got ${describe(v)}`);
  if (Math.abs(v) > LATTICE_MAX_COORDINATE) throw new ElasticFFDError(`${file}: ${field}`, `expected a coordinate within ±${LATTICE_MAX_COORDINATE}, got ${v}`);
  return v;
}

function triple(file: string, field: string, v: unknown, what: string): [number, number, number] {
  if (!Array.isArray(v) || v.length !== 3) throw new ElasticFFDError(`${file}: ${field}`, `expected ${what}, an array of 3 numbers, got ${describe(v)}`);
  return [numberAt(file, `${field}[0]`, v[0]), numberAt(file, `${field}[1]`, v[1]), numberAt(file, `${field}[2]`, v[2])];
}

/**
 * Validates a parsed lattice file and returns its volume (control points
 * Float64Array, or Float32Array with precision 'f32'). `file` names the
 * file in error messages. Throws ElasticFFDError.
 */
export function parseLattice(value: unknown, file: string, precision: 'f64' | 'f32' = 'f64'): BezierVolume {
  if (value === null || typeof value !== 'object' || Array.isArray(value)) {
    throw new ElasticFFDError(file, `expected a JSON object {"degree", "origin", "size", "axes"?, "controlPoints"?}, got ${describe(value)}`);
  }
  const o = value as Record<string, unknown>;
  for (const key of Object.keys(o)) {
    if (!KEYS.has(key)) throw new ElasticFFDError(`${file}: ${key}`, `unknown key; expected one of ${[...KEYS].join(', ')}`);
  }
  for (const key of ['degree', 'origin', 'size']) {
    if (!(key in o)) throw new ElasticFFDError(`${file}: ${key}`, 'missing (required: degree, origin, size)');
  }
  const d = o.degree;
  if (!Array.isArray(d) || d.length !== 3) throw new ElasticFFDError(`${file}: degree`, `expected [l, m, n], three integers from 1 to ${MAX_DEGREE}, got ${describe(d)}`);
  const degree: Degree3 = [0, 0, 0];
  for (let a = 0; a < 3; a++) {
    const x = d[a];
    if (typeof x !== 'number' || !Number.isInteger(x) || x < 1 || x > MAX_DEGREE) {
      throw new ElasticFFDError(`${file}: degree[${a}]`, `expected an integer degree from 1 to ${MAX_DEGREE}, got ${describe(x)}`);
    }
    degree[a] = x;
  }
  const origin = triple(file, 'origin', o.origin, 'the box corner [x, y, z]');
  const size = triple(file, 'size', o.size, 'the box size [sx, sy, sz]');
  for (let a = 0; a < 3; a++) {
    if (!(size[a] >= LATTICE_MIN_SIZE)) throw new ElasticFFDError(`${file}: size[${a}]`, `expected a box size >= ${LATTICE_MIN_SIZE}, got ${size[a]}`);
  }
  let axes: number[] | undefined;
  if (o.axes !== undefined) {
    const ax = o.axes;
    if (!Array.isArray(ax) || ax.length !== 3) throw new ElasticFFDError(`${file}: axes`, `expected three axes [[x, y, z], [x, y, z], [x, y, z]], got ${describe(ax)}`);
    axes = [];
    for (let a = 0; a < 3; a++) axes.push(...triple(file, `axes[${a}]`, ax[a], `axis ${a}`));
  }
  let controlPoints: Float64Array | undefined;
  const count = controlPointCount(degree);
  if (o.controlPoints !== undefined) {
    const cp = o.controlPoints;
    if (!Array.isArray(cp)) throw new ElasticFFDError(`${file}: controlPoints`, `expected an array of ${count} [x, y, z] points, got ${describe(cp)}`);
    if (cp.length !== count) {
      throw new ElasticFFDError(`${file}: controlPoints`,
        `expected ${count} control points for degree [${degree.join(', ')}] ((l+1)(m+1)(n+1) = ${degree.map((x) => x + 1).join('*')}), got ${cp.length}`);
    }
    controlPoints = new Float64Array(count * 3);
    for (let q = 0; q < count; q++) {
      const p = triple(file, `controlPoints[${q}]`, cp[q], `control point ${q}`);
      controlPoints[q * 3] = p[0]; controlPoints[q * 3 + 1] = p[1]; controlPoints[q * 3 + 2] = p[2];
    }
  }
  if (o.name !== undefined && typeof o.name !== 'string') throw new ElasticFFDError(`${file}: name`, `expected a string, got ${describe(o.name)}`);
  if (o.comment !== undefined && typeof o.comment !== 'string') throw new ElasticFFDError(`${file}: comment`, `expected a string, got ${describe(o.comment)}`);
  // The remaining check (orthonormal axes) is createVolume's; its messages read `${file}: axes: ...`.
  return createVolume({ degree, origin, size, axes, controlPoints, precision }, `${file}:`);
}

/** The lattice-file form of a volume (control points always written). */
export function latticeToJSON(volume: BezierVolume): LatticeFileJSON {
  const ax = volume.axes, cp = volume.controlPoints;
  const points: [number, number, number][] = [];
  for (let q = 0; q < cp.length; q += 3) points.push([cp[q], cp[q + 1], cp[q + 2]]);
  return {
    degree: [volume.degree[0], volume.degree[1], volume.degree[2]],
    origin: [volume.origin[0], volume.origin[1], volume.origin[2]],
    size: [volume.size[0], volume.size[1], volume.size[2]],
    axes: [[ax[0], ax[1], ax[2]], [ax[3], ax[4], ax[5]], [ax[6], ax[7], ax[8]]],
    controlPoints: points,
  };
}
