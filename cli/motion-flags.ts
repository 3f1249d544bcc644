/**
 * The secondary-motion flags shared by `simulate` and `bake` (issue 10):
 * --gravity, --wind, --colliders. Defaults, units and checks come from the
 * library (MOTION_DEFAULTS, Character's option checks).
 */
import { ElasticFFDError, MOTION_DEFAULTS, REFERENCE_HEIGHT, type MotionOptions } from 'elastic-ffd/core';

export const MOTION_FLAGS = {
  gravity: { type: 'string' },
  wind: { type: 'string' },
  colliders: { type: 'string' },
} as const;

export const MOTION_USAGE = `  --gravity g          gravity: 'on' (9.81 down, -Y), a number g (g down), x,y,z, or 'off' (default);
                       m/s² for a ${REFERENCE_HEIGHT} m figure, scaled to the model's height
  --wind x,y,z[,gust]  wind (same units), gust strength 0.. as a fraction of it (default none)
  --colliders mode     none (default), auto (fitted to the body, or the file's VRMC_springBone
                       colliders) or rig (the rig file's "colliders"); frames gain "penetration"`;

function numbers(text: string, flag: string, counts: number[]): number[] {
  const parts = text.split(',').map((s) => s.trim()), v = parts.map(Number);
  if (!counts.includes(parts.length) || parts.some((p) => p === '') || v.some((x) => !Number.isFinite(x))) {
    throw new ElasticFFDError(flag, `expected ${counts.join(' or ')} comma-separated numbers, got '${text}'`);
  }
  return v;
}

/** The Character options the motion flags ask for (only those given). */
export function motionOptionsFromFlags(values: Record<string, unknown>): Partial<MotionOptions> {
  const out: Partial<MotionOptions> = {};
  const g = values.gravity as string | undefined;
  if (g !== undefined) {
    if (g === 'on') out.gravity = [0, -9.81, 0];
    else if (g === 'off') out.gravity = [0, 0, 0];
    else {
      const v = numbers(g, '--gravity', [1, 3]);
      out.gravity = v.length === 1 ? [0, -v[0], 0] : [v[0], v[1], v[2]];
    }
  }
  const w = values.wind as string | undefined;
  if (w !== undefined) {
    const v = numbers(w, '--wind', [3, 4]);
    out.wind = [v[0], v[1], v[2]];
    if (v.length === 4) {
      if (!(v[3] >= 0)) throw new ElasticFFDError('--wind', `expected a gust strength >= 0, got ${v[3]}`);
      out.windGust = v[3];
    }
  }
  const c = values.colliders as string | undefined;
  if (c !== undefined) {
    if (c !== 'auto' && c !== 'none' && c !== 'rig') throw new ElasticFFDError('--colliders', `expected auto, none or rig, got '${c}'`);
    out.colliders = c;
  }
  return out;
}

export { MOTION_DEFAULTS };
