// Collider math against brute force, and the spring projection: a control
// point whose target is inside a collider rests on the surface plus the
// margin, without jitter, with its inward velocity removed.
import { describe, expect, it } from 'vitest';
import { Colliders, closestSegmentParameters, constrainSprings } from '../../../src/core/collide/index.ts';
import { SpringSystem } from '../../../src/core/springs/index.ts';
import { mat4 } from '../../../src/core/math/index.ts';
import { rng } from '../../helpers/random.ts';

const at = (p: number[], q: number[], t: number) => p.map((x, a) => x + t * (q[a] - x));
const dist = (p: number[], q: number[]) => Math.hypot(p[0] - q[0], p[1] - q[1], p[2] - q[2]);

describe('segment math', () => {
  it('closest points of two segments match a brute-force search (150 random pairs)', () => {
    const r = rng(5), st = new Float64Array(2);
    for (let k = 0; k < 150; k++) {
      const v = () => [r() * 2 - 1, r() * 2 - 1, r() * 2 - 1];
      const p0 = v(), p1 = k % 10 === 0 ? p0 : v(), q0 = v(), q1 = v();
      closestSegmentParameters(st, p0[0], p0[1], p0[2], p1[0], p1[1], p1[2], q0[0], q0[1], q0[2], q1[0], q1[1], q1[2]);
      const d = dist(at(p0, p1, st[0]), at(q0, q1, st[1]));
      let best = Infinity;
      for (let i = 0; i <= 100; i++) for (let j = 0; j <= 100; j++) best = Math.min(best, dist(at(p0, p1, i / 100), at(q0, q1, j / 100)));
      expect(d).toBeLessThanOrEqual(best + 1e-12);
      expect(best - d).toBeLessThan(4e-2);
    }
  });

  it('signed distance and pushOut of a capsule on a moved, scaled bone', () => {
    const world = mat4.create();
    world[0] = 2; world[5] = 2; world[10] = 2; world[12] = 1; // scale 2, moved +1 in x
    const c = new Colliders([{ bone: 'b', offset: [0, 0, 0], tail: [0, 1, 0], radius: 0.1 }], () => 0);
    c.update(world);
    expect(Array.from(c.world)).toEqual([1, 0, 0, 1, 2, 0]);
    expect(c.radius[0]).toBe(0.2);
    const n = new Float64Array(3);
    expect(c.signedDistance(n, 0, 0, 1.5, 1, 0)).toBeCloseTo(0.3, 12);
    expect(Array.from(n)).toEqual([1, 0, 0]);
    expect(c.signedDistance(n, 0, 0, 1, 2.1, 0)).toBeCloseTo(-0.1, 12); // the cap
    const p = new Float64Array([1.05, 1, 0]);
    expect(c.pushOut(p, 0, 0.01, null, 0, n)).toBeCloseTo(0.15, 12);
    expect(p[0]).toBeCloseTo(1.21, 12);
    // on the axis: a fixed perpendicular, never NaN
    expect(Number.isFinite(c.signedDistance(n, 0, 0, 1, 1, 0))).toBe(true);
    expect(Math.hypot(n[0], n[1], n[2])).toBeCloseTo(1, 12);
  });
});

describe('constrainSprings', () => {
  for (const integrator of ['verlet', 'exact'] as const) {
    it(`${integrator}: a point pulled into a sphere rests on it (surface + margin), no jitter, never inside`, () => {
      const s = new SpringSystem(1, { integrator, sleepEnergy: 0 });
      s.reset();
      const world = mat4.create(), inv = new Float64Array(16), scratch = new Float64Array(32), skip = new Uint8Array(1);
      const c = new Colliders([{ bone: 'b', offset: [0, -0.5, 0], radius: 0.4 }], () => 0);
      c.update(world);
      const cp = new Float64Array(3), margin = 0.01;
      s.targets[1] = -0.5; s.targetsChanged(); // the target is the sphere's centre: the spring pulls the point in
      const ys: number[] = [];
      for (let f = 0; f < 600; f++) {
        s.advance(1 / 60);
        s.interpolate(cp);
        scratch[7] = margin;
        constrainSprings(s, cp, world, inv, c, skip, scratch);
        const d = Math.hypot(s.positions[0], s.positions[1] + 0.5, s.positions[2]) - 0.4;
        expect(d).toBeGreaterThanOrEqual(margin - 1e-12);
        expect(Math.hypot(cp[0], cp[1] + 0.5, cp[2]) - 0.4).toBeGreaterThanOrEqual(margin - 1e-9);
        ys.push(s.positions[1]);
      }
      // at rest on the top of the sphere: y = -0.5 + 0.4 + margin; no frame-to-frame motion at the end
      expect(ys.at(-1)!).toBeCloseTo(-0.09, 9);
      let jitter = 0;
      for (let f = 500; f < 600; f++) jitter = Math.max(jitter, Math.abs(ys[f] - ys[f - 1]));
      expect(jitter).toBeLessThan(1e-12);
      expect(Math.abs(s.velocities[1])).toBeLessThan(1e-9);
    });
  }
});
