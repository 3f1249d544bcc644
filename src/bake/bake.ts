/**
 * Bakes the reach / hold / release / settle scenario (`runScenario`) into a
 * glTF 2.0 document that plays it back in any viewer without this library:
 * bone animation for the pose, morph targets with animated weights for the
 * lattice deformation. Runs in Node and in the browser (no Node import: the
 * CLI writes the document with `NodeIO`, the web app with `WebIO`, or calls
 * `bakeToGLB` for the bytes of a .glb).
 *
 * What is written
 * - Nodes: an `Armature` node carrying the skeleton's `rootMatrix`, one node
 *   per bone (the skeleton's depth-first order, rest TRS), and the skinned
 *   mesh node at the scene root with no transform (so the mesh node's own
 *   transform, which glTF ignores for skinned meshes, can mislead no viewer).
 * - The mesh is the model in its bind pose (the rest pose): bind-space
 *   positions, normals, TEXCOORD_0, COLOR_0, the Character's normalised skin
 *   weights (up to 8: JOINTS_0/1), one primitive per material group (see
 *   "Vertex layout" below).
 * - Animations: first `reach` (the scenario; `reach (elastic-ffd)` if a clip
 *   has that name), then every clip of the model unchanged, by name (same key
 *   times, values and interpolation, on the same joint nodes).
 * - Animation `reach`, LINEAR, a key at every simulated frame (time i / fps):
 *   per joint node translation (local translation + `skeleton.offsets`, the
 *   hierarchy-of-deformations stretch), rotation (kept in one hemisphere from
 *   key to key so that slerp takes the short way) and scale; and the morph
 *   weights of the mesh node.
 *
 * Morph targets (design note)
 * - The lattice deformation of a frame is the Character's final world
 *   position minus plain linear-blend skinning of the same pose (the
 *   Character's deform step keeps it: `deformJob.skinnedPositions`). glTF applies morph
 *   targets before skinning, so the world offset d becomes the bind-space
 *   offset x = M^-1 d through the vertex's blended skinning matrix
 *   M = sum_j w_j * skinMatrix_j (3x3 part): skinning p + x gives
 *   LBS(p) + M x = LBS(p) + d, exact for linear blend skinning. Normals get
 *   the same treatment (n' = normalize(M^-1 n_final), delta n' - n): a viewer
 *   that skins normals by M shades the stretched limb as the library does.
 * - Encoding: a reduced basis (`bake-basis.ts`: pivoted QR, then the SVD of
 *   the compressed offsets), not one target per frame. Measured on the
 *   built-in character reaching 1.3 x its rest reach, 4 s at 30 fps (121
 *   frames, 893 vertices that ever move; a throwaway probe, December 2026):
 *   one sparse target per frame would store ~71,000 vertex offsets (~1.0 MB
 *   of targets for positions, ~1.85 MB with normals) and grows with the frame
 *   count; the basis needs 10 targets for the default tolerance (1e-4 x
 *   height = 0.16 mm; measured error 0.11 mm, normals within 0.5 degrees):
 *   553 KB for the whole file (426 KB without normals); at 60 fps, 13
 *   targets and 730 KB. The deformation of a lattice in its bone's space has
 *   few degrees of freedom (for rigidly bound vertices it is exactly the span
 *   of the spring modes), so the rank grows slowly with the frame count. The
 *   price: frames are reproduced within the tolerance, not exactly. The rank
 *   is the smallest whose measured worst vertex error (world units, bounded
 *   through the largest singular value of M over the run) is within
 *   `tolerance` while every normal is within `normalTolerance`; the error is
 *   reported (`BakeStats.morphError`, `normalErrorDegrees`). Positions and
 *   normals share one basis (rows scaled so that 1 is each one's tolerance).
 *   Targets are sparse accessors (deformed vertices only) where fewer than
 *   half the vertices move; weights are scaled into [-1, 1]. At any moment
 *   all targets are active (a renderer that caps active morphs at 4 or 8 would
 *   need a lower --max-targets).
 * - Vertex layout: loaded glTF primitives keep their own vertex ranges (one
 *   primitive per material group, disjoint ranges), so a viewer skins each
 *   vertex once; only overlapping groups share one vertex buffer.
 * - Vertices that never leave plain skinning by more than 1% of the
 *   tolerance are left out of the targets (their error counts in morphError).
 *
 * Spaces: model (bind) space for the mesh and the targets; the animation is in
 * each joint's parent space, as glTF wants; lengths in the model's units.
 */
import { Document, WebIO } from '@gltf-transform/core';
import type { Accessor, Material, Mesh, Node, Primitive } from '@gltf-transform/core';
import { Character } from '../core/character/character.ts';
import type { CharacterOptions } from '../core/character/options.ts';
import { runScenario, validateScenario, type ScenarioFrame, type ScenarioOptions, type ScenarioSummary } from '../core/character/scenario.ts';
import { ElasticFFDError } from '../core/errors.ts';
import { mat4 } from '../core/math/index.ts';
import type { CharacterModel } from '../core/model.ts';
import { MAX_INFLUENCES } from '../core/model.ts';
import type { RigDesc } from '../core/rig/types.ts';
import { BAKE_OPTIONS } from '../core/options/bake.ts';
import { checkOption, defaultsOf, type SameKeys } from '../core/options/schema.ts';
import { invert as invert3, largestSingularValue as largestSingularValue3 } from '../core/math/mat3.ts';
import { reducedBasis, type ReducedBasis } from './bake-basis.ts';
import { copyMaterials } from './bake-materials.ts';

