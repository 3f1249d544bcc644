/**
 * `window.elasticFFD`: an inspection object for people and tests (documented
 * in docs/app.md). `state()` returns a fresh plain-data snapshot; nothing in it
 * is live. The one thing on it that changes the app is `advance(frames)`, the
 * test driver: it runs frames of the simulation at once (ElasticApp.advance).
 * `deformCheck()` (while the deform pool runs) reruns the pool and the
 * single-thread deform step (and the colliders' vertex push) on the current pose and compares them; it writes
 * the core's own positions, which nothing reads while the pool deforms.
 */
import type { ChartState } from './overlay.ts';
import type { ElasticApp } from './app.ts';
import type { BakeController, BakeState } from './bake.ts';
import type { MessageBar } from './overlay.ts';
import type { EditorState } from './editor.ts';
import type { DeformState } from './app.ts';
import { wasmKernels } from 'elastic-ffd/core';

type V3 = [number, number, number];

export interface LimbState {
  name: string;
  /** True for the limbs the app treats as arms (clicks send them). */
  arm: boolean;
  /** World position of the effector (the middle of the hand), model units. */
  hand: V3;
  /** The limb's goal, world space, or null. */
  target: V3 | null;
  /** Largest stretch ratio of the limb's elastic segments (1 = rest). */
  stretch: number;
  /** Where a released arm comes back to: the hand of the rest pose, or with a clip playing, where the clip has it now. */
  restHand: V3;
  /** IK weight 0..1 (the reach fades in and out over the layering options' times). */
  weight: number;
  /** Chain root, reach at rest length and at full stretch (Character.chainRoot / restReach / maxReach). */
  chainRoot: V3;
  restReach: number;
  maxReach: number;
  /**
   * Each joint of the limb's IK chain, root to effector: bone name, world
   * position (this frame's skeleton, hierarchy offsets included) and its
   * screen position (CSS px, viewport; NaN behind the camera).
   */
  joints: { name: string; world: V3; screen: [number, number] }[];
}

export interface ObjectState {
  name: string;
  kind: 'near' | 'stretch' | 'beyond';
  /** Its stand: where it is placed, what a click reaches for, where it goes back to. */
  position: V3;
  /** Where it is drawn now: on the hand(s) while held, on its way home after a release. */
  current: V3;
  /** Centre on screen, CSS pixels in the viewport (NaN when behind the camera). */
  screen: [number, number];
  radius: number;
  /** Name of the limb reaching for it or holding it, or null (the first of `limbs`). */
  targetedBy: string | null;
  /** Every limb reaching for it or holding it (two for a two-hand grip). */
  limbs: string[];
  /** True once the hand got there (and holds it). */
  held: boolean;
  /** Stretch a straight arm from the shoulder would need (placement plan). */
  plannedStretch: number;
}

export interface AppState {
  ready: boolean;
  loading: boolean;
  characterName: string;
  /** Character height and ground level, model units (2 cm on a 1.6 m character = height / 80). */
  height: number;
  groundY: number;
  simTime: number;
  paused: boolean;
  /** The ?dt= fixed step, or null. */
  fixedDt: number | null;
  frames: number;
  vertices: number;
  deformedVertices: number;
  lattices: number;
  /** Control points the lattice helper holds (0 before it is first shown). */
  latticePoints: number;
  /** `gpu`: the GPU path toggle (false again after the GPU path was refused). */
  display: { lattices: boolean; controlPoints: boolean; skeleton: boolean; targets: boolean; wireframe: boolean; gpu: boolean };
  options: Record<string, unknown>;
  limbs: LimbState[];
  objects: ObjectState[];
  timings: { frameMs: number; updateMs: number; fps: number };
  /**
   * What the renderer drew in the last frame (three's renderer.info.render), the path that draws
   * the character ('cpu': CharacterMesh, 'gpu': GPUCharacterMesh) and why the GPU path was last
   * refused or dropped (null when it was not).
   */
  render: { calls: number; triangles: number; lines: number; points: number; path: 'cpu' | 'gpu'; gpuError: string | null };
  viewport: { width: number; height: number; pixelRatio: number };
  /** The visible message (#message), or null. */
  message: { text: string; kind: string | null } | null;
  /** The last bake of the panel's "download scenario as .glb" (a copy), or null before the first. */
  lastBake: BakeState | null;
  /** The character's clips and what plays (Character.clip / clipTime / clipSpeed / paused). */
  animation: { clips: string[]; clip: string | null; time: number; speed: number; paused: boolean };
  /** The chart (overlay.ts): its samples over the window shown, and its stretch axis. */
  chart: ChartState;
  /** The rig editor (editor.ts), or null without the panel. */
  editor: EditorState | null;
  /** Which limb a click sends ('auto' or a role). */
  limbChoice: string;
  /** The kernels skinning and the lattices run on: 'wasm' once the WebAssembly SIMD module is compiled (main.ts waits for it), else 'js'. */
  kernels: 'wasm' | 'js';
  /** Which thread(s) skin and deform on the CPU path: the deform pool on module workers, or the page's thread, and why (app.ts DeformState). */
  deform: DeformState;
}

