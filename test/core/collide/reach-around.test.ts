// Issue 10, Must show: for 200 seeded targets around, behind, across and inside
// the body of the built-in character, CesiumMan and RobotExpressive, no
// deformed vertex of the reaching limb is deeper than 1% of the model height
// inside any collider at any frame; for targets the body does not block, the
// hand gets as close as without colliders.
//
// The depth is measured here with this file's own capsule distance, from the
// colliders' bone-space ends and the skeleton's world matrices (not with the
// library's projection code). "The reaching limb": the vertices the library
// assigns to it (LimbCollision.vertices: skinned mostly to the bone above its
// first elastic segment or below); a vertex already inside a collider in the
// rest pose is not counted for that collider. "Unblocked": a target for which
// the run without colliders never brought a limb vertex inside the same
// colliders (posed the same way).
import { describe, expect, it } from 'vitest';
import { BUILTIN_RIG, createBuiltinCharacter } from '../../../src/core/builtin/index.ts';
import { Character } from '../../../src/core/character/index.ts';
import type { CharacterModel } from '../../../src/core/model.ts';
import type { RigDesc } from '../../../src/core/rig/types.ts';
import { loadGltfCharacter } from '../../../src/io/load-character.ts';
import { HAVE_MODELS, modelPath } from '../../io/models.ts';
import { rng } from '../../helpers/random.ts';

const TARGETS = 200;
const FPS = 15, FRAMES = 15;

/** Numbers per capsule in a `capsulesInto` array: end a (3), end b (3), radius; world space. */
const CAP = 7;

/** Depth (>= 0) of p inside capsule c of `caps` (a..b, radius r). */
function depth(px: number, py: number, pz: number, caps: Float64Array, c: number): number {
  // (scalars and a square root, not an array and Math.hypot: this runs ~10^7 times in the file)
  const o = c * CAP, ax = caps[o], ay = caps[o + 1], az = caps[o + 2], r = caps[o + 6];
  const dx = caps[o + 3] - ax, dy = caps[o + 4] - ay, dz = caps[o + 5] - az, dd = dx * dx + dy * dy + dz * dz;
  let t = dd > 0 ? ((px - ax) * dx + (py - ay) * dy + (pz - az) * dz) / dd : 0;
  t = Math.max(0, Math.min(1, t));
  const ex = px - ax - t * dx, ey = py - ay - t * dy, ez = pz - az - t * dz;
  return Math.max(0, r - Math.sqrt(ex * ex + ey * ey + ez * ez));
}

/** World capsules of `ref`'s colliders, posed by `ch`'s skeleton, into `out` (CAP numbers each). */
function capsulesInto(out: Float64Array, ref: Character, ch: Character): Float64Array {
  const C = ref.collision!.colliders, w = ch.skeleton.world, L = C.local;
  for (let i = 0; i < C.count; i++) {
    const o = C.bones[i] * 16;
    for (let e = 0; e < 2; e++) {
      const q = i * 6 + e * 3;
      for (let r = 0; r < 3; r++) out[i * CAP + e * 3 + r] = w[o + r] * L[q] + w[o + 4 + r] * L[q + 1] + w[o + 8 + r] * L[q + 2] + w[o + 12 + r];
    }
    const s = Math.max(Math.hypot(w[o], w[o + 1], w[o + 2]), Math.hypot(w[o + 4], w[o + 5], w[o + 6]), Math.hypot(w[o + 8], w[o + 9], w[o + 10]));
    out[i * CAP + 6] = C.localRadius[i] * s;
  }
  return out;
}

/**
 * The deepest vertex of limb `limb` of `ch` (its deformed positions) inside `ref`'s colliders posed by
 * `ch`'s skeleton, skipping the pairs marked in `restInside`. Exactly the maximum of `depth` over all
 * pairs: a pair is left out only where `depth` is 0 for certain, the vertex outside the capsule's box
 * (segment box grown by the radius and a margin far above the rounding of `depth`). A NaN anywhere in
 * the limb turns the box tests off, so that it reaches the maximum as before. `caps`: scratch of CAP
 * numbers per collider.
 */
function limbDepth(ref: Character, ch: Character, limb: number, restInside: Uint8Array[], caps: Float64Array): number {
  const n = ref.collision!.colliders.count, V = ref.collision!.limbs[limb]!.vertices, p = ch.positions, mask = restInside[limb];
  capsulesInto(caps, ref, ch);
  let x0 = Infinity, y0 = Infinity, z0 = Infinity, x1 = -Infinity, y1 = -Infinity, z1 = -Infinity, nan = 0;
  for (let q = 0; q < V.length; q++) {
    const v = V[q] * 3, px = p[v], py = p[v + 1], pz = p[v + 2];
    x0 = Math.min(x0, px); y0 = Math.min(y0, py); z0 = Math.min(z0, pz);
    x1 = Math.max(x1, px); y1 = Math.max(y1, py); z1 = Math.max(z1, pz);
    if (px !== px || py !== py || pz !== pz) nan = 1;
  }
  if (nan) x0 = y0 = z0 = -Infinity, x1 = y1 = z1 = Infinity; // no box skips a pair
  let worst = 0;
  for (let c = 0; c < n; c++) {
    const o = c * CAP, g = nan ? Infinity : caps[o + 6] * (1 + 1e-6) + 1e-9;
    const lx = Math.min(caps[o], caps[o + 3]) - g, hx = Math.max(caps[o], caps[o + 3]) + g;
    const ly = Math.min(caps[o + 1], caps[o + 4]) - g, hy = Math.max(caps[o + 1], caps[o + 4]) + g;
    const lz = Math.min(caps[o + 2], caps[o + 5]) - g, hz = Math.max(caps[o + 2], caps[o + 5]) + g;
    if (x1 < lx || x0 > hx || y1 < ly || y0 > hy || z1 < lz || z0 > hz) continue; // the whole limb outside
    for (let q = 0; q < V.length; q++) {
      if (mask[q * n + c]) continue;
      const v = V[q] * 3, px = p[v], py = p[v + 1], pz = p[v + 2];
      if (px < lx || px > hx || py < ly || py > hy || pz < lz || pz > hz) continue;
      worst = Math.max(worst, depth(px, py, pz, caps, c));
    }
  }
  return worst;
}

