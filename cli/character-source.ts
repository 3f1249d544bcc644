/**
 * Where a command's character comes from: `--builtin` (the default) or a glTF
 * file, with a rig file (`--rig`) or auto-rigging. Shared by simulate, bake
 * and inspect so they all read a model the same way.
 */
import { createBuiltinCharacter, BUILTIN_RIG } from '../src/core/builtin/index.ts';
import type { CharacterModel } from '../src/core/model.ts';
import type { RigDesc } from '../src/core/rig/types.ts';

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
}

export async function loadCharacterSource(file: string | null, rigFile: string | null): Promise<CharacterSource> {
  if (!file) {
    return { label: 'built-in character', model: createBuiltinCharacter(), rig: BUILTIN_RIG, vertexLists: new Map(), notes: [], file: null };
  }
  const { loadGltfCharacter } = await import('../src/io/load-character.ts');
  return loadGltfCharacter(file, rigFile);
}
