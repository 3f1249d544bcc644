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
  /** CPU path: threads that skin and deform (1: the page's; more: the deform pool), and why one when the pool would take it (or null). */
  deformThreads: number;
  deformNote: string | null;
}

const SAMPLES = 600;

/** What the chart holds (AppState.chart): samples in the window, their stretch range, the axis. */
export interface ChartState {
  samples: number;
  /** Lowest and highest stretch sample in the window (1 when empty). */
  minStretch: number;
  maxStretch: number;
  /** Stretch axis ends and the value labels drawn on it. */
  axis: { stretchLo: number; stretchHi: number; labels: string[] };
  /** Simulated time of the first and last sample in the window, s. */
  from: number;
  to: number;
}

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
  /** Lower end of the stretch axis: below rest length, so the squash after a release shows. */
  minStretch = 0.6;
  /** Last stretch sample pushed (the readout next to the chart). */
  lastStretch = 1;

  constructor(parent: HTMLElement) {
    this.element = document.createElement('div');
    this.element.id = 'overlay';
    this.text = document.createElement('pre');
    this.text.id = 'stats';
    this.canvas = document.createElement('canvas');
    this.canvas.id = 'chart';
    this.canvas.width = 260;
    this.canvas.height = 110;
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
    this.lastStretch = stretch;
    this.t[this.head] = time;
    this.stretch[this.head] = stretch;
    this.dist[this.head] = handDistance;
    this.head = (this.head + 1) % SAMPLES;
    this.size = Math.min(SAMPLES, this.size + 1);
  }

  /** The chart's contents (for the inspector and the tests). */
  chartState(): ChartState {
    const newest = this.size ? this.t[(this.head + SAMPLES - 1) % SAMPLES] : 0;
    const t0 = newest - this.windowSeconds;
    let lo = Infinity, hi = -Infinity, n = 0, from = newest;
    for (let s = 0; s < this.size; s++) {
      const i = (this.head + SAMPLES - this.size + s) % SAMPLES;
      if (this.t[i] < t0) continue;
      n++;
      if (this.t[i] < from) from = this.t[i];
      lo = Math.min(lo, this.stretch[i]); hi = Math.max(hi, this.stretch[i]);
    }
    const a = this.stretchAxis();
    return { samples: n, minStretch: n ? lo : 1, maxStretch: n ? hi : 1, axis: { stretchLo: a.lo, stretchHi: a.hi, labels: a.ticks.map((v) => a.label(v)) }, from, to: newest };
  }

  private stretchAxis() {
    const lo = Math.min(this.minStretch, 0.95), hi = Math.max(1.01, this.maxStretch);
    return { lo, hi, ticks: [lo, 1, (1 + hi) / 2, hi], label: (v: number) => v.toFixed(v === 1 ? 0 : 1) };
  }

  update(stats: OverlayStats, now: number): void {
    if (now - this.lastText > 250) {
      this.lastText = now;
      this.text.textContent =
        `${stats.characterName}\n` +
        `${stats.fps.toFixed(0).padStart(3)} fps   frame ${stats.frameMs.toFixed(1)} ms\n` +
        `update ${stats.updateMs.toFixed(2)} ms   ${stats.path === 'gpu' ? 'GPU' : 'CPU'} path${stats.paused ? '   PAUSED' : ''}\n` +
        `deformed ${stats.deformedVertices} / ${stats.vertices} vertices, ${stats.lattices} lattices\n` +
        (stats.path === 'cpu' ? `deform on ${stats.deformThreads > 1 ? `${stats.deformThreads} threads (worker pool)` : '1 thread'}${stats.deformNote ? ` (${stats.deformNote})` : ''}\n` : '') +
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
    ctx.fillText(`stretch ${this.lastStretch.toFixed(3)}`, 4, 11);
    ctx.fillStyle = '#6fd3ff';
    ctx.fillText('hand to target', 120, 11);
    // Plot area, with room for the axis values: stretch on the left, distance on the right, time below.
    const left = 30, right = w - 34, top = 18, bottom = h - 14;
    const axis = this.stretchAxis();
    const sLo = axis.lo, sHi = axis.hi, dHi = Math.max(1e-6, this.maxDistance);
    const ys = (v: number) => bottom - Math.min(1, Math.max(0, (v - sLo) / (sHi - sLo))) * (bottom - top);
    ctx.textBaseline = 'middle';
    for (const v of axis.ticks) {
      const y = ys(v);
      ctx.strokeStyle = v === 1 ? 'rgba(255,255,255,0.45)' : 'rgba(255,255,255,0.12)';
      ctx.beginPath(); ctx.moveTo(left, y); ctx.lineTo(right, y); ctx.stroke();
      ctx.fillStyle = '#ffb347';
      ctx.textAlign = 'right';
      ctx.fillText(axis.label(v), left - 3, y);
    }
    ctx.fillStyle = '#6fd3ff';
    ctx.textAlign = 'left';
    ctx.fillText(fmtDistance(dHi), right + 3, top);
    ctx.fillText('0', right + 3, bottom);
    ctx.textBaseline = 'alphabetic';
    ctx.textAlign = 'left';
    if (this.size === 0) return;
    const newest = this.t[(this.head + SAMPLES - 1) % SAMPLES];
    const t0 = newest - this.windowSeconds;
    ctx.fillStyle = 'rgba(255,255,255,0.7)';
    ctx.fillText(`${Math.max(0, t0).toFixed(1)} s`, left, h - 3);
    ctx.textAlign = 'right';
    ctx.fillText(`${newest.toFixed(1)} s (sim time)`, right, h - 3);
    ctx.textAlign = 'left';
    // stretch sLo .. maxStretch (1 = rest, marked); distance 0 .. maxDistance
    const series: [Float32Array, string, number, number][] = [
      [this.stretch, '#ffb347', sLo, sHi],
      [this.dist, '#6fd3ff', 0, dHi],
    ];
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
        const x = left + ((this.t[i] - t0) / this.windowSeconds) * (right - left);
        const y = bottom - Math.min(1, Math.max(0, (v - lo) / (hi - lo))) * (bottom - top);
        if (pen) ctx.lineTo(x, y);
        else ctx.moveTo(x, y);
        pen = true;
      }
      ctx.stroke();
    }
  }
}

/** A distance for an axis label: 3 significant digits, no exponent for ordinary sizes. */
function fmtDistance(d: number): string {
  return d >= 0.01 && d < 1e4 ? String(Number(d.toPrecision(2))) : d.toExponential(0);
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
