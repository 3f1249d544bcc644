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
 */
export interface AppParams {
  fixedDt: number | null;
  paused: boolean;
  ui: boolean;
  model: string | null;
  antialias: boolean;
  /** Start on the GPU path (GPUCharacterMesh). */
  gpu: boolean;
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
  return { params: { fixedDt, paused: flag('paused', false), ui: flag('ui', true), model: q.get('model'), antialias: flag('aa', true), gpu: flag('gpu', false) }, errors };
}
