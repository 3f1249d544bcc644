/**
 * A glTF character ready to run, in one call (Node): the model (`loadGltf`),
 * its rig (the rig file when given, read with `readRigFile`, else
 * `autoRig`), the vertex lists the rig file points to, and notes saying what
 * was loaded and found. This is what the CLI commands need; the shape matches
 * cli/character-source.ts's `CharacterSource`.
 */
import type { Document } from '@gltf-transform/core';
import type { CharacterModel } from '../core/model.ts';
import { autoRig } from '../core/rig/autorig.ts';
import type { AutoRigOptions } from '../core/rig/autorig.ts';
import type { RigDesc } from '../core/rig/types.ts';
import { loadGltf } from './gltf.ts';
import type { GltfLimits } from './gltf-check.ts';
import type { LoadReport } from '../core/scene/report.ts';
import { readRigFile } from './rig-io.ts';

export interface GltfCharacter {
  label: string;
  model: CharacterModel;
  rig: RigDesc;
  /** Vertex lists by lattice bone name (from `selection: {"mode": "list", "file": ...}` in the rig file). */
  vertexLists: Map<string, ArrayLike<number>>;
  /** What was loaded and found: auto-rig lines, loader warnings and skipped parts. */
  notes: string[];
  file: string;
  report: LoadReport;
  /** The glTF document as read (materials, textures: what a bake keeps). */
  document: Document;
}

export async function loadGltfCharacter(
  file: string, rigFile: string | null, autoRigOptions?: Partial<AutoRigOptions>, limits: Partial<GltfLimits> = {},
): Promise<GltfCharacter> {
  const { model, report, document } = await loadGltf(file, limits);
  const notes: string[] = [
    `${file}: ${report.joints} joints, ${report.vertices} vertices, ${report.triangles} triangles`,
    ...report.warnings.map((w) => `warning: ${w}`),
    ...report.skipped.map((s) => `skipped: ${s}`),
  ];
  let rig: RigDesc;
  if (rigFile) {
    rig = await readRigFile(rigFile, model.skeleton, model.mesh.positions.length / 3);
    notes.push(`rig: ${rigFile}`);
  } else {
    const auto = autoRig(model, autoRigOptions);
    rig = auto.rig;
    notes.push('rig: auto-rigged (no --rig file)', ...auto.found.map((f) => `  ${f}`));
  }
  const vertexLists = new Map<string, ArrayLike<number>>();
  for (const l of rig.lattices) if (l.selection.mode === 'list' && l.selection.vertices) vertexLists.set(l.bone, l.selection.vertices);
  return { label: model.name, model, rig, vertexLists, notes, file, report, document };
}
