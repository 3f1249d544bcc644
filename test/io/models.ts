// The real test characters (/work/shared/models, read where they are, never
// copied) and small helpers shared by the loader, auto-rig, three.js and CLI
// tests. Rest-pose skinning is computed here with src/core/math only, as an
// independent check of what the loaders produce.
import { existsSync, readFileSync } from 'node:fs';
import { join } from 'node:path';
import { mat4 } from '../../src/core/math/index.ts';
import type { CharacterModel, SkeletonDesc } from '../../src/core/model.ts';

const repoRoot = join(import.meta.dirname, '..', '..');
export const MODELS_DIR = process.env.ELASTIC_FFD_MODELS ?? join(repoRoot, '..', 'shared', 'models');
export const HAVE_MODELS = existsSync(join(MODELS_DIR, 'stats.json'));
if (!HAVE_MODELS) {
  console.warn(`[elastic-ffd tests] the real glTF test models are not at ${MODELS_DIR} (set ELASTIC_FFD_MODELS): tests on them are skipped`);
}

export interface ModelStats {
  file: string;
  meshes: number;
  primitives: number;
  vertices: number;
  triangles: number;
  skins: number;
  uniqueJoints: number;
  maxInfluencesPerVertex: number;
  threejs?: { restPoseBox: { min: number[]; max: number[]; size: number[] }; bones: number; skinnedMeshes: number };
}

export function modelStats(): ModelStats[] {
  return HAVE_MODELS ? (JSON.parse(readFileSync(join(MODELS_DIR, 'stats.json'), 'utf8')) as ModelStats[]) : [];
}

export function modelPath(file: string): string {
  return join(MODELS_DIR, file);
}

/** Rest world matrices of the bones (rootMatrix * T R S down the chain), 16 per bone. */
export function restWorlds(sk: SkeletonDesc): Float64Array {
  const n = sk.parents.length;
  const out = new Float64Array(n * 16);
  const local = mat4.create();
  for (let b = 0; b < n; b++) {
    mat4.fromRotationTranslationScale(local, sk.restRotations.subarray(b * 4, b * 4 + 4), sk.restTranslations.subarray(b * 3, b * 3 + 3), sk.restScales.subarray(b * 3, b * 3 + 3));
    const parent = sk.parents[b] >= 0 ? out.subarray(sk.parents[b] * 16, sk.parents[b] * 16 + 16) : (sk.rootMatrix ?? mat4.create());
    mat4.multiply(out.subarray(b * 16, b * 16 + 16), parent, local);
  }
  return out;
}

/** Linear blend skinning at rest: sum_j w_j * W_j * IBM_j * p, 3 per vertex (float64). */
export function skinAtRest(model: CharacterModel): Float64Array {
  const { mesh, skeleton } = model;
  const W = restWorlds(skeleton);
  const n = skeleton.parents.length;
  const skinM = new Float64Array(n * 16);
  for (let b = 0; b < n; b++) mat4.multiply(skinM.subarray(b * 16, b * 16 + 16), W.subarray(b * 16, b * 16 + 16), skeleton.inverseBindMatrices.subarray(b * 16, b * 16 + 16));
  const nv = mesh.positions.length / 3;
  const out = new Float64Array(nv * 3);
  const p = new Float64Array(3), q = new Float64Array(3);
  for (let v = 0; v < nv; v++) {
    p[0] = mesh.positions[v * 3]; p[1] = mesh.positions[v * 3 + 1]; p[2] = mesh.positions[v * 3 + 2];
    for (let s = 0; s < 8; s++) {
      const w = mesh.weights[v * 8 + s];
      if (w === 0) continue;
      const j = mesh.joints[v * 8 + s];
      mat4.transformPoint(q, skinM.subarray(j * 16, j * 16 + 16), p);
      out[v * 3] += w * q[0]; out[v * 3 + 1] += w * q[1]; out[v * 3 + 2] += w * q[2];
    }
  }
  return out;
}

export function bbox(points: ArrayLike<number>): { min: number[]; max: number[] } {
  const min = [Infinity, Infinity, Infinity], max = [-Infinity, -Infinity, -Infinity];
  for (let i = 0; i < points.length; i += 3) {
    for (let k = 0; k < 3; k++) { min[k] = Math.min(min[k], points[i + k]); max[k] = Math.max(max[k], points[i + k]); }
  }
  return { min, max };
}

/**
 * A GLB whose JSON has no images, textures or samplers (three.js's texture
 * loading needs a browser); the BIN chunk is kept byte for byte.
 */
export function glbWithoutTextures(bytes: Uint8Array): ArrayBuffer {
  const dv = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  const jsonLength = dv.getUint32(12, true);
  const json = JSON.parse(new TextDecoder().decode(bytes.subarray(20, 20 + jsonLength)));
  delete json.images; delete json.textures; delete json.samplers;
  for (const m of json.materials ?? []) {
    if (m.pbrMetallicRoughness) { delete m.pbrMetallicRoughness.baseColorTexture; delete m.pbrMetallicRoughness.metallicRoughnessTexture; }
    delete m.normalTexture; delete m.occlusionTexture; delete m.emissiveTexture;
  }
  let text = JSON.stringify(json);
  while (text.length % 4) text += ' ';
  const jsonBytes = new TextEncoder().encode(text);
  const rest = bytes.subarray(20 + jsonLength);
  const out = new Uint8Array(20 + jsonBytes.length + rest.length);
  const o = new DataView(out.buffer);
  o.setUint32(0, 0x46546c67, true); o.setUint32(4, 2, true); o.setUint32(8, out.length, true);
  o.setUint32(12, jsonBytes.length, true); o.setUint32(16, 0x4e4f534a, true);
  out.set(jsonBytes, 20); out.set(rest, 20 + jsonBytes.length);
  return out.buffer;
}
