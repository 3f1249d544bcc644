/**
 * Which vertices a bone's lattice deforms (paper section 3): only chosen
 * vertices, so that vertices of other parts that wander into the box (a bent
 * arm near the chest, the paper's figure 2) are never touched.
 *
 * Each selected vertex also gets a blend weight w: the lattice moves it by
 * w (F(x) - x). In weight mode w is the vertex's skin weight on the bone (plus
 * its descendants' when asked): a wrist vertex bound half to the forearm and
 * half to the hand then gets half the forearm's stretch from the lattice and
 * half the hand's translation from the skeleton, which add up to the same
 * displacement as its neighbours on either side. Blending by the skin weight
 * is what keeps the seam continuous; a hard 0/1 selection would tear it. The
 * threshold only decides which vertices are worth processing. In list mode the
 * listed vertices are deformed fully (w = 1), as the paper's per-model lists.
 */
import { ElasticFFDError } from '../errors.ts';
import type { SkinnedMeshDesc } from '../model.ts';
import type { SelectionDesc } from '../rig/types.ts';

export interface VertexSelection {
  /** Selected vertex indices, ascending. */
  indices: Uint32Array;
  /** Blend weight per selected vertex (aligned with indices), in (0, 1]. */
  blend: Float32Array;
}

/**
 * Selects vertices for the lattice on `bone`. `subtreeEnd` is the skeleton's
 * depth-first subtree bound (bones bone..subtreeEnd[bone]-1 are the bone and its
 * descendants). For list mode, `list` holds the already parsed and validated
 * vertex indices (inline `vertices` or a vertex-list file).
 */
export function selectVertices(
  mesh: SkinnedMeshDesc,
  bone: number,
  subtreeEnd: Int32Array,
  selection: SelectionDesc,
  list: ArrayLike<number> | null,
  where: string,
): VertexSelection {
  const vertexCount = mesh.positions.length / 3;
  if (selection.mode === 'list') {
    const src = list ?? selection.vertices;
    if (!src) throw new ElasticFFDError(`${where}.selection`, "mode 'list' needs 'vertices' or a vertex-list 'file'");
    const seen = new Uint8Array(vertexCount);
    const indices = new Uint32Array(src.length);
    for (let q = 0; q < src.length; q++) {
      const v = src[q];
      if (!Number.isInteger(v) || v < 0 || v >= vertexCount) {
        throw new ElasticFFDError(`${where}.selection.vertices[${q}]`, `expected a vertex index 0..${vertexCount - 1}, got ${v}`);
      }
      if (seen[v]) throw new ElasticFFDError(`${where}.selection.vertices[${q}]`, `vertex ${v} is listed twice`);
      seen[v] = 1;
      indices[q] = v;
    }
    indices.sort();
    const blend = new Float32Array(indices.length).fill(1);
    return { indices, blend };
  }
  const threshold = selection.threshold;
  if (!(threshold >= 0 && threshold <= 1)) throw new ElasticFFDError(`${where}.selection.threshold`, `expected a number in [0, 1], got ${threshold}`);
  const end = selection.includeDescendants ? subtreeEnd[bone] : bone + 1;
  const { joints, weights } = mesh;
  const picked: number[] = [];
  const w: number[] = [];
  for (let v = 0; v < vertexCount; v++) {
    let sum = 0;
    for (let s = 0; s < 8; s++) {
      const j = joints[v * 8 + s];
      if (j >= bone && j < end) sum += weights[v * 8 + s];
    }
    // A vertex with no weight on the bone is never selected, whatever the threshold.
    if (sum > 0 && sum >= threshold) { picked.push(v); w.push(Math.min(1, sum)); }
  }
  return { indices: Uint32Array.from(picked), blend: Float32Array.from(w) };
}
