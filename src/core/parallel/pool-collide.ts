/**
 * The colliders' final vertex push (issue 10) in the deform pool: each thread
 * of the pool (DeformThread, with all of its vertex ranges; a DeformPart is one
 * range's skinning and lattices, ThreadCollide one thread's push) pushes its
 * ranges' reaching-limb vertices out of the body colliders after their
 * skinning and lattices, as `Character.projectLimbs` does on one thread
 * (`LimbCollision.projectVertices`, src/core/collide/limb.ts).
 *
 * Design note: why the output stays bit for bit the single thread's.
 * The push of one vertex depends only on its own position and on three
 * decisions the single thread makes for the whole limb: which colliders are
 * looked at (those whose box meets the box of all the limb's deformed
 * vertices and that come near a segment), whether a second pass with every
 * collider runs (some vertex moved in the first), and, across frames, that
 * the next frame redoes every vertex (the push wrote after the deform step,
 * `deformJob.force`). So per reaching limb, in Character.limbs order:
 *   1. each thread grows the box by its own limb vertices (`limbBox`: min and
 *      max are exact, so the merged box is the whole's), barrier;
 *   2. each thread merges the boxes and decides the colliders (`colliderHitsBox`
 *      and the segments' `nearMask`, computed once by the calling thread
 *      before the frame), pushes its vertices (`projectLimbRange`, the single
 *      thread's function), writes its largest depth, barrier;
 *   3. if any thread's depth is > 0, each pushes its vertices again with every
 *      collider.
 * A thread touches only its own vertices, so a thread that starts the next limb
 * early reads nothing another thread is still writing. Then, when something
 * was pushed, each thread's remaining depth (`limbPenetrationRange`) for the
 * pool's `penetration`, and the pool redoes every vertex on the next update.
 * Cost: two barriers per reaching limb and frame (none when no limb reaches
 * or settles); the calling thread computes the near masks (segments x
 * colliders) before starting the frame. Nothing is allocated per frame.
 *
 * Barrier: [COUNT] counts the threads arrived, the last one resets it and bumps
 * [GEN]; the others wait for [GEN] to move (workers `Atomics.wait`, the
 * calling thread as the pool's `wait` option says, 'spin' with the pool's
 * spin limit). `close()` bumps [GEN] so that no worker stays in a barrier.
 */
import type { Character } from '../character/index.ts';
import type { ColliderDesc } from '../collide/index.ts';
import { Colliders } from '../collide/shapes.ts';
import { colliderHitsBox, limbBox, limbPenetrationRange, projectLimbRange, resetBox } from '../collide/limb.ts';
import type { LimbCollision } from '../collide/limb.ts';
import type { CollisionState } from '../character/motion.ts';
import { ElasticFFDError } from '../errors.ts';

const COUNT = 0, GEN = 1;

/** What every thread needs for the push (structured-clonable: SharedArrayBuffers, numbers, plain data). */
export interface PoolCollideShared {
  /** Int32: [COUNT], [GEN] of the barrier. */
  control: SharedArrayBuffer;
  /** Threads, the calling one included. */
  threads: number;
  /** The colliders (plain descs) and their bones, to build each thread's own Colliders. */
  descs: ColliderDesc[];
  bones: number[];
  /** World units. */
  margin: number;
  /** Float64 per frame: the colliders' world ends (6 per collider), then their world radii. */
  world: SharedArrayBuffer;
  /** Per limb that can collide (Character.limbs index in `limb`): its vertices (ascending) and vertices x colliders skip mask. */
  limbs: { limb: number; count: number; vertices: SharedArrayBuffer; skip: SharedArrayBuffer }[];
  /** Int32 per entry of `limbs`, per frame: 1 when it is pushed this frame (reaching or settling). */
  on: SharedArrayBuffer;
  /** Uint8, entries x colliders, per frame: LimbCollision.nearMask. */
  near: SharedArrayBuffer;
  /** Float64, 6 per thread: each thread's box of the current limb. */
  boxes: SharedArrayBuffer;
  /** Float64 per thread: the current limb's first-pass depth; then, per thread, the depth left after the push. */
  depth: SharedArrayBuffer;
  left: SharedArrayBuffer;
  /** Int32 [0]: 1 when something was pushed this frame (every thread knows it; thread 0 writes it). */
  pushed: SharedArrayBuffer;
}

