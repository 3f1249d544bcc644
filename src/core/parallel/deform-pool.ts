/**
 * Skinning + FFD of one character split over threads (worker pool), engine
 * agnostic: this module uses only SharedArrayBuffer and Atomics (plain
 * JavaScript); the thread itself comes from an adapter that knows how to start
 * one (src/parallel/node.ts: worker_threads). See docs/design.md.
 *
 * Split. The vertices are cut into ranges, each thread (`threads` of them, the
 * calling one included) getting the same share of every lattice's vertices and
 * of the rest (poolRanges: its design note says why, measured). Each range is
 * a DeformPart, and each does, on its range, what the Character's deform step does
 * (src/core/deformer/deform.ts, the 'bone' path), with the same functions
 * and kernels (the character's `kernel` option, read each update): one
 * SkinningJob over a palette of the skin matrices and each lattice's relative
 * matrices (computed once per update on the calling thread by the lattices'
 * LatticeSpace), then for each lattice that must be recomputed its slice of
 * the selection (the selection is ascending: a binary search gives the slice;
 * its blend weights are the same slice): the hierarchy-offset shift, the FFD
 * in bone space into the kept bone-space results, the shift back; then W_l
 * times the kept result for the lattices whose bone moved. The output is a
 * pure function of the update's inputs, so it equals the single-thread
 * output bit for bit, whichever parts skipped what.
 *
 * Work only where something moved, as the deform step: the calling thread
 * decides per lattice (LatticeSpace.changed: its path bones' local pose; its
 * control points, exactly or within the deform tolerance as the deform step
 * does, with the same OffsetBound for a translation of its relative matrices,
 * offset-bound.ts, and the parts' margins of the FFD inputs; childOffset; its
 * bone's world matrix) and shares the
 * decision ([latticeFlags]: 1 recompute, 2 write); each part keeps its own
 * SkinDirtyTracker over its range (lattice vertices excluded) and skins only
 * the vertices of the bones whose skin matrix changed, plus the slices of the
 * lattices to recompute (all of its range when that list is long).
 *
 * Memory. The rest positions, normals and skin influences (joints remapped
 * into the palette) are copied once into SharedArrayBuffers; the outputs
 * (`positions`, `normals`) and the kept bone-space results are shared too.
 * Each `update()` copies what moved from the Character: the skin matrices
 * (16 per bone) and the relative matrices of the lattices to recompute into
 * the palette, and per lattice its control points, its bone's world matrix,
 * its shift vector (bone space) and childOffset, and whether it is at rest.
 * Each lattice's per-vertex shift weights W_d are shared once. On the 'wasm'
 * kernel a part whose slice of a (float32) lattice is runs of consecutive
 * vertices keeps that slice's kept results in its own thread's WebAssembly
 * memory instead (as DeformJob: the FFD writes them there, FFDJob.wasmOutput,
 * and kernels.c world_f32 writes W_l times them to the shared outputs: the
 * same bits as the JS toWorld); when that changes (a kernel switch,
 * WebAssembly compiled later) moveResults() copies them over, run by run.
 * Such a slice's FFD inputs live there too (as DeformJob's since session 6:
 * FFDJob.wasmInput, an input block of the same layout): a full skinning run on
 * 'wasm' skins the slice straight into it when its lattice is re-deformed this
 * frame (SkinningJob.skipTo; and leaves out the slices of the lattices kept
 * this frame, which are written from their kept results), a list run or the
 * JS fallback skins into the shared outputs and the slice is copied in; the
 * hierarchy-offset shift, the face margin and the shift back run there
 * (kernels.c shift_out, face_margin, shift_back: the JS loops' bits,
 * test/core/wasm/shift.test.ts). Other slices and the 'js' kernel keep the
 * shared arrays and the JS loops.
 *
 * The colliders' push of the reaching limbs' vertices (`colliders` option,
 * issue 10) is done by each thread on its ranges after all its parts ran
 * (DeformThread: one ThreadCollide a thread), with the
 * single thread's functions and decisions (pool-collide.ts: two barriers per
 * reaching limb), so it too is bit for bit the single thread's.
 *
 * Protocol (control Int32Array): [GEN] is bumped to start a frame, [LEFT]
 * counts the worker threads still running, [STOP] ends the workers, [READY]
 * counts the workers that finished their setup, [KERNEL] is the kernel choice
 * (0 'wasm', 1 'js'), [FORCE] 1 when every vertex is to be redone (the first
 * update, a kernel switch, a new tolerance, a Character.refresh() or reset(), a frame
 * after the colliders' push, invalidate()), [TOLERANT] 1 when the deform
 * tolerance is above 0 (each part then measures its FFD inputs' margin to the
 * box faces for the offset bound, offset-bound.ts, into its slot of
 * [margins]). The calling thread runs thread 0's parts itself and then waits
 * for [LEFT] to reach 0: `wait: 'block'` with
 * `Atomics.wait` (allowed on Node's main thread and in workers), `wait:
 * 'spin'` polling `Atomics.load` (a browser page's main thread, where
 * `Atomics.wait` throws; app/deform-pool.ts says why spinning, measured).
 * Nothing is allocated per frame.
 *
 * Small characters stay on the calling thread: below `minVertices` (or with
 * `workers: 0`) there is one thread with one range (one part) and no worker
 * is started.
 */
import { createVolume, FFDJob } from '../bezier/index.ts';
import type { Character } from '../character/index.ts';
import { FULL_FRACTION } from '../deformer/deform.ts';
import { LatticeSpace, selectionRuns, shiftBack, shiftOut, toWorld, WORLD_PARAMS, withinTolerance, worldParams } from '../deformer/lattice-space.ts';
import { OffsetBound, faceMargin, joinMargin, offsetBones } from '../deformer/offset-bound.ts';
import { ElasticFFDError } from '../errors.ts';
import { SkinDirtyTracker, SkinningJob } from '../skinning/index.ts';
import type { WasmOutput } from '../wasm/ffd.ts';
import { wasmKernels, type KernelChoice, type WasmKernels } from '../wasm/runtime.ts';
import { WasmWorldRunner } from '../wasm/world.ts';
import { lowerBound, PoolCollide, ThreadCollide, type PoolCollideShared } from './pool-collide.ts';

