/**
 * A small hand-made character for deformer tests: a body box and a straight
 * arm along +X made of three closed tubes (upper arm, forearm, hand), each
 * bound rigidly to its bone, with coincident vertex rings where the tubes meet
 * (the "shared border"). Built from first principles here so the tests do not
 * depend on the built-in character.
 */
import type { CharacterModel } from '../../src/core/model.ts';

export interface ArmModel extends CharacterModel {
  /** vertex index ranges per part: [start, end) */
  parts: Record<'body' | 'upper' | 'fore' | 'hand' | 'pocket', [number, number]>;
  /** rest lengths of the arm bones, metres */
  lengths: { upper: number; fore: number; hand: number };
}

export function makeArmModel(opts: { radius?: number; rings?: number; around?: number; pocket?: boolean } = {}): ArmModel {
  const radius = opts.radius ?? 0.04, rings = opts.rings ?? 12, around = opts.around ?? 16;
  const names = ['body', 'upper', 'fore', 'hand'];
  const parents = Int32Array.from([-1, 0, 1, 2]);
  // joints: body at origin, shoulder at x=0.2,y=1.4; upper 0.3, fore 0.3, hand 0.15
  const lengths = { upper: 0.3, fore: 0.3, hand: 0.15 };
  const jointX = [0, 0.2, 0.2 + lengths.upper, 0.2 + lengths.upper + lengths.fore];
  const restT = new Float64Array([0, 1.4, 0, 0.2, 0, 0, lengths.upper, 0, 0, lengths.fore, 0, 0]);
  const restR = new Float64Array([0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1]);
  const restS = new Float64Array(12).fill(1);
  const ibm = new Float64Array(64);
  for (let b = 0; b < 4; b++) {
    const o = b * 16;
    ibm[o] = ibm[o + 5] = ibm[o + 10] = ibm[o + 15] = 1;
    ibm[o + 12] = -jointX[b];
    ibm[o + 13] = -1.4;
  }
  const tails = new Float64Array(12).fill(NaN);
  tails.set([lengths.hand, 0, 0], 9);

  const pos: number[] = [], nrm: number[] = [], idx: number[] = [], joints: number[] = [], weights: number[] = [];
  const parts = {} as ArmModel['parts'];
  const addVertex = (p: number[], n: number[], bone: number) => {
    pos.push(...p); nrm.push(...n);
    joints.push(bone, 0, 0, 0, 0, 0, 0, 0);
    weights.push(1, 0, 0, 0, 0, 0, 0, 0);
    return pos.length / 3 - 1;
  };
  // closed tube along x from x0 to x1 with caps
  const tube = (x0: number, x1: number, bone: number) => {
    const first = pos.length / 3;
    for (let r = 0; r <= rings; r++) {
      const x = x0 + ((x1 - x0) * r) / rings;
      for (let a = 0; a < around; a++) {
        const th = (2 * Math.PI * a) / around;
        addVertex([x, 1.4 + radius * Math.cos(th), radius * Math.sin(th)], [0, Math.cos(th), Math.sin(th)], bone);
      }
    }
    for (let r = 0; r < rings; r++) for (let a = 0; a < around; a++) {
      const i0 = first + r * around + a, i1 = first + r * around + ((a + 1) % around);
      const j0 = i0 + around, j1 = i1 + around;
      idx.push(i0, j0, i1, i1, j0, j1);
    }
    const c0 = addVertex([x0, 1.4, 0], [-1, 0, 0], bone), c1 = addVertex([x1, 1.4, 0], [1, 0, 0], bone);
    for (let a = 0; a < around; a++) {
      const i0 = first + a, i1 = first + ((a + 1) % around);
      idx.push(c0, i0, i1);
      const k0 = first + rings * around + a, k1 = first + rings * around + ((a + 1) % around);
      idx.push(c1, k1, k0);
    }
    return [first, pos.length / 3] as [number, number];
  };
  // body: a tube along x too (simple), centred, bound to body; it lies where a bent arm could wander
  parts.body = tube(-0.15, 0.15, 0);
  parts.upper = tube(jointX[1], jointX[2], 1);
  parts.fore = tube(jointX[2], jointX[3], 2);
  parts.hand = tube(jointX[3], jointX[3] + lengths.hand, 3);
  // A part of the body that lies inside the forearm's lattice box (the paper's
  // figure 2: a bent arm near the chest), bound to the body bone only.
  parts.pocket = opts.pocket ? tube(jointX[2] + 0.05, jointX[2] + 0.2, 0) : [pos.length / 3, pos.length / 3];
  return {
    name: 'arm-test',
    skeleton: { names, parents, restTranslations: restT, restRotations: restR, restScales: restS, inverseBindMatrices: ibm, tails },
    mesh: {
      positions: Float32Array.from(pos), normals: Float32Array.from(nrm), indices: Uint32Array.from(idx),
      joints: Uint16Array.from(joints), weights: Float32Array.from(weights),
    },
    parts,
    lengths,
  };
}

/** Signed volume of a closed triangle mesh (divergence theorem) over triangles [t0, t1). */
export function meshVolume(positions: ArrayLike<number>, indices: ArrayLike<number>, t0 = 0, t1 = indices.length / 3): number {
  let v = 0;
  for (let t = t0; t < t1; t++) {
    const a = indices[t * 3] * 3, b = indices[t * 3 + 1] * 3, c = indices[t * 3 + 2] * 3;
    const ax = positions[a], ay = positions[a + 1], az = positions[a + 2];
    const bx = positions[b], by = positions[b + 1], bz = positions[b + 2];
    const cx = positions[c], cy = positions[c + 1], cz = positions[c + 2];
    v += ax * (by * cz - bz * cy) - ay * (bx * cz - bz * cx) + az * (bx * cy - by * cx);
  }
  return v / 6;
}
