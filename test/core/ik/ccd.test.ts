import { describe, expect, it } from 'vitest';
import { CCD_DEFAULTS, createChain, effectorPosition, solveCCD, solveCCDPath, validateChain, type CCDChain, type JointLimit } from '../../../src/core/ik/index.ts';
import { Skeleton } from '../../../src/core/skeleton/index.ts';
import { ElasticFFDError } from '../../../src/core/errors.ts';
import { mat4, quat, vec3 } from '../../../src/core/math/index.ts';
import { ARM, TREE, axisAngle, makeDesc, rand, type BoneSpec } from '../skeleton/fixtures.ts';

const REACH = 2.0; // ARM: 1 + 0.8 + 0.2 (effector at the hand's tip)

function errorOf(fn: () => unknown): ElasticFFDError {
  try { fn(); } catch (e) { expect(e).toBeInstanceOf(ElasticFFDError); return e as ElasticFFDError; }
  throw new Error('expected a throw');
}

function arm(root?: Float64Array) {
  const sk = new Skeleton(makeDesc(ARM, root));
  const chain = createChain(sk, ['upper', 'fore', 'hand'], { effectorOffset: [0.2, 0, 0] });
  return { sk, chain };
}

/** The effector computed independently: the hand's world matrix, rebuilt from the local pose with mat4, times the offset. */
function effectorByMatrices(sk: Skeleton, chain: CCDChain): Float64Array {
  let m = mat4.copy(mat4.create(), sk.rootMatrix);
  const path: number[] = [];
  for (let b = chain.joints[chain.joints.length - 1]; b >= 0; b = sk.parents[b]) path.unshift(b);
  for (const b of path) {
    const t = vec3.add([0, 0, 0], vec3.fromFlat([0, 0, 0], sk.localTranslations, b), vec3.fromFlat([0, 0, 0], sk.offsets, b));
    const local = mat4.fromRotationTranslationScale(mat4.create(), sk.localRotations.subarray(4 * b, 4 * b + 4), t, sk.localScales.subarray(3 * b, 3 * b + 3));
    m = mat4.multiply(mat4.create(), m, local) as Float64Array;
  }
  return mat4.transformPoint(vec3.create(), m, chain.effectorOffset) as Float64Array;
}

function randomPose(sk: Skeleton, joints: ArrayLike<number>, r: () => number, maxAngle = 3): void {
  for (let i = 0; i < joints.length; i++) sk.localRotations.set(axisAngle([r() - 0.5, r() - 0.5, r() - 0.5], maxAngle * r()), 4 * joints[i]);
  sk.updateWorld();
}

/** Rotation of bone b relative to its rest rotation (rest^-1 * R), unit, w >= 0. */
function deltaOf(sk: Skeleton, b: number): Float64Array {
  const rest = quat.conjugate(quat.create(), sk.restRotations.subarray(4 * b, 4 * b + 4));
  const d = quat.multiply(quat.create(), rest, quat.normalize(quat.create(), sk.localRotations.subarray(4 * b, 4 * b + 4))) as Float64Array;
  if (d[3] < 0) for (let i = 0; i < 4; i++) d[i] = -d[i];
  return d;
}

function allFinite(sk: Skeleton): boolean {
  return sk.localRotations.every(Number.isFinite) && sk.world.every(Number.isFinite) && sk.skinMatrices.every(Number.isFinite);
}