export interface DeformPoolOptions {
  /**
   * Worker threads besides the calling thread (which runs its own share of the ranges too); 0: the calling thread
   * alone. Left out: DEFORM_POOL_DEFAULTS.workers (2) here; the adapters (createNodeDeformPool, the app's) use
   * workersFor(cores) instead.
   */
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

/**
 * The adapters' default number of worker threads on a machine with `cores`
 * logical cores: cores - 1 (the calling thread runs its share too), at least
 * 1, at most DEFORM_POOL_DEFAULTS.workers. More threads than cores measured
 * slower: `million` reaching on 2 cores (AMD EPYC, shared), 8.9 ms an update
 * with 1 worker and 12.8 ms with 2 (`npm run -s bench -- --cpu --filter
 * workers=`, wall clock). (On one core the rule still gives 1 worker: two
 * threads on that core.)
 */
export function workersFor(cores: number): number {
  return Math.max(1, Math.min(DEFORM_POOL_DEFAULTS.workers, Math.floor(cores) - 1 || 1));
}

/** The one place pool options are completed and checked. */
export function resolveDeformPoolOptions(o: DeformPoolOptions): Required<DeformPoolOptions> {
  const r = { ...DEFORM_POOL_DEFAULTS, ...o };
  if (!Number.isInteger(r.workers) || r.workers < 0 || r.workers > 64) throw new ElasticFFDError('DeformPoolOptions.workers', `expected an integer 0..64, got ${r.workers}`);
  if (!(r.minVertices >= 0)) throw new ElasticFFDError('DeformPoolOptions.minVertices', `expected a number >= 0, got ${r.minVertices}`);
  if (r.wait !== 'block' && r.wait !== 'spin') throw new ElasticFFDError('DeformPoolOptions.wait', `expected 'block' or 'spin', got ${JSON.stringify(r.wait)}`);
  return r;
}

/** [start, end) of piece k of `count` items cut into `pieces` nearly equal contiguous ranges (poolRanges: a segment over the threads). */
export function splitRange(out: Int32Array | number[], count: number, pieces: number, k: number): Int32Array | number[] {
  out[0] = Math.floor((count * k) / pieces);
  out[1] = Math.floor((count * (k + 1)) / pieces);
  return out;
}

/**
 * @deprecated The old name of splitRange (its pieces are neither threads nor
 * DeformParts: a thread's piece of each segment, merged with an adjacent one).
 */
export const partRange = splitRange;

/**
 * poolRanges' segment length: runs of one class shorter than count /
 * POOL_SEGMENTS vertices are gathered with their neighbours. So about
 * POOL_SEGMENTS segments of at least that length, and the short ones left
 * before a long run and at the end: up to about 2 POOL_SEGMENTS + 1 (1,600
 * vertices as 100 of a lattice, 50 of the rest, repeated: 21). Each segment is
 * split over the threads, and a thread runs one DeformPart per piece: its fixed
 * cost, the trackers' bone pass and the per-lattice setup, is paid per piece.
 */
export const POOL_SEGMENTS = 16;

/**
 * The pool's split of `count` vertices over `threads`: per thread, its vertex
 * ranges as pairs [start, end) (non-empty, ascending, disjoint, together
 * covering every vertex once; a thread may get none). Design note: why not one contiguous range per thread. A
 * lattice's vertices cost several times a plain vertex while it deforms (the
 * FFD with normals, then the world write) and less than one while it is kept
 * (the world write only; skinning skips them), and which lattices deform
 * changes from frame to frame. Real meshes keep a limb's vertices together
 * (the 1M-vertex bench character has its three lattices' 300k vertices
 * first), so with equal contiguous ranges one thread got every lattice:
 * measured on `million` reaching (a probe script, not kept), the calling
 * thread's part took 12.9 ms of a 12.9 ms update with 1 worker (the worker's
 * part finished well before); with these ranges, scripts/pool-balance.ts 2
 * (the threads' parts run one after another, CPU time): 9.59 / 9.58 ms a
 * thread, critical path 9.9 ms against 20.5 ms on one thread (commit
 * 4ca6c91). So the vertices are first cut into segments
 * where the class of a vertex (which lattice it is in, or none) changes, runs
 * shorter than count / POOL_SEGMENTS merged with their neighbours, and each
 * segment is split into `threads` nearly equal pieces, piece t for thread t:
 * every thread gets the same share of every lattice and of the rest,
 * whichever deform. `selections`: the lattices' ascending vertex indices
 * (disjoint: the pool refuses shared vertices).
 */
export function poolRanges(count: number, selections: readonly ArrayLike<number>[], threads: number): number[][] {
  const out: number[][] = Array.from({ length: threads }, () => []);
  if (threads <= 1 || count === 0) { if (threads >= 1 && count > 0) out[0].push(0, count); return out; } // no empty range
  const cls = new Int32Array(count).fill(-1);
  selections.forEach((sel, l) => { for (let q = 0; q < sel.length; q++) cls[sel[q]] = l; });
  const min = Math.max(1, Math.floor(count / POOL_SEGMENTS));
  const cuts: number[] = [0];
  let start = 0; // the open segment's start
  for (let v = 0; v < count;) {
    let e = v + 1;
    while (e < count && cls[e] === cls[v]) e++;
    // a long run of one class is a segment of its own (closing the open one); short runs gather
    if (e - v >= min) { if (v > start) cuts.push(v); cuts.push(e); start = e; }
    else if (e - start >= min) { cuts.push(e); start = e; }
    v = e;
  }
  if (cuts[cuts.length - 1] !== count) cuts.push(count);
  const r = [0, 0];
  for (let i = 0; i + 1 < cuts.length; i++) {
    const a = cuts[i], n = cuts[i + 1] - a;
    for (let t = 0; t < threads; t++) {
      splitRange(r, n, threads, t);
      if (r[1] <= r[0]) continue;
      const o = out[t];
      if (o.length > 0 && o[o.length - 1] === a + r[0]) o[o.length - 1] = a + r[1]; // adjacent: one range
      else o.push(a + r[0], a + r[1]);
    }
  }
  return out;
}

const GEN = 0, LEFT = 1, STOP = 2, READY = 3, KERNEL = 4, FORCE = 5, TOLERANT = 6;
const KERNELS: readonly KernelChoice[] = ['wasm', 'js'];

/** Plain data (structured-clonable: SharedArrayBuffers and numbers) a thread needs; the same for every thread. */
export interface DeformShared {
  control: SharedArrayBuffer;
  vertexCount: number;
  boneCount: number;
  /** Threads, the calling one included. */
  threads: number;
  /** @deprecated The old name of `threads` (the same number; a "part" is one range's DeformPart). */
  parts: number;
  /** Per thread, its vertex ranges as pairs [start, end) (poolRanges); each is one DeformPart, numbered in this order over the threads (its margin slot). */
  ranges: number[][];
  positionsIn: SharedArrayBuffer;
  normalsIn: SharedArrayBuffer;
  /** 8 per vertex, a lattice vertex's pointing into its lattice's palette block (l + 1) * boneCount + b. */
  joints: SharedArrayBuffer;
  weights: SharedArrayBuffer;
  /** Float64, 16 per bone per block: block 0 the skin matrices, block l + 1 lattice l's relative matrices. */
  palette: SharedArrayBuffer;
  positionsOut: SharedArrayBuffer;
  normalsOut: SharedArrayBuffer;
  /** Float32, 3 per vertex: the lattice vertices' kept results, bone space. */
  boneP: SharedArrayBuffer;
  boneN: SharedArrayBuffer;
  /** Int32 per lattice: 1 while it is at rest (no FFD). */
  latticeAtRest: SharedArrayBuffer;
  /** Int32 per lattice: bit 0 recompute its result, bit 1 write its vertices (W_l times the result), bit 2 (at rest) skin all its vertices. */
  latticeFlags: SharedArrayBuffer;
  lattices: {
    degree: [number, number, number];
    origin: number[];
    size: number[];
    axes: number[];
    precision: 'f32' | 'f64';
    controlPoints: SharedArrayBuffer;
    /**
     * Float64: bone world matrix (16), then the lattice shift: (sx, sy, sz)
     * = childOffset dir, bone space, and childOffset (BoneLattice.deform).
     */
    matrices: SharedArrayBuffer;
    indices: SharedArrayBuffer;
    blend: SharedArrayBuffer | null;
    /** Float32 per selected vertex: W_d, its skin weight on the bone's descendants (BoneLattice.shiftWeight). */
    shiftWeight: SharedArrayBuffer;
    /** Uint32, ascending: 3 v of the vertices whose FFD input a translation of the relative matrices moves (OffsetBound.sensitive). */
    sensitive: SharedArrayBuffer;
  }[];
  /** Float64, 2 per range per lattice (lattice-major, ranges numbered as in `ranges`): faceMargin of the range's FFD inputs at the lattice's last FFD (min distance, max radius). */
  margins: SharedArrayBuffer;
  /** The colliders' vertex push (pool-collide.ts); null when the character has no colliders. */
  collide?: PoolCollideShared | null;
}

/** Per lattice, a part's lattice shift: its slice's vertices with W_d > 0 (BoneLattice.deform). */
interface PartShift {
  /** The shift (sx, sy, sz, childOffset), bone space: a view of the shared matrices. */
  shift: Float64Array;
  /** Per shifted vertex: its position index (3 v) and W_d. */
  at: Uint32Array;
  weight: Float32Array;
  /** Per shifted vertex: skinned position, then as shifted (float32) (scratch). */
  keep: Float64Array;
}

/** The jobs of one vertex range over the shared arrays (a thread runs one per range: DeformThread). */
export class DeformPart {
  private readonly skin = new SkinningJob();
  private readonly tracker: SkinDirtyTracker;
  /** Rows of this range's lattice vertices only; `owner`: each range vertex's lattice, -1 none. */
  private readonly latticeTracker: SkinDirtyTracker;
  private readonly owner: Int32Array;
  private readonly skinMatrices: Float64Array;
  private readonly ffd: FFDJob[] = [];
  private readonly shifts: PartShift[] = [];
  /** Per lattice: the whole selection, this part's slice [lo, hi) of it, and the slice as range-local indices. */
  private readonly all: Uint32Array[] = [];
  private readonly slice: Int32Array;
  private readonly local: Uint32Array[] = [];
  private readonly world: Float64Array[] = [];
  private readonly atRest: Int32Array;
  private readonly flags: Int32Array;
  private readonly control: Int32Array;
  private readonly positions: Float32Array;
  private readonly normals: Float32Array;
  private readonly boneP: Float32Array;
  private readonly boneN: Float32Array;
  private readonly size: number;
  private kernel: KernelChoice;
  /** Per lattice: its sensitive vertices in this part's range and this part's margin slot (offset-bound.ts). */
  private readonly sensitive: Uint32Array[] = [];
  private readonly margin: Float64Array[] = [];
  // The kept results of a slice that is runs of consecutive vertices stay in this thread's WebAssembly memory on the
  // 'wasm' kernel (as DeformJob's: the FFD writes them there, world_f32 reads them; the same bits as toWorld)
  /** Per lattice: this slice's runs (pairs [v0, v1)); 1 when it is resident on the 'wasm' kernel. */
  private readonly runs: Uint32Array[] = [];
  private readonly residentOk: Uint8Array;
  /** Per lattice: its block (vertex v of the slice's range at 12 (v - base) bytes, positions then normals), offsets until allocated. */
  private readonly wout: WasmOutput[] = [];
  private readonly shiftAtRes: Uint32Array[] = [];
  /**
   * Per resident lattice: its slice's FFD inputs' block (the same layout as wout; FFDJob.wasmInput), where a full
   * skinning run on 'wasm' skins the slice (SkinningJob.skipTo) or it is copied from the shared positions/normals
   * (inSrcP/inSrcN: views over the slice's range), shifted (kernels.c shift_out) and measured (face_margin); and the
   * addresses there of shiftAtRes (u32), the shift weights (f32), the kept values (6 f32 a shifted vertex) and the
   * sensitive set relative to the block (u32): DeformJob's layout. Offsets until allocated.
   */
  private readonly win: WasmOutput[] = [];
  private readonly shAt: Int32Array;
  private readonly shW: Int32Array;
  private readonly shKeep: Int32Array;
  private readonly sensAt: Int32Array;
  private readonly inSrcP: Float32Array[] = [];
  private readonly inSrcN: Float32Array[] = [];
  /** A full run's skipped ranges (range-local, ascending; SkinningJob.skip) and where each is skinned instead (skipTo; 0: not skinned). */
  private readonly skipBuf: Uint32Array;
  private readonly skipTo: Int32Array;
  private readonly start: number;
  /** Counts (tests): deform() calls that ran on the input block in linear memory, and those of them whose inputs the skinning wrote there (skipTo). */
  inMemoryDeforms = 0;
  redirectedDeforms = 0;
  private readonly worldRun: WasmWorldRunner[] = [];
  private readonly wp = new Float64Array(WORLD_PARAMS);
  private resBytes = 0;
  private resPtr = 0;
  /** Where the residentOk slices' kept results are now: true in linear memory, false in boneP/boneN. */
  private residentNow = false;

