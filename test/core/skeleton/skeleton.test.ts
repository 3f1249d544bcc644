import { describe, expect, it } from 'vitest';
import { Skeleton, depthFirstOrder } from '../../../src/core/skeleton/index.ts';
import { ElasticFFDError } from '../../../src/core/errors.ts';
import { mat4 } from '../../../src/core/math/index.ts';
import type { SkeletonDesc } from '../../../src/core/model.ts';
import { ARM, TREE, axisAngle, makeDesc, rand, worldByRecursion, type BoneSpec } from './fixtures.ts';

const S = Math.SQRT1_2;

function expectMat(actual: ArrayLike<number>, expected: number[], digits = 12): void {
  expect(actual.length).toBe(16);
  for (let i = 0; i < 16; i++) expect(actual[i], `element ${i}`).toBeCloseTo(expected[i], digits);
}
const worldOf = (sk: Skeleton, b: number) => sk.world.subarray(16 * b, 16 * b + 16);

function errorOf(fn: () => unknown): ElasticFFDError {
  try { fn(); } catch (e) { expect(e).toBeInstanceOf(ElasticFFDError); return e as ElasticFFDError; }
  throw new Error('expected a throw');
}

describe('Skeleton forward kinematics', () => {
  it('matches hand-computed world matrices of a bent arm', () => {
    // upper arm turned 90 degrees about z, elbow bent another 90: upper (0,0,0) -> +y,
    // elbow at (0,1,0), forearm pointing -x, wrist at (-0.8,1,0), hand rotated 180 about z.
    const sk = new Skeleton(makeDesc(ARM));
    sk.localRotations.set([0, 0, S, S], 0);
    sk.localRotations.set([0, 0, S, S], 4);
    sk.updateWorld();
    expectMat(worldOf(sk, 0), [0, 1, 0, 0, -1, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]);
    expectMat(worldOf(sk, 1), [-1, 0, 0, 0, 0, -1, 0, 0, 0, 0, 1, 0, 0, 1, 0, 1]);
    expectMat(worldOf(sk, 2), [-1, 0, 0, 0, 0, -1, 0, 0, 0, 0, 1, 0, -0.8, 1, 0, 1]);
    const p = sk.jointPosition([0, 0, 0], 2);
    expect(p[0]).toBeCloseTo(-0.8, 12); expect(p[1]).toBeCloseTo(1, 12); expect(p[2]).toBeCloseTo(0, 12);
  });

  it('applies scale, a root matrix and offsets as hand-computed', () => {
    // root matrix: translate (0, 0, 5). Upper arm scaled (2, 1, 1): the elbow (1,0,0) lands at x = 2.
    const root = mat4.fromTranslation(mat4.create(), [0, 0, 5]) as Float64Array;
    const sk = new Skeleton(makeDesc(ARM, root));
    sk.localScales.set([2, 1, 1], 0);
    sk.offsets.set([0.5, 0, 0], 3); // forearm's joint pushed 0.5 along the upper arm's x (scaled by 2 too)
    sk.updateWorld();
    expectMat(worldOf(sk, 0), [2, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 5, 1]);
    expectMat(worldOf(sk, 1), [2, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 3, 0, 5, 1]);
    expectMat(worldOf(sk, 2), [2, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 4.6, 0, 5, 1]);
  });

  it('agrees with a recursive evaluation on random poses of a branching tree', () => {
    const r = rand(7);
    const sk = new Skeleton(makeDesc(TREE));
    for (let trial = 0; trial < 20; trial++) {
      const posed: BoneSpec[] = TREE.map((b) => ({
        ...b,
        t: [b.t[0] + r() - 0.5, b.t[1] + r() - 0.5, b.t[2] + r() - 0.5],
        r: axisAngle([r() - 0.5, r() - 0.5, r() - 0.5], 6 * r()),
        s: [0.5 + r(), 0.5 + r(), 0.5 + r()],
      }));
      posed.forEach((b, i) => {
        sk.localTranslations.set(b.t, 3 * i); sk.localRotations.set(b.r!, 4 * i); sk.localScales.set(b.s!, 3 * i);
      });
      sk.updateWorld();
      for (let i = 0; i < TREE.length; i++) expectMat(worldOf(sk, i), Array.from(worldByRecursion(posed, i)), 10);
    }
  });

  it('has identity skin matrices at rest and world * inverseBind when posed', () => {
    const sk = new Skeleton(makeDesc(TREE));
    for (let i = 0; i < sk.count; i++) expectMat(sk.skinMatrices.subarray(16 * i, 16 * i + 16), Array.from(mat4.create()));
    sk.localRotations.set(axisAngle([1, 2, 3], 0.7), 4 * 3);
    sk.updateWorld();
    for (let i = 0; i < sk.count; i++) {
      const expected = mat4.multiply(mat4.create(), worldOf(sk, i), sk.inverseBindMatrices.subarray(16 * i, 16 * i + 16));
      expectMat(sk.skinMatrices.subarray(16 * i, 16 * i + 16), Array.from(expected));
    }
  });

  it('updates one subtree with a partial loop exactly as a full update does', () => {
    const a = new Skeleton(makeDesc(TREE));
    const b = new Skeleton(makeDesc(TREE));
    for (const sk of [a, b]) { sk.localRotations.set(axisAngle([0, 1, 1], 0.4), 4 * 4); sk.localTranslations.set([0.2, 0.1, 0], 3 * 6); }
    a.updateWorld();
    b.updateWorld(4, b.subtreeEnd[4]);
    expect(Array.from(b.world)).toEqual(Array.from(a.world));
    expect(Array.from(b.skinMatrices)).toEqual(Array.from(a.skinMatrices));
  });

  it('updates world matrices only (skin false, a path) and the skin matrices later, exactly as a full update does', () => {
    const a = new Skeleton(makeDesc(TREE)), b = new Skeleton(makeDesc(TREE)), c = new Skeleton(makeDesc(TREE));
    const staleB = Array.from(b.skinMatrices);
    for (const sk of [a, b, c]) {
      for (let i = 0; i < sk.count; i++) { sk.localRotations.set(axisAngle([1, 2, 3 + i], 0.3 + 0.1 * i), 4 * i); sk.offsets.set([0.01 * i, 0, 0.02], 3 * i); }
      sk.localScales.set([1.2, 0.9, 1], 3 * 2);
    }
    a.updateWorld();
    b.updateWorld(0, b.count, false);
    expect(Array.from(b.world)).toEqual(Array.from(a.world));
    expect(Array.from(b.skinMatrices)).toEqual(staleB); // left as they were
    b.updateSkinMatrices();
    expect(Array.from(b.skinMatrices)).toEqual(Array.from(a.skinMatrices));
    // a root-to-leaf path (parent before child) gives the same world matrices on that path, nothing else written
    const path: number[] = [];
    for (let i = c.count - 1; i >= 0; i = c.parents[i]) path.unshift(i);
    const before = Float64Array.from(c.world);
    c.updateWorldPath(Int32Array.from(path));
    for (let i = 0; i < c.count; i++) {
      const want = path.includes(i) ? a.world : before;
      expect(Array.from(c.world.subarray(16 * i, 16 * i + 16)), `bone ${i}`).toEqual(Array.from(want.subarray(16 * i, 16 * i + 16)));
    }
    expect(errorOf(() => c.updateWorldPath(Int32Array.of(0, 99))).where).toBe('skeleton.updateWorldPath: path[1]');
    expect(errorOf(() => c.updateWorldPath(Int32Array.of(0), 0, 2)).where).toBe('skeleton.updateWorldPath');
    expect(errorOf(() => c.updateSkinMatrices(2, 1)).where).toBe('skeleton.updateSkinMatrices');
  });

  it('treats a non-unit rotation as its normalised rotation and a zero one as the identity', () => {
    const sk = new Skeleton(makeDesc(ARM));
    const q = axisAngle([0, 1, 0], 1.1);
    sk.localRotations.set(q, 4);
    sk.updateWorld();
    const unit = Array.from(sk.world);
    sk.localRotations.set(q.map((x) => 3 * x), 4);
    sk.updateWorld();
    for (let i = 0; i < unit.length; i++) expect(sk.world[i]).toBeCloseTo(unit[i], 12);
    sk.localRotations.set([0, 0, 0, 0], 4);
    sk.updateWorld();
    expect(sk.world.every(Number.isFinite)).toBe(true);
    expectMat(worldOf(sk, 1), [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 1, 0, 0, 1]);
  });

  it('resetPose restores the rest pose and clears the offsets', () => {
    const sk = new Skeleton(makeDesc(TREE));
    const rest = Array.from(sk.world);
    sk.localRotations.set(axisAngle([1, 0, 0], 1), 0);
    sk.localScales.set([2, 2, 2], 3);
    sk.localTranslations.set([9, 9, 9], 6);
    sk.offsets.set([1, 2, 3], 9);
    sk.updateWorld();
    sk.resetPose();
    sk.updateWorld();
    expect(Array.from(sk.offsets).every((x) => x === 0)).toBe(true);
    for (let i = 0; i < rest.length; i++) expect(sk.world[i]).toBeCloseTo(rest[i], 14);
    expect(Array.from(sk.restWorld)).toEqual(rest);
  });

  it('copies the desc: later edits to the desc do not reach the skeleton', () => {
    const desc = makeDesc(ARM);
    const sk = new Skeleton(desc);
    desc.restTranslations[3] = 100; desc.parents[2] = 0; desc.names[0] = 'x';
    expect(sk.restTranslations[3]).toBe(1);
    expect(sk.parents[2]).toBe(1);
    expect(sk.names[0]).toBe('upper');
  });
});