describe('solveCCD reaching', () => {
  it('reaches random reachable targets within 1e-4 of the chain length', () => {
    const { sk, chain } = arm();
    const r = rand(21);
    for (let t = 0; t < 60; t++) {
      sk.resetPose();
      randomPose(sk, chain.joints, r);
      const target = effectorPosition(vec3.create(), sk, chain); // reachable by construction
      sk.resetPose(); sk.updateWorld();
      const res = solveCCD(sk, chain, target, { iterations: 5000, tolerance: 1e-5 * REACH });
      const e = effectorByMatrices(sk, chain);
      expect(vec3.distance(e, target), `target ${t}`).toBeLessThanOrEqual(1e-4 * REACH);
      expect(res.residual).toBeCloseTo(vec3.distance(e, target), 12);
      expect(res.reached).toBe(res.residual <= 1e-5 * REACH);
    }
  });

  it('reaches a target in line with the straight rest pose (the fixed point of plain CCD)', () => {
    for (const limits of [undefined, [null, { kind: 'hinge', axis: [0, 0, 1], min: 0, max: 2.5 }, null] as (JointLimit | null)[]]) {
      const { sk } = arm();
      const chain = createChain(sk, ['upper', 'fore', 'hand'], { effectorOffset: [0.2, 0, 0], limits });
      const target = [1.5, 0, 0];
      const res = solveCCD(sk, chain, target, { iterations: 500, tolerance: 1e-6 });
      expect(res.residual).toBeLessThan(1e-6);
      expect(vec3.distance(effectorByMatrices(sk, chain), target)).toBeLessThan(1e-6);
    }
  });

  it('leaves the chain straight and pointing at an unreachable target, reporting the rest as residual', () => {
    const { sk, chain } = arm();
    const r = rand(22);
    for (let t = 0; t < 30; t++) {
      sk.resetPose();
      randomPose(sk, chain.joints, r, 1.5);
      const dir = vec3.normalize(vec3.create(), [r() - 0.5, r() - 0.5, r() - 0.5]);
      const dist = REACH * (1.2 + 2 * r());
      const target = vec3.scale(vec3.create(), dir, dist);
      const res = solveCCD(sk, chain, target, { iterations: 200, tolerance: 1e-6 });
      expect(res.reached).toBe(false);
      expect(res.iterations).toBe(200);
      expect(res.residual).toBeCloseTo(dist - REACH, 6);
      // every joint and the effector lie on the ray from the root toward the target, in order
      const points = [sk.jointPosition(vec3.create(), 1), sk.jointPosition(vec3.create(), 2), effectorByMatrices(sk, chain)];
      const along = [1, 1.8, 2];
      points.forEach((p, i) => {
        for (let c = 0; c < 3; c++) expect(p[c]).toBeCloseTo(dir[c] * along[i], 6);
      });
    }
  });

  it('covers more with a stretched bone (offsets make the chain longer)', () => {
    const { sk, chain } = arm();
    const target = [0, 2.3, 0.5];
    const d = vec3.length(target); // 2.354 > 2: out of reach at rest
    let res = solveCCD(sk, chain, target, { iterations: 300, tolerance: 1e-6 });
    expect(res.residual).toBeCloseTo(d - REACH, 5);
    // stretch the forearm by 0.5: the hand's joint moves 0.5 along the forearm (its parent's x)
    sk.resetPose();
    sk.offsets.set([0.5, 0, 0], 3 * 2);
    sk.updateWorld();
    res = solveCCD(sk, chain, target, { iterations: 300, tolerance: 1e-6 });
    expect(res.reached).toBe(true);
    expect(vec3.distance(effectorByMatrices(sk, chain), target)).toBeLessThan(1e-6);
  });

  it('aligns in world space under a non-uniform scale above the chain', () => {
    const root = mat4.fromRotationTranslationScale(mat4.create(), axisAngle([1, 1, 0], 0.5), [1, 2, 3], [1, 2, 0.5]) as Float64Array;
    const { sk, chain } = arm(root);
    const r = rand(23);
    for (let t = 0; t < 20; t++) {
      sk.resetPose();
      randomPose(sk, chain.joints, r, 2);
      const target = effectorPosition(vec3.create(), sk, chain);
      sk.resetPose(); sk.updateWorld();
      const res = solveCCD(sk, chain, target, { iterations: 5000, tolerance: 1e-6 });
      expect(vec3.distance(effectorByMatrices(sk, chain), target)).toBeLessThan(1e-4 * REACH);
      expect(res.residual).toBeLessThan(1e-4 * REACH);
    }
  });

  it('solves a chain that skips a bone and keeps the whole subtree of its root up to date', () => {
    // hips -> thigh.L -> shin.L -> foot.L -> toes; chain thigh.L .. foot.L skipping nothing,
    // and a second chain thigh.L, foot.L skipping the shin
    for (const names of [['thigh.L', 'shin.L', 'foot.L'], ['thigh.L', 'foot.L']]) {
      const sk = new Skeleton(makeDesc(TREE));
      const chain = createChain(sk, names, { effectorOffset: [0.15, -0.02, 0] });
      const target = [0.6, 0.35, 0.3]; // 0.84 from the thigh joint: reachable by both chains
      solveCCD(sk, chain, target, { iterations: 2000, tolerance: 1e-7 });
      expect(vec3.distance(effectorByMatrices(sk, chain), target)).toBeLessThan(1e-6);
      const after = Array.from(sk.world), skin = Array.from(sk.skinMatrices);
      sk.updateWorld();
      expect(Array.from(sk.world)).toEqual(after); // nothing was stale, toes and all
      expect(Array.from(sk.skinMatrices)).toEqual(skin);
      if (names.length === 2) expect(Array.from(sk.localRotations.subarray(16, 20))).toEqual(Array.from(sk.restRotations.subarray(16, 20)));
    }
  });

  it('with skinMatrices false leaves the same world matrices and pose, and the skin matrices to updateSkinMatrices', () => {
    const a = new Skeleton(makeDesc(TREE)), b = new Skeleton(makeDesc(TREE));
    const names = ['thigh.L', 'shin.L', 'foot.L'], target = [0.6, 0.35, 0.3];
    const ca = createChain(a, names, { effectorOffset: [0.15, -0.02, 0] }), cb = createChain(b, names, { effectorOffset: [0.15, -0.02, 0] });
    const stale = Array.from(b.skinMatrices);
    const ra = solveCCD(a, ca, target, { iterations: 50, tolerance: 1e-7 });
    const rb = solveCCD(b, cb, target, { iterations: 50, tolerance: 1e-7 }, undefined, false);
    expect(rb).toEqual(ra);
    expect(Array.from(b.localRotations)).toEqual(Array.from(a.localRotations));
    expect(Array.from(b.world)).toEqual(Array.from(a.world));
    expect(Array.from(b.skinMatrices)).toEqual(stale); // not written
    b.updateSkinMatrices();
    expect(Array.from(b.skinMatrices)).toEqual(Array.from(a.skinMatrices));
  });

  it('solveCCDPath: the same pose and path world matrices as solveCCD, the rest of the subtree left stale; a later subtree update gives the same bits', () => {
    const a = new Skeleton(makeDesc(TREE)), b = new Skeleton(makeDesc(TREE));
    const names = ['thigh.L', 'shin.L', 'foot.L'], target = [0.6, 0.35, 0.3];
    const ca = createChain(a, names, { effectorOffset: [0.15, -0.02, 0] }), cb = createChain(b, names, { effectorOffset: [0.15, -0.02, 0] });
    const root = a.boneIndex('thigh.L'), end = a.subtreeEnd[root];
    const staleWorld = Array.from(b.world);
    // two solves in a row with an offset changed in between (the planner's stretch refinement)
    for (const [sk, solve] of [[a, (): unknown => solveCCD(a, ca, target, { iterations: 3, tolerance: 1e-9 }, undefined, false)], [b, (): unknown => solveCCDPath(b, cb, target, { iterations: 3, tolerance: 1e-9 })]] as const) {
      const r1 = solve();
      sk.offsets[3 * sk.boneIndex('foot.L')] = 0.05;
      const r2 = solve();
      expect(r1).toBeDefined(); expect(r2).toBeDefined();
    }
    expect(Array.from(b.localRotations)).toEqual(Array.from(a.localRotations));
    const path = names.map((n) => a.boneIndex(n));
    for (const i of path) expect(Array.from(b.world.subarray(16 * i, 16 * i + 16))).toEqual(Array.from(a.world.subarray(16 * i, 16 * i + 16)));
    const offPath = [];
    for (let i = root; i < end; i++) if (!path.includes(i)) offPath.push(i);
    expect(offPath.length).toBeGreaterThan(0); // the toes hang below the effector bone
    for (const i of offPath) expect(Array.from(b.world.subarray(16 * i, 16 * i + 16))).toEqual(staleWorld.slice(16 * i, 16 * i + 16)); // not written
    b.updateWorld(root, end, false);
    expect(Array.from(b.world)).toEqual(Array.from(a.world));
  });

  it('each step sees the effector the world matrices give after the steps before it (a plain CCD sweep recomputing them after every step, written here)', () => {
    // The solver moves a tracked effector after each step instead of recomputing the path's world
    // matrices (ccd.ts, moveEffector): the same point up to rounding. The reference below is plain
    // CCD in the parent's space, with the matrices rebuilt after every step: free joints (weight 1
    // and 0.5), a non-uniform scale above the chain and on a chain bone, offsets, and a chain that
    // skips a bone (its parent is then not the joint before it).
    const root = mat4.fromRotationTranslationScale(mat4.create(), axisAngle([1, 1, 0], 0.5), [1, 2, 3], [1, 2, 0.5]) as Float64Array;
    const r = rand(77);
    let worst = 0;
    for (const names of [['hips', 'thigh.L', 'shin.L', 'foot.L'], ['hips', 'thigh.L', 'foot.L']]) {
      for (let trial = 0; trial < 6; trial++) {
        const sk = [new Skeleton(makeDesc(TREE, root)), new Skeleton(makeDesc(TREE, root))];
        const weights = names.map((_, k) => (k === 1 ? 0.5 : 1));
        const chains = sk.map((s) => createChain(s, names, { effectorOffset: [0.15, -0.02, 0.03], weights }));
        const target = [r() * 2 - 1, r() * 4, r() * 6 - 1];
        for (const s of sk) {
          s.localScales.set([1.3, 0.7, 1.1], 3 * s.boneIndex('shin.L'));
          s.offsets.set([0.05, 0.01, 0], 3 * s.boneIndex('foot.L'));
          s.updateWorld();
        }
        const sweeps = 1 + (trial % 3);
        solveCCD(sk[0], chains[0], target, { iterations: sweeps, tolerance: 0 });
        const s = sk[1], J = chains[1].joints, inv = mat4.create(), e = vec3.create(), t = vec3.create(), q = quat.create(), id = quat.create();
        for (let it = 0; it < sweeps; it++) {
          for (let k = J.length - 1; k >= 0; k--) {
            const j = J[k], p = s.parents[j];
            s.updateWorld();
            mat4.invert(inv, p < 0 ? s.rootMatrix : s.world.subarray(16 * p, 16 * p + 16));
            const jt = vec3.add(vec3.create(), vec3.fromFlat(vec3.create(), s.localTranslations, j), vec3.fromFlat(vec3.create(), s.offsets, j));
            vec3.normalize(e, vec3.sub(e, mat4.transformPoint(e, inv, effectorByMatrices(s, chains[1])), jt));
            vec3.normalize(t, vec3.sub(t, mat4.transformPoint(t, inv, target), jt));
            quat.slerp(q, id, quat.fromUnitVectors(q, e, t), weights[k]);
            const rq = s.localRotations.subarray(4 * j, 4 * j + 4);
            quat.normalize(rq, quat.multiply(rq, q, quat.normalize(rq, rq)));
          }
        }
        for (const j of J) for (let c = 0; c < 4; c++) worst = Math.max(worst, Math.abs(sk[0].localRotations[4 * j + c] - s.localRotations[4 * j + c]));
        expect(Array.from(sk[0].localRotations).every(Number.isFinite)).toBe(true);
      }
    }
    expect(worst).toBeLessThan(1e-12);
  });

  it('changes nothing when the effector is already on the target', () => {
    const { sk, chain } = arm();
    sk.localRotations.set(axisAngle([0, 0, 1], 0.3), 4);
    sk.updateWorld();
    const before = Array.from(sk.localRotations);
    const res = solveCCD(sk, chain, effectorPosition(vec3.create(), sk, chain));
    expect(res).toEqual({ residual: 0, iterations: 0, reached: true });
    expect(Array.from(sk.localRotations)).toEqual(before);
  });

  it('never rotates a joint of weight 0, and still converges with partial weights', () => {
    const sk = new Skeleton(makeDesc(ARM));
    const locked = createChain(sk, ['upper', 'fore', 'hand'], { effectorOffset: [0.2, 0, 0], weights: { upper: 0 } });
    const rest = Array.from(sk.localRotations.subarray(0, 4));
    solveCCD(sk, locked, [1.2, 0.6, 0.1], { iterations: 50, tolerance: 1e-9 });
    expect(Array.from(sk.localRotations.subarray(0, 4))).toEqual(rest);
    sk.resetPose(); sk.updateWorld();
    const soft = createChain(sk, ['upper', 'fore', 'hand'], { effectorOffset: [0.2, 0, 0], weights: Float64Array.from([0.3, 0.5, 0.5]) });
    expect(Array.from(soft.weights)).toEqual([0.3, 0.5, 0.5]);
    const res = solveCCD(sk, soft, [0.4, 1.2, -0.5], { iterations: 3000, tolerance: 1e-6 });
    expect(res.reached).toBe(true);
  });
});