  /** The vertices [s, e); `slot`: the range's number over all threads' ranges (its margin slot). */
  constructor(shared: DeformShared, slot: number, s: number, e: number) {
    const n = shared.vertexCount, B = shared.boneCount;
    this.size = e - s;
    this.start = s;
    const sk = this.skin;
    sk.skinMatrices = new Float64Array(shared.palette);
    this.skinMatrices = new Float64Array(shared.palette, 0, 16 * B);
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
    this.flags = new Int32Array(shared.latticeFlags);
    const positions = new Float32Array(shared.positionsOut), normals = new Float32Array(shared.normalsOut);
    this.positions = positions; this.normals = normals;
    this.boneP = new Float32Array(shared.boneP); this.boneN = new Float32Array(shared.boneN);
    this.slice = new Int32Array(2 * shared.lattices.length);
    const exclude = new Uint8Array(e - s);
    this.owner = new Int32Array(e - s).fill(-1);
    shared.lattices.forEach((l, i) => {
      const all = new Uint32Array(l.indices);
      const lo = lowerBound(all, s), hi = lowerBound(all, e);
      this.all.push(all);
      this.slice[2 * i] = lo; this.slice[2 * i + 1] = hi;
      const local = new Uint32Array(hi - lo);
      for (let q = lo; q < hi; q++) { local[q - lo] = all[q] - s; exclude[all[q] - s] = 1; this.owner[all[q] - s] = i; }
      this.local.push(local);
      const volume = createVolume({ degree: l.degree, origin: l.origin, size: l.size, axes: l.axes, precision: l.precision }, `DeformPart: lattice ${i}`);
      const cp = l.precision === 'f32' ? new Float32Array(l.controlPoints) : new Float64Array(l.controlPoints);
      const job = new FFDJob({ precision: l.precision, kernel: this.kernel });
      job.volume = { ...volume, controlPoints: cp };
      const m = new Float64Array(l.matrices);
      this.world.push(m.subarray(0, 16));
      const wd = new Float32Array(l.shiftWeight), at: number[] = [], weight: number[] = [];
      for (let q = lo; q < hi; q++) if (wd[q] > 0) { at.push(3 * all[q]); weight.push(wd[q]); }
      this.shifts.push({ shift: m.subarray(16, 20), at: Uint32Array.from(at), weight: Float32Array.from(weight), keep: new Float64Array(6 * at.length) });
      const sens = new Uint32Array(l.sensitive);
      this.sensitive.push(sens.subarray(lowerBound(sens, 3 * s), lowerBound(sens, 3 * e)));
      this.margin.push(new Float64Array(shared.margins, 16 * (i * slots(shared) + slot), 2));
      job.indices = all.subarray(lo, hi);
      job.blend = l.blend ? new Float32Array(l.blend).subarray(lo, hi) : null;
      job.positionsIn = positions; job.positionsOut = this.boneP;
      job.normalsIn = normals; job.normalsOut = this.boneN;
      job.count = n;
      this.ffd.push(job);
    });
    const bones = sk.joints.map((j) => j % B); // the palette joints back to bone indices (once)
    this.tracker = new SkinDirtyTracker(bones, sk.weights, e - s, B, exclude);
    for (let v = 0; v < e - s; v++) exclude[v] = exclude[v] === 0 ? 1 : 0;
    this.latticeTracker = new SkinDirtyTracker(bones, sk.weights, e - s, B, exclude);
    this.residentOk = new Uint8Array(shared.lattices.length);
    let bytes = 0;
    for (let l = 0; l < shared.lattices.length; l++) {
      const lo = this.slice[2 * l], hi = this.slice[2 * l + 1], all = this.all[l];
      const runs = hi > lo ? selectionRuns(all.subarray(lo, hi)) : new Uint32Array(0);
      this.runs.push(runs);
      // runs of 16 vertices or more on average (DeformJob's rule for toWorldRange), float32 lattices (the WebAssembly FFD's)
      const ok = hi > lo && runs.length <= Math.floor((hi - lo) / 8) && shared.lattices[l].precision === 'f32';
      this.residentOk[l] = ok ? 1 : 0;
      const base = hi > lo ? all[lo] : 0, o: WasmOutput = { positions: bytes, normals: bytes, base };
      if (ok) { const a = (12 * (all[hi - 1] - base + 1) + 15) & ~15; o.normals = bytes + a; bytes += 2 * a; }
      this.wout.push(o);
      this.shiftAtRes.push(Uint32Array.from(this.shifts[l].at, (x) => x - 3 * base));
      this.worldRun.push(new WasmWorldRunner());
    }
    // the resident slices' input blocks and shift data, after the kept results (DeformJob's layout)
    const L = shared.lattices.length;
    this.shAt = new Int32Array(L); this.shW = new Int32Array(L); this.shKeep = new Int32Array(L); this.sensAt = new Int32Array(L);
    let runTotal = 0;
    for (let l = 0; l < L; l++) {
      runTotal += this.runs[l].length;
      const o: WasmOutput = { positions: 0, normals: 0, base: this.wout[l].base };
      this.win.push(o);
      if (this.residentOk[l] === 0) { this.inSrcP.push(positions.subarray(0, 0)); this.inSrcN.push(normals.subarray(0, 0)); continue; }
      const lo = this.slice[2 * l], hi = this.slice[2 * l + 1], first = this.all[l][lo], last = this.all[l][hi - 1];
      this.inSrcP.push(positions.subarray(3 * first, 3 * (last + 1))); this.inSrcN.push(normals.subarray(3 * first, 3 * (last + 1)));
      const a = (12 * (last - first + 1) + 15) & ~15, ns = this.shifts[l].at.length, sens = this.sensitive[l];
      for (let q = 0; q < sens.length; q++) {
        if (sens[q] < 3 * first || sens[q] > 3 * last) throw new ElasticFFDError('DeformPart', `lattice ${l}: a sensitive vertex (${sens[q] / 3}) outside its slice's range [${first}, ${last}]`);
      }
      o.positions = bytes; o.normals = bytes + a; bytes += 2 * a;
      this.shAt[l] = bytes; bytes += (4 * ns + 15) & ~15;
      this.shW[l] = bytes; bytes += (4 * ns + 15) & ~15;
      this.shKeep[l] = bytes; bytes += (24 * ns + 15) & ~15;
      this.sensAt[l] = bytes; bytes += (4 * sens.length + 15) & ~15;
    }
    this.resBytes = bytes;
    this.skipBuf = new Uint32Array(runTotal);
    this.skipTo = new Int32Array(runTotal);
    sk.skip = this.skipBuf;
    sk.skipTo = this.skipTo;
  }