function sharedBytes(n: number): SharedArrayBuffer {
  return new SharedArrayBuffer(Math.max(8, n));
}

/** First position in ascending `a` whose value is >= v (also deform-pool.ts's, at construction). */
export function lowerBound(a: ArrayLike<number>, v: number): number {
  let lo = 0, hi = a.length;
  while (lo < hi) {
    const mid = (lo + hi) >> 1;
    if (a[mid] < v) lo = mid + 1;
    else hi = mid;
  }
  return lo;
}

/** The calling thread's side: builds the shared block, writes each frame's inputs, reads the results. */
export class PoolCollide {
  readonly shared: PoolCollideShared;
  /** The collision state the pool was made for (a rebuild, colliders toggled, needs a new pool). */
  readonly state: CollisionState;
  /** Largest depth of a reaching-limb vertex inside a collider before the last push, and after it (world units); as LimbCollision.depthBefore and Character.penetration. */
  depthBefore = 0;
  penetration = 0;
  private readonly world: Float64Array;
  private readonly on: Int32Array;
  private readonly near: Uint8Array;
  private readonly left: Float64Array;
  private readonly pushed: Int32Array;
  private readonly control: Int32Array;
  private readonly entries: { limb: number; lc: LimbCollision }[];

  constructor(character: Character, state: CollisionState, threads: number) {
    this.state = state;
    const C = state.colliders, nc = C.count;
    this.entries = [];
    state.limbs.forEach((lc, limb) => { if (lc) this.entries.push({ limb, lc }); });
    const world = sharedBytes(8 * 7 * nc), on = sharedBytes(4 * this.entries.length), near = sharedBytes(this.entries.length * nc);
    const depth = sharedBytes(8 * threads), left = sharedBytes(8 * threads), pushed = sharedBytes(4);
    this.shared = {
      control: sharedBytes(8), threads,
      descs: C.descs.map((d) => ({ ...d, offset: [...d.offset] as [number, number, number], ...(d.tail ? { tail: [...d.tail] as [number, number, number] } : {}) })),
      bones: Array.from(C.bones),
      margin: state.margin,
      world, on, near, boxes: sharedBytes(8 * 6 * threads), depth, left, pushed,
      limbs: this.entries.map(({ limb, lc }) => {
        const V = lc.vertices;
        for (let q = 1; q < V.length; q++) if (V[q] <= V[q - 1]) throw new ElasticFFDError('DeformPool', `limb ${character.limbs[limb]?.name ?? limb}: its collision vertices are not ascending (internal error)`);
        const vertices = sharedBytes(4 * V.length), skip = sharedBytes(lc.vertexSkip.length);
        new Int32Array(vertices, 0, V.length).set(V);
        new Uint8Array(skip, 0, lc.vertexSkip.length).set(lc.vertexSkip);
        return { limb, count: V.length, vertices, skip };
      }),
    };
    this.world = new Float64Array(world, 0, 7 * nc);
    this.on = new Int32Array(on, 0, this.entries.length);
    this.near = new Uint8Array(near, 0, this.entries.length * nc);
    this.left = new Float64Array(left, 0, threads);
    this.pushed = new Int32Array(pushed, 0, 1);
    this.control = new Int32Array(this.shared.control);
  }

  /** Before the frame: the colliders' world ends and radii, which limbs are pushed, their near masks. */
  prepare(character: Character): void {
    const C = this.state.colliders, nc = C.count, W = this.world, E = this.entries;
    for (let i = 0; i < 6 * nc; i++) W[i] = C.world[i];
    for (let c = 0; c < nc; c++) W[6 * nc + c] = C.radius[c];
    for (let k = 0; k < E.length; k++) {
      const l = character.limbs[E[k].limb];
      const on = !!l.target || l.settling; // as Character.projectLimbs
      this.on[k] = on ? 1 : 0;
      if (on) E[k].lc.nearMask(this.near, k * nc);
    }
  }

