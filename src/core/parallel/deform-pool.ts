/**
 * Skinning + FFD of one character split over threads (worker pool), engine
 * agnostic: this module uses only SharedArrayBuffer and Atomics (plain
 * JavaScript); the thread itself comes from an adapter that knows how to start
 * one (src/parallel/node.ts: worker_threads). See docs/design.md.
 *
 * Split. The vertices are cut into `parts` contiguous ranges of (nearly) equal
 * size. Part k skins its range, then runs each lattice that is not at rest on
 * the lattice's selected vertices that fall in its range (the selection is
 * ascending: a binary search gives the slice; its blend weights are the same
 * slice). A vertex is skinned and deformed by one part, in the same order as
 * `Character` does it (skin, then lattice 0, 1, ...), with the same kernels
 * (the character's `kernel` option, read each update) and the same lattice
 * shift as `BoneLattice.deform` (the hierarchy offset taken out of the
 * vertices bound partly to the bone's descendants before the lattice and put
 * back after, on the kept float64 skinned position), and the parts never write
 * one another's vertices: the result equals the single-thread output bit for
 * bit.
 *
 * Memory. The rest positions, normals and skin influences are copied once into
 * SharedArrayBuffers; the outputs (`positions`, `normals`) are shared too.
 * Each `update()` copies what moved from the Character: the skin matrices
 * (16 per bone), and per lattice its control points, its bone's world matrix
 * and inverse, its shift vector (world space) and childOffset, and whether it
 * is at rest. Each lattice's per-vertex shift weights W_d are shared once.
 *
 * Not done here: the colliders' vertex projection of a reaching limb
 * (`colliders` option, default 'none'); with colliders on, the pool's output
 * lacks that push.
 *
 * Protocol (control Int32Array): [GEN] is bumped to start a frame, [LEFT]
 * counts the worker parts still running, [STOP] ends the workers, [READY]
 * counts the workers that finished their setup, [KERNEL] is the kernel choice
 * (0 'wasm', 1 'js'). The calling thread runs part
 * 0 itself and then waits for [LEFT] to reach 0: `wait: 'block'` with
 * `Atomics.wait` (allowed on Node's main thread and in workers), `wait:
 * 'spin'` polling `Atomics.load` (a browser page's main thread, where
 * `Atomics.wait` throws; app/deform-pool.ts says why spinning, measured).
 * Nothing is allocated per frame.
 *
 * Small characters stay on the calling thread: below `minVertices` (or with
 * `workers: 0`) there is one part and no worker is started.
 */
import { createVolume, FFDJob } from '../bezier/index.ts';
import type { Character } from '../character/index.ts';
import { ElasticFFDError } from '../errors.ts';
import { mat4 } from '../math/index.ts';
import { SkinningJob } from '../skinning/index.ts';
import type { KernelChoice } from '../wasm/runtime.ts';

export interface DeformPoolOptions {
  /** Worker threads besides the calling thread (which runs a part too); 0: the calling thread alone. */
  workers?: number;
  /** Characters with fewer vertices than this stay on the calling thread. */
  minVertices?: number;
  /**
   * How the calling thread waits for the workers: 'block' (`Atomics.wait`:
   * Node, a worker) or 'spin' (polls `Atomics.load`: a browser page's main
   * thread, where `Atomics.wait` is not allowed; gives up with an error after
   * `SPIN_LIMIT_MS` of `Date.now()` time, a worker that died).
   */
  wait?: 'block' | 'spin';
}

/** 'spin': the longest the calling thread spins for the workers before `update()` throws, ms. */
export const SPIN_LIMIT_MS = 5000;

export const DEFORM_POOL_DEFAULTS: Readonly<Required<DeformPoolOptions>> = Object.freeze({
  workers: 2,
  minVertices: 50_000,
  wait: 'block',
});

/** The one place pool options are completed and checked. */
export function resolveDeformPoolOptions(o: DeformPoolOptions): Required<DeformPoolOptions> {
  const r = { ...DEFORM_POOL_DEFAULTS, ...o };
  if (!Number.isInteger(r.workers) || r.workers < 0 || r.workers > 64) throw new ElasticFFDError('DeformPoolOptions.workers', `expected an integer 0..64, got ${r.workers}`);
  if (!(r.minVertices >= 0)) throw new ElasticFFDError('DeformPoolOptions.minVertices', `expected a number >= 0, got ${r.minVertices}`);
  if (r.wait !== 'block' && r.wait !== 'spin') throw new ElasticFFDError('DeformPoolOptions.wait', `expected 'block' or 'spin', got ${JSON.stringify(r.wait)}`);
  return r;
}

