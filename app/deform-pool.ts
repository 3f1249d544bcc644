/**
 * The deform pool (elastic-ffd/core's `DeformPool`: skinning + lattices of one
 * character split over threads, bit for bit the single-thread output) on
 * browser module workers (deform-worker.ts, bundled by Vite from
 * `new Worker(new URL('./deform-worker.ts', import.meta.url), { type: 'module' })`).
 * It needs SharedArrayBuffer, so a cross-origin isolated page (vite.config.ts
 * sends COOP/COEP); elsewhere the app stays on one thread and says why.
 *
 * Design note: how the page's main thread waits for the workers. The pool
 * runs part 0 on the calling thread and then waits until the workers' parts
 * are done; `Atomics.wait` throws on a page's main thread. Three ways were
 * weighed:
 * - spin on `Atomics.load` (DeformPoolOptions `wait: 'spin'`): the frame
 *   stays synchronous (simulate, deform, draw in one animation frame, and
 *   `elasticFFD.advance` / `deformCheck` keep working as they are); the spin
 *   lasts only as long as the slowest worker part runs past part 0, which is
 *   of the same size.
 * - `Atomics.waitAsync`: the frame loop would split into a simulate half and
 *   a draw half resumed from a promise, a frame of latency or a draw outside
 *   the animation frame, and every synchronous caller of the character's
 *   output (picking, the rig editor's brush, the tests' hooks) would have to
 *   wait for it. It frees the main thread only for the spin time above.
 * - a coordinator worker holding the Character (the page only draws): the
 *   main thread still waits for the coordinator's result before it draws
 *   (the same problem one hop later, plus a copy of the inspector's state
 *   across threads), and it means moving the whole app state off the page.
 * Measured (`npx tsx test/app/pool-measure.ts`: headless Chromium 156 on this
 * machine's 2 AMD EPYC cores, shared with other work at a load average of
 * 12-18, so read the ratios; medians of 200 interleaved rounds, 4 samples
 * from 2 runs):
 * a worker doing ~2 ms of work while the page waits at once: spin 7.7-10.1 ms
 * a round, waitAsync 3.9-5.1 ms (the spinning thread takes a core from the
 * worker it waits for when the machine has no free core); the page doing
 * ~2 ms of its own first, as part 0 does: spin 7.5-10.3 ms, waitAsync
 * 6.2-8.7 ms. On the app's 74,482-vertex character reaching, on the same
 * loaded machine, the pool itself did not pay (3 runs): 1 worker 0.64-0.96x
 * the single thread's speed, 2 workers 0.34-0.82x (bit for bit equal in
 * every run). The same in Node (`npx tsx test/parallel/spin-measure.ts N`,
 * load 16, medians of 300 interleaved frames of that character): 2 threads,
 * block 17.9-18.1 ms a frame, spin 17.9-18.0, single thread 17.5-17.7;
 * 3 threads on the 2 cores, block 16.3, spin 19.6, single 13.9. So where
 * cores are free the spin lasts only the parts' imbalance
 * (the same size each), and where they are not the pool does not help with
 * either wait. Spinning was kept for the synchronous frame; the pool starts
 * at most hardwareConcurrency - 1 workers by default (1 on 2 cores) so that
 * the page's own threads never outnumber the cores; an asynchronous frame
 * (waitAsync) is the thing to measure on a quiet multi-core machine with the
 * same script before changing it.
 *
 * When the pool runs: the app calls `PoolView.update()` in each drawn frame;
 * it runs the pool only when the skin matrices, a lattice's control points or
 * rest state, the options, or (with colliders) which limbs are pushed out of
 * them moved since its last run, so that the view's
 * `outputVersion` moves only then (CharacterMesh uploads nothing for a still
 * character). It makes no object per frame (the pool's own allocation is
 * measured in Node: test/parallel/worker-allocation.test.ts).
 */
import { DeformPool, workersFor, type Character, type DeformShared } from 'elastic-ffd/core';
import type { DeformWorkerMessage } from './deform-worker.ts';

/** Why the pool cannot run on this page, or null when it can. */
export function poolUnavailable(): string | null {
  const g = globalThis as { crossOriginIsolated?: boolean; SharedArrayBuffer?: unknown; Worker?: unknown };
  if (g.crossOriginIsolated !== true || typeof g.SharedArrayBuffer !== 'function') {
    return 'the page is not cross-origin isolated (it needs the headers Cross-Origin-Opener-Policy: same-origin and Cross-Origin-Embedder-Policy: require-corp), so there is no SharedArrayBuffer for worker threads';
  }
  if (typeof g.Worker !== 'function') return 'this browser has no module workers';
  return null;
}

/** Worker threads besides the page's: hardwareConcurrency - 1, at least 1, at most the pool's default (2): workersFor. */
export function defaultWorkers(): number {
  return workersFor((globalThis as { navigator?: { hardwareConcurrency?: number } }).navigator?.hardwareConcurrency ?? 2);
}