/** What `deformCheck()` found. */
export interface DeformCheck {
  /** Threads the pool splits the vertices over. */
  parts: number;
  vertices: number;
  /** Vertices whose position or normal differs in any bit from the single-thread output. */
  differing: number;
  /** Largest difference of a coordinate, model units (0 when bit for bit equal). */
  maxDiff: number;
  /** Wall time of this call's pool run and of the single-thread run, ms (performance.now: 0 under a paused test clock). */
  poolMs: number;
  singleMs: number;
}

export interface Inspector {
  readonly version: 1;
  state(): AppState;
  /**
   * Runs `frames` frames (an integer 0..100000) of the frame loop at once without
   * drawing them, as the loop would run them (nothing advances while paused but
   * pending single steps); each frame's step is `?dt=`, else 1/60 s. Returns
   * `state()` after them. The browser tests drive simulated time with it.
   */
  advance(frames: number): AppState;
  /** Screen position (CSS px, viewport) of a world point; NaN when behind the camera. Reads only. */
  screenOf(p: [number, number, number]): [number, number];
  /**
   * While the deform pool runs (state().deform.path 'pool'): runs it on the
   * current pose, then runs the character's own single-thread deform step (its
   * DeformJob, forced) into the core's positions/normals, which nothing reads
   * while the pool deforms, and compares the two bit for bit. null when the
   * pool does not run.
   */
  deformCheck(): DeformCheck | null;
}

const v3 = (a: ArrayLike<number>): V3 => [a[0], a[1], a[2]];