describe('solveCCD limits', () => {
  const elbow: JointLimit = { kind: 'hinge', axis: [0, 0, 1], min: 0, max: 2.5 };
  const shoulder: JointLimit = { kind: 'cone', axis: [1, 0, 0], maxAngle: 1.0, maxTwist: 0.4 };
  const wrist: JointLimit = { kind: 'cone', maxAngle: 0.6 }; // axis: the bone direction

  function checkLimits(sk: Skeleton, chain: CCDChain): void {
    const eps = 1e-9;
    chain.limits.forEach((L, k) => {
      if (!L) return;
      const d = deltaOf(sk, chain.joints[k]);
      const axis = vec3.normalize(vec3.create(), L.axis!);
      if (L.kind === 'hinge') {
        // a rotation about the axis only, by an angle within [min, max]
        const along = vec3.dot(d, axis);
        expect(vec3.length(vec3.scaleAndAdd(vec3.create(), d, axis, -along))).toBeLessThan(eps); // no off-axis part
        const theta = 2 * Math.atan2(along, d[3]);
        expect(theta).toBeGreaterThanOrEqual(L.min - eps);
        expect(theta).toBeLessThanOrEqual(L.max + eps);
      } else {
        const moved = quat.rotateVec3(vec3.create(), d, axis);
        const swing = Math.acos(Math.min(1, Math.max(-1, vec3.dot(moved, axis))));
        expect(swing).toBeLessThanOrEqual(L.maxAngle + eps);
        if (L.maxTwist !== undefined) {
          // twist: what is left of d after the shortest arc that carries the axis where d carries it
          const arc = quat.fromUnitVectors(quat.create(), axis, moved);
          const twist = quat.multiply(quat.create(), quat.conjugate(arc, arc), d);
          expect(quat.angle(twist)).toBeLessThanOrEqual(L.maxTwist + eps);
        }
      }
    });
  }

  it('resolves the default cone axis from the bone direction', () => {
    const sk = new Skeleton(makeDesc(ARM));
    const chain = createChain(sk, ['upper', 'fore', 'hand'], { limits: [shoulder, elbow, wrist] });
    expect(chain.limits[2]).toEqual({ kind: 'cone', axis: [1, 0, 0], maxAngle: 0.6 });
    expect(Array.from(chain.effectorOffset)).toEqual([0.1, 0, 0]); // default: the middle of the hand
  });

  it('never violates hinge and cone limits on random targets, solve after solve', () => {
    const sk = new Skeleton(makeDesc(ARM));
    const chain = createChain(sk, ['upper', 'fore', 'hand'], { effectorOffset: [0.2, 0, 0], limits: [shoulder, elbow, wrist], weights: [1, 1, 0.8] });
    const r = rand(31);
    for (let t = 0; t < 150; t++) {
      const target = [4 * r() - 2, 4 * r() - 2, 4 * r() - 2];
      solveCCD(sk, chain, target, { iterations: 1 + Math.floor(30 * r()), tolerance: 1e-6 });
      checkLimits(sk, chain);
      expect(allFinite(sk)).toBe(true);
      if (t % 50 === 49) { sk.resetPose(); sk.updateWorld(); }
    }
  });

  it('never violates the limits of joints whose rest rotation is not about their limit axis', () => {
    // The hinge step works from per-solve linear forms of the rest rotation and the axis (ccd.ts,
    // prepareJoints); with identity rest rotations (ARM) a wrong sign in them cancels out, here not.
    const bent: BoneSpec[] = ARM.map((b, i) => ({ ...b, r: axisAngle(i === 1 ? [0.3, 1, 0.2] : [1, 0.4, -0.6], 0.4 + 0.3 * i) }));
    const sk = new Skeleton(makeDesc(bent));
    const chain = createChain(sk, ['upper', 'fore', 'hand'], { effectorOffset: [0.2, 0, 0], limits: [shoulder, elbow, wrist], weights: [1, 0.25, 0.8] });
    const r = rand(32);
    for (let t = 0; t < 100; t++) {
      solveCCD(sk, chain, [4 * r() - 2, 4 * r() - 2, 4 * r() - 2], { iterations: 1 + Math.floor(20 * r()), tolerance: 1e-6 });
      checkLimits(sk, chain);
    }
  });

  it('brings a pose that starts outside its limits inside them', () => {
    const sk = new Skeleton(makeDesc(ARM));
    const chain = createChain(sk, ['upper', 'fore', 'hand'], { effectorOffset: [0.2, 0, 0], limits: [shoulder, elbow, wrist] });
    sk.localRotations.set(axisAngle([0, 1, 1], 2.5), 0);
    sk.localRotations.set(axisAngle([1, 1, 0], -1), 4);
    sk.localRotations.set(axisAngle([0, 0, 1], 1.5), 8);
    sk.updateWorld();
    solveCCD(sk, chain, [0, 3, 0], { iterations: 1, tolerance: 0 });
    checkLimits(sk, chain);
  });

  it('sees a limit changed in place between two solves of the same chain (the per-solve tables follow the values, not the objects)', () => {
    // The solver keeps the tables of the chain it last prepared (ccd.ts, prepare) while the skeleton,
    // joints, limit objects and their values stay the same. Here one value at a time changes in the
    // same object; the second solve must equal a fresh chain built with the new values.
    type Cone = Extract<JointLimit, { kind: 'cone' }>;
    type Hinge = Extract<JointLimit, { kind: 'hinge' }>;
    const changes: [string, (L: JointLimit[]) => void][] = [
      ['a cone axis', (L) => { (L[0] as Cone).axis!.splice(0, 3, 0, 0.6, 0.8); }],
      ['a cone maxAngle', (L) => { (L[2] as Cone).maxAngle = 0.15; }],
      ['a default cone axis', (L) => { (L[2] as Cone).axis!.splice(0, 3, 0, 0, 1); }],
      ['a hinge axis', (L) => { (L[1] as Hinge).axis.splice(0, 3, 0, 1, 0); }],
      ['a limit kind', (L) => { Object.assign(L[0], { kind: 'hinge', min: -0.5, max: 0.5 }); }],
      ['the limit object', (L) => { L[2] = { kind: 'cone', maxAngle: 0.1, axis: [1, 0, 0] }; }],
    ];
    for (const [what, change] of changes) {
      const a = new Skeleton(makeDesc(ARM)), b = new Skeleton(makeDesc(ARM));
      const ca = createChain(a, ['upper', 'fore', 'hand'], { effectorOffset: [0.2, 0, 0], limits: [shoulder, elbow, wrist] });
      const target = [0.4, 1.2, 0.9], opts = { iterations: 6, tolerance: 0 };
      solveCCD(a, ca, target, opts);
      change(ca.limits as JointLimit[]);
      a.resetPose(); a.updateWorld();
      solveCCD(a, ca, target, opts);
      const cb = createChain(b, ['upper', 'fore', 'hand'], { effectorOffset: [0.2, 0, 0], limits: ca.limits.map((L) => structuredClone(L)) });
      solveCCD(b, cb, target, opts);
      expect(Array.from(a.localRotations), what).toEqual(Array.from(b.localRotations));
      checkLimits(a, ca);
    }
  });

  it('sees the joints of a chain changed in place between two solves', () => {
    const a = new Skeleton(makeDesc(TREE)), b = new Skeleton(makeDesc(TREE));
    const ca = createChain(a, ['thigh.L', 'shin.L'], { effectorOffset: [0.3, 0, 0] });
    const target = [0.3, 0.2, 0.4], opts = { iterations: 4, tolerance: 0 };
    solveCCD(a, ca, target, opts);
    b.localRotations.set(a.localRotations); b.updateWorld(); // the pose after the first solve, on another skeleton
    ca.joints.set([a.boneIndex('thigh.R'), a.boneIndex('shin.R')]);
    solveCCD(a, ca, target, opts);
    solveCCD(b, createChain(b, ['thigh.R', 'shin.R'], { effectorOffset: [0.3, 0, 0] }), target, opts);
    expect(Array.from(a.localRotations)).toEqual(Array.from(b.localRotations));
  });

  it('reaches a planar target with two hinges (analytically reachable)', () => {
    const sk = new Skeleton(makeDesc(ARM));
    const chain = createChain(sk, ['upper', 'fore'], {
      effectorOffset: [0.8, 0, 0],
      limits: [{ kind: 'hinge', axis: [0, 0, 1], min: -Math.PI, max: Math.PI }, { kind: 'hinge', axis: [0, 0, 1], min: 0, max: 2.5 }],
    });
    // law of cosines: elbow bend 1.2 rad puts the wrist at distance sqrt(1 + 0.64 + 1.6 cos 1.2) from the shoulder
    const d = Math.sqrt(1 + 0.64 + 1.6 * Math.cos(1.2));
    const target = [d * Math.cos(2), d * Math.sin(2), 0];
    const res = solveCCD(sk, chain, target, { iterations: 2000, tolerance: 1e-8 });
    expect(res.reached).toBe(true);
    expect(2 * Math.atan2(deltaOf(sk, 1)[2], deltaOf(sk, 1)[3])).toBeCloseTo(1.2, 6);
  });
});