/** What to bake: the model and its rig (as `loadCharacterSource` gives them), and optionally the glTF it came from. */
/** Most frames x deformed vertices a bake keeps (see the work cap in bakeScenario; docs/gltf.md). */
export const BAKE_MAX_FRAME_VERTICES = 10_000_000;

export interface BakeSource {
  model: CharacterModel;
  rig: RigDesc;
  /** Vertex lists by bone name, for rigs whose selection mode is 'list'. */
  vertexLists?: Map<string, ArrayLike<number>>;
  /** The glTF document the model was read from: its materials and textures are carried over (`mesh.groups[k].material` indexes its materials). */
  document?: Document | null;
  /** Name of the scene and of the mesh; default: model.name. */
  label?: string;
}

export type BakeStage = 'simulate' | 'basis' | 'document';

export interface BakeOptions {
  /** Character options (springs, stretch, integrator...), as for `new Character`. */
  character: Partial<CharacterOptions>;
  /** Largest morph reconstruction error allowed, as a fraction of the model's height (y extent at rest): 1e-4 is 0.17 mm on a 1.7 m character. */
  tolerance: number;
  /** Most morph targets written (the tolerance may then not be met: see BakeStats.morphConverged). */
  maxMorphTargets: number;
  /** Also bake normal deltas into the morph targets. */
  normals: boolean;
  /** Largest angle between a baked and the simulated normal, degrees (normal deltas share the targets: this can add targets). */
  normalTolerance: number;
  /** Called as the bake advances (frames simulated, then the basis, then the document). */
  onProgress: ((stage: BakeStage, done: number, total: number) => void) | null;
}

true satisfies SameKeys<typeof BAKE_OPTIONS, Omit<BakeOptions, 'character' | 'onProgress'>>;
/** The numbers from the options schema (src/core/options/bake.ts). */
export const BAKE_DEFAULTS: Readonly<BakeOptions> = Object.freeze({
  character: {},
  ...defaultsOf<Omit<BakeOptions, 'character' | 'onProgress'>>(BAKE_OPTIONS),
  onProgress: null,
});

export interface BakeStats {
  /** Keys of the animation (simulated frames, frame 0 included). */
  frames: number;
  fps: number;
  /** Seconds, last key time. */
  duration: number;
  joints: number;
  vertices: number;
  triangles: number;
  primitives: number;
  /** Vertices that some morph target moves. */
  deformedVertices: number;
  morphTargets: number;
  /** Measured worst vertex error of the morph reconstruction over all frames, world units (an upper bound: offsets are bounded through the largest singular value of M). */
  morphError: number;
  /** The tolerance it was chosen against, world units (BakeOptions.tolerance x modelHeight). */
  morphTolerance: number;
  morphConverged: boolean;
  /** Worst angle between the reconstructed and the simulated normal direction (bind space), degrees; null without normals. */
  normalErrorDegrees: number | null;
  /** Rest y extent of the model, world units. */
  modelHeight: number;
  /** Vertices whose blended skinning matrix was singular in some frame (their offset cannot be pulled back: left out, counted in morphError). */
  singularVertices: number;
  /** Singular values of the offsets (QR-compressed), largest first. */
  singularValues: number[];
  /** What of the source could not be carried into the bake. */
  dropped: string[];
}

/** The model vertices a primitive of the baked mesh holds: model vertex `first + i` is its vertex i. */
export interface PrimitiveRange {
  first: number;
  count: number;
}

export interface BakeResult {
  document: Document;
  /** Per primitive of the baked mesh (in order), the range of model vertices it holds (all of them when the vertex buffer is shared). */
  layout: PrimitiveRange[];
  frames: ScenarioFrame[];
  summary: ScenarioSummary;
  stats: BakeStats;
  /** The Character that ran (state: the end of the run). */
  character: Character;
}

/** Vertices that never leave plain skinning by more than this fraction of the tolerance are not stored. */
const NEGLIGIBLE = 0.01;

function resolveOptions(options: Partial<BakeOptions>): BakeOptions {
  const o: BakeOptions = { ...BAKE_DEFAULTS, ...options };
  for (const [k, spec] of Object.entries(BAKE_OPTIONS)) checkOption(`bake.${k}`, spec, o[k as keyof typeof BAKE_OPTIONS]);
  return o;
}

/**
 * Runs the scenario on a fresh Character built from `source` and returns the
 * baked glTF document, the frames and summary of the run, and bake stats.
 * Throws `ElasticFFDError` on a bad scenario, rig or option.
 */
