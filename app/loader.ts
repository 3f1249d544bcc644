/**
 * Loading a character from a .glb (or self-contained .gltf) file dropped on
 * the page or picked with the file input: GLTFLoader -> modelFromThree ->
 * autoRig -> Character. Imported lazily by main.ts on the first file, so the
 * loader code is not in the initial page. Every failure throws an Error whose
 * message names the file and says what was wrong; the caller shows it and
 * keeps the previous character.
 */
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { Character, autoRig } from 'elastic-ffd/core';
import { modelFromThree, type ThreeAssociation } from 'elastic-ffd/three';
import { checkGltfBytes } from './gltf-check.ts';

export interface LoadedCharacter {
  character: Character;
  name: string;
  /** What the auto-rigger found (one line per limb / lattice). */
  found: string[];
  /** Materials by the model's group material index (from the file), for CharacterMesh. */
  materials: THREE.Material[] | null;
  /** Warnings worth showing (skipped parts, no arms found...). */
  notes: string[];
}

export async function characterFromFile(bytes: ArrayBuffer, fileName: string): Promise<LoadedCharacter> {
  checkGltfBytes(bytes, fileName);
  const name = fileName.replace(/\.(glb|gltf)$/i, '') || 'model';
  let gltf: Awaited<ReturnType<GLTFLoader['parseAsync']>>;
  try {
    gltf = await new GLTFLoader().parseAsync(bytes, '');
  } catch (e) {
    throw new Error(`${fileName}: three.js could not read it as glTF: ${e instanceof Error ? e.message : String(e)}`);
  }
  const associations = gltf.parser.associations as unknown as Map<unknown, ThreeAssociation>;
  // json: the file's VRMC_springBone colliders (issue 10), read by the same parser as the Node loader
  const { model, report } = modelFromThree(gltf.scene, name, { associations, file: fileName, json: gltf.parser.json });
  const rigged = autoRig(model);
  const character = new Character(model, rigged.rig);
  const notes = [...report.skipped];
  if (character.limbs.length === 0) notes.push('no arm found: nothing will reach (see docs/rig-format.md to describe the rig by hand)');

  // The file's own materials, by glTF material index (what the model's groups refer to).
  const byIndex = new Map<number, THREE.Material>();
  gltf.scene.traverse((o) => {
    const m = o as THREE.Mesh;
    if (!m.isMesh) return;
    const mat = Array.isArray(m.material) ? m.material[0] : m.material;
    const index = associations.get(mat)?.materials;
    if (index !== undefined && !byIndex.has(index)) byIndex.set(index, mat);
  });
  let materials: THREE.Material[] | null = null;
  if (model.mesh.groups && model.mesh.groups.length > 0 && byIndex.size > 0) {
    const fallback = new THREE.MeshStandardMaterial({ color: 0xcccccc, roughness: 0.7 });
    const max = Math.max(...model.mesh.groups.map((g) => g.material), 0);
    materials = [];
    for (let i = 0; i <= max; i++) materials.push(byIndex.get(i) ?? fallback);
    materials.push(fallback); // CharacterMesh draws groups without a material (-1) with the last one
  }
  return { character, name, found: rigged.found, materials, notes };
}