describe('solveCCD robustness', () => {
  const degenerate: [string, (sk: Skeleton) => number[]][] = [
    ['on the root joint', () => [0, 0, 0]],
    ['on the elbow', (sk) => Array.from(sk.jointPosition([0, 0, 0], 1))],
    ['on the wrist', (sk) => Array.from(sk.jointPosition([0, 0, 0], 2))],
    ['straight behind the root', () => [-1, 0, 0]],
    ['far behind the root', () => [-1e6, 0, 0]],
    ['on the chain line, inside', () => [0.5, 0, 0]],
    ['very close to the effector', () => [2 + 1e-13, 0, 0]],
  ];
  const limitSets: [string, (JointLimit | null)[] | undefined][] = [
    ['free joints', undefined],
    ['limited joints', [{ kind: 'cone', maxAngle: 1.2, maxTwist: 0.3 }, { kind: 'hinge', axis: [0, 0, 1], min: 0, max: 2.5 }, { kind: 'cone', maxAngle: 0.5 }]],
  ];
  for (const [lname, limits] of limitSets) {
    for (const [what, targetOf] of degenerate) {
      it(`never makes NaN for a target ${what} (${lname}), and is deterministic`, () => {
        const runs: number[][] = [];
        for (let rep = 0; rep < 2; rep++) {
          const sk = new Skeleton(makeDesc(ARM));
          const chain = createChain(sk, ['upper', 'fore', 'hand'], { effectorOffset: [0.2, 0, 0], limits });
          const target = targetOf(sk);
          const res = solveCCD(sk, chain, target, { iterations: 40, tolerance: 1e-9 });
          expect(Number.isFinite(res.residual)).toBe(true);
          expect(allFinite(sk)).toBe(true);
          runs.push([...sk.localRotations, res.residual, res.iterations]);
        }
        expect(runs[1]).toEqual(runs[0]);
      });
    }
  }

  it('a zero scale on a chain bone: the joints below it (a singular parent matrix) are not turned, the ones above still aim, no NaN', () => {
    // fore scaled to 0: the hand's parent matrix is singular and the whole hand collapses onto the
    // elbow, so the hand is left alone, the elbow's own step has nothing to aim (the effector is on
    // its joint) and the shoulder points the elbow at the target
    const sk = new Skeleton(makeDesc(ARM));
    const chain = createChain(sk, ['upper', 'fore', 'hand'], { effectorOffset: [0.2, 0, 0] });
    sk.localScales.set([0, 0, 0], 3 * 1);
    sk.localRotations.set(axisAngle([0, 1, 0], 0.4), 4 * 2);
    sk.updateWorld();
    const before = Array.from(sk.localRotations);
    const target = [0.3, 1.2, 0.4];
    solveCCD(sk, chain, target, { iterations: 20, tolerance: 1e-9 });
    expect(allFinite(sk)).toBe(true);
    expect(Array.from(sk.localRotations.subarray(4, 12))).toEqual(before.slice(4, 12)); // fore and hand as they were
    const elbow = sk.jointPosition(vec3.create(), 1);
    expect(vec3.distance(vec3.normalize(elbow, elbow), vec3.normalize(vec3.create(), target))).toBeLessThan(1e-9);
    // the chain's root scaled to 0: everything collapses onto the root joint, nothing to aim, nothing turned
    const sk2 = new Skeleton(makeDesc(ARM));
    const chain2 = createChain(sk2, ['upper', 'fore', 'hand'], { effectorOffset: [0.2, 0, 0] });
    sk2.localScales.set([0, 0, 0], 0);
    sk2.updateWorld();
    const before2 = Array.from(sk2.localRotations);
    const res = solveCCD(sk2, chain2, target, { iterations: 20, tolerance: 1e-9 });
    expect(allFinite(sk2)).toBe(true);
    expect(Array.from(sk2.localRotations)).toEqual(before2);
    expect(res.residual).toBeCloseTo(vec3.length(target), 12);
  });

  it('is deterministic over a sequence of random targets', () => {
    const runs: number[][] = [];
    for (let rep = 0; rep < 2; rep++) {
      const { sk, chain } = arm();
      const r = rand(41);
      const out: number[] = [];
      for (let t = 0; t < 40; t++) {
        const res = solveCCD(sk, chain, [4 * r() - 2, 4 * r() - 2, 4 * r() - 2]);
        out.push(res.residual, res.iterations, ...sk.localRotations);
      }
      runs.push(out);
    }
    expect(runs[1]).toEqual(runs[0]);
  });

  it('uses CCD_DEFAULTS and writes into a given result object', () => {
    const { sk, chain } = arm();
    const result = { residual: -1, iterations: -1, reached: false };
    const back = solveCCD(sk, chain, [0, 10, 0], undefined, result);
    expect(back).toBe(result);
    expect(result.iterations).toBe(CCD_DEFAULTS.iterations);
    expect(result.residual).toBeCloseTo(8, 3);
  });

  it('rejects a non-finite target and bad options, naming them', () => {
    const { sk, chain } = arm();
    expect(errorOf(() => solveCCD(sk, chain, [0, NaN, 0])).where).toBe('solveCCD: target');
    expect(errorOf(() => solveCCD(sk, chain, [0, 1, 0], { iterations: 1.5, tolerance: 0 })).where).toBe('solveCCD: options.iterations');
    expect(errorOf(() => solveCCD(sk, chain, [0, 1, 0], { iterations: 1, tolerance: -1 })).where).toBe('solveCCD: options.tolerance');
    const bad: CCDChain = { ...chain, joints: Int32Array.from([2, 0]), weights: new Float64Array([1, 1]), limits: [null, null] };
    expect(errorOf(() => solveCCD(sk, bad, [0, 1, 0])).where).toBe('solveCCD: chain.joints');
  });
});

