// OffsetBound's constants are fitted only while they can be used (session 7, src/core/deformer/offset-bound.ts):
// refit() skips the fit while the lattice's relative matrices turn (the last keep() found a 3x3 block changed),
// and a keep() that gets past the 3x3 test without fitted constants must not keep (the lattice is recomputed, and
// that FFD's refit fits them). Checked on the built-in character's forearm lattice with its own relative matrices
// (LatticeSpace, the deform step's), a translation of 1 nm and the control points at their snapshot: with fitted
// constants the bound keeps the result (the translation's share is far below eps), without them it must not, even
// when the constants of an earlier fit are still there (planted once: keep() without the fitted check kept it).
import { describe, expect, it } from 'vitest';
import { BUILTIN_RIG, Character, createBuiltinCharacter } from '../../../src/core/index.ts';
import { LatticeSpace } from '../../../src/core/deformer/lattice-space.ts';
import type { OffsetBound } from '../../../src/core/deformer/offset-bound.ts';

describe('OffsetBound: the constants fitted only while they can be used', () => {
  it('skips the fit while the matrices turn, and keeps nothing on constants it did not fit', () => {
    const ch = new Character(createBuiltinCharacter(), BUILTIN_RIG, { kernel: 'js' });
    const sk = ch.skeleton, lat = ch.lattices[0], B = sk.count;
    const bound = (ch.deformJob as unknown as { bounds: OffsetBound[] }).bounds[0];
    const pal = new Float64Array(16 * B);
    const space = new LatticeSpace(sk, lat.bone, lat.selection.indices, ch.skinJoints, ch.skinWeights); // (the bound's bones are its)
    space.write(pal, 0, sk);
    const snap = Float32Array.from(lat.volume.controlPoints), cp = Float32Array.from(snap);
    const W = sk.world, o = 16 * lat.bone, tol = Float64Array.of(1e-5);
    const moved = Float64Array.of(1e-9, 0, 0), none = new Float64Array(3);
    const turned = Float64Array.from(pal), b0 = 16 * space.bones[0];
    turned[b0] *= 1 + 1e-6; // a 3x3 entry of one relative matrix
    const keep = (fresh: Float64Array, ds: Float64Array): boolean => {
      bound.margin[0] = 1; bound.margin[1] = 0; // a margin far from every face (as faceMargin writes it)
      return bound.keep(W, o, fresh, pal, 0, ds, cp, snap, tol);
    };
    bound.refit(snap, pal, 0);
    expect(bound.fitted).toBe(true);
    expect(keep(pal, moved)).toBe(true); // fitted: the translation's share is ~1e-9, below eps
    expect(keep(turned, none)).toBe(false); // a 3x3 block changed
    bound.refit(snap, pal, 0);
    expect(bound.fitted).toBe(false); // the matrices turn: no fit at this FFD
    expect(keep(pal, moved)).toBe(false); // not fitted: recompute (the earlier fit's constants are still there)
    bound.refit(snap, pal, 0);
    expect(bound.fitted).toBe(true); // that recompute's FFD fits them
    expect(keep(pal, moved)).toBe(true);
  });
});
