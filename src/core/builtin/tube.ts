/**
 * Closed tubes of vertex rings: the one primitive the built-in character is
 * made of. A tube is a list of rings (each an ellipse, or a superellipse, in
 * the plane spanned by two unit axes u, v around a centre) closed by a pole
 * vertex at each end, so every tube is a watertight genus-0 surface:
 * V = rings * segments + 2, F = 2 * rings * segments, every edge shared by
 * exactly two triangles.
 *
 * Orientation: rings advance along t = u x v; with that, the triangles below
 * wind counter-clockwise seen from outside (outward face normals). Normals
 * are computed at the end from the triangles (area-weighted average of the
 * incident face normals), which is smooth because no vertex is duplicated.
 *
 * Generation code, not a hot path: it allocates freely.
 */
import type { V3 } from './skeleton.ts';

export type RGB = readonly [number, number, number];

/** Skin influences of a vertex: up to 4 bones, weights summing to 1. */
export interface Influence {
  bones: number[];
  weights: number[];
}

export interface RingSpec {
  /** Ring centre, model space, metres. */
  centre: V3;
  /** Unit axes of the ring's plane; the tube advances along u x v. */
  u: V3;
  v: V3;
  /** Radii along u and v, metres. */
  ru: number;
  rv: number;
  /** Superellipse exponent (2 = ellipse; larger is boxier). */
  exponent: number;
  influence: Influence;
}

export interface PoleSpec {
  point: V3;
  influence: Influence;
}

export interface TubeSpec {
  name: string;
  /** Vertices per ring (>= 3). */
  segments: number;
  rings: RingSpec[];
  start: PoleSpec;
  end: PoleSpec;
  /** Colour of a vertex from its position and ring index (-1 start pole, rings.length end pole). */
  color: (p: V3, ring: number) => RGB;
}

/** Vertex and index range of one closed part of the merged mesh. */
export interface BuiltinPart {
  name: string;
  firstVertex: number;
  vertexCount: number;
  /** Into `mesh.indices` (a multiple of 3). */
  firstIndex: number;
  indexCount: number;
}

function se(c: number, exponent: number): number {
  if (exponent === 2) return c;
  return Math.sign(c) * Math.pow(Math.abs(c), 2 / exponent);
}

/** Accumulates tubes into one mesh; `finish` computes normals and typed arrays. */
export class MeshBuilder {
  readonly positions: number[] = [];
  readonly joints: number[] = [];
  readonly weights: number[] = [];
  readonly colors: number[] = [];
  readonly indices: number[] = [];
  readonly parts: BuiltinPart[] = [];

  private vertex(p: V3, inf: Influence, color: RGB): number {
    const i = this.positions.length / 3;
    this.positions.push(p[0], p[1], p[2]);
    for (let k = 0; k < 8; k++) {
      this.joints.push(k < inf.bones.length ? inf.bones[k] : 0);
      this.weights.push(k < inf.weights.length ? inf.weights[k] : 0);
    }
    this.colors.push(color[0], color[1], color[2]);
    return i;
  }

  addTube(spec: TubeSpec): BuiltinPart {
    const S = spec.segments, R = spec.rings.length;
    const firstVertex = this.positions.length / 3, firstIndex = this.indices.length;
    for (let r = 0; r < R; r++) {
      const ring = spec.rings[r];
      for (let j = 0; j < S; j++) {
        const th = (2 * Math.PI * j) / S;
        const a = ring.ru * se(Math.cos(th), ring.exponent), b = ring.rv * se(Math.sin(th), ring.exponent);
        const p: V3 = [
          ring.centre[0] + a * ring.u[0] + b * ring.v[0],
          ring.centre[1] + a * ring.u[1] + b * ring.v[1],
          ring.centre[2] + a * ring.u[2] + b * ring.v[2],
        ];
        this.vertex(p, ring.influence, spec.color(p, r));
      }
    }
    const p0 = this.vertex(spec.start.point, spec.start.influence, spec.color(spec.start.point, -1));
    const p1 = this.vertex(spec.end.point, spec.end.influence, spec.color(spec.end.point, R));
    const at = (r: number, j: number) => firstVertex + r * S + (j % S);
    for (let j = 0; j < S; j++) this.indices.push(p0, at(0, j + 1), at(0, j));
    for (let r = 0; r + 1 < R; r++) {
      for (let j = 0; j < S; j++) {
        const a = at(r, j), b = at(r, j + 1), c = at(r + 1, j), d = at(r + 1, j + 1);
        this.indices.push(a, b, c, b, d, c);
      }
    }
    for (let j = 0; j < S; j++) this.indices.push(at(R - 1, j), at(R - 1, j + 1), p1);
    const part: BuiltinPart = {
      name: spec.name,
      firstVertex,
      vertexCount: this.positions.length / 3 - firstVertex,
      firstIndex,
      indexCount: this.indices.length - firstIndex,
    };
    this.parts.push(part);
    return part;
  }

  /** Area-weighted vertex normals from the triangles, unit length. */
  computeNormals(): Float32Array {
    const P = this.positions, I = this.indices;
    const n = new Float64Array(P.length);
    for (let t = 0; t < I.length; t += 3) {
      const a = 3 * I[t], b = 3 * I[t + 1], c = 3 * I[t + 2];
      const ux = P[b] - P[a], uy = P[b + 1] - P[a + 1], uz = P[b + 2] - P[a + 2];
      const vx = P[c] - P[a], vy = P[c + 1] - P[a + 1], vz = P[c + 2] - P[a + 2];
      // cross product = 2 * area * unit normal (area weighting)
      const nx = uy * vz - uz * vy, ny = uz * vx - ux * vz, nz = ux * vy - uy * vx;
      for (const k of [a, b, c]) { n[k] += nx; n[k + 1] += ny; n[k + 2] += nz; }
    }
    const out = new Float32Array(P.length);
    for (let k = 0; k < P.length; k += 3) {
      const l = Math.hypot(n[k], n[k + 1], n[k + 2]);
      out[k] = n[k] / l; out[k + 1] = n[k + 1] / l; out[k + 2] = n[k + 2] / l;
    }
    return out;
  }
}

/**
 * Rings of an ellipsoidal cap, from its base ring (at `centre`, full radii)
 * toward its pole (at centre + length * dir), pole excluded: `count` rings at
 * angles phi_k = k * (pi/2) / count, ring k at centre + length sin(phi_k) dir
 * with radii scaled by cos(phi_k).
 */
export function capRings(
  count: number, centre: V3, dir: V3, length: number,
  base: Omit<RingSpec, 'centre'>,
): { rings: RingSpec[]; pole: V3 } {
  const rings: RingSpec[] = [];
  for (let k = 0; k < count; k++) {
    const phi = (k * Math.PI) / 2 / count;
    const h = length * Math.sin(phi), c = Math.cos(phi);
    rings.push({
      ...base,
      centre: [centre[0] + h * dir[0], centre[1] + h * dir[1], centre[2] + h * dir[2]],
      ru: base.ru * c,
      rv: base.rv * c,
    });
  }
  return { rings, pole: [centre[0] + length * dir[0], centre[1] + length * dir[1], centre[2] + length * dir[2]] };
}