export function createInspector(app: ElasticApp, message: MessageBar, status: { ready: boolean; loading: boolean }, baker: BakeController | null = null): Inspector {
  const hand = new Float64Array(3);
  const root = new Float64Array(3);
  const inspector: Inspector = Object.freeze({
    version: 1 as const,
    advance(frames: number): AppState {
      if (!Number.isInteger(frames) || frames < 0 || frames > 100_000) throw new Error(`elasticFFD.advance(frames): expected an integer 0..100000, got ${frames}`);
      if (app.character) app.advance(frames);
      return inspector.state();
    },
    screenOf: (p: [number, number, number]) => app.screenOf(p),
    deformCheck(): DeformCheck | null {
      const pv = app.poolView;
      if (!pv || !pv.current || app.deform.path !== 'pool') return null;
      const t0 = performance.now();
      pv.update(true);
      const t1 = performance.now();
      const c = app.character;
      c.deformJob.force = true;
      c.deformJob.run();
      // then, as Character.update does on one thread, the reaching limbs' vertices out of the body colliders
      const col = c.collision;
      if (col) for (let i = 0; i < col.limbs.length; i++) { const lc = col.limbs[i], l = c.limbs[i]; if (lc && (l.target || l.settling)) lc.projectVertices(c.positions); }
      const t2 = performance.now();
      const pa = pv.positions, na = pv.normals, pb = c.positions, nb = c.normals;
      const ua = new Uint32Array(pa.buffer, pa.byteOffset, pa.length), ub = new Uint32Array(pb.buffer, pb.byteOffset, pb.length);
      const va = new Uint32Array(na.buffer, na.byteOffset, na.length), vb = new Uint32Array(nb.buffer, nb.byteOffset, nb.length);
      let differing = 0, maxDiff = 0;
      for (let i = 0; i < ua.length; i += 3) {
        let d = false;
        for (let k = i; k < i + 3; k++) {
          if (ua[k] !== ub[k] || va[k] !== vb[k]) d = true;
          maxDiff = Math.max(maxDiff, Math.abs(pa[k] - pb[k]));
        }
        if (d) differing++;
      }
      return { parts: pv.pool.threads, vertices: ua.length / 3, differing, maxDiff, poolMs: t1 - t0, singleMs: t2 - t1 };
    },
    state(): AppState {
      const c = app.character;
      if (!c) {
        return {
          ready: false, loading: status.loading, characterName: '', height: 0, groundY: 0, simTime: 0, paused: app.paused, fixedDt: app.fixedDt,
          frames: app.frames, vertices: 0, deformedVertices: 0, lattices: 0, latticePoints: 0, display: { ...app.display }, options: {}, limbs: [], objects: [],
          timings: { frameMs: app.frameMs, updateMs: app.updateMs, fps: 1000 / app.frameMs }, render: { calls: 0, triangles: 0, lines: 0, points: 0, path: app.renderPath, gpuError: app.gpuError },
          viewport: { width: innerWidth, height: innerHeight, pixelRatio: 1 }, message: message.text ? { text: message.text, kind: message.kind } : null,
          chart: app.overlay.chartState(),
          lastBake: baker?.snapshot() ?? null, editor: null, limbChoice: app.limbChoice, kernels: wasmKernels() ? 'wasm' : 'js',
          deform: { ...app.deform, workerKernels: [...app.deform.workerKernels] },
          animation: { clips: [], clip: null, time: 0, speed: 1, paused: false },
        };
      }
      const info = app.stage.renderer.info.render;
      const canvas = app.stage.renderer.domElement;
      return {
        ready: status.ready,
        loading: status.loading,
        characterName: app.characterName,
        height: app.height,
        groundY: app.groundY,
        simTime: c.simTime,
        paused: app.paused,
        fixedDt: app.fixedDt,
        frames: app.frames,
        vertices: c.positions.length / 3,
        deformedVertices: c.deformedVertexCount,
        lattices: c.lattices.length,
        latticePoints: app.latticeHelper.pointCount,
        display: { ...app.display },
        options: JSON.parse(JSON.stringify(c.options)) as Record<string, unknown>,
        limbs: c.limbs.map((l, i) => ({
          name: l.name,
          arm: app.arms.includes(i),
          hand: v3(c.handPosition(hand, i)),
          target: l.target ? v3(l.target) : null,
          stretch: l.stretch,
          restHand: c.clipIndex >= 0 ? v3(c.animatedHandPosition(hand, i)) : app.restHands[i] ? [...app.restHands[i]] : v3(c.handPosition(hand, i)),
          weight: l.weight,
          chainRoot: v3(c.chainRoot(root, i)),
          restReach: c.restReach(i),
          maxReach: c.maxReach(i),
          joints: Array.from(l.chain.joints, (b) => {
            const w = v3(c.skeleton.jointPosition(hand, b));
            return { name: c.skeleton.names[b], world: w, screen: app.screenOf(w) };
          }),
        })),
        objects: app.objects.map((o) => ({
          name: o.spec.name,
          kind: o.spec.kind,
          position: [...o.spec.position],
          current: [o.body.position.x, o.body.position.y, o.body.position.z],
          screen: app.screenOf([o.body.position.x, o.body.position.y, o.body.position.z]),
          radius: o.spec.radius,
          targetedBy: o.limb >= 0 ? c.limbs[o.limb].name : null,
          limbs: o.limbs.map((l) => c.limbs[l].name),
          held: o.held,
          plannedStretch: o.spec.plannedStretch,
        })),
        timings: { frameMs: app.frameMs, updateMs: app.updateMs, fps: 1000 / Math.max(1e-3, app.frameMs) },
        render: { calls: info.calls, triangles: info.triangles, lines: info.lines, points: info.points, path: app.renderPath, gpuError: app.gpuError },
        viewport: { width: canvas.clientWidth, height: canvas.clientHeight, pixelRatio: app.stage.renderer.getPixelRatio() },
        message: message.text ? { text: message.text, kind: message.kind } : null,
        lastBake: baker?.snapshot() ?? null,
        animation: { clips: c.clips.map((k) => k.name), clip: c.clip, time: c.clipTime, speed: c.clipSpeed, paused: c.paused },
        chart: app.overlay.chartState(),
        editor: app.editor?.state() ?? null,
        limbChoice: app.limbChoice,
        kernels: wasmKernels() ? 'wasm' : 'js',
        deform: { ...app.deform, workerKernels: [...app.deform.workerKernels] },
      };
    },
  });
  return inspector;
}