/**
 * A DeformPool on module workers that waits by spinning on the page's thread;
 * resolves once every worker has set up its part (told by its 'ready'
 * message: no timer, so a paused test clock does not stop it), rejects with
 * the first worker's error. A worker error after that goes to `onLateError`
 * (the caller drops the pool: its next update would spin until SPIN_LIMIT_MS).
 */
export function createBrowserDeformPool(character: Character, workers: number, minVertices: number, onLateError: (message: string) => void): Promise<{ pool: DeformPool; kernels: ('wasm' | 'js')[] }> {
  return new Promise((resolve, reject) => {
    const kernels: ('wasm' | 'js')[] = [];
    let ready = 0, failed = false, resolved = false, pool: DeformPool | null = null;
    const fail = (message: string) => {
      if (failed) return;
      failed = true;
      if (resolved) { onLateError(message); return; }
      pool?.close();
      reject(new Error(message));
    };
    const done = () => { if (pool && !failed && !resolved && ready === pool.threads - 1) { resolved = true; resolve({ pool, kernels }); } };
    try {
      pool = new DeformPool(character, (shared: DeformShared, part: number) => {
        const w = new Worker(new URL('./deform-worker.ts', import.meta.url), { type: 'module', name: `elastic-ffd deform ${part}` });
        w.onmessage = (e: MessageEvent<DeformWorkerMessage>) => {
          const m = e.data;
          if (m.type === 'error') fail(`worker ${m.part}: ${m.message}`);
          else { kernels[m.part - 1] = m.kernels; ready++; done(); }
        };
        w.onerror = (e) => { e.preventDefault(); fail(`worker ${part}: ${e.message || 'its script did not load'}`); };
        w.postMessage({ shared, part });
        return w;
      }, { workers, minVertices, wait: 'spin' });
    } catch (e) {
      fail(e instanceof Error ? e.message : String(e));
      return;
    }
    done(); // no workers (one part)
  });
}

/**
 * What CharacterMesh draws while the pool deforms: the character, with the
 * pool's positions and normals, and an `outputVersion` that moves when the
 * pool ran (a CharacterView, elastic-ffd/three).
 */
export class PoolView {
  readonly character: Character;
  readonly pool: DeformPool;
  /** The lattices and colliders the pool was made for (a rebuild needs a new pool). */
  readonly lattices: Character['lattices'];
  readonly collision: Character['collision'];
  outputVersion = 0;
  /** Milliseconds of the last pool run (performance.now), and runs so far. */
  lastMs = 0;
  runs = 0;
  private readonly skinSnap: Float64Array;
  private readonly cpSnaps: Float64Array[];
  private readonly restSnap: Uint8Array;
  /** Per limb: 1 while the colliders push its vertices out (reaching or settling). */
  private readonly pushSnap: Uint8Array;
  private lastOptions: object | null = null;

  constructor(character: Character, pool: DeformPool) {
    this.character = character;
    this.pool = pool;
    this.lattices = character.lattices;
    this.collision = character.collision;
    this.skinSnap = new Float64Array(character.skeleton.skinMatrices.length);
    this.cpSnaps = character.lattices.map((l) => new Float64Array(l.volume.controlPoints.length));
    this.restSnap = new Uint8Array(character.lattices.length);
    this.pushSnap = new Uint8Array(character.limbs.length);
  }

  get model() { return this.character.model; }
  get skeleton() { return this.character.skeleton; }
  get options() { return this.character.options; }
  get skinJoints() { return this.character.skinJoints; }
  get skinWeights() { return this.character.skinWeights; }
  get positions(): Float32Array { return this.pool.positions; }
  get normals(): Float32Array { return this.pool.normals; }

  /** True while the character still has the lattices and colliders this pool was made for. */
  get current(): boolean {
    return this.character.lattices === this.lattices && this.character.collision === this.collision;
  }

  /** Runs the pool if the character's pose, lattices or options moved since its last run (or `force`); returns true when it ran. */
  update(force = false): boolean {
    const c = this.character;
    let moved = this.lastOptions !== c.options;
    const skin = c.skeleton.skinMatrices, s = this.skinSnap;
    for (let i = 0; i < skin.length; i++) if (skin[i] !== s[i]) { moved = true; s[i] = skin[i]; }
    const lats = c.lattices;
    for (let l = 0; l < lats.length; l++) {
      const rest = lats[l].atRest ? 1 : 0;
      if (rest !== this.restSnap[l]) { moved = true; this.restSnap[l] = rest; }
      const cp = lats[l].volume.controlPoints, snap = this.cpSnaps[l];
      for (let i = 0; i < cp.length; i++) if (cp[i] !== snap[i]) { moved = true; snap[i] = cp[i]; }
    }
    if (c.collision) {
      // the colliders' push starts or stops with a limb's reach (and its settling back)
      for (let i = 0; i < c.limbs.length; i++) {
        const l = c.limbs[i], on = l.target || l.settling ? 1 : 0;
        if (on !== this.pushSnap[i]) { moved = true; this.pushSnap[i] = on; }
      }
    }
    if (!moved && !force) return false;
    this.lastOptions = c.options;
    const t0 = performance.now();
    this.pool.update();
    this.lastMs = performance.now() - t0;
    this.runs++;
    this.outputVersion++;
    return true;
  }
}