  /** After the frame (every thread done): the depths; true when something was pushed (the pool then redoes every vertex next time). */
  finish(thread0: ThreadCollide): boolean {
    const pushed = this.pushed[0] !== 0;
    this.depthBefore = thread0.depthBefore;
    let left = 0;
    if (pushed) for (let k = 0; k < this.left.length; k++) if (this.left[k] > left) left = this.left[k];
    this.penetration = left;
    return pushed;
  }

  /** Lets every worker out of a barrier (the pool is closing). */
  release(): void {
    Atomics.add(this.control, GEN, 1);
    Atomics.notify(this.control, GEN);
  }
}

/** One thread's push: its slices (one a range) of each limb's vertices, its own Colliders (ends and radii copied each frame). */
export class ThreadCollide {
  /** Largest first-pass depth over the limbs pushed in the last frame (world units; the same in every thread). */
  depthBefore = 0;
  private readonly C: Colliders;
  private readonly world: Float64Array;
  private readonly thread: number;
  private readonly threads: number;
  private readonly control: Int32Array;
  private readonly spin: boolean;
  private readonly spinLimitMs: number;
  private readonly V: Int32Array[] = [];
  private readonly skip: Uint8Array[] = [];
  /** Per limb entry, per range of this thread: the range's slice [qlo, qhi) of the limb's vertices (2 * ranges numbers an entry). */
  private readonly slice: Int32Array;
  private readonly ranges: number;
  private readonly on: Int32Array;
  private readonly near: Uint8Array;
  private readonly boxes: Float64Array;
  private readonly depth: Float64Array;
  private readonly left: Float64Array;
  private readonly pushed: Int32Array;
  private readonly box = new Float64Array(7);
  private readonly merged = new Float64Array(7);
  private readonly active: Uint8Array;
  private readonly s = new Float64Array(9);

  /** `ranges`: the thread's vertex ranges, pairs [start, end); `wait`: how this thread waits in a barrier (workers 'block'). */
  constructor(shared: PoolCollideShared, thread: number, ranges: readonly number[], wait: 'block' | 'spin', spinLimitMs: number) {
    const byName = new Map<string, number>();
    shared.descs.forEach((d, i) => byName.set(d.bone, shared.bones[i]));
    this.C = new Colliders(shared.descs, (name) => byName.get(name)!, 'DeformPool: colliders');
    const nc = this.C.count;
    this.world = new Float64Array(shared.world, 0, 7 * nc);
    this.thread = thread; this.threads = shared.threads;
    this.control = new Int32Array(shared.control);
    this.spin = wait === 'spin'; this.spinLimitMs = spinLimitMs;
    const R = ranges.length >> 1;
    this.ranges = R;
    this.slice = new Int32Array(2 * R * shared.limbs.length);
    shared.limbs.forEach((l, k) => {
      const V = new Int32Array(l.vertices, 0, l.count);
      this.V.push(V);
      this.skip.push(new Uint8Array(l.skip));
      for (let j = 0; j < R; j++) { this.slice[2 * (k * R + j)] = lowerBound(V, ranges[2 * j]); this.slice[2 * (k * R + j) + 1] = lowerBound(V, ranges[2 * j + 1]); }
    });
    this.on = new Int32Array(shared.on);
    this.near = new Uint8Array(shared.near);
    this.boxes = new Float64Array(shared.boxes);
    this.depth = new Float64Array(shared.depth);
    this.left = new Float64Array(shared.left);
    this.pushed = new Int32Array(shared.pushed);
    this.active = new Uint8Array(nc);
    this.s[7] = shared.margin;
  }