  /**
   * The kept results go to (resident) or come back from linear memory, run by run (a kernel switch, or
   * WebAssembly compiled later): the same numbers, so nothing needs recomputing. Not per frame.
   */
  private moveResults(wk: WasmKernels, toMemory: boolean): void {
    if (this.resPtr === 0) {
      const ptr = wk.alloc(this.resBytes);
      wk.freeWith(this, { ptr });
      this.resPtr = ptr;
      for (let l = 0; l < this.wout.length; l++) {
        if (this.residentOk[l] === 0) continue;
        this.wout[l].positions += ptr; this.wout[l].normals += ptr;
        this.win[l].positions += ptr; this.win[l].normals += ptr;
        this.shAt[l] += ptr; this.shW[l] += ptr; this.shKeep[l] += ptr; this.sensAt[l] += ptr;
        // the constant lists (the kept values are written by each shift_out)
        const base3 = 3 * this.wout[l].base, sens = this.sensitive[l], U = wk.u32;
        U.set(this.shiftAtRes[l], this.shAt[l] >> 2);
        wk.f32.set(this.shifts[l].weight, this.shW[l] >> 2);
        for (let q = 0; q < sens.length; q++) U[(this.sensAt[l] >> 2) + q] = sens[q] - base3;
      }
    }
    for (let l = 0; l < this.wout.length; l++) {
      if (this.residentOk[l] === 0) continue;
      const wo = this.wout[l], runs = this.runs[l], F = wk.f32;
      for (let r = 0; r < runs.length; r += 2) {
        const a = 3 * runs[r], b = 3 * runs[r + 1], o = 3 * (runs[r] - wo.base);
        for (const [mem, arr] of [[wo.positions, this.boneP], [wo.normals, this.boneN]] as const) {
          if (toMemory) F.set(arr.subarray(a, b), (mem >> 2) + o);
          else arr.set(F.subarray((mem >> 2) + o, (mem >> 2) + o + b - a), a);
        }
      }
    }
  }