export function bakeScenario(source: BakeSource, scenario: ScenarioOptions, options: Partial<BakeOptions> = {}): BakeResult {
  const o = resolveOptions(options);
  validateScenario(scenario);
  const { model, rig } = source;
  // The bake reads the CPU output (positions) every frame: cpuDeform is forced on.
  const character = new Character(model, rig, { ...o.character, cpuDeform: true }, source.vertexLists ?? new Map());
  if (scenario.limb !== null) character.limbIndex(scenario.limb, 'scenario.limb'); // (the CLI shows it as --limb)
  else if (character.limbs.length === 0) throw new ElasticFFDError('scenario.limb', 'the character has no limb that can reach (the rig has no limbs)');
  const sk = character.skeleton;
  const B = sk.count;
  const N = character.vertexCount;
  const mesh = model.mesh;

  // Skin weights exactly as the Character skins with (normalised on load).
  const joints = character.skinJoints;
  const weights = character.skinWeights;
  // Plain skinning of the lattice vertices, as the Character's deform step computes it on the way.
  character.deformJob.keepSkinned = true;
  character.refresh();
  const plain = character.deformJob.skinnedPositions;

  // Height: rest y extent of the output (at construction the lattices are at rest).
  let yMin = Infinity, yMax = -Infinity, ext = 0;
  for (let v = 0; v < N; v++) { const y = character.positions[v * 3 + 1]; if (y < yMin) yMin = y; if (y > yMax) yMax = y; }
  for (let a = 0; a < 3; a++) {
    let lo = Infinity, hi = -Infinity;
    for (let v = 0; v < N; v++) { const x = character.positions[v * 3 + a]; if (x < lo) lo = x; if (x > hi) hi = x; }
    ext = Math.max(ext, hi - lo);
  }
  const height = yMax - yMin > 0 ? yMax - yMin : ext;
  const tol = o.tolerance * (height > 0 ? height : 1);

  // Candidate vertices: those some lattice deforms (everything else is plain skinning exactly).
  const dv = character.deformJob.latticeVertices;
  const D = dv.length;

  const F = Math.round(scenario.duration * scenario.fps) + 1;
  // Work cap: the bake keeps offsets (and normals) of every deformed vertex in every frame, and its
  // basis matrix, about 72 bytes per frame-vertex: refused before anything of that size is allocated.
  if (F * D > BAKE_MAX_FRAME_VERTICES) {
    throw new ElasticFFDError('--duration', `${F} frames x ${D} deformed vertices is ${F * D} frame-vertices, more than the bake's limit of ${BAKE_MAX_FRAME_VERTICES} (about ${Math.round(BAKE_MAX_FRAME_VERTICES * 72 / 2 ** 20)} MiB); shorten --duration or lower --fps`);
  }
  const trans = new Float32Array(F * B * 3), rot = new Float32Array(F * B * 4), scl = new Float32Array(F * B * 3);
  // effector point of each limb, in its effector bone's space, per frame (it
  // moves when the effector bone itself stretches)
  const NL = character.limbs.length;
  const effectors = new Float32Array(F * NL * 3);
  const offs = new Float64Array(F * D * 3);
  const nrms = o.normals ? new Float64Array(F * D * 3) : null;
  const mScale = new Float64Array(D);
  const singular = new Uint8Array(D);
  let singularError = 0;
  const prevQ = new Float64Array(B * 4);
  const m = new Float64Array(9), inv = new Float64Array(9);

  const record = (f: number): void => {
    const lt = sk.localTranslations, off = sk.offsets, lr = sk.localRotations, ls = sk.localScales;
    for (let l = 0; l < NL; l++) effectors.set(character.limbs[l].chain.effectorOffset, (f * NL + l) * 3);
    for (let b = 0; b < B; b++) {
      const t3 = (f * B + b) * 3, t4 = (f * B + b) * 4;
      trans[t3] = lt[b * 3] + off[b * 3]; trans[t3 + 1] = lt[b * 3 + 1] + off[b * 3 + 1]; trans[t3 + 2] = lt[b * 3 + 2] + off[b * 3 + 2];
      scl[t3] = ls[b * 3]; scl[t3 + 1] = ls[b * 3 + 1]; scl[t3 + 2] = ls[b * 3 + 2];
      let x = lr[b * 4], y = lr[b * 4 + 1], z = lr[b * 4 + 2], w = lr[b * 4 + 3];
      const l = Math.hypot(x, y, z, w) || 1;
      x /= l; y /= l; z /= l; w /= l;
      if (f > 0 && x * prevQ[b * 4] + y * prevQ[b * 4 + 1] + z * prevQ[b * 4 + 2] + w * prevQ[b * 4 + 3] < 0) { x = -x; y = -y; z = -z; w = -w; }
      prevQ[b * 4] = x; prevQ[b * 4 + 1] = y; prevQ[b * 4 + 2] = z; prevQ[b * 4 + 3] = w;
      rot[t4] = x; rot[t4 + 1] = y; rot[t4 + 2] = z; rot[t4 + 3] = w;
    }
    const P = character.positions, Nw = character.normals, S = sk.skinMatrices;
    for (let k = 0; k < D; k++) {
      const v = dv[k];
      blendedMatrix(m, S, joints, weights, v);
      const o3 = (f * D + k) * 3;
      const dx = P[v * 3] - plain[v * 3], dy = P[v * 3 + 1] - plain[v * 3 + 1], dz = P[v * 3 + 2] - plain[v * 3 + 2];
      if (!invert3(inv, m)) {
        singular[k] = 1;
        singularError = Math.max(singularError, Math.hypot(dx, dy, dz));
        continue;
      }
      offs[o3] = inv[0] * dx + inv[3] * dy + inv[6] * dz;
      offs[o3 + 1] = inv[1] * dx + inv[4] * dy + inv[7] * dz;
      offs[o3 + 2] = inv[2] * dx + inv[5] * dy + inv[8] * dz;
      const s = largestSingularValue3(m);
      if (s > mScale[k]) mScale[k] = s;
      if (nrms) {
        const nx = Nw[v * 3], ny = Nw[v * 3 + 1], nz = Nw[v * 3 + 2];
        let bx = inv[0] * nx + inv[3] * ny + inv[6] * nz, by = inv[1] * nx + inv[4] * ny + inv[7] * nz, bz = inv[2] * nx + inv[5] * ny + inv[8] * nz;
        const bl = Math.hypot(bx, by, bz) || 1;
        bx /= bl; by /= bl; bz /= bl;
        nrms[o3] = bx - mesh.normals[v * 3]; nrms[o3 + 1] = by - mesh.normals[v * 3 + 1]; nrms[o3 + 2] = bz - mesh.normals[v * 3 + 2];
      }
    }
  };

  const progress = o.onProgress;
  const { frames, summary } = runScenario(character, scenario, (_frame, i) => {
    record(i);
    progress?.('simulate', i + 1, F);
  });
  if (frames.length !== F) throw new ElasticFFDError('bake', `internal: expected ${F} frames, the scenario ran ${frames.length}`);

  // ---- morph basis over the vertices that matter
  // Rows are scaled so that an error of 1 is the tolerance: position blocks by
  // (largest singular value of M) / tol (world units), normal blocks by
  // 1 / angle tolerance (a small change e of a unit normal turns it by ~|e| rad).
  progress?.('basis', 0, 1);
  const angleTol = (o.normalTolerance * Math.PI) / 180;
  const keep: number[] = [];
  let leftPos = singularError, leftNrm = 0;
  for (let k = 0; k < D; k++) {
    if (singular[k]) continue;
    let mp = 0, mn = 0;
    for (let f = 0; f < F; f++) {
      const o3 = (f * D + k) * 3;
      mp = Math.max(mp, Math.hypot(offs[o3], offs[o3 + 1], offs[o3 + 2]) * mScale[k]);
      if (nrms) mn = Math.max(mn, Math.hypot(nrms[o3], nrms[o3 + 1], nrms[o3 + 2]));
    }
    if (mp > NEGLIGIBLE * tol || mn > NEGLIGIBLE * angleTol) keep.push(k);
    else { leftPos = Math.max(leftPos, mp); leftNrm = Math.max(leftNrm, mn); }
  }
  const K = keep.length, RP = K * 3, R = nrms ? RP * 2 : RP;
  const A = new Float64Array(R * F);
  const rowScale = new Float64Array(R);
  keep.forEach((k, i) => {
    for (let c = 0; c < 3; c++) { rowScale[i * 3 + c] = mScale[k] / tol; if (nrms) rowScale[RP + i * 3 + c] = 1 / angleTol; }
  });
  for (let f = 0; f < F; f++) {
    for (let i = 0; i < K; i++) {
      const src = (f * D + keep[i]) * 3, dst = f * R + i * 3;
      for (let c = 0; c < 3; c++) {
        A[dst + c] = offs[src + c] * rowScale[i * 3 + c];
        if (nrms) A[dst + RP + c] = nrms[src + c] * rowScale[RP + i * 3 + c];
      }
    }
  }
  const budget = Math.max(0.5, 1 - Math.max(leftPos / tol, leftNrm / angleTol));
  const basis = K > 0 && F > 0
    ? reducedBasis(A, R, F, new Float64Array(R / 3).fill(1), { tolerance: budget, maxRank: o.maxMorphTargets })
    : emptyBasis(R, F);
  const r = basis.rank;
  // back to model units: position part (bind space, model units), normal part (bind space, unitless)
  const posBasis = new Float64Array(r * RP), nrmBasis = nrms ? new Float64Array(r * RP) : null;
  for (let t = 0; t < r; t++) {
    for (let j = 0; j < RP; j++) {
      posBasis[t * RP + j] = basis.basis[t * R + j] / rowScale[j];
      if (nrmBasis) nrmBasis[t * RP + j] = basis.basis[t * R + RP + j] / rowScale[RP + j];
    }
  }
  const morphError = Math.max(leftPos, positionError(posBasis, basis.weights, offs, keep, D, F, r, mScale));
  const normalErrorDegrees = nrms && nrmBasis ? normalAngleError(nrmBasis, basis.weights, nrms, keep, D, F, r, mesh.normals, dv) : null;
  progress?.('basis', 1, 1);

  // ---- the document
  progress?.('document', 0, 1);
  const { document, layout, dropped } = buildDocument(source, character, {
    joints, weights, trans, rot, scl, effectors, F, fps: scenario.fps,
    rank: r, posBasis, nrmBasis, morphWeights: basis.weights, keep: Int32Array.from(keep, (k) => dv[k]),
  });
  const asset = document.getRoot().getAsset();
  asset.generator = 'elastic-ffd bake';
  document.getRoot().setExtras({
    elasticFFD: {
      scenario: { target: [...scenario.target], limb: summary.limb, hold: scenario.hold, duration: scenario.duration, fps: scenario.fps },
      summary: { ...summary },
      morphTargets: r, morphError, morphTolerance: tol,
    },
  });
  progress?.('document', 1, 1);

  const stats: BakeStats = {
    frames: F, fps: scenario.fps, duration: (F - 1) / scenario.fps,
    joints: B, vertices: N, triangles: mesh.indices.length / 3, primitives: layout.length,
    deformedVertices: K, morphTargets: r, morphError, morphTolerance: tol,
    morphConverged: basis.converged && morphError <= tol,
    normalErrorDegrees,
    modelHeight: height,
    singularVertices: singular.reduce((a, b) => a + b, 0),
    singularValues: Array.from(basis.singularValues),
    dropped,
  };
  return { document, frames, summary, stats, character, layout };
}

