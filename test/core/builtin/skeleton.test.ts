// The built-in character's skeleton: names and hierarchy as specified, rest
// transforms and inverse bind matrices consistent, bone +Y toward the child.
import { describe, expect, it } from 'vitest';
import * as mat4 from '../../../src/core/math/mat4.ts';
import { createBuiltinCharacter, BUILTIN_DEFAULTS } from '../../../src/core/builtin/index.ts';
import { boneSegment, dot, len, point, restWorld, sub, type V } from './helpers.ts';

// The hierarchy of the issue, written out independently of the generator.
const EXPECTED_PARENT: Record<string, string | null> = {
  hips: null, spine: 'hips', chest: 'spine', neck: 'chest', head: 'neck',
  'shoulder.L': 'chest', 'upperarm.L': 'shoulder.L', 'forearm.L': 'upperarm.L', 'hand.L': 'forearm.L',
  'shoulder.R': 'chest', 'upperarm.R': 'shoulder.R', 'forearm.R': 'upperarm.R', 'hand.R': 'forearm.R',
  'thigh.L': 'hips', 'shin.L': 'thigh.L', 'foot.L': 'shin.L',
  'thigh.R': 'hips', 'shin.R': 'thigh.R', 'foot.R': 'shin.R',
};

const model = createBuiltinCharacter();
const sk = model.skeleton;
const world = restWorld(sk);
const n = sk.names.length;

describe('builtin skeleton', () => {
  it('has exactly the named bones, parents before children, with the specified hierarchy', () => {
    expect([...sk.names].sort()).toEqual(Object.keys(EXPECTED_PARENT).sort());
    for (let i = 0; i < n; i++) {
      expect(sk.parents[i]).toBeLessThan(i);
      const p = sk.parents[i];
      expect(p < 0 ? null : sk.names[p]).toBe(EXPECTED_PARENT[sk.names[i]]);
    }
    // depth-first: every bone's subtree is contiguous (a child follows its parent or a sibling's subtree)
    for (let i = 1; i < n; i++) {
      let a = i - 1; // the previous bone must be the parent or a descendant of the parent
      while (a >= 0 && a !== sk.parents[i]) a = sk.parents[a];
      expect(a).toBe(sk.parents[i]);
    }
    expect(sk.restTranslations.length).toBe(3 * n);
    expect(sk.restRotations.length).toBe(4 * n);
    expect(sk.restScales.length).toBe(3 * n);
    expect(sk.inverseBindMatrices.length).toBe(16 * n);
    expect(sk.tails?.length).toBe(3 * n);
  });

  it('stores unit rest rotations and unit scales', () => {
    for (let i = 0; i < n; i++) {
      const q = sk.restRotations.subarray(4 * i, 4 * i + 4);
      expect(Math.hypot(q[0], q[1], q[2], q[3])).toBeCloseTo(1, 12);
      expect([...sk.restScales.subarray(3 * i, 3 * i + 3)]).toEqual([1, 1, 1]);
    }
  });

  it('has inverse bind matrices that invert the rest world matrices composed from the local TRS', () => {
    const prod = mat4.create();
    for (let i = 0; i < n; i++) {
      const ibm = sk.inverseBindMatrices.subarray(16 * i, 16 * i + 16);
      mat4.multiply(prod, world[i], ibm);
      for (let k = 0; k < 16; k++) expect(Math.abs(prod[k] - (k % 5 === 0 ? 1 : 0))).toBeLessThan(1e-12);
      const inv = mat4.invert(mat4.create(), world[i])!;
      for (let k = 0; k < 16; k++) expect(Math.abs(ibm[k] - inv[k])).toBeLessThan(1e-12);
    }
  });

  it('orients every bone with local +Y toward its child (or its tail), tail = (0, length, 0)', () => {
    const t = sk.tails!;
    for (let i = 0; i < n; i++) {
      expect(t[3 * i]).toBe(0);
      expect(t[3 * i + 2]).toBe(0);
      expect(t[3 * i + 1]).toBeGreaterThan(0.03);
      const { head, tail } = boneSegment(model, world, sk.names[i]);
      const children = [...sk.parents].map((p, c) => (p === i ? c : -1)).filter((c) => c >= 0);
      if (children.length > 0) {
        // the tail is the joint of one child (the main one)
        const d = Math.min(...children.map((c) => len(sub(point(world[c], [0, 0, 0]), tail))));
        expect(d).toBeLessThan(1e-12);
      }
      // every bone's frame is orthonormal and right-handed
      const X: V = [world[i][0], world[i][1], world[i][2]], Y: V = [world[i][4], world[i][5], world[i][6]], Z: V = [world[i][8], world[i][9], world[i][10]];
      expect(len(X)).toBeCloseTo(1, 12); expect(len(Y)).toBeCloseTo(1, 12); expect(len(Z)).toBeCloseTo(1, 12);
      expect(dot(X, Y)).toBeCloseTo(0, 12); expect(dot(Y, Z)).toBeCloseTo(0, 12);
      expect(dot([X[1] * Y[2] - X[2] * Y[1], X[2] * Y[0] - X[0] * Y[2], X[0] * Y[1] - X[1] * Y[0]], Z)).toBeCloseTo(1, 12);
      expect(len(sub(tail, head))).toBeCloseTo(t[3 * i + 1], 12);
    }
  });

  it('is laid out as a humanoid: +Y up, left on +X, spine vertical, symmetric', () => {
    const head = (name: string) => boneSegment(model, world, name).head;
    expect(head('head')[1]).toBeGreaterThan(head('neck')[1]);
    expect(head('neck')[1]).toBeGreaterThan(head('chest')[1]);
    expect(head('chest')[1]).toBeGreaterThan(head('spine')[1]);
    expect(head('spine')[1]).toBeGreaterThan(head('hips')[1]);
    expect(head('shin.L')[1]).toBeLessThan(head('thigh.L')[1]);
    for (const b of ['shoulder', 'upperarm', 'forearm', 'hand', 'thigh', 'shin', 'foot']) {
      const l = head(`${b}.L`), r = head(`${b}.R`);
      if (b !== 'shoulder') expect(l[0]).toBeGreaterThan(0.05);
      expect(l[0]).toBeCloseTo(-r[0], 12);
      expect(l[1]).toBeCloseTo(r[1], 12);
      expect(l[2]).toBeCloseTo(r[2], 12);
    }
    // the feet point forward (+Z)
    const foot = boneSegment(model, world, 'foot.L');
    expect(foot.tail[2] - foot.head[2]).toBeGreaterThan(0.05);
  });

  it('hangs the arms at the A-pose angle below horizontal (and level for armAngle 0)', () => {
    const dirOf = (m: ReturnType<typeof createBuiltinCharacter>, name: string) => {
      const s = boneSegment(m, restWorld(m.skeleton), name);
      const d = sub(s.tail, s.head);
      return Math.asin(-d[1] / len(d));
    };
    for (const b of ['upperarm.L', 'forearm.L', 'hand.R']) expect(dirOf(model, b)).toBeCloseTo(BUILTIN_DEFAULTS.armAngle, 12);
    const tpose = createBuiltinCharacter({ armAngle: 0 });
    for (const b of ['upperarm.L', 'forearm.R']) expect(dirOf(tpose, b)).toBeCloseTo(0, 12);
  });
});
