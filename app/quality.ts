/**
 * Drawing resolution for slow renderers (issue 11). On a software renderer
 * the page drew 1.3-4.5 frames/s at 1280x800; the spring-back, the point of
 * the demo, then fell between drawn frames. Two measures:
 * - at start, `isSoftwareRenderer()` (the WebGL renderer string names
 *   SwiftShader, llvmpipe or a software rasteriser) turns antialiasing off
 *   (about twice as fast there; main.ts, unless ?aa= is given);
 * - while running, `RenderQuality` watches the drawn frame rate and lowers the
 *   pixel ratio (x0.75 a step, down to 0.5 of the device's) while it stays
 *   under MIN_FPS, and raises it again above 2 x MIN_FPS.
 * With `?aa=` in the URL the quality is the one asked for: neither measure runs.
 * The simulation does not depend on it: app.ts steps at most SIM_STEP at a
 * time between drawn frames and charts every step.
 */
import type { Stage } from './stage.ts';

/** The frame rate the drawing resolution is lowered to keep, frames per second. */
export const MIN_FPS = 20;
const LOWEST = 0.5;

/** True when the browser's WebGL renderer is a software one. */
export function isSoftwareRenderer(): boolean {
  try {
    const gl = document.createElement('canvas').getContext('webgl2');
    if (!gl) return false;
    const ext = gl.getExtension('WEBGL_debug_renderer_info');
    const name = String(gl.getParameter(ext ? ext.UNMASKED_RENDERER_WEBGL : gl.RENDERER));
    gl.getExtension('WEBGL_lose_context')?.loseContext();
    return /swiftshader|llvmpipe|softpipe|software/i.test(name);
  } catch {
    return false;
  }
}

export class RenderQuality {
  private readonly stage: Stage;
  private last = -1;
  private avgMs = 1000 / 60;
  private frames = 0;
  /** The current scale of the device pixel ratio (1 = full resolution). */
  scale = 1;

  constructor(stage: Stage) {
    this.stage = stage;
  }

  /** Call once per drawn frame with the time (ms). */
  frame(now: number): void {
    if (this.last >= 0) {
      const ms = Math.min(2000, Math.max(0, now - this.last));
      this.avgMs += (ms - this.avgMs) * 0.2;
      this.frames++;
    }
    this.last = now;
    if (this.frames < 8) return; // let the average settle after each change
    const fps = 1000 / Math.max(1e-3, this.avgMs);
    let next = this.scale;
    if (fps < MIN_FPS && this.scale > LOWEST) next = Math.max(LOWEST, this.scale * 0.75);
    else if (fps > 2 * MIN_FPS && this.scale < 1) next = Math.min(1, this.scale / 0.75);
    if (next !== this.scale) {
      this.scale = next;
      this.frames = 0;
      this.stage.pixelScale = next;
      this.stage.resize();
    }
  }
}