/** Bakes and writes a binary glTF (.glb), in Node or the browser. */
export async function bakeToGLB(source: BakeSource, scenario: ScenarioOptions, options: Partial<BakeOptions> = {}): Promise<Uint8Array> {
  const { document } = bakeScenario(source, scenario, options);
  return new WebIO().writeBinary(document);
}

// --------------------------------------------------------------------------- document

interface Baked {
  joints: Uint16Array;
  weights: Float32Array;
  trans: Float32Array;
  rot: Float32Array;
  scl: Float32Array;
  /** Effector offset per frame per limb (3 each, effector bone space). */
  effectors: Float32Array;
  F: number;
  fps: number;
  /** Morph targets: r vectors of 3 per kept vertex (bind space, model units), normal deltas the same way, weights r per frame. */
  rank: number;
  posBasis: Float64Array;
  nrmBasis: Float64Array | null;
  morphWeights: Float64Array;
  /** Vertex index of each basis row triple. */
  keep: Int32Array;
}

function buildDocument(source: BakeSource, character: Character, baked: Baked): { document: Document; layout: PrimitiveRange[]; dropped: string[] } {
  const { model } = source;
  const sk = character.skeleton, mesh = model.mesh;
  const B = sk.count, N = character.vertexCount, F = baked.F;
  const doc = new Document();
  const buffer = doc.createBuffer('buffer');
  const acc = (name: string, type: 'SCALAR' | 'VEC2' | 'VEC3' | 'VEC4' | 'MAT4', array: Float32Array | Uint8Array | Uint16Array | Uint32Array): Accessor =>
    doc.createAccessor(name).setType(type).setArray(array as Float32Array).setBuffer(buffer);
  const dropped: string[] = [];
  const name = source.label ?? model.name;

  // --- nodes
  const scene = doc.createScene(name);
  doc.getRoot().setDefaultScene(scene);
  const armature = doc.createNode('Armature');
  {
    const t = new Float64Array(3), q = new Float64Array(4), s = new Float64Array(3), back = mat4.create();
    mat4.decompose(t, q, s, sk.rootMatrix);
    mat4.fromRotationTranslationScale(back, q, t, s);
    let err = 0, mag = 1;
    for (let i = 0; i < 16; i++) { err = Math.max(err, Math.abs(back[i] - sk.rootMatrix[i])); mag = Math.max(mag, Math.abs(sk.rootMatrix[i])); }
    if (err > 1e-6 * mag) dropped.push(`the transform above the skeleton has shear: written as its nearest translation/rotation/scale (error ${(err / mag).toExponential(1)})`);
    armature.setTranslation([t[0], t[1], t[2]]).setRotation([q[0], q[1], q[2], q[3]]).setScale([s[0], s[1], s[2]]);
  }
  scene.addChild(armature);
  const jointNodes: Node[] = [];
  for (let b = 0; b < B; b++) {
    const n = doc.createNode(sk.names[b])
      .setTranslation([sk.restTranslations[b * 3], sk.restTranslations[b * 3 + 1], sk.restTranslations[b * 3 + 2]])
      .setRotation([sk.restRotations[b * 4], sk.restRotations[b * 4 + 1], sk.restRotations[b * 4 + 2], sk.restRotations[b * 4 + 3]])
      .setScale([sk.restScales[b * 3], sk.restScales[b * 3 + 1], sk.restScales[b * 3 + 2]]);
    (sk.parents[b] >= 0 ? jointNodes[sk.parents[b]] : armature).addChild(n);
    jointNodes.push(n);
  }
  // One node per limb at its effector (the hand): a child of the effector
  // bone, animated below, so a viewer can attach things to the hand.
  const effectorNodes = character.limbs.map((l) => {
    const n = doc.createNode(`${l.name} effector`);
    jointNodes[l.chain.joints[l.chain.joints.length - 1]].addChild(n);
    return n;
  });
  const skin = doc.createSkin(`${name} skin`).setSkeleton(armature)
    .setInverseBindMatrices(acc('inverseBindMatrices', 'MAT4', Float32Array.from(sk.inverseBindMatrices)));
  for (const n of jointNodes) skin.addJoint(n);

  // --- materials
  const groups = mesh.groups && mesh.groups.length ? mesh.groups : [{ start: 0, count: mesh.indices.length, material: -1 }];
  const usedMaterials = new Set(groups.map((g) => g.material).filter((i) => i >= 0));
  let materials = new Map<number, Material>();
  if (source.document) {
    const copied = copyMaterials(doc, source.document, usedMaterials);
    materials = copied.materials;
    dropped.push(...copied.dropped);
    dropped.push(...sourceDrops(source.document, model.clips));
  }
  const hasColor = !!mesh.colors;
  let fallback: Material | null = null;
  const materialFor = (index: number): Material | null => {
    const m = materials.get(index);
    if (m) return m;
    if (!hasColor && source.document) return null; // the source had no material here either: the viewer's default
    // The built-in character (or a glTF primitive without a material but with vertex colours): plain matte,
    // coloured by COLOR_0 (glTF multiplies it into the base colour).
    fallback ??= doc.createMaterial(hasColor ? 'vertex colours' : 'default').setBaseColorFactor([1, 1, 1, 1]).setMetallicFactor(0).setRoughnessFactor(0.8);
    return fallback;
  };

  // --- vertex layout: one vertex range per primitive when the groups use disjoint ranges (as loaded
  // glTF primitives do), so that a viewer skins each vertex once; else one shared vertex buffer.
  const ranges = groups.map((g) => {
    let lo = Infinity, hi = -1;
    for (let i = g.start; i < g.start + g.count; i++) { const x = mesh.indices[i]; if (x < lo) lo = x; if (x > hi) hi = x; }
    return hi < 0 ? { first: 0, count: 0 } : { first: lo, count: hi - lo + 1 };
  });
  const order = ranges.map((_, i) => i).sort((x, y) => ranges[x].first - ranges[y].first);
  let disjoint = groups.length > 1;
  for (let k = 1; k < order.length && disjoint; k++) {
    const p = ranges[order[k - 1]], q = ranges[order[k]];
    if (q.count > 0 && p.count > 0 && q.first < p.first + p.count) disjoint = false;
  }
  const layout: PrimitiveRange[] = disjoint ? ranges : groups.map(() => ({ first: 0, count: N }));

  const sets = packInfluences(baked.joints, baked.weights, N, B);
  const r = baked.rank, R = baked.keep.length * 3;
  const rowOf = new Int32Array(N).fill(-1);
  baked.keep.forEach((v, i) => { rowOf[v] = i; });
  const slice = <T extends Float32Array | Uint8Array | Uint16Array>(a: T, per: number, first: number, count: number): T => a.slice(first * per, (first + count) * per) as T;
  const shared = new Map<string, Accessor>();
  const attribute = (key: string, type: 'VEC2' | 'VEC3' | 'VEC4', make: () => Float32Array | Uint8Array | Uint16Array): Accessor => {
    if (!disjoint) { let x = shared.get(key); if (!x) { x = acc(key, type, make()); shared.set(key, x); } return x; }
    return acc(key, type, make());
  };

  // --- mesh and primitives
  const gmesh: Mesh = doc.createMesh(name);
  groups.forEach((g, gi) => {
    const { first, count } = layout[gi];
    const IndexArray = count > 65535 ? Uint32Array : Uint16Array;
    const idx = new IndexArray(g.count);
    for (let i = 0; i < g.count; i++) idx[i] = mesh.indices[g.start + i] - first;
    const prim: Primitive = doc.createPrimitive()
      .setAttribute('POSITION', attribute('POSITION', 'VEC3', () => slice(mesh.positions, 3, first, count)))
      .setAttribute('NORMAL', attribute('NORMAL', 'VEC3', () => slice(mesh.normals, 3, first, count)))
      .setIndices(acc(`indices ${gi}`, 'SCALAR', idx));
    if (mesh.uvs) prim.setAttribute('TEXCOORD_0', attribute('TEXCOORD_0', 'VEC2', () => slice(mesh.uvs!, 2, first, count)));
    if (mesh.colors) prim.setAttribute('COLOR_0', attribute('COLOR_0', 'VEC3', () => slice(mesh.colors!, 3, first, count)));
    sets.joints.forEach((j, i) => prim.setAttribute(`JOINTS_${i}`, attribute(`JOINTS_${i}`, 'VEC4', () => slice(j, 4, first, count))));
    sets.weights.forEach((w, i) => prim.setAttribute(`WEIGHTS_${i}`, attribute(`WEIGHTS_${i}`, 'VEC4', () => slice(w, 4, first, count))));
    const mat = materialFor(g.material);
    if (mat) prim.setMaterial(mat);
    // morph targets: sparse (index + value per deformed vertex) where fewer than half the vertices move
    let moving = 0;
    for (let v = first; v < first + count; v++) if (rowOf[v] >= 0) moving++;
    const sparse = moving < count / 2;
    for (let t = 0; t < r; t++) {
      const key = `morph ${t}`;
      const make = (basis: Float64Array) => () => {
        const out = new Float32Array(count * 3);
        for (let v = first; v < first + count; v++) {
          const i = rowOf[v];
          if (i < 0) continue;
          for (let c = 0; c < 3; c++) out[(v - first) * 3 + c] = basis[t * R + i * 3 + c];
        }
        return out;
      };
      const target = doc.createPrimitiveTarget(key).setAttribute('POSITION', attribute(`${key} POSITION`, 'VEC3', make(baked.posBasis)).setSparse(sparse));
      if (baked.nrmBasis) target.setAttribute('NORMAL', attribute(`${key} NORMAL`, 'VEC3', make(baked.nrmBasis)).setSparse(sparse));
      prim.addTarget(target);
    }
    gmesh.addPrimitive(prim);
  });
  if (r > 0) gmesh.setExtras({ targetNames: Array.from({ length: r }, (_, t) => `elastic ${t}`) });
  const meshNode = doc.createNode(name).setMesh(gmesh).setSkin(skin);
  scene.addChild(meshNode);

  // --- animation: the scenario (layered on its clip, when it has one)
  const clips = model.clips ?? [];
  let reachName = 'reach';
  while (clips.some((c) => c.name === reachName)) reachName = `${reachName} (elastic-ffd)`;
  const anim = doc.createAnimation(reachName);
  const times = new Float32Array(F);
  for (let f = 0; f < F; f++) times[f] = f / baked.fps;
  const input = acc('time', 'SCALAR', times);
  const channel = (node: Node, path: 'translation' | 'rotation' | 'scale' | 'weights', output: Accessor): void => {
    const sampler = doc.createAnimationSampler().setInput(input).setOutput(output).setInterpolation('LINEAR');
    anim.addSampler(sampler).addChannel(doc.createAnimationChannel().setTargetNode(node).setTargetPath(path).setSampler(sampler));
  };
  for (let b = 0; b < B; b++) {
    const t = new Float32Array(F * 3), q = new Float32Array(F * 4), s = new Float32Array(F * 3);
    for (let f = 0; f < F; f++) {
      for (let c = 0; c < 3; c++) { t[f * 3 + c] = baked.trans[(f * B + b) * 3 + c]; s[f * 3 + c] = baked.scl[(f * B + b) * 3 + c]; }
      for (let c = 0; c < 4; c++) q[f * 4 + c] = baked.rot[(f * B + b) * 4 + c];
    }
    channel(jointNodes[b], 'translation', acc(`${sk.names[b]} translation`, 'VEC3', t));
    channel(jointNodes[b], 'rotation', acc(`${sk.names[b]} rotation`, 'VEC4', q));
    channel(jointNodes[b], 'scale', acc(`${sk.names[b]} scale`, 'VEC3', s));
  }
  const NL = effectorNodes.length;
  effectorNodes.forEach((n, l) => {
    const t = new Float32Array(F * 3);
    for (let f = 0; f < F; f++) for (let c = 0; c < 3; c++) t[f * 3 + c] = baked.effectors[(f * NL + l) * 3 + c];
    n.setTranslation([t[0], t[1], t[2]]);
    channel(n, 'translation', acc(`${n.getName()} translation`, 'VEC3', t));
  });
  if (r > 0) channel(meshNode, 'weights', acc('morph weights', 'SCALAR', Float32Array.from(baked.morphWeights)));

  // --- the model's own clips, unchanged (same keys and interpolation, by name), each its own animation
  for (const clip of clips) {
    const a = doc.createAnimation(clip.name);
    clip.channels.forEach((c, k) => {
      const type = c.path === 'rotation' ? 'VEC4' : 'VEC3';
      const sampler = doc.createAnimationSampler()
        .setInput(acc(`${clip.name} ${k} time`, 'SCALAR', Float32Array.from(c.times)))
        .setOutput(acc(`${clip.name} ${k} ${c.path}`, type, Float32Array.from(c.values)))
        .setInterpolation(c.interpolation);
      a.addSampler(sampler).addChannel(doc.createAnimationChannel().setTargetNode(jointNodes[c.bone]).setTargetPath(c.path).setSampler(sampler));
    });
  }
  return { document: doc, layout, dropped };
}