describe('Skeleton structure', () => {
  it('computes subtree ranges of a branching tree', () => {
    const sk = new Skeleton(makeDesc(TREE));
    expect(Array.from(sk.subtreeEnd)).toEqual([10, 3, 3, 8, 8, 8, 7, 8, 10, 10]);
    // every bone in [i, subtreeEnd[i]) has i as an ancestor, and none outside does
    for (let i = 0; i < sk.count; i++) {
      for (let j = 0; j < sk.count; j++) {
        let a = j; while (a >= 0 && a !== i) a = sk.parents[a];
        expect(a === i, `bone ${j} below ${i}`).toBe(j >= i && j < sk.subtreeEnd[i]);
      }
    }
  });

  it('finds bones by name', () => {
    const sk = new Skeleton(makeDesc(TREE));
    expect(sk.boneIndex('foot.L')).toBe(5);
    expect(sk.boneIndex('nope')).toBe(-1);
    expect(sk.requireBone('shin.R', 'rig.json: limbs[0]')).toBe(9);
    const e = errorOf(() => sk.requireBone('nope', 'rig.json: limbs[0].chain[1]'));
    expect(e.where).toBe('rig.json: limbs[0].chain[1]');
    expect(e.message).toContain('"nope"');
  });

  it('takes the direction from the farthest child, or an explicit tail', () => {
    const sk = new Skeleton(makeDesc(TREE));
    expect(sk.mainChild[0]).toBe(1); // spine (0.3) is farther than the thighs (0.11)
    expect(sk.mainChild[5]).toBe(7); // toe2 (0.151) is farther than toe1 (0.112)
    expect(Array.from(sk.localTail([0, 0, 0], 5))).toEqual([0.15, -0.02, 0]);
    expect(Array.from(sk.localTail([0, 0, 0], 2))).toEqual([0, 0.25, 0]); // head: explicit tail
    expect(Array.from(sk.localTail([0, 0, 0], 3))).toEqual([0.45, 0, 0]);
    expect(sk.hasTail(6)).toBe(false);
    expect(sk.hasTail(9)).toBe(true);
  });

  it('measures bone length in world units at rest, through the scales above', () => {
    const specs: BoneSpec[] = [
      { name: 'root', parent: -1, t: [0, 0, 0], s: [2, 2, 2] },
      { name: 'a', parent: 0, t: [0, 1, 0], s: [1, 3, 1] },
      { name: 'b', parent: 1, t: [0, 0.5, 0], tail: [0.1, 0, 0] },
    ];
    const sk = new Skeleton(makeDesc(specs, mat4.fromRotationTranslationScale(mat4.create(), [0, 0, 0, 1], [0, 0, 0], [0.5, 0.5, 0.5]) as Float64Array));
    expect(sk.boneLength(0)).toBeCloseTo(1 * 2 * 0.5, 12);      // child at 1, root scale 2, root matrix 0.5
    expect(sk.boneLength(1)).toBeCloseTo(0.5 * 3 * 2 * 0.5, 12); // along a's y (scale 3)
    expect(sk.boneLength(2)).toBeCloseTo(0.1 * 1 * 2 * 0.5, 12); // tail along x (a's x scale is 1)
    // the current pose does not change it
    sk.localScales.set([5, 5, 5], 0); sk.updateWorld();
    expect(sk.boneLength(0)).toBeCloseTo(1, 12);
  });

  it('refuses a direction for a leaf without a tail and for a zero-length bone, naming the bone', () => {
    const sk = new Skeleton(makeDesc(TREE));
    let e = errorOf(() => sk.localTail([0, 0, 0], 6));
    expect(e.where).toContain('bone 6 "toe1.L"');
    expect(e.message).toContain('no child');
    const zero = new Skeleton(makeDesc([
      { name: 'a', parent: -1, t: [0, 0, 0] },
      { name: 'b', parent: 0, t: [0, 0, 0] },
      { name: 'c', parent: 1, t: [0, 0, 0], tail: [0, 0, 0] },
    ]));
    e = errorOf(() => zero.boneLength(0));
    expect(e.where).toContain('bone 0 "a"');
    expect(e.message).toContain('zero length');
    e = errorOf(() => zero.localTail([0, 0, 0], 2));
    expect(e.where).toContain('bone 2 "c"');
    expect(errorOf(() => zero.localTail([0, 0, 0], 3)).message).toContain('0..2');
  });
});