function check(model: CharacterModel, rig: RigDesc, seed: number) {
  const auto = new Character(model, rig, { colliders: 'auto' });
  const none = new Character(model, rig, { colliders: 'none' });
  expect(auto.collision).not.toBeNull();
  const height = auto.modelHeight;
  const C = auto.collision!;
  // rest-inside masks, from the rest output
  const n = C.colliders.count, caps = capsulesInto(new Float64Array(n * CAP), auto, auto);
  const restInside = C.limbs.map((lc) => {
    const m = new Uint8Array(lc ? lc.vertices.length * n : 0);
    if (lc) lc.vertices.forEach((v, q) => { for (let k = 0; k < n; k++) m[q * n + k] = depth(auto.positions[v * 3], auto.positions[v * 3 + 1], auto.positions[v * 3 + 2], caps, k) > 0 ? 1 : 0; });
    return m;
  });
  // targets in the body's box grown by 40% (so around, behind, across, inside)
  const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
  for (let i = 0; i < auto.positions.length; i += 3) for (let a = 0; a < 3; a++) { lo[a] = Math.min(lo[a], auto.positions[i + a]); hi[a] = Math.max(hi[a], auto.positions[i + a]); }
  const rand = rng(seed);
  const arms = C.limbs.map((lc, i) => (lc ? i : -1)).filter((i) => i >= 0);
  let worst = 0, unblocked = 0, worstGap = 0, noneWorst = 0, planned = 0, noneMean = 0;
  for (let t = 0; t < TARGETS; t++) {
    const target = [0, 1, 2].map((a) => { const m = (hi[a] - lo[a]) * 0.4; return lo[a] - m + rand() * (hi[a] - lo[a] + 2 * m); });
    const limb = arms[t % arms.length];
    for (const ch of [auto, none]) { ch.reset(); ch.reach(limb, target); }
    let noneDepth = 0, plannedDepth = 0;
    for (let f = 0; f < FRAMES; f++) {
      auto.update(1 / FPS);
      none.update(1 / FPS);
      worst = Math.max(worst, limbDepth(auto, auto, limb, restInside, caps));
      plannedDepth = Math.max(plannedDepth, C.limbs[limb]!.depthBefore); // what planning left to the vertex projection
      noneDepth = Math.max(noneDepth, limbDepth(auto, none, limb, restInside, caps));
    }
    noneWorst = Math.max(noneWorst, noneDepth);
    planned += plannedDepth / TARGETS; noneMean += noneDepth / TARGETS;
    if (noneDepth === 0) {
      unblocked++;
      const ha = auto.handPosition(new Float64Array(3), limb), hn = none.handPosition(new Float64Array(3), limb);
      const da = Math.hypot(ha[0] - target[0], ha[1] - target[1], ha[2] - target[2]);
      const dn = Math.hypot(hn[0] - target[0], hn[1] - target[1], hn[2] - target[2]);
      worstGap = Math.max(worstGap, da - dn);
    }
  }
  return { worst, height, unblocked, worstGap, noneWorst, planned, noneMean, colliders: C.colliders.count };
}

function report(name: string, r: ReturnType<typeof check>): void {
  console.log(`[reach-around] ${name}: ${r.colliders} colliders, deepest limb vertex ${(r.worst / r.height * 100).toFixed(3)}% of the height ` +
    `(without colliders ${(r.noneWorst / r.height * 100).toFixed(1)}%; per target, mean deepest ${(r.noneMean / r.height * 100).toFixed(2)}% without colliders, ${(r.planned / r.height * 100).toFixed(2)}% in the planned pose before the vertex projection); ${r.unblocked}/${TARGETS} unblocked, hand at most ${(r.worstGap / r.height * 100).toFixed(3)}% of the height farther`);
  expect(r.worst).toBeLessThanOrEqual(0.01 * r.height);
  expect(r.noneWorst).toBeGreaterThan(0.01 * r.height); // the targets do make the body block: the check can fail
  expect(r.planned).toBeLessThan(r.noneMean); // on average, planning takes the limb out of the body before the projection does
  expect(r.unblocked).toBeGreaterThan(TARGETS / 10);
  expect(r.worstGap).toBeLessThanOrEqual(1e-3 * r.height);
}

describe('the reaching limb stays out of the body', () => {
  it('built-in character: 200 seeded targets', () => {
    report('built-in', check(createBuiltinCharacter(), BUILTIN_RIG, 101));
  }, 300_000);
  for (const file of ['CesiumMan.glb', 'RobotExpressive.glb']) {
    it.skipIf(!HAVE_MODELS)(`${file}: 200 seeded targets`, async () => {
      const src = await loadGltfCharacter(modelPath(file), null);
      report(file, check(src.model, src.rig, 202));
    }, 300_000);
  }
});