/** What the loaded model never had from the source document (the loader ignores them). */
function sourceDrops(src: Document, clips: readonly { name: string }[] | undefined): string[] {
  const root = src.getRoot();
  const out: string[] = [];
  const carried = new Set((clips ?? []).map((c) => c.name));
  const anims = root.listAnimations().map((a, i) => a.getName() || `clip${i}`).filter((n) => !carried.has(n));
  if (anims.length) out.push(`${anims.length} animation(s) of the source (${anims.join(', ')}): not carried (the model has no clip of that name)`);
  let morphs = 0, uv1 = 0, tangents = 0;
  for (const m of root.listMeshes()) for (const p of m.listPrimitives()) {
    if (p.listTargets().length) morphs++;
    if (p.getAttribute('TEXCOORD_1')) uv1++;
    if (p.getAttribute('TANGENT')) tangents++;
  }
  if (morphs) out.push(`morph targets of ${morphs} source primitive(s): not carried (the base shape is baked)`);
  if (uv1) out.push(`TEXCOORD_1 of ${uv1} primitive(s): not carried (only TEXCOORD_0)`);
  if (tangents) out.push(`TANGENT of ${tangents} primitive(s): not carried (viewers compute tangents for normal maps)`);
  if (root.listSkins().length > 1) out.push(`${root.listSkins().length} skins merged into one`);
  const cameras = root.listCameras().length, lights = root.listExtensionsUsed().map((e) => e.extensionName);
  if (cameras) out.push(`${cameras} camera(s): not carried`);
  if (lights.length) out.push(`extensions ${lights.join(', ')}: not carried`);
  return out;
}