/** [start, end) of part k of `count` items cut into `parts` nearly equal contiguous ranges. */
export function partRange(out: Int32Array | number[], count: number, parts: number, k: number): Int32Array | number[] {
  out[0] = Math.floor((count * k) / parts);
  out[1] = Math.floor((count * (k + 1)) / parts);
  return out;
}

/** First position in ascending `a` whose value is >= v. */
function lowerBound(a: ArrayLike<number>, v: number): number {
  let lo = 0, hi = a.length;
  while (lo < hi) {
    const mid = (lo + hi) >> 1;
    if (a[mid] < v) lo = mid + 1;
    else hi = mid;
  }
  return lo;
}

const GEN = 0, LEFT = 1, STOP = 2, READY = 3, KERNEL = 4;
const KERNELS: readonly KernelChoice[] = ['wasm', 'js'];

/** Plain data (structured-clonable: SharedArrayBuffers and numbers) a part needs; the same for every part. */
export interface DeformShared {
  control: SharedArrayBuffer;
  vertexCount: number;
  parts: number;
  positionsIn: SharedArrayBuffer;
  normalsIn: SharedArrayBuffer;
  joints: SharedArrayBuffer;
  weights: SharedArrayBuffer;
  skinMatrices: SharedArrayBuffer;
  positionsOut: SharedArrayBuffer;
  normalsOut: SharedArrayBuffer;
  /** Int32 per lattice: 1 while it is at rest (skipped). */
  latticeAtRest: SharedArrayBuffer;
  lattices: {
    degree: [number, number, number];
    origin: number[];
    size: number[];
    axes: number[];
    precision: 'f32' | 'f64';
    controlPoints: SharedArrayBuffer;
    /**
     * Float64: bone world matrix (16), its inverse (16), then the lattice
     * shift: (sx, sy, sz) world space and childOffset (BoneLattice.deform).
     */
    matrices: SharedArrayBuffer;
    indices: SharedArrayBuffer;
    blend: SharedArrayBuffer | null;
    /** Float32 per selected vertex: W_d, its skin weight on the bone's descendants (BoneLattice.shiftWeight). */
    shiftWeight: SharedArrayBuffer;
  }[];
}

/** Per lattice, a part's lattice shift: its slice's vertices with W_d > 0 (BoneLattice.deform). */
interface PartShift {
  /** The shift (sx, sy, sz, childOffset): a view of the shared matrices. */
  shift: Float64Array;
  /** Per shifted vertex: its position index (3 v) and W_d. */
  at: Uint32Array;
  weight: Float32Array;
  /** Per shifted vertex: skinned position, then as shifted (float32) (scratch). */
  keep: Float64Array;
}

/** One part's jobs over the shared arrays: the calling thread's and each worker's. */
export class DeformPart {
  private readonly skin = new SkinningJob();
  private readonly ffd: FFDJob[] = [];
  private readonly shifts: PartShift[] = [];
  private readonly atRest: Int32Array;
  private readonly control: Int32Array;
  private readonly positions: Float32Array;
  private kernel: KernelChoice;

  constructor(shared: DeformShared, part: number) {
    const n = shared.vertexCount;
    const [s, e] = partRange([0, 0], n, shared.parts, part);
    const sk = this.skin;
    sk.skinMatrices = new Float64Array(shared.skinMatrices);
    sk.positionsIn = new Float32Array(shared.positionsIn, 12 * s, 3 * (e - s));
    sk.normalsIn = new Float32Array(shared.normalsIn, 12 * s, 3 * (e - s));
    sk.joints = new Uint16Array(shared.joints, 16 * s, 8 * (e - s));
    sk.weights = new Float32Array(shared.weights, 32 * s, 8 * (e - s));
    sk.positionsOut = new Float32Array(shared.positionsOut, 12 * s, 3 * (e - s));
    sk.normalsOut = new Float32Array(shared.normalsOut, 12 * s, 3 * (e - s));
    sk.count = e - s;
    this.control = new Int32Array(shared.control);
    this.kernel = KERNELS[Atomics.load(this.control, KERNEL)];
    sk.kernel = this.kernel;
    sk.validate();
    this.atRest = new Int32Array(shared.latticeAtRest);
    const positions = new Float32Array(shared.positionsOut), normals = new Float32Array(shared.normalsOut);
    this.positions = positions;
    shared.lattices.forEach((l, i) => {
      const all = new Uint32Array(l.indices);
      const lo = lowerBound(all, s), hi = lowerBound(all, e);
      const volume = createVolume({ degree: l.degree, origin: l.origin, size: l.size, axes: l.axes, precision: l.precision }, `DeformPart: lattice ${i}`);
      const cp = l.precision === 'f32' ? new Float32Array(l.controlPoints) : new Float64Array(l.controlPoints);
      const job = new FFDJob({ precision: l.precision, kernel: this.kernel });
      job.volume = { ...volume, controlPoints: cp };
      const m = new Float64Array(l.matrices);
      const wd = new Float32Array(l.shiftWeight), at: number[] = [], weight: number[] = [];
      for (let q = lo; q < hi; q++) if (wd[q] > 0) { at.push(3 * all[q]); weight.push(wd[q]); }
      this.shifts.push({ shift: m.subarray(32, 36), at: Uint32Array.from(at), weight: Float32Array.from(weight), keep: new Float64Array(6 * at.length) });
      job.fromVolume = m.subarray(0, 16);
      job.toVolume = m.subarray(16, 32);
      job.indices = all.subarray(lo, hi);
      job.blend = l.blend ? new Float32Array(l.blend).subarray(lo, hi) : null;
      job.positionsIn = positions; job.positionsOut = positions;
      job.normalsIn = normals; job.normalsOut = normals;
      job.count = n;
      this.ffd.push(job);
    });
  }

