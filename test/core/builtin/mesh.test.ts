// The built-in character's mesh: sizes, closed watertight parts with outward
// normals, skin weights (normalised, <= 4 influences, smooth bands at the
// joints, forearm and hand rigid away from them), colours, determinism.
import { describe, expect, it } from 'vitest';
import { ElasticFFDError } from '../../../src/core/errors.ts';
import {
  BUILTIN_COLORS, BUILTIN_DEFAULTS, createBuiltinCharacter, createBuiltinCharacterWithParts, type BuiltinOptions,
} from '../../../src/core/builtin/index.ts';
import type { CharacterModel } from '../../../src/core/model.ts';
import {
  boneSegment, components, cross, dot, len, restWorld, signedVolume, sub, vertex, weightOf, type V,
} from './helpers.ts';

const { model, parts } = createBuiltinCharacterWithParts();
const mesh = model.mesh;
const nv = mesh.positions.length / 3;
const world = restWorld(model.skeleton);
const bone = (name: string) => model.skeleton.names.indexOf(name);

/** Parameter of p along segment a-b (0 at a, 1 at b) and its distance from the segment's line. */
function along(p: V, seg: { head: V; tail: V }): { t: number; radial: number } {
  const d = sub(seg.tail, seg.head), l = len(d);
  const t = dot(sub(p, seg.head), d) / (l * l);
  const foot: V = [seg.head[0] + t * d[0], seg.head[1] + t * d[1], seg.head[2] + t * d[2]];
  return { t, radial: len(sub(p, foot)) };
}

function checkTopology(m: CharacterModel, expectedParts: number) {
  const { positions, normals, indices } = m.mesh;
  const n = positions.length / 3;
  for (let i = 0; i < indices.length; i++) expect(indices[i]).toBeLessThan(n);
  const comps = components(indices, n);
  expect(comps.length).toBe(expectedParts);
  const compOf = new Int32Array(n);
  comps.forEach((c, k) => c.forEach((v) => (compOf[v] = k)));
  const tris: number[][][] = comps.map(() => []);
  for (let t = 0; t < indices.length; t += 3) tris[compOf[indices[t]]].push([indices[t], indices[t + 1], indices[t + 2]]);
  comps.forEach((verts, k) => {
    // watertight and consistently oriented: each directed edge once, its reverse once
    const directed = new Map<string, number>();
    for (const [a, b, c] of tris[k]) {
      for (const [p, q] of [[a, b], [b, c], [c, a]]) {
        const key = `${p},${q}`;
        directed.set(key, (directed.get(key) ?? 0) + 1);
      }
      // no degenerate triangle
      const area = len(cross(sub(vertex(positions, b), vertex(positions, a)), sub(vertex(positions, c), vertex(positions, a)))) / 2;
      expect(area).toBeGreaterThan(1e-9);
    }
    let bad = 0;
    for (const [key, count] of directed) {
      const [p, q] = key.split(',');
      if (count !== 1 || directed.get(`${q},${p}`) !== 1) bad++;
    }
    expect(bad).toBe(0);
    // closed genus-0 surface: V - E + F = 2
    expect(verts.length - directed.size / 2 + tris[k].length).toBe(2);
    // outward orientation: the enclosed volume is positive
    expect(signedVolume(positions, tris[k])).toBeGreaterThan(1e-6);
  });
  // vertex normals: unit, and on the outer side of every incident face
  const faceNormalsAt: V[][] = Array.from({ length: n }, () => []);
  for (let t = 0; t < indices.length; t += 3) {
    const [a, b, c] = [indices[t], indices[t + 1], indices[t + 2]];
    const fn = cross(sub(vertex(positions, b), vertex(positions, a)), sub(vertex(positions, c), vertex(positions, a)));
    for (const v of [a, b, c]) faceNormalsAt[v].push(fn);
  }
  const badNormals: number[] = [];
  for (let v = 0; v < n; v++) {
    const nn = vertex(normals, v);
    if (!(Math.abs(len(nn) - 1) < 1e-6) || faceNormalsAt[v].some((fn) => !(dot(nn, fn) > 0))) badNormals.push(v);
  }
  expect(badNormals).toEqual([]);
}

