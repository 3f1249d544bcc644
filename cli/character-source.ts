/**
 * Where a command's character comes from: `--builtin` (the default) or a glTF
 * file, with a rig file (`--rig`) or auto-rigging. Shared by simulate, bake
 * and inspect so they all read a model the same way.
 */
import { basename, extname } from 'node:path';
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

export async function loadCharacterSource(file: string | null, rigFile: string | null, maxVertices?: number): Promise<CharacterSource> {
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
  return loadGltfCharacter(file, rigFile, undefined, maxVertices === undefined ? {} : { maxVertices });
}

/**
 * The core names a loaded model by its name (the file's base name, e.g.
 * `robot: skeleton bone 3 ...`); on the command line the message should name
 * the file the user gave. Returns the message with the model name replaced
 * by the path of the .glb/.gltf argument it came from, and a rig error (`rig: ...`)
 * by the --rig file, or when no --rig was given by the model file (the rig
 * was auto-rigged from it); unchanged otherwise.
 */
export function messageNamingFile(message: string, args: readonly string[]): string {
  // no --rig file: a rig error is about the rig auto-rigged from the model file
  const model = args.find((a) => !a.startsWith('-') && /\.(glb|gltf)$/i.test(a));
  if (model && !args.some((a) => a === '--rig' || a.startsWith('--rig=')) && message.startsWith('rig: ')) {
    return `${model}: the auto-rigged rig: ${message.slice(5)}`;
  }
  // a --rig file: a rig error the core found (e.g. its dynamics with the step) is about that file
  const r = args.findIndex((a) => a === '--rig' || a.startsWith('--rig='));
  const rigFile = r < 0 ? undefined : args[r] === '--rig' ? args[r + 1] : args[r].slice(6);
  if (rigFile && message.startsWith('rig: ')) return `${rigFile}: ${message.slice(5)}`;
  for (const a of args) {
    if (a.startsWith('-') || !/\.(glb|gltf)$/i.test(a)) continue;
    const name = basename(a, extname(a));
    if (message.startsWith(`${name}: `) || message.startsWith(`${name} `)) return `${a}: ${message.slice(name.length + (message[name.length] === ':' ? 2 : 1))}`;
  }
  return message;
}