  run(): void {
    const kernel = KERNELS[Atomics.load(this.control, KERNEL)];
    if (kernel !== this.kernel) {
      // the character's kernel option changed: validate() packs the weights for 'wasm' (once, not per frame)
      this.kernel = kernel;
      this.skin.kernel = kernel;
      this.skin.validate();
      for (const job of this.ffd) job.kernel = kernel;
    }
    this.skin.run();
    for (let l = 0; l < this.ffd.length; l++) if (this.atRest[l] === 0 && this.ffd[l].indices!.length > 0) this.deform(l);
  }

  /**
   * Lattice l on this part's slice, with BoneLattice.deform's arithmetic: the
   * vertices with W_d > 0 are moved by -W_d (sx, sy, sz) before the job (their
   * float64 skinned position kept) and get the lattice's displacement added to
   * the kept position after (one float32 rounding).
   */
  private deform(l: number): void {
    const job = this.ffd[l], sh = this.shifts[l], at = sh.at;
    const d = sh.shift[3];
    if (d === 0 || at.length === 0) { job.run(); return; }
    const positions = this.positions, wd = sh.weight, keep = sh.keep;
    const sx = sh.shift[0], sy = sh.shift[1], sz = sh.shift[2];
    for (let i = 0; i < at.length; i++) {
      const v = at[i], k = wd[i], o = i * 6;
      keep[o] = positions[v]; keep[o + 1] = positions[v + 1]; keep[o + 2] = positions[v + 2];
      positions[v] = keep[o] - k * sx; positions[v + 1] = keep[o + 1] - k * sy; positions[v + 2] = keep[o + 2] - k * sz;
      keep[o + 3] = positions[v]; keep[o + 4] = positions[v + 1]; keep[o + 5] = positions[v + 2]; // as stored (float32)
    }
    job.run();
    for (let i = 0; i < at.length; i++) {
      const v = at[i], o = i * 6;
      positions[v] = keep[o] + (positions[v] - keep[o + 3]);
      positions[v + 1] = keep[o + 1] + (positions[v + 1] - keep[o + 4]);
      positions[v + 2] = keep[o + 2] + (positions[v + 2] - keep[o + 5]);
    }
  }
}

/** A worker thread as the pool sees it (the adapter makes one). */
export interface PoolWorker {
  terminate(): unknown;
}

/** Starts a worker that calls `runDeformWorker(shared, part)` (the adapter's worker script). */
export type StartWorker = (shared: DeformShared, part: number) => PoolWorker;

/** Optional calls of the worker loop (an adapter's or a measurement's); neither is needed to run the pool. */
export interface DeformWorkerHooks {
  /** After the part is set up and counted in [READY] (a browser adapter posts a message: its page cannot block on [READY]). */
  ready?: () => void;
  /** After each frame's part ran, before it is counted done (the worker-path allocation test reads its heap here). */
  frame?: () => void;
}

