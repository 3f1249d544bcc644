/**
 * Rig checks that warn (the rig still builds and runs): what an editor shows
 * while a user sets up a character, and what `inspect` prints.
 *
 * Each warning has a stable `code`, the rig field it is about (`where`, e.g.
 * `rig.lattices[0]`) and a message in plain words:
 * - `tail-outside-selection`: the selected vertices do not span the bone
 *   from joint to tail; the box was extended to hold the segment so the tail
 *   (which carries the children, the hand) is inside it.
 * - `seam-cut`: the selection stops in the middle of a connected surface:
 *   a selected vertex and its mesh neighbour outside the selection would move
 *   apart by a visible fraction of the stretch (the mesh tears there).
 * - `shared-lattice`: two limbs stretch the same bone.
 * - `low-degree`: an elastic lattice whose degree along the bone cannot hold
 *   the squash profile (a parabola along the bone needs degree >= 2).
 *
 * The seam test is measured, not modelled: the caller deforms the mesh once
 * with the lattice held at a probe stretch (its spring targets snapped there,
 * hierarchy offsets applied) and once at rest, and hands both world-space
 * position arrays in. An edge between a selected vertex and one outside the
 * selection is a cut when it lengthens by more than the stretch allows
 * (lambda x its rest length) plus `SEAM_GAP` of the stretch's extra length
 * ((lambda - 1) x bone length): its two ends separate.
 * (A first-order model of the displacement, blend x tau + descendant weight,
 * got this wrong: the lattice acts on the already skinned, already offset
 * position, and a point pushed past the box's end is left as it is.)
 */
import type { SkinnedMeshDesc } from '../model.ts';
import type { Degree3 } from './types.ts';

export type RigWarningCode = 'tail-outside-selection' | 'seam-cut' | 'shared-lattice' | 'low-degree';

export interface RigWarning {
  code: RigWarningCode;
  /** The rig field it is about, e.g. `rig.lattices[2]` or `rig.limbs[1].elastic`. */
  where: string;
  message: string;
  /** seam-cut: the selected vertex at the worst cut edge, and how far its ends separate (fraction of the stretch's extra length). */
  vertex?: number;
  gap?: number;
}

/** What the checks read of one built lattice (a `BoneLattice` has every field). */
export interface CheckedLattice {
  boneName: string;
  elastic: boolean;
  degree: Readonly<Degree3>;
  selection: { indices: Uint32Array; blend: Float32Array };
  boxExtendedToTail: boolean;
}

/** The measured deformation of one elastic lattice at a probe stretch (see the module note). */
export interface SeamProbe {
  /** World positions, 3 per vertex: at rest, and with the lattice at the probe stretch. */
  rest: Float32Array;
  stretched: Float32Array;
  /** The probe stretch lambda, and (lambda - 1) x bone length in world units. */
  lambda: number;
  extra: number;
}

export interface RigCheckInput {
  mesh: Pick<SkinnedMeshDesc, 'indices'>;
  vertexCount: number;
  lattices: readonly CheckedLattice[];
  /** Per lattice (same order): its seam probe, or null to skip the seam test. */
  probes?: readonly (SeamProbe | null)[];
  /** Per limb: its name and the lattice indices it stretches. */
  limbs: readonly { name: string; elastic: readonly number[] }[];
  volumePreservation: boolean;
}

/** Two neighbours separating by more than this fraction of the stretch's extra length are a seam cut. */
export const SEAM_GAP = 0.1;

export function checkRig(input: RigCheckInput): RigWarning[] {
  const out: RigWarning[] = [];
  const { lattices, limbs } = input;
  lattices.forEach((lat, i) => {
    const where = `rig.lattices[${i}]`;
    if (lat.boxExtendedToTail) {
      out.push({ code: 'tail-outside-selection', where, message: `the ${lat.selection.indices.length} selected vertices of the lattice on '${lat.boneName}' do not reach the bone's tail: the box was extended to the bone segment so the stretch still carries the bone's children` });
    }
    if (lat.elastic && input.volumePreservation && lat.degree[0] < 2) {
      out.push({ code: 'low-degree', where: `${where}.degree`, message: `the lattice on '${lat.boneName}' has degree ${lat.degree[0]} along the bone: the squash profile needs >= 2 (it stretches, but does not thin)` });
    }
    const probe = input.probes?.[i] ?? null;
    if (probe) {
      const cut = seamCuts(input, lat, probe);
      if (cut.count > 0) {
        out.push({
          code: 'seam-cut', where: `${where}.selection`, vertex: cut.worst, gap: cut.gap,
          message: `${cut.count} selected vertices of the lattice on '${lat.boneName}' have a mesh neighbour outside the selection that separates from them by up to ${(cut.gap * 100).toFixed(0)}% of the stretch's extra length (vertex ${cut.worst}): the surface tears there (select the whole part, or select by skin weight)`,
        });
      }
    }
  });
  const owner = new Map<number, number>();
  limbs.forEach((limb, li) => {
    for (const lat of limb.elastic) {
      const first = owner.get(lat);
      if (first !== undefined && first !== li) {
        out.push({ code: 'shared-lattice', where: `rig.limbs[${li}].elastic`, message: `limbs '${limbs[first].name}' and '${limb.name}' both stretch the bone '${lattices[lat].boneName}': their reaches fight over one lattice` });
      } else owner.set(lat, li);
    }
  });
  return out;
}

/** Number of selected vertices with a mesh neighbour outside the selection whose displacements differ by more than SEAM_GAP x extra. */
function seamCuts(input: RigCheckInput, lat: CheckedLattice, probe: SeamProbe): { count: number; worst: number; gap: number } {
  const { indices } = input.mesh;
  const selected = new Uint8Array(input.vertexCount);
  for (let q = 0; q < lat.selection.indices.length; q++) selected[lat.selection.indices[q]] = 1;
  const { rest, stretched } = probe, limit = SEAM_GAP * probe.extra;
  const flagged = new Uint8Array(input.vertexCount);
  let count = 0, worst = -1, gap = 0;
  for (let t = 0; t + 2 < indices.length; t += 3) {
    for (let e = 0; e < 3; e++) {
      const a = indices[t + e], b = indices[t + ((e + 1) % 3)];
      if (selected[a] === selected[b]) continue;
      const u = selected[a] ? a : b;
      // The edge may lengthen by the stretch itself (lambda x its rest length at
      // most); what it gains beyond that is the two ends separating.
      const a3 = a * 3, b3 = b * 3;
      const r = Math.hypot(rest[a3] - rest[b3], rest[a3 + 1] - rest[b3 + 1], rest[a3 + 2] - rest[b3 + 2]);
      const d = Math.hypot(stretched[a3] - stretched[b3], stretched[a3 + 1] - stretched[b3 + 1], stretched[a3 + 2] - stretched[b3 + 2]);
      const sep = d - probe.lambda * r;
      if (sep > gap) { gap = sep; worst = u; }
      if (sep > limit && !flagged[u]) { flagged[u] = 1; count++; }
    }
  }
  return { count, worst, gap: probe.extra > 0 ? gap / probe.extra : 0 };
}