describe('builtin mesh', () => {
  it('is about the size of the paper\'s model (2,552 vertices, 4,895 faces)', () => {
    expect(nv).toBeGreaterThanOrEqual(2300);
    expect(nv).toBeLessThanOrEqual(3000);
    expect(mesh.indices.length / 3).toBeGreaterThanOrEqual(4500);
    expect(mesh.indices.length / 3).toBeLessThanOrEqual(6000);
    expect(mesh.normals.length).toBe(3 * nv);
    expect(mesh.joints.length).toBe(8 * nv);
    expect(mesh.weights.length).toBe(8 * nv);
    expect(mesh.colors?.length).toBe(3 * nv);
    expect(mesh.indices.length % 3).toBe(0);
    expect(model.name).toBe('builtin');
  });

  it('is made of closed watertight parts with outward unit normals', () => {
    checkTopology(model, parts.length);
    expect(parts.map((p) => p.name)).toEqual(['body', 'arm.L', 'arm.R', 'leg.L', 'leg.R', 'shoe.L', 'shoe.R', 'eye.L', 'eye.R']);
  });

  it('stays watertight at other resolutions', () => {
    for (const o of [{ segments: 8, forearmRings: 2 }, { segments: 33, forearmRings: 41, armAngle: 0 }, { forearmRings: 60, headRings: 5 }]) {
      const r = createBuiltinCharacterWithParts(o);
      checkTopology(r.model, r.parts.length);
    }
  });

  it('reports part ranges that match the connected components', () => {
    const comps = components(mesh.indices, nv).map((c) => [c[0], c.length]).sort((a, b) => a[0] - b[0]);
    expect(comps).toEqual(parts.map((p) => [p.firstVertex, p.vertexCount]));
    let next = 0;
    for (const p of parts) {
      expect(p.firstIndex).toBe(next);
      next += p.indexCount;
      for (let i = p.firstIndex; i < p.firstIndex + p.indexCount; i++) {
        expect(mesh.indices[i]).toBeGreaterThanOrEqual(p.firstVertex);
        expect(mesh.indices[i]).toBeLessThan(p.firstVertex + p.vertexCount);
      }
    }
    expect(next).toBe(mesh.indices.length);
  });

  it('has arm normals pointing away from the arm axis', () => {
    for (const side of ['L', 'R']) {
      const p = parts.find((q) => q.name === `arm.${side}`)!;
      const axis = { head: boneSegment(model, world, `upperarm.${side}`).head, tail: boneSegment(model, world, `hand.${side}`).tail };
      for (let v = p.firstVertex; v < p.firstVertex + p.vertexCount; v++) {
        const x = vertex(mesh.positions, v);
        const { t } = along(x, axis);
        const tc = Math.min(Math.max(t, 0), 1);
        const c: V = [axis.head[0] + tc * (axis.tail[0] - axis.head[0]), axis.head[1] + tc * (axis.tail[1] - axis.head[1]), axis.head[2] + tc * (axis.tail[2] - axis.head[2])];
        const out = sub(x, c);
        if (len(out) < 1e-6) continue;
        expect(dot(vertex(mesh.normals, v), out)).toBeGreaterThan(0);
      }
    }
  });

  it('stands on y = 0, about 1.6 m tall, facing +Z', () => {
    let miny = Infinity, maxy = -Infinity;
    for (let v = 0; v < nv; v++) { miny = Math.min(miny, mesh.positions[3 * v + 1]); maxy = Math.max(maxy, mesh.positions[3 * v + 1]); }
    expect(Math.abs(miny)).toBeLessThan(1e-6);
    expect(maxy).toBeGreaterThan(1.5);
    expect(maxy).toBeLessThan(1.7);
    // the pupils (dark vertices) are on the front of the head
    const pupil = BUILTIN_COLORS.pupil;
    let count = 0;
    for (let v = 0; v < nv; v++) {
      if ([0, 1, 2].every((c) => Math.abs(mesh.colors![3 * v + c] - pupil[c]) < 1e-6)) {
        count++;
        expect(mesh.positions[3 * v + 2]).toBeGreaterThan(0.1);
        expect(mesh.positions[3 * v + 1]).toBeGreaterThan(1.3);
      }
    }
    expect(count).toBeGreaterThanOrEqual(2);
  });

  it('has normalised skin weights, at most 4 influences, valid bone indices', () => {
    const nb = model.skeleton.names.length;
    const bad: string[] = [];
    for (let v = 0; v < nv; v++) {
      let sum = 0, nonzero = 0;
      for (let k = 0; k < 8; k++) {
        const w = mesh.weights[8 * v + k];
        if (!(w >= 0)) bad.push(`vertex ${v} slot ${k}: negative weight ${w}`);
        if (w > 0) { nonzero++; if (!(mesh.joints[8 * v + k] < nb)) bad.push(`vertex ${v} slot ${k}: bone ${mesh.joints[8 * v + k]}`); }
        if (k >= 4 && w !== 0) bad.push(`vertex ${v} slot ${k}: weight in slots 4..7`);
        sum += w;
      }
      if (!(Math.abs(sum - 1) < 1e-6)) bad.push(`vertex ${v}: weights sum to ${sum}`);
      if (nonzero < 1 || nonzero > 4) bad.push(`vertex ${v}: ${nonzero} influences`);
    }
    expect(bad).toEqual([]);
  });

  it('puts left-side bones on +X and right-side bones on -X', () => {
    for (let v = 0; v < nv; v++) {
      const l = weightOf(model, v, model.skeleton.names.flatMap((n, i) => (n.endsWith('.L') ? [i] : [])));
      const r = weightOf(model, v, model.skeleton.names.flatMap((n, i) => (n.endsWith('.R') ? [i] : [])));
      if (l >= 0.5) expect(mesh.positions[3 * v]).toBeGreaterThan(0);
      if (r >= 0.5) expect(mesh.positions[3 * v]).toBeLessThan(0);
    }
  });

  it('blends weights smoothly at the joints: no seam, a band at every arm and leg joint', () => {
    const nb = model.skeleton.names.length;
    // no triangle jumps from one bone to another
    const seams: string[] = [];
    for (let t = 0; t < mesh.indices.length; t += 3) {
      for (let b = 0; b < nb; b++) {
        const w = [0, 1, 2].map((k) => weightOf(model, mesh.indices[t + k], [b]));
        if (!(Math.max(...w) - Math.min(...w) < 0.75)) seams.push(`triangle ${t / 3} bone ${model.skeleton.names[b]}`);
      }
    }
    expect(seams).toEqual([]);
    // each joint has vertices of intermediate weight
    for (const [parent, child] of [['upperarm.L', 'forearm.L'], ['forearm.R', 'hand.R'], ['shoulder.L', 'upperarm.L'], ['thigh.L', 'shin.L'], ['spine', 'chest'], ['chest', 'neck']]) {
      let blended = 0;
      for (let v = 0; v < nv; v++) {
        const wc = weightOf(model, v, [bone(child)]), wp = weightOf(model, v, [bone(parent)]);
        if (wc > 0.05 && wc < 0.95 && Math.abs(wc + wp - 1) < 1e-6) blended++;
      }
      expect(blended, `${parent}/${child}`).toBeGreaterThanOrEqual(16);
    }
  });

  it('weights the forearm rigidly away from its joints, and its >= 0.5 vertices lie on the forearm', () => {
    for (const side of ['L', 'R']) {
      const fore = boneSegment(model, world, `forearm.${side}`);
      const L = len(sub(fore.tail, fore.head));
      const handL = model.skeleton.tails![3 * bone(`hand.${side}`) + 1];
      let selected = 0;
      for (let v = 0; v < nv; v++) {
        const x = vertex(mesh.positions, v);
        const { t, radial } = along(x, fore);
        const w = weightOf(model, v, [bone(`forearm.${side}`)]);
        if (w >= 0.5) {
          selected++;
          expect(t).toBeGreaterThan(0);
          expect(t).toBeLessThan(1);
          expect(radial).toBeLessThan(0.06);
        }
        // rigid (weight exactly 1, one influence) between the +-20 % bands of the elbow and the wrist
        if (radial < 0.08 && t * L > 0.2 * L && (1 - t) * L > 0.2 * Math.min(L, handL)) {
          expect(w).toBe(1);
        }
      }
      expect(selected).toBe(BUILTIN_DEFAULTS.forearmRings * BUILTIN_DEFAULTS.segments);
    }
  });

  it('binds the hand rigidly to the hand bone beyond the wrist band', () => {
    for (const side of ['L', 'R']) {
      const hand = boneSegment(model, world, `hand.${side}`);
      const L = len(sub(hand.tail, hand.head));
      let rigid = 0;
      for (let v = 0; v < nv; v++) {
        const { t, radial } = along(vertex(mesh.positions, v), hand);
        if (radial < 0.08 && t * L > 0.2 * L) {
          expect(weightOf(model, v, [bone(`hand.${side}`)])).toBe(1);
          rigid++;
        }
      }
      expect(rigid).toBeGreaterThanOrEqual(3 * BUILTIN_DEFAULTS.segments);
    }
  });

  it('gives the forearm enough rings for a smooth lattice (>= 24 around, >= 20 along)', () => {
    const fore = boneSegment(model, world, 'forearm.L');
    const ts = new Set<string>();
    let count = 0;
    for (let v = 0; v < nv; v++) {
      if (weightOf(model, v, [bone('forearm.L')]) >= 0.5) { ts.add(along(vertex(mesh.positions, v), fore).t.toFixed(4)); count++; }
    }
    expect(ts.size).toBeGreaterThanOrEqual(20);
    expect(count / ts.size).toBeGreaterThanOrEqual(24);
    const more = createBuiltinCharacter({ segments: 32, forearmRings: 40 });
    let sel = 0;
    for (let v = 0; v < more.mesh.positions.length / 3; v++) if (weightOf(more, v, [bone('forearm.R')]) >= 0.5) sel++;
    expect(sel).toBe(32 * 40);
  });

  it('colours every vertex in 0..1: skin on forearms and hands, shoe colours on the (rigid) shoes', () => {
    const c = mesh.colors!;
    for (let i = 0; i < c.length; i++) { expect(c[i]).toBeGreaterThanOrEqual(0); expect(c[i]).toBeLessThanOrEqual(1); }
    const is = (v: number, rgb: readonly number[]) => rgb.every((x, k) => Math.abs(c[3 * v + k] - x) < 1e-6);
    for (let v = 0; v < nv; v++) {
      if (weightOf(model, v, [bone('forearm.L'), bone('hand.L'), bone('hand.R')]) >= 0.5) expect(is(v, BUILTIN_COLORS.skin)).toBe(true);
    }
    for (const side of ['L', 'R']) {
      const shoe = parts.find((p) => p.name === `shoe.${side}`)!;
      for (let v = shoe.firstVertex; v < shoe.firstVertex + shoe.vertexCount; v++) {
        expect(is(v, BUILTIN_COLORS.shoe) || is(v, BUILTIN_COLORS.sole)).toBe(true);
        expect(weightOf(model, v, [bone(`foot.${side}`)])).toBe(1);
      }
    }
  });

  it('is deterministic: two calls give identical arrays', () => {
    const a = createBuiltinCharacter(), b = createBuiltinCharacter();
    for (const k of ['positions', 'normals', 'indices', 'joints', 'weights', 'colors'] as const) {
      expect(a.mesh[k]).not.toBe(b.mesh[k]);
      expect(Buffer.from(a.mesh[k]!.buffer).equals(Buffer.from(b.mesh[k]!.buffer))).toBe(true);
    }
    for (const k of ['parents', 'restTranslations', 'restRotations', 'restScales', 'inverseBindMatrices', 'tails'] as const) {
      expect(Buffer.from(a.skeleton[k]!.buffer).equals(Buffer.from(b.skeleton[k]!.buffer))).toBe(true);
    }
    expect(a.skeleton.names).toEqual(b.skeleton.names);
  });

  it('headRings: 1 is the default mesh bit for bit; 5 gives the body above the neck joint about 5x the rings (issue 14\'s paper workload: a ~1,500-vertex neck lattice)', () => {
    const d = createBuiltinCharacter(), one = createBuiltinCharacter({ headRings: 1 });
    expect(one.mesh.positions).toEqual(d.mesh.positions);
    expect(one.mesh.indices).toEqual(d.mesh.indices);
    const neckY = restWorld(d.skeleton)[d.skeleton.names.indexOf('neck')][13];
    // body vertices above the neck joint (the part's vertex range)
    const above = (r: ReturnType<typeof createBuiltinCharacterWithParts>) => {
      const b = r.parts.find((p) => p.name === 'body')!;
      let k = 0;
      for (let v = b.firstVertex; v < b.firstVertex + b.vertexCount; v++) if (r.model.mesh.positions[3 * v + 1] > neckY + 0.01) k++;
      return k;
    };
    const n1 = above(createBuiltinCharacterWithParts()), n5 = above(createBuiltinCharacterWithParts({ headRings: 5 }));
    // each key interval's ring count is rounded: about 5x (measured 5.98 at the default 24 segments)
    expect(n5 / n1).toBeGreaterThan(4.5);
    expect(n5 / n1).toBeLessThan(6.5);
  });

  it('rejects bad options with an ElasticFFDError naming the option', () => {
    const bad: [Partial<BuiltinOptions> | Record<string, unknown>, string][] = [
      [{ segments: 7 }, 'options.segments'],
      [{ segments: 24.5 }, 'options.segments'],
      [{ segments: Number.NaN }, 'options.segments'],
      [{ forearmRings: 0 }, 'options.forearmRings'],
      [{ headRings: 0 }, 'options.headRings'],
      [{ headRings: 2.5 }, 'options.headRings'],
      [{ armAngle: -0.1 }, 'options.armAngle'],
      [{ armAngle: 2 }, 'options.armAngle'],
      [{ armAngle: '0.5' }, 'options.armAngle'],
      [{ segmnets: 24 }, 'options.segmnets'],
    ];
    for (const [o, where] of bad) {
      let err: unknown;
      try { createBuiltinCharacter(o as Partial<BuiltinOptions>); } catch (e) { err = e; }
      expect(err).toBeInstanceOf(ElasticFFDError);
      expect((err as ElasticFFDError).where).toBe(`builtin ${where}`);
    }
    expect(() => createBuiltinCharacter(null as unknown as Partial<BuiltinOptions>)).toThrow(ElasticFFDError);
    expect(() => createBuiltinCharacter({ segments: undefined })).not.toThrow();
  });
});