/** The worker side: sets up its part, says it is ready, then runs a part per generation until told to stop. Blocks its thread. */
export function runDeformWorker(shared: DeformShared, part: number, hooks: DeformWorkerHooks = {}): void {
  const control = new Int32Array(shared.control);
  const job = new DeformPart(shared, part);
  // The generation is read before this part counts as ready: the calling thread starts the
  // first frame (bumps [GEN]) only once every part is ready, so a worker reading it later could
  // take the first frame's generation for the one it has seen and never run that frame.
  let seen = Atomics.load(control, GEN);
  Atomics.add(control, READY, 1);
  Atomics.notify(control, READY);
  hooks.ready?.();
  const frame = hooks.frame ?? null;
  for (;;) {
    Atomics.wait(control, GEN, seen);
    if (Atomics.load(control, STOP) !== 0) return;
    const g = Atomics.load(control, GEN);
    if (g === seen) continue;
    seen = g;
    job.run();
    if (frame !== null) frame();
    if (Atomics.sub(control, LEFT, 1) === 1) Atomics.notify(control, LEFT);
  }
}

function sharedCopy<T extends Float32Array | Float64Array | Uint16Array | Uint32Array>(src: T, Ctor: { new (b: SharedArrayBuffer): T; BYTES_PER_ELEMENT: number }): { buffer: SharedArrayBuffer; view: T } {
  const buffer = new SharedArrayBuffer(Math.max(Ctor.BYTES_PER_ELEMENT, src.length * Ctor.BYTES_PER_ELEMENT));
  const view = new Ctor(buffer);
  view.set(src as never);
  return { buffer, view };
}

/**
 * Skinning + lattices of a `Character` on `workers` threads plus the calling
 * one. Run the character with `cpuDeform: false` (it then skips its own
 * skinning and lattices), and call `update()` after each `character.update()`:
 * `positions` / `normals` then hold what the character would have written.
 * A lattice rebuild (a new degree or selection) needs a new pool.
 */
export class DeformPool {
  readonly positions: Float32Array;
  readonly normals: Float32Array;
  /** Parts (threads) the vertices are split over; 1: the calling thread alone. */
  readonly parts: number;
  readonly options: Readonly<Required<DeformPoolOptions>>;
  private readonly character: Character;
  private readonly shared: DeformShared;
  private readonly control: Int32Array;
  private readonly own: DeformPart;
  private readonly workers: PoolWorker[] = [];
  private readonly skin: Float64Array;
  private readonly cps: (Float32Array | Float64Array)[];
  /** Per lattice: its bone's world matrix, the inverse and the shift (sx, sy, sz, childOffset) (views of the shared matrices). */
  private readonly mats: { world: Float64Array; inverse: Float64Array; shift: Float64Array }[];
  private readonly atRest: Int32Array;
  private readonly lattices: readonly unknown[];

  constructor(character: Character, startWorker: StartWorker | null, options: DeformPoolOptions = {}) {
    this.options = Object.freeze(resolveDeformPoolOptions(options));
    this.character = character;
    const n = character.vertexCount;
    const threads = startWorker && n >= this.options.minVertices ? this.options.workers : 0;
    this.parts = 1 + threads;
    const mesh = character.model.mesh;
    const pos = sharedCopy(mesh.positions, Float32Array), nrm = sharedCopy(mesh.normals, Float32Array);
    const out = sharedCopy(character.positions, Float32Array), outN = sharedCopy(character.normals, Float32Array);
    const skin = sharedCopy(character.skeleton.skinMatrices, Float64Array);
    this.positions = out.view;
    this.normals = outN.view;
    this.skin = skin.view;
    this.lattices = character.lattices;
    const lat = character.lattices.map((l) => {
      const v = l.volume;
      const precision: 'f32' | 'f64' = v.controlPoints instanceof Float32Array ? 'f32' : 'f64';
      const cp = precision === 'f32' ? sharedCopy(v.controlPoints as Float32Array, Float32Array) : sharedCopy(v.controlPoints as Float64Array, Float64Array);
      const matrices = new SharedArrayBuffer(36 * 8);
      return {
        desc: {
          degree: [v.degree[0], v.degree[1], v.degree[2]] as [number, number, number],
          origin: Array.from(v.origin), size: Array.from(v.size), axes: Array.from(v.axes), precision,
          controlPoints: cp.buffer, matrices,
          indices: sharedCopy(l.selection.indices, Uint32Array).buffer,
          blend: l.selection.blend ? sharedCopy(l.selection.blend, Float32Array).buffer : null,
          shiftWeight: sharedCopy(l.shiftWeight, Float32Array).buffer,
        },
        cp: cp.view, mats: { world: new Float64Array(matrices, 0, 16), inverse: new Float64Array(matrices, 128, 16), shift: new Float64Array(matrices, 256, 4) },
      };
    });
    this.cps = lat.map((l) => l.cp);
    this.mats = lat.map((l) => l.mats);
    const atRest = new SharedArrayBuffer(4 * Math.max(1, lat.length));
    this.atRest = new Int32Array(atRest);
    this.shared = {
      control: new SharedArrayBuffer(20), vertexCount: n, parts: this.parts,
      positionsIn: pos.buffer, normalsIn: nrm.buffer,
      joints: sharedCopy(character.skinJoints, Uint16Array).buffer, weights: sharedCopy(character.skinWeights, Float32Array).buffer,
      skinMatrices: skin.buffer, positionsOut: out.buffer, normalsOut: outN.buffer, latticeAtRest: atRest,
      lattices: lat.map((l) => l.desc),
    };
    this.control = new Int32Array(this.shared.control);
    Atomics.store(this.control, KERNEL, KERNELS.indexOf(character.options.kernel));
    this.own = new DeformPart(this.shared, 0);
    for (let k = 1; k < this.parts; k++) this.workers.push(startWorker!(this.shared, k));
  }

