/**
 * Colliders fitted to the body (issue 10): one capsule per torso, pelvis,
 * head and upper-leg bone (found by name, `classifyBoneName`), around the
 * vertices skinned mostly to it.
 *
 * Design note. For a bone with at least 8 such vertices, in its bind-pose
 * bone space (IBM · p): the axis runs along the bone's direction (joint ->
 * tail); the capsule's ends are the 15th and 85th percentiles of the
 * vertices' positions along it and its radius the 40th percentile of their
 * distances from the axis, so it sits inside the part's surface where the
 * cross-section is not round (a chest is wider than deep) rather than
 * bulging out of it. Then it is shrunk until no vertex of a reaching limb is
 * within `margin` of it in the rest pose (the arm hanging at the side of the
 * torso, a hand near a thigh), so nothing starts inside; a capsule that would
 * lose more than 75% of its radius that way is dropped. What is left is
 * conservative (the body is a little larger than its colliders); the
 * projection's margin covers part of the difference.
 */
import { classifyBoneName } from '../rig/autorig.ts';
import type { SkinnedMeshDesc } from '../model.ts';
import type { Skeleton } from '../skeleton/index.ts';
import { closestParameter, type ColliderDesc } from './shapes.ts';

const PARTS = new Set(['spine', 'hips', 'head', 'upperleg']);

export interface FitInput {
  skeleton: Skeleton;
  /** Model-space mesh with normalised weights (the Character's copy). */
  mesh: SkinnedMeshDesc;
  /** Skinned rest-pose world positions, 3 per vertex. */
  restPositions: Float32Array;
  /** Vertices of the reaching limbs (must stay outside in the rest pose). */
  avoid: ArrayLike<number>;
  /** World units: the clearance the limbs keep at rest. */
  margin: number;
}

/** Index of the bone each vertex is skinned to most (ties: the first). */
export function dominantBones(mesh: SkinnedMeshDesc): Int32Array {
  const n = mesh.positions.length / 3, out = new Int32Array(n);
  for (let v = 0; v < n; v++) {
    let best = -1, bw = -1;
    for (let k = 0; k < 8; k++) { const w = mesh.weights[v * 8 + k]; if (w > bw) { bw = w; best = mesh.joints[v * 8 + k]; } }
    out[v] = best;
  }
  return out;
}

function percentile(a: number[], q: number): number {
  const s = a.slice().sort((x, y) => x - y);
  return s[Math.min(s.length - 1, Math.max(0, Math.round(q * (s.length - 1))))];
}

export function fitColliders(input: FitInput): ColliderDesc[] {
  const { skeleton: sk, mesh, restPositions, avoid, margin } = input;
  const dom = dominantBones(mesh);
  const byBone: number[][] = Array.from({ length: sk.count }, () => []);
  for (let v = 0; v < dom.length; v++) if (dom[v] >= 0) byBone[dom[v]].push(v);
  const out: ColliderDesc[] = [];
  const tail = new Float64Array(3), p = new Float64Array(3), seg = new Float64Array(6);
  for (let b = 0; b < sk.count; b++) {
    if (!PARTS.has(classifyBoneName(sk.names[b]).part)) continue;
    const verts = byBone[b];
    if (verts.length < 8) continue;
    sk.localTail(tail, b);
    const len = Math.hypot(tail[0], tail[1], tail[2]);
    const ibm = sk.inverseBindMatrices, o = b * 16;
    const pts: number[][] = verts.map((v) => {
      const x = mesh.positions[v * 3], y = mesh.positions[v * 3 + 1], z = mesh.positions[v * 3 + 2];
      return [ibm[o] * x + ibm[o + 4] * y + ibm[o + 8] * z + ibm[o + 12], ibm[o + 1] * x + ibm[o + 5] * y + ibm[o + 9] * z + ibm[o + 13], ibm[o + 2] * x + ibm[o + 6] * y + ibm[o + 10] * z + ibm[o + 14]];
    });
    let dir = [0, 1, 0];
    if (len > 0) dir = [tail[0] / len, tail[1] / len, tail[2] / len];
    // centre of the vertices across the axis: the axis goes through it (a bone's joint is not always centred)
    const along = pts.map((q) => q[0] * dir[0] + q[1] * dir[1] + q[2] * dir[2]);
    const c = [0, 0, 0];
    pts.forEach((q, i) => { for (let a = 0; a < 3; a++) c[a] += (q[a] - along[i] * dir[a]) / pts.length; });
    const t0 = percentile(along, 0.15), t1 = percentile(along, 0.85);
    const radial = pts.map((q, i) => Math.hypot(q[0] - c[0] - along[i] * dir[0], q[1] - c[1] - along[i] * dir[1], q[2] - c[2] - along[i] * dir[2]));
    const r0 = percentile(radial, 0.4);
    if (!(r0 > 0)) continue;
    const a: [number, number, number] = [c[0] + t0 * dir[0], c[1] + t0 * dir[1], c[2] + t0 * dir[2]];
    const e: [number, number, number] = [c[0] + t1 * dir[0], c[1] + t1 * dir[1], c[2] + t1 * dir[2]];
    // rest world ends, and the scale of the bone's rest world matrix
    const W = sk.restWorld, wo = b * 16;
    const scale = Math.max(Math.hypot(W[wo], W[wo + 1], W[wo + 2]), Math.hypot(W[wo + 4], W[wo + 5], W[wo + 6]), Math.hypot(W[wo + 8], W[wo + 9], W[wo + 10]));
    [a, e].forEach((q, k) => {
      for (let r = 0; r < 3; r++) seg[k * 3 + r] = W[wo + r] * q[0] + W[wo + 4 + r] * q[1] + W[wo + 8 + r] * q[2] + W[wo + 12 + r];
    });
    let r = r0 * scale;
    for (let i = 0; i < avoid.length; i++) {
      const v = avoid[i];
      p[0] = restPositions[v * 3]; p[1] = restPositions[v * 3 + 1]; p[2] = restPositions[v * 3 + 2];
      const t = closestParameter(seg, 0, 3, p[0], p[1], p[2]);
      const d = Math.hypot(p[0] - (seg[0] + t * (seg[3] - seg[0])), p[1] - (seg[1] + t * (seg[4] - seg[1])), p[2] - (seg[2] + t * (seg[5] - seg[2])));
      if (d - margin < r) r = d - margin;
    }
    if (!(r > 0.25 * r0 * scale)) continue;
    out.push({ bone: sk.names[b], offset: a, tail: e, radius: r / scale, source: 'auto' });
  }
  return out;
}
