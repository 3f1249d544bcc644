/**
 * The overlay: frames per second, the simulation's update time, the number of
 * deformed vertices, and a live chart (2D canvas) of the stretch and the hand
 * distance over the last seconds. The chart keeps its history in fixed ring
 * buffers and redraws at most 15 times a second.
 */

export interface OverlayStats {
  fps: number;
  frameMs: number;
  updateMs: number;
  vertices: number;
  deformedVertices: number;
  lattices: number;
  simTime: number;
  paused: boolean;
  characterName: string;
  /** Which view draws the character: 'cpu' (CharacterMesh) or 'gpu' (vertex shader). */
  path: 'cpu' | 'gpu';
}

const SAMPLES = 600;

export class Overlay {
  readonly element: HTMLElement;
  private readonly text: HTMLElement;
  private readonly canvas: HTMLCanvasElement;
  private readonly ctx: CanvasRenderingContext2D;
  /** Ring buffers: simulated time (s), stretch ratio, hand distance (world units; NaN = no target). */
  private readonly t = new Float64Array(SAMPLES);
  private readonly stretch = new Float32Array(SAMPLES);
  private readonly dist = new Float32Array(SAMPLES);
  private head = 0;
  private size = 0;
  private lastDraw = -Infinity;
  private lastText = -Infinity;
  /** Seconds of history shown. */
  windowSeconds = 8;
  /** Upper end of the stretch axis (set from options.maxStretch). */
  maxStretch = 2.5;
  /** Upper end of the distance axis, world units (set from the character's reach). */
  maxDistance = 1;

  constructor(parent: HTMLElement) {
    this.element = document.createElement('div');
    this.element.id = 'overlay';
    this.text = document.createElement('pre');
    this.text.id = 'stats';
    this.canvas = document.createElement('canvas');
    this.canvas.id = 'chart';
    this.canvas.width = 260;
    this.canvas.height = 90;
    this.element.append(this.text, this.canvas);
    parent.appendChild(this.element);
    const ctx = this.canvas.getContext('2d');
    if (!ctx) throw new Error('2D canvas not available');
    this.ctx = ctx;
  }

  /** Adds a sample at simulated time `time` (s). A time going backwards clears the history. */
  push(time: number, stretch: number, handDistance: number): void {
    const last = this.size > 0 ? this.t[(this.head + SAMPLES - 1) % SAMPLES] : -Infinity;
    if (time < last) this.size = 0;
    else if (time - last < 1 / 60) return; // enough resolution for the chart
    this.t[this.head] = time;
    this.stretch[this.head] = stretch;
    this.dist[this.head] = handDistance;
    this.head = (this.head + 1) % SAMPLES;
    this.size = Math.min(SAMPLES, this.size + 1);
  }

  update(stats: OverlayStats, now: number): void {
    if (now - this.lastText > 250) {
      this.lastText = now;
      this.text.textContent =
        `${stats.characterName}\n` +
        `${stats.fps.toFixed(0).padStart(3)} fps   frame ${stats.frameMs.toFixed(1)} ms\n` +
        `update ${stats.updateMs.toFixed(2)} ms   ${stats.path === 'gpu' ? 'GPU' : 'CPU'} path${stats.paused ? '   PAUSED' : ''}\n` +
        `deformed ${stats.deformedVertices} / ${stats.vertices} vertices, ${stats.lattices} lattices\n` +
        `sim time ${stats.simTime.toFixed(2)} s`;
    }
    if (now - this.lastDraw > 66) {
      this.lastDraw = now;
      this.draw();
    }
  }

  private draw(): void {
    const { ctx, canvas } = this;
    const w = canvas.width, h = canvas.height;
    ctx.clearRect(0, 0, w, h);
    ctx.fillStyle = 'rgba(20, 24, 32, 0.55)';
    ctx.fillRect(0, 0, w, h);
    ctx.font = '10px ui-monospace, monospace';
    ctx.fillStyle = '#ffb347';
    ctx.fillText('stretch', 4, 11);
    ctx.fillStyle = '#6fd3ff';
    ctx.fillText('hand to target', 58, 11);
    if (this.size === 0) return;
    const newest = this.t[(this.head + SAMPLES - 1) % SAMPLES];
    const t0 = newest - this.windowSeconds;
    const top = 16, bottom = h - 4;
    // stretch 1 .. maxStretch; distance 0 .. maxDistance
    const series: [Float32Array, string, number, number][] = [
      [this.stretch, '#ffb347', 1, Math.max(1.01, this.maxStretch)],
      [this.dist, '#6fd3ff', 0, Math.max(1e-6, this.maxDistance)],
    ];
    // Line at stretch 1 (rest)
    ctx.strokeStyle = 'rgba(255,255,255,0.15)';
    ctx.beginPath();
    ctx.moveTo(0, bottom);
    ctx.lineTo(w, bottom);
    ctx.stroke();
    for (const [data, color, lo, hi] of series) {
      ctx.strokeStyle = color;
      ctx.lineWidth = 1.5;
      ctx.beginPath();
      let pen = false;
      for (let s = 0; s < this.size; s++) {
        const i = (this.head + SAMPLES - this.size + s) % SAMPLES;
        if (this.t[i] < t0) continue;
        const v = data[i];
        if (!Number.isFinite(v)) { pen = false; continue; }
        const x = ((this.t[i] - t0) / this.windowSeconds) * w;
        const y = bottom - Math.min(1, Math.max(0, (v - lo) / (hi - lo))) * (bottom - top);
        if (pen) ctx.lineTo(x, y);
        else ctx.moveTo(x, y);
        pen = true;
      }
      ctx.stroke();
    }
  }
}

/** The visible message line (#message): errors of a dropped file, hints. */
export class MessageBar {
  readonly element: HTMLElement;
  private timer: ReturnType<typeof setTimeout> | null = null;

  constructor(parent: HTMLElement) {
    this.element = document.createElement('div');
    this.element.id = 'message';
    this.element.setAttribute('role', 'status');
    this.element.hidden = true;
    parent.appendChild(this.element);
  }

  /** Shows a message; errors stay until dismissed or replaced, notes fade after a few seconds. */
  show(text: string, kind: 'error' | 'info' = 'info'): void {
    this.element.textContent = text;
    this.element.dataset.kind = kind;
    this.element.hidden = false;
    if (this.timer) clearTimeout(this.timer);
    this.timer = kind === 'info' ? setTimeout(() => this.clear(), 5000) : null;
  }

  clear(): void {
    this.element.hidden = true;
    this.element.textContent = '';
    delete this.element.dataset.kind;
  }

  get text(): string {
    return this.element.hidden ? '' : (this.element.textContent ?? '');
  }

  get kind(): string | null {
    return this.element.hidden ? null : (this.element.dataset.kind ?? null);
  }
}