  run(): void {
    const kernel = KERNELS[Atomics.load(this.control, KERNEL)];
    let force = Atomics.load(this.control, FORCE) !== 0;
    if (kernel !== this.kernel) {
      // the character's kernel option changed: validate() packs the weights for 'wasm' (once, not per frame)
      this.kernel = kernel;
      this.skin.kernel = kernel;
      this.skin.validate();
      for (const job of this.ffd) job.kernel = kernel;
      force = true;
    }
    const tr = this.tracker, lt = this.latticeTracker, flags = this.flags, L = this.ffd.length, atRest = this.atRest;
    tr.markChangedMatrices(this.skinMatrices);
    lt.markChangedMatrices(this.skinMatrices);
    let extra = 0;
    for (let l = 0; l < L; l++) if ((flags[l] & 5) !== 0) extra += this.local[l].length;
    const full = force || tr.pending() + lt.pending() + extra > FULL_FRACTION[this.kernel] * this.size;
    let n = this.size;
    if (full) { tr.clear(); lt.clear(); } else {
      n = tr.collect();
      for (let l = 0; l < L; l++) if ((flags[l] & 5) !== 0) n = tr.addVertices(this.local[l]);
      // the vertices of lattices at rest whose bones moved (plain skinning)
      const m = lt.collect(), lv = lt.vertices, owner = this.owner;
      let k = 0;
      for (let q = 0; q < m; q++) { const v = lv[q]; if (atRest[owner[v]] !== 0) lv[k++] = v; }
      if (k > 0) n = tr.addVertices(lv, k);
    }
    // kept results (and the FFD inputs) in linear memory on the 'wasm' kernel (where it runs); the kept results
    // moved there or back when that changes
    const wasmOn = this.kernel === 'wasm' && wasmKernels() !== null;
    const wk = wasmOn && this.resBytes > 0 ? wasmKernels() : null;
    if ((wk !== null) !== this.residentNow) {
      const k = wk ?? wasmKernels();
      if (k !== null) this.moveResults(k, wk !== null);
      this.residentNow = wk !== null;
    }
    const skin = this.skin;
    skin.indices = full ? null : tr.vertices;
    skin.indexCount = full ? -1 : n;
    // a full run on 'wasm' leaves out the slices of the lattices kept this frame (written from their kept results
    // below, over whatever is there) and skins the resident slices re-deformed this frame straight into their FFD
    // input blocks (SkinningJob.skipTo), as the deform step does
    skin.skipCount = full && wasmOn ? this.skipRuns(wk !== null) : 0;
    if (n > 0) skin.run();
    // where the WebAssembly skinning did not run (its JS fallback skins every vertex into P), deform() copies the inputs
    const redirected = skin.skipCount > 0 && n > 0 && skin.lastPath === 'wasm';
    const P = this.positions, N = this.normals, bp = this.boneP, bn = this.boneN;
    for (let l = 0; l < L; l++) {
      const lo = this.slice[2 * l], hi = this.slice[2 * l + 1];
      if ((flags[l] & 1) === 0 || lo === hi) continue;
      this.deform(l, wk, redirected);
    }
    for (let l = 0; l < L; l++) {
      const lo = this.slice[2 * l], hi = this.slice[2 * l + 1];
      if (((flags[l] & 2) === 0 && !full) || lo === hi || atRest[l] !== 0) continue;
      if (wk !== null && this.residentOk[l] !== 0) {
        const wo = this.wout[l], runs = this.runs[l], wp = this.wp;
        this.worldRun[l].run(wk, wp, worldParams(this.world[l], wp), runs, runs.length, wo.positions, wo.normals, wo.base, P, N);
      } else toWorld(this.world[l], this.all[l], lo, hi, bp, bn, P, N);
    }
  }

  /**
   * The runs of this part's slices of the lattices not at rest whose FFD does not run this frame (flags bit 0 clear),
   * range-local and ascending, into skipBuf (skipTo 0: not skinned); with `redirect`, also the runs of the resident
   * slices whose FFD runs, with their input block's addresses in skipTo (skinned there). Returns how many. The
   * bone path's lattices share no vertex, so the runs are disjoint. Allocation-free.
   */
  private skipRuns(redirect: boolean): number {
    const out = this.skipBuf, to = this.skipTo, flags = this.flags, s = this.start;
    let n = 0;
    for (let l = 0; l < this.ffd.length; l++) {
      if (this.slice[2 * l] === this.slice[2 * l + 1] || this.atRest[l] !== 0) continue;
      const into = redirect && (flags[l] & 1) !== 0 && this.residentOk[l] !== 0;
      if ((flags[l] & 1) !== 0 && !into) continue;
      const runs = this.runs[l], wi = this.win[l];
      for (let r = 0; r < runs.length; r += 2) {
        // insertion by start (a few runs a slice)
        const a = runs[r] - s;
        let q = n;
        while (q > 0 && out[2 * q - 2] > a) {
          out[2 * q] = out[2 * q - 2]; out[2 * q + 1] = out[2 * q - 1]; to[2 * q] = to[2 * q - 2]; to[2 * q + 1] = to[2 * q - 1]; q--;
        }
        out[2 * q] = a; out[2 * q + 1] = runs[r + 1] - s;
        to[2 * q] = into ? wi.positions + 12 * (runs[r] - wi.base) : 0; to[2 * q + 1] = into ? wi.normals + 12 * (runs[r] - wi.base) : 0;
        n++;
      }
    }
    return n;
  }

