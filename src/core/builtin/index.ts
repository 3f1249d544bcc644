/**
 * The built-in cartoon character: a procedural humanoid generated in code (no
 * external file), the default model of the web app and the CLI.
 *
 * Model space = rest pose: metres, +Y up, facing +Z, the character's left
 * (`.L`) on +X, standing on y = 0, 1.60 m tall. Arms in an A-pose (35 degrees
 * below horizontal by default), see docs/builtin.md for why.
 *
 * The mesh is a few closed watertight parts (body+head, arms, legs, shoes,
 * eyes) merged into one triangle list; `createBuiltinCharacterWithParts`
 * also returns each part's vertex and index range (for volume measurements).
 * Deterministic: the same options give bit-identical arrays on every call.
 */
import { ElasticFFDError } from '../errors.ts';
import type { CharacterModel } from '../model.ts';
import { buildParts, partCounts } from './parts.ts';
import { buildSkeleton, builtinJoints } from './skeleton.ts';
import { createBuiltinClips } from './clips.ts';
import type { BuiltinPart } from './tube.ts';

export { BUILTIN_RIG, BUILTIN_LIMITS, createBuiltinRig, type BuiltinJointLimit } from './rig.ts';
export { BUILTIN_BONE_NAMES, PROPORTIONS as BUILTIN_PROPORTIONS, type BuiltinBoneName } from './skeleton.ts';
export { BUILTIN_COLORS } from './parts.ts';
export { BUILTIN_CLIP_NAMES, BUILTIN_CLIP_RATE, createBuiltinClips } from './clips.ts';
export type { BuiltinPart } from './tube.ts';

export interface BuiltinOptions {
  /**
   * Vertices around each arm ring (the body gets 5/6 of it, legs and shoes
   * about 5/12 rounded to an even number, eyes 1/2.4). Also sets the ring
   * density of the parts other than the forearms. Integer, 8..128.
   */
  segments: number;
  /** Rings along each forearm (the stretching part). Integer, 2..256. */
  forearmRings: number;
  /** How far the arms hang below horizontal at rest, radians, 0 (T-pose) .. 75 degrees. */
  armAngle: number;
  /**
   * Ring density of the body from the neck joint up (the neck and the head,
   * what the neck lattice selects), times that of the rest of the body.
   * Integer, 1..16; 1 (default) keeps the default character. Issue 14's
   * `paper-workload` uses 5 with `forearmRings: 60`: three lattices of about
   * 1,500 vertices each.
   */
  headRings: number;
}

/** Defaults: 2,682 vertices, 5,328 triangles (the paper's model: 2,552 and 4,895). */
export const BUILTIN_DEFAULTS: Readonly<BuiltinOptions> = Object.freeze({
  segments: 24,
  forearmRings: 20,
  armAngle: (35 * Math.PI) / 180,
  headRings: 1,
});

function resolveOptions(options: Partial<BuiltinOptions> | undefined): BuiltinOptions {
  if (options !== undefined && (options === null || typeof options !== 'object')) {
    throw new ElasticFFDError('builtin options', `expected an object, got ${options === null ? 'null' : typeof options}`);
  }
  const o = { ...BUILTIN_DEFAULTS };
  for (const [key, value] of Object.entries(options ?? {})) {
    if (!(key in BUILTIN_DEFAULTS)) {
      throw new ElasticFFDError(`builtin options.${key}`, `unknown option; expected one of ${Object.keys(BUILTIN_DEFAULTS).join(', ')}`);
    }
    if (value === undefined) continue;
    (o as Record<string, unknown>)[key] = value;
  }
  const int = (key: 'segments' | 'forearmRings' | 'headRings', lo: number, hi: number) => {
    const v = o[key];
    if (typeof v !== 'number' || !Number.isInteger(v) || v < lo || v > hi) {
      throw new ElasticFFDError(`builtin options.${key}`, `expected an integer in ${lo}..${hi}, got ${String(v)}`);
    }
  };
  int('segments', 8, 128);
  int('forearmRings', 2, 256);
  int('headRings', 1, 16);
  const a = o.armAngle;
  if (typeof a !== 'number' || !Number.isFinite(a) || a < 0 || a > (75 * Math.PI) / 180) {
    throw new ElasticFFDError('builtin options.armAngle', `expected radians in 0..${((75 * Math.PI) / 180).toFixed(4)} (0..75 degrees), got ${String(a)}`);
  }
  return o;
}

/** The character and the vertex/index range of each closed part, in mesh order. */
export function createBuiltinCharacterWithParts(options?: Partial<BuiltinOptions>): { model: CharacterModel; parts: BuiltinPart[] } {
  const o = resolveOptions(options);
  const joints = builtinJoints(o.armAngle);
  const skeleton = buildSkeleton(joints);
  const b = buildParts(joints, partCounts(o.segments, o.forearmRings, o.headRings));
  const model: CharacterModel = {
    name: 'builtin',
    skeleton,
    mesh: {
      positions: new Float32Array(b.positions),
      normals: b.computeNormals(),
      indices: new Uint32Array(b.indices),
      joints: new Uint16Array(b.joints),
      weights: new Float32Array(b.weights),
      colors: new Float32Array(b.colors),
    },
    clips: createBuiltinClips(skeleton),
  };
  return { model, parts: b.parts.map((p) => ({ ...p })) };
}

/** The built-in cartoon character (name 'builtin'); fresh arrays on every call. */
export function createBuiltinCharacter(options?: Partial<BuiltinOptions>): CharacterModel {
  return createBuiltinCharacterWithParts(options).model;
}