/**
 * Up to 8 influences per vertex (the Character's normalised weights) as glTF
 * sets of 4: duplicates merged, sorted by weight, zero slots on joint 0, and
 * the float32 sum made 1 on the largest weight (the validator checks it).
 */
function packInfluences(joints: Uint16Array, weights: Float32Array, n: number, bones: number): { joints: (Uint8Array | Uint16Array)[]; weights: Float32Array[] } {
  const S = MAX_INFLUENCES;
  const J: number[] = new Array(S), W: number[] = new Array(S);
  let most = 1;
  const per: { j: number[]; w: number[] }[] = [];
  for (let v = 0; v < n; v++) {
    let k = 0;
    for (let s = 0; s < S; s++) {
      const w = weights[v * S + s];
      if (w === 0) continue;
      const j = joints[v * S + s];
      const at = J.slice(0, k).indexOf(j);
      if (at >= 0) W[at] += w; else { J[k] = j; W[k] = w; k++; }
    }
    const idx = Array.from({ length: k }, (_, i) => i).sort((a, b) => W[b] - W[a] || J[a] - J[b]);
    const j = idx.map((i) => J[i]), w = idx.map((i) => Math.fround(W[i]));
    let sum = 0;
    for (let i = 1; i < w.length; i++) sum += w[i];
    if (w.length) w[0] = Math.fround(1 - sum);
    per.push({ j, w });
    most = Math.max(most, k);
  }
  const setCount = most > 4 ? 2 : 1;
  const JA = bones <= 256 ? Uint8Array : Uint16Array;
  const js = Array.from({ length: setCount }, () => new JA(n * 4));
  const ws = Array.from({ length: setCount }, () => new Float32Array(n * 4));
  for (let v = 0; v < n; v++) {
    const { j, w } = per[v];
    for (let i = 0; i < j.length; i++) { js[i >> 2][v * 4 + (i & 3)] = j[i]; ws[i >> 2][v * 4 + (i & 3)] = w[i]; }
  }
  return { joints: js, weights: ws };
}