describe('Skeleton validation', () => {
  const arm = () => makeDesc(ARM);
  const cases: [string, (d: SkeletonDesc) => void, string, string][] = [
    ['a parent after its child', (d) => { d.parents = Int32Array.from([-1, 2, 0]); }, 'skeleton.parents[1]', 'comes after'],
    ['a cycle', (d) => { d.parents = Int32Array.from([-1, 2, 1]); }, 'skeleton.parents[1]', 'cycle'],
    ['a self-parent', (d) => { d.parents = Int32Array.from([-1, 1, 1]); }, 'skeleton.parents[1]', 'cycle'],
    ['a parent index out of range', (d) => { d.parents = Int32Array.from([-1, 0, 7]); }, 'skeleton.parents[2]', '0..2'],
    ['a duplicate name', (d) => { d.names = ['upper', 'fore', 'upper']; }, 'skeleton.names[2]', 'already used by bone 0'],
    ['an empty name', (d) => { d.names = ['upper', '', 'hand']; }, 'skeleton.names[1]', 'non-empty'],
    ['a non-finite translation', (d) => { d.restTranslations[7] = NaN; }, 'skeleton.restTranslations[2][1]', 'finite'],
    ['a non-finite scale', (d) => { d.restScales[3] = Infinity; }, 'skeleton.restScales[1][0]', 'finite'],
    ['a non-unit rotation', (d) => { d.restRotations[7] = 2; }, 'skeleton.restRotations[1]', 'unit quaternion'],
    ['a non-finite rotation', (d) => { d.restRotations[4] = NaN; }, 'skeleton.restRotations[1][0]', 'finite'],
    ['a singular inverse bind', (d) => { d.inverseBindMatrices.fill(0, 16, 32); }, 'skeleton.inverseBindMatrices[1]', 'invertible'],
    ['a non-finite inverse bind', (d) => { d.inverseBindMatrices[40] = NaN; }, 'skeleton.inverseBindMatrices[2][8]', 'finite'],
    ['a short translations array', (d) => { d.restTranslations = new Float64Array(8); }, 'skeleton.restTranslations', '9 for 3 bones'],
    ['a half-given tail', (d) => { d.tails = Float64Array.from([NaN, NaN, NaN, 1, NaN, NaN, NaN, NaN, NaN]); }, 'skeleton.tails[1]', 'three finite numbers'],
    ['a singular root matrix', (d) => { d.rootMatrix = new Float64Array(16); }, 'skeleton.rootMatrix', 'invertible'],
  ];
  for (const [what, edit, where, text] of cases) {
    it(`rejects ${what}, naming ${where}`, () => {
      const d = arm();
      edit(d);
      const e = errorOf(() => new Skeleton(d));
      expect(e.where).toBe(where);
      expect(e.message).toContain(text);
    });
  }

  it('rejects a subtree that is not contiguous (a parent closed by a sibling)', () => {
    // bone 3's parent is 1, but bone 2 (a sibling of 1) came between: not depth-first
    const d = makeDesc([
      { name: 'r', parent: -1, t: [0, 0, 0] }, { name: 'a', parent: 0, t: [1, 0, 0] },
      { name: 'b', parent: 0, t: [0, 1, 0] }, { name: 'a2', parent: 1, t: [1, 0, 0] },
    ]);
    const e = errorOf(() => new Skeleton(d));
    expect(e.where).toBe('skeleton.parents[3]');
    expect(e.message).toContain('depth-first');
  });

  it('prefixes errors with the given where', () => {
    const d = arm(); d.restScales[0] = NaN;
    expect(errorOf(() => new Skeleton(d, 'hero.glb: skin 0')).where).toBe('hero.glb: skin 0.restScales[0][0]');
  });

  it('accepts several roots and renormalises slightly-off rest rotations', () => {
    const d = makeDesc([{ name: 'a', parent: -1, t: [0, 0, 0] }, { name: 'b', parent: -1, t: [1, 0, 0] }]);
    d.restRotations.set([0, 0, 0, 1.0005], 4);
    const sk = new Skeleton(d);
    expect(sk.restRotations[7]).toBe(1);
    expect(Array.from(sk.subtreeEnd)).toEqual([1, 2]);
  });
});

describe('depthFirstOrder', () => {
  it('orders a shuffled tree so that a Skeleton accepts it, keeping sibling order', () => {
    // old indices: 0 foot(parent 3), 1 root, 2 spine(1), 3 shin(4), 4 thigh(1), 5 head(2)
    const parents = [3, -1, 1, 4, 1, 2];
    const order = depthFirstOrder(parents);
    expect(Array.from(order)).toEqual([1, 2, 5, 4, 3, 0]);
    const newOf = new Int32Array(6); order.forEach((old, k) => { newOf[old] = k; });
    const remapped = Array.from(order, (old) => (parents[old] < 0 ? -1 : newOf[parents[old]]));
    const specs: BoneSpec[] = remapped.map((p, k) => ({ name: `b${k}`, parent: p, t: [k, 0, 0] }));
    expect(() => new Skeleton(makeDesc(specs))).not.toThrow();
  });

  it('names a bone on a cycle', () => {
    const e = errorOf(() => depthFirstOrder([-1, 2, 1]));
    expect(e.where).toBe('skeleton.parents[1]');
    expect(e.message).toContain('cycle');
  });
});