  /** The push on this thread's vertices of `positions` (the pool's whole output, world). Every thread calls it every frame. */
  run(positions: Float32Array): void {
    const C = this.C, nc = C.count, W = this.world, CW = C.world, CR = C.radius;
    for (let i = 0; i < 6 * nc; i++) CW[i] = W[i];
    for (let c = 0; c < nc; c++) CR[c] = W[6 * nc + c];
    const on = this.on, box = this.box, m = this.merged, boxes = this.boxes, P = this.threads, s = this.s, active = this.active, R = this.ranges, sl = this.slice;
    let pushed = false, deepest = 0;
    for (let k = 0; k < this.V.length; k++) {
      if (on[k] === 0) continue;
      const V = this.V[k], skip = this.skip[k], q0 = 2 * k * R, q1 = q0 + 2 * R;
      // 1. this thread's box of the limb
      resetBox(box);
      for (let q = q0; q < q1; q += 2) limbBox(box, positions, V, sl[q], sl[q + 1]);
      const o = 6 * this.thread;
      for (let a = 0; a < 6; a++) boxes[o + a] = box[a];
      this.barrier();
      // 2. the whole limb's box, the colliders looked at, the first pass
      resetBox(m);
      for (let p = 0; p < P; p++) {
        for (let a = 0; a < 3; a++) {
          const lo = boxes[6 * p + a], hi = boxes[6 * p + 3 + a];
          if (lo < m[a]) m[a] = lo;
          if (hi > m[3 + a]) m[3 + a] = hi;
        }
      }
      m[6] = s[7];
      let any = false;
      for (let c = 0; c < nc; c++) {
        const a = this.near[k * nc + c] !== 0 && colliderHitsBox(C, c, m);
        active[c] = a ? 1 : 0;
        if (a) any = true;
      }
      let first = 0;
      if (any) for (let q = q0; q < q1; q += 2) { projectLimbRange(positions, V, sl[q], sl[q + 1], C, active, skip, s); if (s[8] > first) first = s[8]; }
      this.depth[this.thread] = first;
      this.barrier();
      // 3. the limb's first-pass depth (the largest over the threads): a second pass with every collider
      let worst = 0;
      for (let p = 0; p < P; p++) if (this.depth[p] > worst) worst = this.depth[p];
      if (worst > 0) for (let q = q0; q < q1; q += 2) projectLimbRange(positions, V, sl[q], sl[q + 1], C, null, skip, s);
      if (worst > deepest) deepest = worst;
      if (worst > 0) pushed = true;
      // the next limb's barrier 1 keeps [depth] from being overwritten before every thread read it:
      // a thread writes depth only after passing that barrier, which the slowest reader must reach first
    }
    let left = 0;
    if (pushed) {
      for (let k = 0; k < this.V.length; k++) {
        if (on[k] === 0) continue;
        for (let q = 2 * k * R; q < 2 * (k + 1) * R; q += 2) {
          limbPenetrationRange(positions, this.V[k], sl[q], sl[q + 1], C, this.skip[k], s);
          if (s[8] > left) left = s[8];
        }
      }
    }
    this.left[this.thread] = left;
    if (this.thread === 0) this.pushed[0] = pushed ? 1 : 0;
    this.depthBefore = deepest;
  }

  private barrier(): void {
    const ctl = this.control;
    if (this.threads === 1) return;
    const g = Atomics.load(ctl, GEN);
    if (Atomics.add(ctl, COUNT, 1) === this.threads - 1) {
      Atomics.store(ctl, COUNT, 0);
      Atomics.add(ctl, GEN, 1);
      Atomics.notify(ctl, GEN);
      return;
    }
    if (!this.spin) {
      while (Atomics.load(ctl, GEN) === g) Atomics.wait(ctl, GEN, g);
      return;
    }
    const t0 = Date.now();
    for (let i = 1; Atomics.load(ctl, GEN) === g; i++) {
      if ((i & 4095) === 0 && Date.now() - t0 > this.spinLimitMs) {
        throw new ElasticFFDError('DeformPool.update', `the worker threads did not reach the colliders' barrier within ${this.spinLimitMs} ms (a worker failed or was stopped)`);
      }
    }
  }
}
