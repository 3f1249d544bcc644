/**
 * URL parameters of the app (documented in docs/app.md):
 *   ?dt=0.0166667   fixed simulated step per frame, seconds, instead of the real
 *                   frame time: the simulation runs the same whatever the frame rate
 *                   (used by the browser tests; a slow renderer then runs in slow motion).
 *   ?paused=1       start paused.
 *   ?ui=0           hide the control panel.
 *   ?model=URL      load this .glb instead of the built-in character.
 *   ?aa=0           no antialiasing (software renderers run about twice as fast without it).
 *   ?gpu=1          draw on the GPU path (skinning + lattices in the vertex shader; app.ts).
 *   ?segments=96&forearmRings=240
 *                   the built-in character's mesh density (BuiltinOptions; 96 and 240 make
 *                   74,482 vertices, a character big enough for the worker pool).
 *   ?pool=auto      skinning + lattices on worker threads (deform-pool.ts): 'auto' (the
 *                   default) for characters of at least the pool's minVertices when the page is
 *                   cross-origin isolated, 'on' for any size, 'off' never.
 *   ?workers=N      worker threads of the pool besides the page's own (1..16; default
 *                   hardwareConcurrency - 1, at most 2).
 */
export interface AppParams {
  fixedDt: number | null;
  paused: boolean;
  ui: boolean;
  model: string | null;
  antialias: boolean;
  /** Start on the GPU path (GPUCharacterMesh). */
  gpu: boolean;
  /** Built-in character options from the URL (segments, forearmRings); {} for the defaults. */
  builtin: { segments?: number; forearmRings?: number };
  /** When the deform pool runs (see ?pool=). */
  pool: 'auto' | 'on' | 'off';
  /** Worker threads of the pool, or null for the default. */
  workers: number | null;
}

/** Longest real frame time passed to the simulation, seconds (a paused tab coming back). */
export const MAX_FRAME_DT = 0.25;

export function parseParams(search: string): { params: AppParams; errors: string[] } {
  const q = new URLSearchParams(search);
  const errors: string[] = [];
  let fixedDt: number | null = null;
  const dt = q.get('dt');
  if (dt !== null) {
    const v = Number(dt);
    if (Number.isFinite(v) && v > 0 && v <= MAX_FRAME_DT) fixedDt = v;
    else errors.push(`?dt=${dt}: expected seconds in (0, ${MAX_FRAME_DT}]; using the real frame time`);
  }
  const flag = (name: string, dflt: boolean) => {
    const v = q.get(name);
    if (v === null) return dflt;
    return !(v === '0' || v === 'false' || v === 'no');
  };
  // Mesh density: checked by createBuiltinCharacter itself (its error names the option), here only read as numbers.
  const builtin: AppParams['builtin'] = {};
  for (const key of ['segments', 'forearmRings'] as const) {
    const v = q.get(key);
    if (v !== null) builtin[key] = Number(v);
  }
  let pool: AppParams['pool'] = 'auto';
  const p = q.get('pool');
  if (p !== null) {
    if (p === 'auto' || p === 'on' || p === 'off') pool = p;
    else if (p === '1' || p === 'true') pool = 'on';
    else if (p === '0' || p === 'false') pool = 'off';
    else errors.push(`?pool=${p}: expected auto, on or off; using auto`);
  }
  let workers: number | null = null;
  const w = q.get('workers');
  if (w !== null) {
    const v = Number(w);
    if (Number.isInteger(v) && v >= 1 && v <= 16) workers = v;
    else errors.push(`?workers=${w}: expected an integer 1..16; using the default`);
  }
  return { params: { fixedDt, paused: flag('paused', false), ui: flag('ui', true), model: q.get('model'), antialias: flag('aa', true), gpu: flag('gpu', false), builtin, pool, workers }, errors };
}