  /** True once every worker finished its setup (`update()` waits for it otherwise). */
  get ready(): boolean {
    return Atomics.load(this.control, READY) === this.parts - 1;
  }

  /** Skinning + lattices of the character's current pose into `positions` / `normals`, split over the parts. */
  update(): void {
    const c = this.character;
    if (c.lattices !== this.lattices) throw new ElasticFFDError('DeformPool.update', 'the character rebuilt its lattices (new degree or selection): make a new pool');
    this.skin.set(c.skeleton.skinMatrices);
    Atomics.store(this.control, KERNEL, KERNELS.indexOf(c.options.kernel));
    const lats = c.lattices;
    for (let l = 0; l < lats.length; l++) {
      const lat = lats[l];
      this.atRest[l] = lat.atRest ? 1 : 0;
      if (lat.atRest) continue;
      this.cps[l].set(lat.volume.controlPoints);
      const m = this.mats[l];
      const w = c.skeleton.world, o = 16 * lat.bone;
      for (let i = 0; i < 16; i++) m.world[i] = w[o + i];
      if (!mat4.invert(m.inverse, m.world)) throw new ElasticFFDError(`bone '${lat.boneName}'`, 'world matrix is singular');
      // the lattice shift, as BoneLattice.deform computes it: world3x3 * (childOffset dir)
      const d = lat.childOffset, dir = lat.dir, wm = m.world, sh = m.shift;
      sh[0] = d * (wm[0] * dir[0] + wm[4] * dir[1] + wm[8] * dir[2]);
      sh[1] = d * (wm[1] * dir[0] + wm[5] * dir[1] + wm[9] * dir[2]);
      sh[2] = d * (wm[2] * dir[0] + wm[6] * dir[1] + wm[10] * dir[2]);
      sh[3] = d;
    }
    const ctl = this.control, workers = this.parts - 1, spin = this.options.wait === 'spin';
    if (workers > 0) {
      if (spin) this.spinUntil(READY, workers);
      else for (let r = Atomics.load(ctl, READY); r < workers; r = Atomics.load(ctl, READY)) Atomics.wait(ctl, READY, r);
      Atomics.store(ctl, LEFT, workers);
      Atomics.add(ctl, GEN, 1);
      Atomics.notify(ctl, GEN);
    }
    this.own.run();
    if (workers > 0) {
      if (spin) this.spinUntil(LEFT, 0);
      else for (let left = Atomics.load(ctl, LEFT); left !== 0; left = Atomics.load(ctl, LEFT)) Atomics.wait(ctl, LEFT, left);
    }
  }

  /** 'spin': polls control[index] until it equals `value`; throws after SPIN_LIMIT_MS (checked every 4,096 polls). */
  private spinUntil(index: number, value: number): void {
    const ctl = this.control;
    if (Atomics.load(ctl, index) === value) return;
    const t0 = Date.now();
    for (let i = 1; Atomics.load(ctl, index) !== value; i++) {
      if ((i & 4095) === 0 && Date.now() - t0 > SPIN_LIMIT_MS) {
        throw new ElasticFFDError('DeformPool.update', `the worker threads did not ${index === READY ? 'start' : 'finish the frame'} within ${SPIN_LIMIT_MS} ms (a worker failed or was stopped)`);
      }
    }
  }

  /** Stops the workers. */
  close(): void {
    Atomics.store(this.control, STOP, 1);
    Atomics.add(this.control, GEN, 1);
    Atomics.notify(this.control, GEN);
    for (const w of this.workers) w.terminate();
    this.workers.length = 0;
  }
}