  /**
   * Lattice l on this part's slice, with the deform step's arithmetic (deform.ts: shift out, the margin, FFD into the
   * kept results, shift back). A resident slice on 'wasm' (wk) does it on its input block in linear memory (filled by
   * the skinning when `redirected`, else copied from the shared outputs) with kernels.c shift_out, face_margin and
   * shift_back: the same bits as the JS loops (test/core/wasm/shift.test.ts).
   */
  private deform(l: number, wk: WasmKernels | null, redirected: boolean): void {
    const job = this.ffd[l], sh = this.shifts[l], at = sh.at;
    const d = sh.shift[3], shifted = d !== 0 && at.length > 0;
    const tolerant = Atomics.load(this.control, TOLERANT) !== 0;
    const inMem = wk !== null && this.residentOk[l] !== 0, wo = this.wout[l];
    if (inMem) {
      const k = wk as WasmKernels, wi = this.win[l];
      if (!redirected) { k.f32.set(this.inSrcP[l], wi.positions >> 2); k.f32.set(this.inSrcN[l], wi.normals >> 2); }
      else this.redirectedDeforms++;
      this.inMemoryDeforms++;
      const pS = k.scratch(24 * 8), F64 = k.f64, s8 = pS >> 3, ex = k.exports, v = sh.shift;
      if (shifted) { F64[s8] = v[0]; F64[s8 + 1] = v[1]; F64[s8 + 2] = v[2]; ex.shift_out(wi.positions, this.shAt[l], this.shW[l], this.shKeep[l], at.length, pS); }
      // tolerance > 0: the margin of this FFD's inputs against the box faces (the deform step's, on this slice)
      if (tolerant) {
        const vol = job.volume!, o = vol.origin, ax = vol.axes, sz = vol.size, mg = this.margin[l];
        for (let i = 0; i < 3; i++) { F64[s8 + 3 + i] = o[i]; F64[s8 + 15 + i] = sz[i]; }
        for (let i = 0; i < 9; i++) F64[s8 + 6 + i] = ax[i];
        ex.face_margin(pS + 18 * 8, wi.positions, this.sensAt[l], this.sensitive[l].length, pS + 3 * 8);
        mg[0] = F64[s8 + 18]; mg[1] = F64[s8 + 19]; // (the same view: face_margin allocates nothing)
      }
      job.wasmInput = wi;
    } else {
      if (shifted) shiftOut(this.positions, at, sh.weight, sh.keep, sh.shift);
      if (tolerant) faceMargin(this.margin[l], this.positions, this.sensitive[l], job.volume!);
      job.wasmInput = null;
    }
    job.wasmOutput = inMem ? wo : null;
    job.run();
    if (shifted) {
      if (inMem) (wk as WasmKernels).exports.shift_back(wo.positions, this.shAt[l], this.shKeep[l], at.length);
      else shiftBack(this.boneP, at, sh.keep);
    }
  }
}

/** The number of ranges over all threads (the margin slots). */
function slots(shared: DeformShared): number {
  let k = 0;
  for (const r of shared.ranges) k += r.length >> 1;
  return k;
}

/** One thread's share of a frame: a DeformPart per range of its own (DeformShared.ranges), then the colliders' push on its vertices. */
export class DeformThread {
  /** Its parts, one per range (read by tests: their counts). */
  readonly parts: DeformPart[] = [];
  /** The colliders' push on this thread's vertices (null: no colliders). */
  readonly collide: ThreadCollide | null;
  private readonly positions: Float32Array;

  /** `wait`: how this thread waits in the colliders' barriers (a worker 'block'; the calling thread the pool's option). */
  constructor(shared: DeformShared, thread: number, wait: 'block' | 'spin' = 'block') {
    let slot = 0;
    for (let t = 0; t < thread; t++) slot += shared.ranges[t].length >> 1;
    const r = shared.ranges[thread];
    for (let i = 0; i < r.length; i += 2) this.parts.push(new DeformPart(shared, slot++, r[i], r[i + 1]));
    this.collide = shared.collide ? new ThreadCollide(shared.collide, thread, r, wait, SPIN_LIMIT_MS) : null;
    this.positions = new Float32Array(shared.positionsOut);
  }