// --------------------------------------------------------------------------- small linear algebra

/** 3x3 part of sum_j w_j * S_j for vertex v, column-major into out (9). */
function blendedMatrix(out: Float64Array, S: Float64Array, joints: Uint16Array, weights: Float32Array, v: number): void {
  out.fill(0);
  for (let s = 0; s < MAX_INFLUENCES; s++) {
    const w = weights[v * MAX_INFLUENCES + s];
    if (w === 0) continue;
    const o = joints[v * MAX_INFLUENCES + s] * 16;
    out[0] += w * S[o]; out[1] += w * S[o + 1]; out[2] += w * S[o + 2];
    out[3] += w * S[o + 4]; out[4] += w * S[o + 5]; out[5] += w * S[o + 6];
    out[6] += w * S[o + 8]; out[7] += w * S[o + 9]; out[8] += w * S[o + 10];
  }
}

/** Worst world-space error bound of the position reconstruction over the kept vertices: |B W - offsets| * (largest singular value of M). */
function positionError(pb: Float64Array, W: Float64Array, offs: Float64Array, keep: number[], D: number, F: number, r: number, mScale: Float64Array): number {
  const R = keep.length * 3;
  let worst = 0;
  for (let f = 0; f < F; f++) {
    for (let i = 0; i < keep.length; i++) {
      const o3 = (f * D + keep[i]) * 3;
      let ex = -offs[o3], ey = -offs[o3 + 1], ez = -offs[o3 + 2];
      for (let t = 0; t < r; t++) {
        const w = W[f * r + t];
        ex += w * pb[t * R + i * 3]; ey += w * pb[t * R + i * 3 + 1]; ez += w * pb[t * R + i * 3 + 2];
      }
      worst = Math.max(worst, Math.hypot(ex, ey, ez) * mScale[keep[i]]);
    }
  }
  return worst;
}

