/**
 * Lattice building: the rig's lattice descriptions (plus a default lattice on
 * every elastic bone the rig does not describe) turned into BoneLattices on a
 * skeleton and mesh, with their vertex selections and spring settings. Runs
 * at construction and when a rebuild option (degree, selection) changes; never
 * per frame.
 */
import { ElasticFFDError } from '../errors.ts';
import type { SkinnedMeshDesc } from '../model.ts';
import { LATTICE_RIG_DEFAULTS, type LatticeRigDesc, type RigDesc, type SelectionDesc } from '../rig/types.ts';
import type { Skeleton } from '../skeleton/index.ts';
import { BoneLattice } from '../deformer/bone-lattice.ts';
import { selectVertices } from '../deformer/selection.ts';
import { springOptionsOf, type SpringOptions } from '../springs/springs.ts';
import { latticeDynamicsFor } from './motion.ts';
import type { CharacterOptions } from './options.ts';

/** A lattice's spring settings: the options' springs with its own frequency and damping ratio (per-lattice dynamics, issue 10; motion.ts). */
export function latticeSpringOptions(o: CharacterOptions, dyn: { frequency: number; dampingRatio: number }): SpringOptions {
  return { ...springOptionsOf(o), frequency: dyn.frequency, dampingRatio: dyn.dampingRatio };
}

/** The rig's lattices, defaults filled in, and whether each is on an elastic (stretching) bone. */
export function latticeDescs(skeleton: Skeleton, rig: RigDesc): { desc: LatticeRigDesc; elastic: boolean }[] {
  const elasticBones = new Set<string>();
  for (const l of rig.limbs) for (const n of l.elastic) elasticBones.add(n);
  const out: { desc: LatticeRigDesc; elastic: boolean }[] = [];
  const seen = new Set<string>();
  for (const d of rig.lattices) {
    skeleton.requireBone(d.bone, 'rig: lattices');
    if (seen.has(d.bone)) throw new ElasticFFDError('rig: lattices', `two lattices on bone '${d.bone}'`);
    seen.add(d.bone);
    out.push({ desc: { ...LATTICE_RIG_DEFAULTS, ...d }, elastic: elasticBones.has(d.bone) });
  }
  for (const b of elasticBones) if (!seen.has(b)) out.push({ desc: { ...LATTICE_RIG_DEFAULTS, bone: b }, elastic: true });
  return out;
}

export interface BuiltLattices {
  lattices: BoneLattice[];
  /** Lattice index per bone, -1 where none. */
  latticeOfBone: Int32Array;
}

/**
 * Builds the lattices. Their FFD jobs are wired to deform `positions`/
 * `normals` in place (world space) with their bone's world matrix
 * (`skeleton.world`).
 */
export function buildLattices(
  skeleton: Skeleton, mesh: SkinnedMeshDesc, rig: RigDesc, o: CharacterOptions,
  vertexLists: Map<string, ArrayLike<number>>, positions: Float32Array, normals: Float32Array,
): BuiltLattices {
  const sk = skeleton;
  const vertexCount = mesh.positions.length / 3;
  const latticeOfBone = new Int32Array(sk.count).fill(-1);
  const lattices: BoneLattice[] = [];
  latticeDescs(sk, rig).forEach(({ desc, elastic }, i) => {
    const where = `rig: lattices[${i}] (bone '${desc.bone}')`;
    const bone = sk.requireBone(desc.bone, where);
    let selection: SelectionDesc = desc.selection;
    let list: ArrayLike<number> | null = vertexLists.get(desc.bone) ?? null;
    if (o.selection === 'weights' && selection.mode !== 'weights') selection = { ...LATTICE_RIG_DEFAULTS.selection } as SelectionDesc;
    if (o.selection === 'list' && selection.mode !== 'list') {
      if (!list) list = selectVertices(mesh, bone, sk.subtreeEnd, { mode: 'weights', threshold: 0.5, includeDescendants: false }, null, where).indices;
      selection = { mode: 'list' };
    }
    const sel = selectVertices(mesh, bone, sk.subtreeEnd, selection, list, where);
    const dyn = latticeDynamicsFor(desc.bone, rig, o); // per-lattice dynamics and stiffness profile (issue 10)
    const lat = new BoneLattice(sk, mesh, {
      bone, degree: o.degree ?? desc.degree, padding: desc.padding, selection: sel, elastic,
      springs: latticeSpringOptions(o, dyn),
      inertia: o.inertia,
    }, where);
    if (dyn.stiffnessProfile.some((m) => m !== 1)) lat.setStiffnessProfile(dyn.stiffnessProfile);
    lat.job.count = vertexCount;
    lat.job.positionsIn = positions; lat.job.positionsOut = positions;
    lat.job.normalsIn = normals; lat.job.normalsOut = normals;
    lat.job.fromVolume = sk.world.subarray(bone * 16, bone * 16 + 16);
    lat.job.kernel = o.kernel;
    lat.job.validate();
    latticeOfBone[bone] = lattices.length;
    lattices.push(lat);
  });
  return { lattices, latticeOfBone };
}
