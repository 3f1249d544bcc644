/**
 * The panel's "download scenario as .glb": bakes the reach / hold / release /
 * settle scenario of the current target (the last object or ground point the
 * user clicked, and the limb that reached for it) into a .glb with
 * `bakeScenario` (src/bake/bake.ts) and downloads it.
 *
 * The bake runs on a fresh Character built from the current model, rig,
 * vertex lists and panel options (timeScale set to 1: slow motion is a way of
 * watching, not part of the motion); the live character is not touched and
 * keeps running. It runs in a module worker (bake-worker.ts), so the page
 * stays responsive: the built-in character at 60 fps takes about a second of
 * one core. Where module workers are missing it runs on the page, in one go
 * (the page then stops for that long).
 */
import { SCENARIO_DEFAULTS } from 'elastic-ffd/core';
import type { BakeStage } from 'elastic-ffd/bake';
import type { ElasticApp } from './app.ts';
import type { BakeOutcome, BakeProgress, BakeRequest } from './bake-run.ts';
import type { MessageBar } from './overlay.ts';

type V3 = [number, number, number];

/** The panel's Bake folder: seconds held, seconds in all, keys per second. */
export interface BakeSettings {
  hold: number;
  duration: number;
  fps: number;
}

export const BAKE_SETTINGS_DEFAULTS: Readonly<BakeSettings> = Object.freeze({
  hold: SCENARIO_DEFAULTS.hold,
  duration: SCENARIO_DEFAULTS.duration,
  fps: SCENARIO_DEFAULTS.fps,
});

/** Messages from the worker. */
export type BakeWorkerMessage =
  | { id: number; type: 'progress'; stage: BakeStage; done: number; total: number }
  | { id: number; type: 'done'; outcome: BakeOutcome }
  | { id: number; type: 'error'; message: string };

/** The last bake, as `window.elasticFFD.state().lastBake` shows it (plain data). */
export interface BakeState {
  status: 'baking' | 'done' | 'failed';
  /** The download's file name, elastic-ffd-<character>.glb. */
  fileName: string;
  characterName: string;
  limb: string;
  /** What was clicked: an object's name, or 'ground'. */
  what: string;
  target: V3;
  hold: number;
  duration: number;
  fps: number;
  /** The stage the bake is in while it runs. */
  progress: { stage: BakeStage; done: number; total: number } | null;
  /** Size of the .glb, bytes (0 until done). */
  bytes: number;
  frames: number;
  morphTargets: number;
  /** The baked run's hand came within the reached tolerance while held (null until done). */
  reached: boolean | null;
  peakStretch: number | null;
  /** The source's materials were carried (a dropped file read with gltf-transform). */
  withDocument: boolean;
  /** What of the source is not in the bake. */
  notes: string[];
  inWorker: boolean;
  /** Wall time of the bake, ms. */
  ms: number;
  error: string | null;
}

/** `elastic-ffd-<name>.glb`, the name made safe for a file system. */
export function bakeFileName(characterName: string): string {
  const slug = characterName.trim().replace(/[^A-Za-z0-9._-]+/g, '-').replace(/^[-.]+|-+$/g, '');
  return `elastic-ffd-${slug || 'character'}.glb`;
}

/** Hands the bytes to the browser as a download (a Blob URL on an `<a download>`). */
export function downloadBytes(bytes: Uint8Array, fileName: string): void {
  const blob = new Blob([bytes as Uint8Array<ArrayBuffer>], { type: 'model/gltf-binary' });
  const url = URL.createObjectURL(blob);
  const a = document.createElement('a');
  a.href = url;
  a.download = fileName;
  a.style.display = 'none';
  document.body.appendChild(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 60_000);
}

const STAGE_LABEL: Record<BakeStage, string> = { simulate: 'simulating', basis: 'morph basis', document: 'writing the .glb' };

export class BakeController {
  readonly settings: BakeSettings = { ...BAKE_SETTINGS_DEFAULTS };
  /** The last bake (null before the first). */
  last: BakeState | null = null;
  private worker: Worker | null = null;
  private workerBroken = false;
  private nextId = 1;
  private readonly pending = new Map<number, { resolve(o: BakeOutcome): void; reject(e: Error): void; progress: BakeProgress }>();

  constructor(
    private readonly app: ElasticApp,
    private readonly message: MessageBar,
  ) {}

  get baking(): boolean {
    return this.last?.status === 'baking';
  }

