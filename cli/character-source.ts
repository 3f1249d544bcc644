/**
 * Where a command's character comes from: `--builtin` (the default) or a glTF
 * file, with a rig file (`--rig`) or auto-rigging. Shared by simulate, bake
 * and inspect so they all read a model the same way.
 */
import { createBuiltinCharacter, BUILTIN_RIG, type CharacterModel, type RigDesc } from 'elastic-ffd/core';
import type { Document } from '@gltf-transform/core';

export interface CharacterSource {
  label: string;
  model: CharacterModel;
  rig: RigDesc;
  /** Vertex lists by bone name (selection mode 'list' with a file). */
  vertexLists: Map<string, ArrayLike<number>>;
  /** Lines saying what was found / loaded (auto-rig report, loader warnings). */
  notes: string[];
  /** Path of the source file, or null for the built-in character. */
  file: string | null;
  /** The glTF document of a file source (for its materials and textures), null for the built-in character. */
  document: Document | null;
}

export async function loadCharacterSource(file: string | null, rigFile: string | null): Promise<CharacterSource> {
  if (!file) {
    const model = createBuiltinCharacter();
    const src: CharacterSource = { label: 'built-in character', model, rig: BUILTIN_RIG, vertexLists: new Map(), notes: [], file: null, document: null };
    if (rigFile) {
      // a rig file applies to the built-in character too
      const { readRigFile } = await import('elastic-ffd/io');
      src.rig = await readRigFile(rigFile, model.skeleton, model.mesh.positions.length / 3);
      for (const l of src.rig.lattices) if (l.selection.mode === 'list' && l.selection.vertices) src.vertexLists.set(l.bone, l.selection.vertices);
      src.notes.push(`rig: ${rigFile}`);
    }
    return src;
  }
  const { loadGltfCharacter } = await import('elastic-ffd/io');
  return loadGltfCharacter(file, rigFile);
}