describe('createChain validation', () => {
  const sk = new Skeleton(makeDesc(TREE));
  const cases: [string, () => unknown, string, string][] = [
    ['an unknown bone', () => createChain(sk, ['thigh.L', 'knee.L']), 'chain.joints[1]', '"knee.L"'],
    ['joints out of order', () => createChain(sk, ['shin.L', 'thigh.L']), 'chain.joints[1]', 'not an ancestor'],
    ['joints on different branches', () => createChain(sk, ['thigh.R', 'foot.L']), 'chain.joints[1]', 'not an ancestor'],
    ['a repeated joint', () => createChain(sk, ['shin.L', 'shin.L']), 'chain.joints[1]', 'not an ancestor'],
    ['an empty chain', () => createChain(sk, []), 'chain.joints', 'at least one'],
    ['a weight above 1', () => createChain(sk, ['thigh.L', 'shin.L'], { weights: [1, 1.5] }), 'chain.weights[1]', '0..1'],
    ['a NaN weight', () => createChain(sk, ['thigh.L', 'shin.L'], { weights: { 'thigh.L': NaN } }), 'chain.weights[0]', '0..1'],
    ['weights of the wrong length', () => createChain(sk, ['thigh.L', 'shin.L'], { weights: [1] }), 'chain.weights', '2 entries'],
    ['a limit for a bone outside the chain', () => createChain(sk, ['thigh.L', 'shin.L'], { limits: { 'foot.L': { kind: 'cone', maxAngle: 1 } } }), 'chain.limits.foot.L', 'not a joint'],
    ['a hinge with min > max', () => createChain(sk, ['thigh.L', 'shin.L'], { limits: [null, { kind: 'hinge', axis: [0, 0, 1], min: 1, max: 0 }] }), 'chain.limits[1]', 'min <= max'],
    ['a hinge range beyond pi', () => createChain(sk, ['thigh.L', 'shin.L'], { limits: [null, { kind: 'hinge', axis: [0, 0, 1], min: 0, max: 4 }] }), 'chain.limits[1].max', '-pi..pi'],
    ['a zero hinge axis', () => createChain(sk, ['thigh.L', 'shin.L'], { limits: [{ kind: 'hinge', axis: [0, 0, 0], min: 0, max: 1 }, null] }), 'chain.limits[0].axis', 'non-zero'],
    ['a negative cone angle', () => createChain(sk, ['thigh.L', 'shin.L'], { limits: [{ kind: 'cone', maxAngle: -0.1 }, null] }), 'chain.limits[0].maxAngle', '0..pi'],
    ['a cone on a bone without direction', () => createChain(sk, ['foot.L', 'toe1.L'], { limits: [null, { kind: 'cone', maxAngle: 1 }] }), 'chain.limits[1].axis', 'no child'],
    ['an unknown limit kind', () => createChain(sk, ['thigh.L', 'shin.L'], { limits: [{ kind: 'slider', maxAngle: 1 } as unknown as JointLimit, null] }), 'chain.limits[0].kind', '"slider"'],
    ['a short effector offset', () => createChain(sk, ['thigh.L', 'shin.L'], { effectorOffset: [1, 2] }), 'chain.effectorOffset', '3 numbers'],
    ['a non-finite effector offset', () => createChain(sk, ['thigh.L', 'shin.L'], { effectorOffset: [1, Infinity, 0] }), 'chain.effectorOffset', 'finite'],
  ];
  for (const [what, fn, where, text] of cases) {
    it(`rejects ${what}, naming ${where}`, () => {
      const e = errorOf(fn);
      expect(e.where).toBe(where);
      expect(e.message).toContain(text);
    });
  }

  it('validateChain names the joint of a hand-built chain', () => {
    const chain: CCDChain = { joints: Int32Array.from([3, 4]), effectorOffset: new Float64Array(3), limits: [null, null], weights: Float64Array.from([1, -1]) };
    const e = errorOf(() => validateChain(sk, chain, 'rig.json: limbs[1]'));
    expect(e.where).toBe('rig.json: limbs[1].weights[1]');
    expect(e.message).toContain('shin.L');
  });

  it('accepts a chain of one joint (the effector rotates alone)', () => {
    const leaf: BoneSpec[] = [{ name: 'a', parent: -1, t: [0, 0, 0], tail: [1, 0, 0] }];
    const s1 = new Skeleton(makeDesc(leaf));
    const chain = createChain(s1, ['a'], { effectorOffset: [1, 0, 0] });
    const res = solveCCD(s1, chain, [0, 5, 0], { iterations: 5, tolerance: 1e-9 });
    expect(res.residual).toBeCloseTo(4, 9);
    const e = effectorByMatrices(s1, chain);
    expect(e[1]).toBeCloseTo(1, 9);
  });
});