  /** The button: bakes the current scenario and downloads it, saying what happens in #message. */
  async bake(): Promise<void> {
    const app = this.app;
    if (this.baking) {
      this.message.show('A bake is already running; wait for its download.', 'info');
      return;
    }
    const sc = app.scenario;
    if (!sc) {
      this.message.show('Nothing to bake yet: click an object (or a spot on the ground) first, then download the scenario.', 'info');
      return;
    }
    const c = app.character;
    const limb = c.limbs[sc.limb]?.name ?? String(sc.limb);
    const s = this.settings;
    const fileName = bakeFileName(app.characterName);
    const request: BakeRequest = {
      model: c.model,
      rig: c.rig,
      vertexLists: app.source.vertexLists,
      // cpuDeform: the bake reads the deformed vertices (the live character may run without them on the GPU path).
      options: { ...c.options, timeScale: 1, cpuDeform: true },
      // the reach layered on the clip playing now, from the clip's start (the same file for the same click; the file also carries every clip unchanged)
      scenario: { target: [...sc.target], limb, hold: s.hold, duration: s.duration, fps: s.fps, clip: c.clipIndex >= 0 ? c.clipIndex : null, clipTime: 0 },
      label: app.characterName,
      file: app.source.file,
    };
    const st: BakeState = {
      status: 'baking', fileName, characterName: app.characterName, limb, what: sc.what, target: [...sc.target],
      hold: s.hold, duration: s.duration, fps: s.fps, progress: null, bytes: 0, frames: 0, morphTargets: 0,
      reached: null, peakStretch: null, withDocument: false, notes: [], inWorker: false, ms: 0, error: null,
    };
    this.last = st;
    const what = sc.what === 'ground' ? 'a spot on the ground' : `the ${sc.what}`;
    const head = `Baking ${limb} reaching for ${what} (${s.hold} s held, ${s.duration} s at ${s.fps} fps)`;
    this.message.show(`${head}…`, 'info');
    const t0 = performance.now();
    const progress: BakeProgress = (stage, done, total) => {
      st.progress = { stage, done, total };
      this.message.show(stage === 'simulate' ? `${head}: ${STAGE_LABEL[stage]}, frame ${done} of ${total}…` : `${head}: ${STAGE_LABEL[stage]}…`, 'info');
    };
    try {
      const { outcome, inWorker } = await this.run(request, progress);
      st.inWorker = inWorker;
      st.ms = performance.now() - t0;
      st.bytes = outcome.bytes.byteLength;
      st.frames = outcome.frames;
      st.morphTargets = outcome.morphTargets;
      st.reached = outcome.summary.reached;
      st.peakStretch = outcome.summary.peakStretch;
      st.withDocument = outcome.withDocument;
      st.notes = outcome.notes;
      st.progress = null;
      downloadBytes(outcome.bytes, fileName);
      st.status = 'done';
      const kB = Math.round(outcome.bytes.byteLength / 1000).toLocaleString('en');
      const lines = [
        `Baked ${limb} reaching for ${what}: ${outcome.frames} frames, ${outcome.morphTargets} morph targets, ${kB} kB in ${(st.ms / 1000).toFixed(1)} s; downloading ${fileName}.`,
      ];
      if (!outcome.summary.reached) lines.push(`In the baked run the hand did not reach the target while it was held (closest ${outcome.summary.closest.toPrecision(3)}): a longer hold may help.`);
      if (outcome.notes.length) lines.push('Not in the bake:', ...outcome.notes.map((n) => `  ${n}`));
      this.message.show(lines.join('\n'), 'info');
    } catch (e) {
      st.status = 'failed';
      st.progress = null;
      st.ms = performance.now() - t0;
      st.error = e instanceof Error ? e.message : String(e);
      console.error(e);
      this.message.show(`The bake failed: ${st.error}`, 'error');
    }
  }

  /** Runs the request in the worker (started on first use), or on the page when there is no usable worker. */
  private async run(request: BakeRequest, progress: BakeProgress): Promise<{ outcome: BakeOutcome; inWorker: boolean }> {
    const worker = this.getWorker();
    if (worker) {
      try {
        return { outcome: await this.post(worker, request, progress), inWorker: true };
      } catch (e) {
        if (!(e instanceof WorkerBroken)) throw e;
        console.warn(`bake worker unusable (${e.message}); baking on the page`);
      }
    }
    // Let the "Baking…" message paint before the page is busy.
    await new Promise((r) => setTimeout(r, 30));
    const { runBakeRequest } = await import('./bake-run.ts');
    return { outcome: await runBakeRequest(request, progress), inWorker: false };
  }

  private getWorker(): Worker | null {
    if (this.worker || this.workerBroken) return this.worker;
    if (typeof Worker === 'undefined') {
      this.workerBroken = true;
      return null;
    }
    try {
      const w = new Worker(new URL('./bake-worker.ts', import.meta.url), { type: 'module', name: 'elastic-ffd bake' });
      w.onmessage = (e: MessageEvent<BakeWorkerMessage>) => {
        const m = e.data;
        const p = this.pending.get(m.id);
        if (!p) return;
        if (m.type === 'progress') p.progress(m.stage, m.done, m.total);
        else {
          this.pending.delete(m.id);
          if (m.type === 'done') p.resolve(m.outcome);
          else p.reject(new Error(m.message));
        }
      };
      // A worker that fails to load (or dies) is not used again; what was pending runs on the page.
      const broken = (why: string) => {
        this.workerBroken = true;
        this.worker = null;
        w.terminate();
        for (const p of this.pending.values()) p.reject(new WorkerBroken(why));
        this.pending.clear();
      };
      w.onerror = (e) => {
        e.preventDefault();
        broken(e.message || 'the worker script failed');
      };
      w.onmessageerror = () => broken('a message could not be read');
      this.worker = w;
    } catch (e) {
      this.workerBroken = true;
      console.warn(`no bake worker: ${e instanceof Error ? e.message : String(e)}`);
    }
    return this.worker;
  }

  private post(worker: Worker, request: BakeRequest, progress: BakeProgress): Promise<BakeOutcome> {
    const id = this.nextId++;
    return new Promise<BakeOutcome>((resolve, reject) => {
      this.pending.set(id, { resolve, reject, progress });
      try {
        worker.postMessage({ id, request });
      } catch (e) {
        // e.g. something in the request could not be cloned
        this.pending.delete(id);
        reject(new WorkerBroken(e instanceof Error ? e.message : String(e)));
      }
    });
  }

  /** A copy of the last bake's state, for the inspector. */
  snapshot(): BakeState | null {
    return this.last ? (JSON.parse(JSON.stringify(this.last)) as BakeState) : null;
  }
}

class WorkerBroken extends Error {}