/** Worst angle (degrees) between the reconstructed and the simulated bind-space normal direction, over every candidate vertex. */
function normalAngleError(nb: Float64Array, W: Float64Array, nrms: Float64Array, keep: number[], D: number, F: number, r: number, rest: Float32Array, dv: ArrayLike<number>): number {
  const R = keep.length * 3;
  const kept = new Int32Array(D).fill(-1);
  keep.forEach((k, i) => { kept[k] = i; });
  let worst = 0;
  for (let f = 0; f < F; f++) {
    for (let k = 0; k < D; k++) {
      const v = dv[k], o3 = (f * D + k) * 3;
      const ex = rest[v * 3] + nrms[o3], ey = rest[v * 3 + 1] + nrms[o3 + 1], ez = rest[v * 3 + 2] + nrms[o3 + 2];
      let gx = rest[v * 3], gy = rest[v * 3 + 1], gz = rest[v * 3 + 2];
      const i = kept[k];
      if (i >= 0) for (let t = 0; t < r; t++) {
        const w = W[f * r + t];
        gx += w * nb[t * R + i * 3]; gy += w * nb[t * R + i * 3 + 1]; gz += w * nb[t * R + i * 3 + 2];
      }
      const c = (ex * gx + ey * gy + ez * gz) / ((Math.hypot(ex, ey, ez) * Math.hypot(gx, gy, gz)) || 1);
      worst = Math.max(worst, Math.acos(Math.min(1, Math.max(-1, c))));
    }
  }
  return (worst * 180) / Math.PI;
}

function emptyBasis(R: number, F: number): ReducedBasis {
  return { rank: 0, rows: R, frames: F, basis: new Float64Array(0), weights: new Float64Array(0), maxError: 0, worstFrame: -1, worstVertex: -1, singularValues: new Float64Array(0), qrRank: 0, converged: true };
}