  run(): void {
    const parts = this.parts;
    for (let i = 0; i < parts.length; i++) parts[i].run();
    if (this.collide !== null) this.collide.run(this.positions); // the reaching limbs' vertices out of the colliders (issue 10)
  }
}

/** A worker thread as the pool sees it (the adapter makes one). */
export interface PoolWorker {
  terminate(): unknown;
}

/** Starts a worker that calls `runDeformWorker(shared, thread)` (the adapter's worker script); `thread`: 1 .. threads - 1 (0 is the calling one). */
export type StartWorker = (shared: DeformShared, thread: number) => PoolWorker;

/** Optional calls of the worker loop (an adapter's or a measurement's); neither is needed to run the pool. */
export interface DeformWorkerHooks {
  /** After the thread's parts are set up and counted in [READY] (a browser adapter posts a message: its page cannot block on [READY]). */
  ready?: () => void;
  /** After each frame's parts (and colliders' push) ran, before the thread is counted done (the worker-path allocation test reads its heap here). */
  frame?: () => void;
}

/** The worker side: sets up thread `thread`'s parts (DeformThread), says it is ready, then runs them once per generation until told to stop. Blocks its thread. */
export function runDeformWorker(shared: DeformShared, thread: number, hooks: DeformWorkerHooks = {}): void {
  const control = new Int32Array(shared.control);
  const job = new DeformThread(shared, thread);
  // The generation is read before this thread counts as ready: the calling thread starts the
  // first frame (bumps [GEN]) only once every worker is ready, so a worker reading it later could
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
 * After `character.refresh()` or `reset()` the next `update()` redoes every
 * vertex, as their forced deform step does (Character.forcedDeforms), so an
 * update right after one holds what it computed, bit for bit.
 * A lattice rebuild (a new degree or selection) needs a new pool.
 */
export class DeformPool {
  readonly positions: Float32Array;
  readonly normals: Float32Array;
  /** Threads the vertices are split over, the calling one included (each runs a DeformPart per range of its own); 1: the calling thread alone. */
  readonly threads: number;
  /** @deprecated The old name of `threads` (a "part" is one range's DeformPart: DeformThread.parts). */
  get parts(): number { return this.threads; }
  readonly options: Readonly<Required<DeformPoolOptions>>;
  private readonly character: Character;
  private readonly shared: DeformShared;
  private readonly control: Int32Array;
  private readonly own: DeformThread;
  private readonly workers: PoolWorker[] = [];
  private readonly palette: Float64Array;
  private readonly cps: (Float32Array | Float64Array)[];
  /** Per lattice: its bone's world matrix and the shift (sx, sy, sz, childOffset), bone space (views of the shared matrices). */
  private readonly mats: { world: Float64Array; shift: Float64Array }[];
  private readonly spaces: LatticeSpace[];
  /** The deform step's offset-bound state, per lattice (deform.ts: the same decisions on the same numbers). */
  private readonly bounds: OffsetBound[];
  private readonly fresh: Float64Array[];
  private readonly freshOk: Uint8Array;
  private readonly drift: Uint8Array;
  private readonly ds = new Float64Array(3);
  /** The ranges' margins (DeformShared.margins) and how many ranges there are over the threads. */
  private readonly margins: Float64Array;
  private readonly rangeCount: number;
  private lastTolerance = 0;
  private readonly atRest: Int32Array;
  private readonly flags: Int32Array;
  private readonly lattices: readonly unknown[];
  private force = true;
  /** The character's forcedDeforms at the last update (a refresh() or reset() forces every vertex, as its deform step). */
  private forcedDeforms = 0;
  private kernel: KernelChoice;
  /** The deform tolerance for withinTolerance (a typed array: a float argument is boxed where not inlined). */
  private readonly tol = new Float64Array(1);
  /** The colliders' vertex push (null: the character has no colliders). */
  private readonly collide: PoolCollide | null;

  constructor(character: Character, startWorker: StartWorker | null, options: DeformPoolOptions = {}) {
    this.options = Object.freeze(resolveDeformPoolOptions(options));
    this.character = character;
    if (character.deformJob.path !== 'bone') throw new ElasticFFDError('DeformPool', "the character's lattices share vertices (its deform step's 'world' path): the pool splits only the bone-space path");
    const n = character.vertexCount, sk = character.skeleton, B = sk.count, L = character.lattices.length;
    const workers = startWorker && n >= this.options.minVertices ? this.options.workers : 0;
    this.threads = 1 + workers;
    const mesh = character.model.mesh;
    const pos = sharedCopy(mesh.positions, Float32Array), nrm = sharedCopy(mesh.normals, Float32Array);
    const out = sharedCopy(character.positions, Float32Array), outN = sharedCopy(character.normals, Float32Array);
    const palette = new SharedArrayBuffer(8 * 16 * B * (L + 1));
    this.palette = new Float64Array(palette);
    this.positions = out.view;
    this.normals = outN.view;
    this.lattices = character.lattices;
    // the deform step's joints: a lattice vertex's point into its lattice's palette block
    const joints = Uint16Array.from(character.skinJoints.subarray(0, 8 * n));
    character.lattices.forEach((l, i) => { for (const v of l.selection.indices) for (let k = 0; k < 8; k++) joints[8 * v + k] += (i + 1) * B; });
    this.spaces = character.lattices.map((l) => new LatticeSpace(sk, l.bone, l.selection.indices, character.skinJoints, character.skinWeights));
    const movable = offsetBones(sk.parents, character.lattices.map((l) => l.bone));
    this.bounds = character.lattices.map((l, i) => new OffsetBound(sk, l.bone, this.spaces[i].bones, l.selection.indices, character.skinJoints, character.skinWeights, l.shiftWeight, movable, l.volume, l.restControlPoints, mesh.positions));
    this.fresh = character.lattices.map(() => new Float64Array(16 * B));
    this.freshOk = new Uint8Array(L);
    this.drift = new Uint8Array(L);
    const ranges = poolRanges(n, character.lattices.map((l) => l.selection.indices), this.threads);
    const nRanges = ranges.reduce((a, r) => a + (r.length >> 1), 0);
    const margins = new SharedArrayBuffer(16 * Math.max(1, L * nRanges));
    this.margins = new Float64Array(margins);
    this.rangeCount = nRanges;
    for (let i = 0; i < this.margins.length; i += 2) { this.margins[i] = Infinity; this.margins[i + 1] = 0; } // a range without the lattice's vertices
    const lat = character.lattices.map((l, i) => {
      const v = l.volume;
      const precision: 'f32' | 'f64' = v.controlPoints instanceof Float32Array ? 'f32' : 'f64';
      const cp = precision === 'f32' ? sharedCopy(v.controlPoints as Float32Array, Float32Array) : sharedCopy(v.controlPoints as Float64Array, Float64Array);
      const matrices = new SharedArrayBuffer(20 * 8);
      return {
        desc: {
          degree: [v.degree[0], v.degree[1], v.degree[2]] as [number, number, number],
          origin: Array.from(v.origin), size: Array.from(v.size), axes: Array.from(v.axes), precision,
          controlPoints: cp.buffer, matrices,
          indices: sharedCopy(l.selection.indices, Uint32Array).buffer,
          blend: l.selection.blend ? sharedCopy(l.selection.blend, Float32Array).buffer : null,
          shiftWeight: sharedCopy(l.shiftWeight, Float32Array).buffer,
          sensitive: sharedCopy(this.bounds[i].sensitive, Uint32Array).buffer,
        },
        cp: cp.view, mats: { world: new Float64Array(matrices, 0, 16), shift: new Float64Array(matrices, 128, 4) },
      };
    });
    this.cps = lat.map((l) => l.cp);
    this.mats = lat.map((l) => l.mats);
    const atRest = new SharedArrayBuffer(4 * Math.max(1, L)), flags = new SharedArrayBuffer(4 * Math.max(1, L));
    this.atRest = new Int32Array(atRest);
    this.flags = new Int32Array(flags);
    this.collide = character.collision ? new PoolCollide(character, character.collision, this.threads) : null;
    this.shared = {
      control: new SharedArrayBuffer(28), vertexCount: n, boneCount: B, threads: this.threads, parts: this.threads, ranges,
      positionsIn: pos.buffer, normalsIn: nrm.buffer,
      joints: sharedCopy(joints, Uint16Array).buffer, weights: sharedCopy(character.skinWeights, Float32Array).buffer,
      palette, positionsOut: out.buffer, normalsOut: outN.buffer,
      boneP: new SharedArrayBuffer(12 * Math.max(1, n)), boneN: new SharedArrayBuffer(12 * Math.max(1, n)),
      latticeAtRest: atRest, latticeFlags: flags,
      lattices: lat.map((l) => l.desc),
      margins,
      collide: this.collide ? this.collide.shared : null,
    };
    this.control = new Int32Array(this.shared.control);
    this.kernel = character.options.kernel;
    Atomics.store(this.control, KERNEL, KERNELS.indexOf(this.kernel));
    this.own = new DeformThread(this.shared, 0, this.options.wait);
    for (let k = 1; k < this.threads; k++) this.workers.push(startWorker!(this.shared, k));
  }

  /** True once every worker finished its setup (`update()` waits for it otherwise). */
  get ready(): boolean {
    return Atomics.load(this.control, READY) === this.threads - 1;
  }

  /** Largest depth of a reaching-limb vertex inside a collider after the last update's push (world units; Character.penetration of the single thread); 0 without colliders. */
  get penetration(): number { return this.collide ? this.collide.penetration : 0; }

  /** The same before the push (the largest LimbCollision.depthBefore over the reaching limbs). */
  get depthBefore(): number { return this.collide ? this.collide.depthBefore : 0; }

  /** Redo every vertex on the next update (after writing `positions`/`normals` by hand). */
  invalidate(): void { this.force = true; }

  /**
   * Skinning + lattices of the character's current pose into `positions` /
   * `normals`, split over the parts; only what moved (see the module note).
   */
  update(): void {
    const c = this.character;
    if (c.lattices !== this.lattices) throw new ElasticFFDError('DeformPool.update', 'the character rebuilt its lattices (new degree or selection): make a new pool');
    if (c.collision !== (this.collide ? this.collide.state : null)) throw new ElasticFFDError('DeformPool.update', 'the character rebuilt its colliders (colliders or collisionMargin option): make a new pool');
    const sk = c.skeleton, S = sk.skinMatrices, pal = this.palette, B = sk.count;
    for (let i = 0; i < 16 * B; i++) pal[i] = S[i];
    if (c.options.kernel !== this.kernel) { this.kernel = c.options.kernel; this.force = true; }
    // refresh() or reset() forced the character's deform step (its kept results are from then): redo every vertex
    // too, so an update right after one holds what it computed, bit for bit
    if (c.forcedDeforms !== this.forcedDeforms) { this.forcedDeforms = c.forcedDeforms; this.force = true; }
    Atomics.store(this.control, KERNEL, KERNELS.indexOf(this.kernel));
    const tolerance = c.deformJob.tolerance, exact = !(tolerance > 0);
    // a new tolerance: every kept result is recomputed (the deform step's rule)
    const force = this.force || tolerance !== this.lastTolerance;
    this.lastTolerance = tolerance;
    Atomics.store(this.control, FORCE, force ? 1 : 0);
    Atomics.store(this.control, TOLERANT, exact ? 0 : 1);
    const lats = c.lattices, W = sk.world, tol = this.tol;
    tol[0] = tolerance; // the deform step's tolerance, world units (the same decisions: deform.ts)
    for (let l = 0; l < lats.length; l++) {
      const lat = lats[l], m = this.mats[l], space = this.spaces[l], base = 16 * B * (l + 1);
      const pathChanged = space.changed(sk);
      let dirty = (exact && pathChanged) || force;
      if (pathChanged || exact) this.freshOk[l] = 0;
      const cp = lat.volume.controlPoints, snap = this.cps[l]; // snap: the shared control points the parts' FFD reads
      if (exact) for (let i = 0; i < cp.length; i++) if (cp[i] !== snap[i]) { dirty = true; snap[i] = cp[i]; }
      const d = lat.childOffset, dir = lat.dir, sh = m.shift;
      if (exact && d !== sh[3]) { dirty = true; sh[3] = d; }
      let out = dirty;
      const o = 16 * lat.bone;
      for (let i = 0; i < 16; i++) if (W[o + i] !== m.world[i]) { out = true; m.world[i] = W[o + i]; }
      const wasRest = this.atRest[l] !== 0;
      this.atRest[l] = lat.atRest ? 1 : 0;
      if (lat.atRest) { // plain skinning (the deform step's rule): the skin matrices in its block, all its vertices when it just came to rest
        space.copy(pal, base, S);
        this.flags[l] = !wasRest || force ? 4 : 0;
        continue;
      }
      if (wasRest) { dirty = true; out = true; }
      if (!exact) { // tolerance > 0: the shared control points and sh[3] are those of the last FFD (deform.ts)
        if (pathChanged) this.drift[l] = 1;
        if (!dirty) {
          const ds = this.ds; // sh[0..3): the kept shift, d0 dir (set with the last FFD)
          ds[0] = d * dir[0] - sh[0]; ds[1] = d * dir[1] - sh[1]; ds[2] = d * dir[2] - sh[2];
          if (this.drift[l] === 0 && ds[0] === 0 && ds[1] === 0 && ds[2] === 0) {
            if (!withinTolerance(W, o, cp, snap, tol)) dirty = true;
          } else {
            const fresh = this.fresh[l];
            if (this.freshOk[l] === 0) { space.write(fresh, 0, sk); this.freshOk[l] = 1; }
            if (!this.bounds[l].keep(W, o, fresh, pal, base, ds, cp, snap, tol)) dirty = true;
          }
        }
        if (dirty) { for (let i = 0; i < cp.length; i++) snap[i] = cp[i]; sh[3] = d; this.drift[l] = 0; out = true; }
      }
      if (dirty) {
        if (this.freshOk[l] !== 0) space.copy(pal, base, this.fresh[l]); else space.write(pal, base, sk);
        if (!exact) this.bounds[l].refit(snap, pal, base); // the bound's constants for this FFD (its margin: the parts')
        sh[0] = d * dir[0]; sh[1] = d * dir[1]; sh[2] = d * dir[2];
      }
      this.flags[l] = (dirty ? 1 : 0) | (out ? 2 : 0);
    }
    this.force = false;
    if (this.collide !== null) this.collide.prepare(c);
    const ctl = this.control, workers = this.threads - 1, spin = this.options.wait === 'spin';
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
    // the margins of this frame's FFDs over the parts (min distance, max radius, NaN if any part's is: the same
    // numbers as one pass, joinMargin)
    if (!exact) {
      const mg = this.margins, R = this.rangeCount;
      for (let l = 0; l < lats.length; l++) {
        if ((this.flags[l] & 1) === 0) continue;
        const out = this.bounds[l].margin;
        out[0] = Infinity; out[1] = 0;
        for (let k = 0; k < R; k++) { const q = 2 * (l * R + k); joinMargin(out, mg[q], mg[q + 1]); }
      }
    }
    // the push wrote after the deform: the output is no longer a function of what the parts skip, so redo every vertex next time (the single thread's deformJob.force)
    if (this.collide !== null && this.collide.finish(this.own.collide!)) this.force = true;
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
    if (this.collide !== null) this.collide.release();
    Atomics.add(this.control, GEN, 1);
    Atomics.notify(this.control, GEN);
    for (const w of this.workers) w.terminate();
    this.workers.length = 0;
  }
}
