/**
 * The demonstration (paper section 4): "the user clicks an object far from the
 * character, which stretches as far as its body allows, then the elastic arm
 * reaches it". ElasticApp owns the stage, the current Character and its
 * three.js views, the clickable objects, and the frame loop.
 *
 * Interaction. A click (pointer moved < 5 CSS px between down and up; more is
 * an orbit drag) on an object sends a limb to it: the one `chooseLimb` picks
 * (src/core/character/reaching.ts: an arm by default, a leg for an object near
 * the floor, the head at face height; `limbChoice` forces a role); a
 * shift-click, or an object marked large, sends both arms, each hand to its
 * side of it. When the hand arrives it grabs the object (grab.ts): the object
 * rides on the hand, and dragging it moves the arm's goal (the elastic arm
 * follows). Clicking the same object again, or the ground, releases it: the
 * arm springs back and the object goes home to its stand. With nothing held,
 * a click on the ground sends a limb toward that point of the ground.
 *
 * Time. Each frame passes the real frame time (capped at MAX_FRAME_DT, so a
 * tab coming back from the background does not jump; the core also clamps and
 * caps its spring sub-steps), or a fixed step with `?dt=`.
 *
 * Render paths. The character is drawn by one view at a time: the CPU path
 * (`CharacterMesh` over the core's `positions` / `normals`, which
 * `Character.update` skins and deforms) or the GPU path (`GPUCharacterMesh`:
 * skinning and the lattices in the vertex shader; the core runs with
 * `cpuDeform: false`, so its `positions` / `normals` go stale). Nothing else
 * in the app reads those arrays after a character is installed: the rest box
 * (size, framing, blob shadow) is measured before the GPU view takes over,
 * picking hits only the objects and the ground, hands and reaches come from
 * the skeleton, and a bake simulates a fresh Character with `cpuDeform: true`.
 * The GPU view is compiled before it replaces the CPU one; any failure
 * (a shader the driver refuses, a vertex in more lattices than the shader
 * handles, now or after a lattice rebuild) keeps or puts back the CPU view
 * and says why through `onNotice`.
 *
 * Worker threads (deform-pool.ts). On the CPU path a character of at least
 * the pool's `minVertices` (50,000) is skinned and deformed by the deform
 * pool on module workers when the page is cross-origin isolated (`?pool=`
 * chooses; `?workers=` sets their number): the core runs with `cpuDeform:
 * false` and the CPU view draws the pool's output (`PoolView`), bit for bit
 * what the core would have written. The workers start in the background; the
 * page's thread deforms until they are ready, and again whenever the pool
 * cannot be used (not isolated, a worker failed; `deform.reason` and a notice
 * say why) or must be rebuilt (a lattice rebuild: degree, selection; the
 * colliders toggled or their margin changed). The body colliders' push of the
 * reaching limbs' vertices runs in the pool too.
 * Smaller characters stay on the page's thread. `deform` says which runs.
 */
import * as THREE from 'three';
import { Character, chooseLimb, limbRole, twoHandGrip, DEFORM_POOL_DEFAULTS, type LimbRole, type RigDesc } from 'elastic-ffd/core';
import { CharacterMesh, GPUCharacterMesh, LatticeHelper, BoneHelper, TargetHelper } from 'elastic-ffd/three';
import { largeObject, placeObjects, type ArmReach } from './objects.ts';
import { armReach, findArms } from './arms.ts';
import { createSceneObject, disposeSceneObject, styleSceneObject, type SceneObject } from './scene-objects.ts';
import type { Stage } from './stage.ts';
import { MAX_FRAME_DT } from './params.ts';
import { Grabber } from './grab.ts';
import type { RigEditor } from './editor.ts';
import type { Overlay, OverlayStats } from './overlay.ts';
import { createBrowserDeformPool, defaultWorkers, poolUnavailable, PoolView } from './deform-pool.ts';

/** Which thread(s) skin and deform the character on the CPU path (AppState.deform). */
export interface DeformState {
  /** 'pool': split over `parts` threads (the page's and module workers); 'starting': the workers are being set up (the page's thread deforms meanwhile); 'single': the page's thread. */
  path: 'pool' | 'starting' | 'single';
  /** Threads that deform: 1 + worker threads while the pool runs, else 1. */
  parts: number;
  /** Worker threads asked for (besides the page's). */
  workers: number;
  /** ?pool= ('auto': characters of at least minVertices, when the page is cross-origin isolated). */
  choice: 'auto' | 'on' | 'off';
  /** Characters with fewer vertices stay on the page's thread ('auto'). */
  minVertices: number;
  /** Why a character the pool would take is deformed on the page's thread (not isolated, a worker failed), else null. */
  reason: string | null;
  crossOriginIsolated: boolean;
  /** The kernels each worker runs ('wasm' once it compiled the module), in part order. */
  workerKernels: ('wasm' | 'js')[];
  /** Pool runs so far for this character, and the last one's time, ms. */
  runs: number;
  lastMs: number;
  /** Pools started so far on this page (a lattice rebuild or a new character starts one). */
  started: number;
}

export interface DisplayOptions {
  lattices: boolean;
  controlPoints: boolean;
  skeleton: boolean;
  targets: boolean;
  wireframe: boolean;
  /** The user's choice of the GPU path (vertex shader); set back to false when it cannot be used. */
  gpu: boolean;
}

/** Which view draws the character: `CharacterMesh` (CPU skinning + FFD) or `GPUCharacterMesh` (vertex shader). */
export type RenderPath = 'cpu' | 'gpu';

/** Longest simulation step between chart samples, seconds (a drawn frame may hold several). */
export const SIM_STEP = 1 / 60;

/** A click is a pointer that moved less than this between down and up (CSS px). */
export const CLICK_SLOP_PX = 5;

type Vec3 = [number, number, number];

/** What the current character was made from, beyond its model and rig (for a bake: bake.ts). */
export interface CharacterSource {
  /** Vertex lists by bone name, as passed to the Character. */
  vertexLists: Map<string, ArrayLike<number>>;
  /** The file the user dropped (its bytes, kept for the bake to read its materials), or null for the built-in character. */
  file: { name: string; bytes: ArrayBuffer } | null;
}

/** The current scenario: the last target the user clicked and the limb sent to it. */
export interface ClickedTarget {
  /** World space, model units. */
  target: Vec3;
  limb: number;
  /** The object's name, or 'ground'. */
  what: string;
}

export class ElasticApp {
  readonly stage: Stage;
  readonly overlay: Overlay;
  character!: Character;
  characterName = '';
  view!: CharacterMesh | GPUCharacterMesh;
  /** The path of `view`. */
  renderPath: RenderPath = 'cpu';
  /** Why the GPU path was last refused or dropped (null when it was not). */
  gpuError: string | null = null;
  /** Messages for the user (main.ts shows them in #message). */
  onNotice: ((text: string, kind: 'error' | 'info') => void) | null = null;
  latticeHelper!: LatticeHelper;
  boneHelper!: BoneHelper;
  targetHelper!: TargetHelper;
  objects: SceneObject[] = [];
  /** Limb indices of the arms, the left (+X) one first. */
  arms: number[] = [];
  /** Rest-pose reach of each arm (same order as `arms`). */
  reaches: ArmReach[] = [];
  /** Hand position of each limb in the rest pose, world space. */
  restHands: [number, number, number][] = [];
  /** Per limb: the ground point it reaches for (not an object), or null. */
  groundTargets: (Vec3 | null)[] = [];
  readonly display: DisplayOptions = { lattices: false, controlPoints: true, skeleton: false, targets: true, wireframe: false, gpu: false };
  paused = false;
  /** Fixed simulated step per frame (s), or null for the real frame time. */
  fixedDt: number | null = null;
  /** Character height and ground level (world units), from the rest pose. */
  height = 1;
  groundY = 0;
  /** The limb the chart follows (the last one sent to a target). */
  focusLimb = 0;
  frameMs = 16.7;
  updateMs = 0;
  frames = 0;
  /** What the current character was made from (set by setCharacter). */
  source: CharacterSource = { vertexLists: new Map(), file: null };
  /** The last target clicked (object or ground point) and its limb; null before the first click on this character. */
  scenario: ClickedTarget | null = null;
  /** Which limb a click sends: 'auto' (chooseLimb's rules) or a role the character has (the panel's "reach with"). */
  limbChoice: LimbRole | 'auto' = 'auto';
  /** The rig editor (editor.ts), when the panel is shown. */
  editor: RigEditor | null = null;
  /** Objects in a hand, dragging them, sending them home (grab.ts). */
  readonly grabber = new Grabber();
  /** Called after a new character is installed (the panel rebuilds its lattice controls). */
  onCharacterChanged: (() => void) | null = null;
  /** Called each frame after the simulation and the views, before the render (labels follow the objects). */
  onFrameDrawn: (() => void) | null = null;
  /** ?pool= and ?workers= (set before the first character). */
  poolChoice: 'auto' | 'on' | 'off' = 'auto';
  poolWorkers: number | null = null;
  /** Which thread(s) deform (see the design note on top). */
  readonly deform: DeformState = { path: 'single', parts: 1, workers: 0, choice: 'auto', minVertices: DEFORM_POOL_DEFAULTS.minVertices, reason: null, crossOriginIsolated: false, workerKernels: [], runs: 0, lastMs: 0, started: 0 };
  /** The pool's output as the CPU view draws it, while the pool runs. */
  poolView: PoolView | null = null;
  /** Bumped whenever a pool is started or dropped: a pool that becomes ready for an older request is closed. */
  private poolRequest = 0;

  private pendingSteps = 0;
  private readonly stats: OverlayStats = { fps: 0, frameMs: 0, updateMs: 0, vertices: 0, deformedVertices: 0, lattices: 0, simTime: 0, paused: false, characterName: '', path: 'cpu', deformThreads: 1, deformNote: null };
  private lastNow = -1;
  private readonly raycaster = new THREE.Raycaster();
  private readonly ndc = new THREE.Vector2();
  private readonly tmp = new Float64Array(3);
  private readonly tmp2 = new Float64Array(3);
  private readonly v3 = new THREE.Vector3();
  private unsubscribe: (() => void)[] = [];
  private characterShadow: THREE.Mesh | null = null;
  /** The current character's materials (a dropped file's, by group), or null for the view's default; both views are built from them. */
  private materials: THREE.Material[] | null = null;

  constructor(stage: Stage, overlay: Overlay) {
    this.stage = stage;
    this.overlay = overlay;
  }

  /**
   * Installs a character (the built-in one, or one loaded from a file), replacing the previous one.
   * `source`: the vertex lists the Character was built with and the dropped file (for the bake).
   */
  setCharacter(character: Character, name: string, materials?: THREE.Material[] | null, source?: Partial<CharacterSource>): void {
    const old = this.character as Character | undefined;
    // The rest box below reads the core's positions: make sure they are computed.
    if (!character.options.cpuDeform) {
      character.setOptions({ cpuDeform: true });
      character.refresh();
    }
    // Build everything new first, so that a failure leaves the old character running.
    // The CPU view first; the GPU path, when chosen, replaces it below (or falls back to it).
    const view = new CharacterMesh(character, materials ?? undefined);
    const lattices = new LatticeHelper(character, { showEdges: true, showPoints: this.display.controlPoints });
    const bones = new BoneHelper(character.skeleton);
    const targets = new TargetHelper(character, { radius: 0.025 * this.measureHeight(character) });
    if (old) {
      for (const u of this.unsubscribe) u();
      this.unsubscribe = [];
      this.view.dispose();
      this.latticeHelper.dispose();
      this.boneHelper.dispose();
      this.targetHelper.dispose();
      this.characterShadow?.removeFromParent();
    }
    this.character = character;
    this.characterName = name;
    this.source = { vertexLists: source?.vertexLists ?? new Map(), file: source?.file ?? null };
    this.scenario = null;
    this.view = view;
    this.renderPath = 'cpu';
    this.materials = materials ?? null;
    this.latticeHelper = lattices;
    this.boneHelper = bones;
    this.targetHelper = targets;
    const scene = this.stage.scene;
    scene.add(view.mesh, lattices.object, bones.object, targets.object);
    this.applyDisplay();

    // Size and placement from the rest pose.
    const box = this.restBox(character);
    this.height = Math.max(1e-6, box.max.y - box.min.y);
    this.groundY = box.min.y;
    const cx = (box.min.x + box.max.x) / 2, cz = (box.min.z + box.max.z) / 2;
    this.stage.frame(this.height, this.groundY, cx, cz);
    this.characterShadow = this.stage.blobShadow(0.3 * this.height);
    this.characterShadow.position.x = cx;
    this.characterShadow.position.z = cz;
    scene.add(this.characterShadow);

    this.arms = findArms(character);
    this.reaches = this.arms.map((limb) => armReach(character, limb));
    this.restHands = character.limbs.map((_, i) => {
      const h = character.handPosition(this.tmp, i);
      return [h[0], h[1], h[2]] as [number, number, number];
    });
    this.groundTargets = character.limbs.map(() => null);
    this.focusLimb = this.arms[0] ?? 0;
    this.placeObjects();
    this.unsubscribe.push(
      character.on('reached', (limb) => this.grabber.reached(character, this.objects, limb)),
    );
    this.overlay.maxStretch = character.options.maxStretch;
    this.overlay.maxDistance = this.arms.length ? character.maxReach(this.arms[0]) : this.height;
    if (this.display.gpu) this.setRenderPath('gpu');
    this.startPool();
    this.playDefaultClip();
    this.onCharacterChanged?.();
  }

  /** The positions the character is drawn with: the pool's output while it runs, else the core's. */
  get drawnPositions(): Float32Array {
    return this.poolView?.positions ?? this.character.positions;
  }

  /**
   * Starts the deform pool for the current character when it qualifies
   * (DeformState); the page's thread deforms until the workers are ready.
   * Drops the previous character's pool first.
   */
  private startPool(): void {
    this.dropPool();
    const c = this.character, d = this.deform;
    d.choice = this.poolChoice;
    d.workers = this.poolWorkers ?? defaultWorkers();
    d.minVertices = this.poolChoice === 'on' ? 0 : DEFORM_POOL_DEFAULTS.minVertices;
    d.crossOriginIsolated = (globalThis as { crossOriginIsolated?: boolean }).crossOriginIsolated === true;
    d.reason = null;
    d.workerKernels = [];
    d.runs = 0;
    d.lastMs = 0;
    if (this.poolChoice === 'off' || c.vertexCount < d.minVertices) return;
    const why = poolUnavailable();
    if (why) {
      d.reason = why;
      this.onNotice?.(`${c.vertexCount} vertices on one thread: ${why}.`, 'info');
      return;
    }
    const request = ++this.poolRequest;
    d.path = 'starting';
    d.started++;
    const lost = (message: string) => {
      if (request !== this.poolRequest) return;
      this.dropPool();
      d.reason = `the worker threads failed: ${message}`;
      if (this.renderPath === 'cpu') this.installCPUView();
      this.onNotice?.(`${c.vertexCount} vertices on one thread: ${d.reason}`, 'error');
    };
    createBrowserDeformPool(c, d.workers, d.minVertices, lost).then(
      ({ pool, kernels }) => {
        if (request !== this.poolRequest || this.character !== c) { pool.close(); return; }
        d.workerKernels = kernels;
        this.poolView = new PoolView(c, pool);
        d.path = 'pool';
        d.parts = pool.threads;
        if (this.renderPath === 'cpu') this.installCPUView();
      },
      (e: unknown) => {
        if (request !== this.poolRequest) return;
        d.path = 'single';
        d.reason = `the worker threads failed: ${e instanceof Error ? e.message : String(e)}`;
        this.onNotice?.(`${c.vertexCount} vertices on one thread: ${d.reason}`, 'error');
      },
    );
  }

  /** Closes the pool (if any); the page's thread deforms again when the CPU view is (re)installed. */
  private dropPool(): void {
    this.poolRequest++;
    this.poolView?.pool.close();
    this.poolView = null;
    this.deform.path = 'single';
    this.deform.parts = 1;
  }

  /**
   * The character's own motion from the start: its idle clip (a clip named
   * 'idle', any case: the built-in character's, RobotExpressive's 'Idle'),
   * else none. Clicks then reach on top of it (the clip picker changes it).
   */
  playDefaultClip(): void {
    const c = this.character;
    const idle = c.clips.findIndex((k) => k.name.toLowerCase() === 'idle');
    if (idle >= 0) c.play(idle, { crossFade: 0 });
  }

  /**
   * Rebuilds the current character with another rig (the rig editor's live
   * preview): same model, materials, file and options; the rig's own
   * dynamics override the options they name. Throws (the old character stays)
   * when the core refuses the rig.
   */
  replaceRig(rig: RigDesc): void {
    const c = this.character;
    const d = rig.dynamics ?? {};
    const options = { ...c.options };
    if (d.maxStretch !== undefined) options.maxStretch = d.maxStretch;
    if (d.frequency !== undefined) options.frequency = d.frequency;
    if (d.dampingRatio !== undefined) options.dampingRatio = d.dampingRatio;
    if (d.integrator !== undefined) options.integrator = d.integrator;
    const next = new Character(c.model, rig, { ...options, cpuDeform: true }, this.source.vertexLists);
    next.moveBy(c.skeleton.rootMatrix[12] - next.skeleton.rootMatrix[12], c.skeleton.rootMatrix[13] - next.skeleton.rootMatrix[13], c.skeleton.rootMatrix[14] - next.skeleton.rootMatrix[14]);
    this.setCharacter(next, this.characterName, this.materials, this.source);
  }

  /**
   * Switches the view of the current character to the CPU or the GPU path.
   * The GPU view is built and compiled (`GPUCharacterMesh.compile`) before it
   * replaces the CPU one; when that fails the CPU view stays, `gpuError` and
   * a notice say why, and `display.gpu` goes back to false. Returns true when
   * `path` is the path drawn afterwards.
   */
  setRenderPath(path: RenderPath): boolean {
    if (path === this.renderPath) {
      this.display.gpu = path === 'gpu';
      return true;
    }
    const c = this.character;
    if (path === 'cpu') {
      this.installCPUView();
      return true;
    }
    const { scene, renderer, camera } = this.stage;
    const old = this.view.mesh;
    let view: GPUCharacterMesh | null = null;
    try {
      view = new GPUCharacterMesh(c, this.materials ?? undefined);
      view.update();
      scene.add(view.mesh);
      old.visible = false; // compile() compiles what is visible in the scene: the new view with this scene's lights and fog
      view.compile(renderer, scene, camera);
    } catch (e) {
      view?.dispose();
      old.visible = true;
      this.refuseGPU(e, 'cannot be used');
      return false;
    }
    this.view.dispose();
    this.view = view;
    this.renderPath = 'gpu';
    this.display.gpu = true;
    if (this.gpuError !== null) this.onNotice?.('Drawing on the GPU path (vertex shader).', 'info'); // in place of the last refusal
    this.gpuError = null;
    c.setOptions({ cpuDeform: false }); // the vertex shader deforms; the core keeps IK, springs and the skeleton
    this.applyDisplay();
    return true;
  }

  /** The CPU view in place of the current one (the core deforms again: its stale output is recomputed now, also while paused). */
  private installCPUView(): void {
    const c = this.character;
    const pv = this.poolView?.current ? this.poolView : null; // a pool for rebuilt lattices is replaced in draw()
    if (pv) {
      c.setOptions({ cpuDeform: false }); // the pool deforms (PoolView)
      pv.update();
    } else {
      c.setOptions({ cpuDeform: true });
      c.refresh();
    }
    const view = new CharacterMesh(pv ?? c, this.materials ?? undefined);
    this.view.dispose();
    this.view = view;
    this.stage.scene.add(view.mesh);
    this.renderPath = 'cpu';
    this.display.gpu = false;
    this.applyDisplay();
  }

  private refuseGPU(e: unknown, what: string): void {
    const text = e instanceof Error ? e.message : String(e);
    console.warn('elastic-ffd: GPU path', what, e);
    this.gpuError = text;
    this.display.gpu = false;
    // Shader logs can be long: the first lines say what failed.
    const lines = text.split('\n');
    const shown = lines.length > 8 ? `${lines.slice(0, 8).join('\n')}\n…` : text;
    this.onNotice?.(`GPU path ${what}, drawing on the CPU path: ${shown}`, 'error');
  }

  private measureHeight(character: Character): number {
    const b = this.restBox(character);
    return Math.max(1e-6, b.max.y - b.min.y);
  }

  private restBox(character: Character): THREE.Box3 {
    const p = character.positions;
    const box = new THREE.Box3();
    for (let i = 0; i < p.length; i += 3) box.expandByPoint(this.v3.set(p[i], p[i + 1], p[i + 2]));
    return box;
  }

  /** (Re)places the objects from the current reach of the arms. */
  placeObjects(): void {
    for (const o of this.objects) disposeSceneObject(o);
    this.objects = [];
    this.grabber.clear();
    // Reaches scale with the current maximum stretch (the panel may change it).
    const ms = this.character.options.maxStretch;
    const reaches = this.reaches.slice(0, 2).map((r) => {
      const el = r.maxStretch > 1 ? (r.maxReach - r.restReach) / (r.maxStretch - 1) : 0;
      return { ...r, maxStretch: ms, maxReach: r.restReach + (ms - 1) * el };
    });
    const ball = largeObject(reaches, this.height, this.groundY);
    for (const spec of [...placeObjects(reaches, this.height, this.groundY), ...(ball ? [ball] : [])]) {
      const o = createSceneObject(spec, this.stage, this.groundY);
      this.objects.push(o);
      this.stage.scene.add(o.group);
    }
  }

  applyDisplay(): void {
    const d = this.display;
    this.latticeHelper.visible = d.lattices;
    this.latticeHelper.options.showPoints = d.controlPoints;
    this.boneHelper.visible = d.skeleton;
    this.targetHelper.object.visible = d.targets;
    const m = this.view.material;
    for (const mat of Array.isArray(m) ? m : [m]) if ('wireframe' in mat) (mat as THREE.MeshStandardMaterial).wireframe = d.wireframe;
  }

  /** Advances one frame step while paused. */
  step(): void {
    this.pendingSteps++;
  }

  /** Releases every limb. */
  releaseAll(): void {
    this.character.limbs.forEach((l, i) => {
      if (l.target) this.character.reach(i, null);
    });
    for (const o of this.objects) this.letGo(o);
    this.groundTargets.fill(null);
  }

  /** The object is no longer reached for or held; a held one goes home to its stand. */
  private letGo(o: SceneObject): void {
    if (o.limbs.length) this.grabber.release(o);
    o.limb = -1; o.limbs = []; o.held = false;
  }

  /** The arm nearest to a point: distance from its own shoulder (rest pose; see arms.ts). */
  nearestArm(p: ArrayLike<number>): number {
    let best = this.arms[0] ?? 0, bestD = Infinity;
    for (const r of this.reaches) {
      const d = Math.hypot(r.root[0] - p[0], r.root[1] - p[1], r.root[2] - p[2]);
      if (d < bestD) { bestD = d; best = r.limb; }
    }
    return best;
  }

  private releaseLimb(limb: number): void {
    this.character.reach(limb, null);
    for (const o of this.objects) {
      if (!o.limbs.includes(limb)) continue;
      for (const l of o.limbs) if (l !== limb) this.character.reach(l, null); // a two-hand grip lets go with both
      this.letGo(o);
    }
    this.groundTargets[limb] = null;
  }

  /** The limb a click on `p` sends (see limbChoice). */
  limbFor(p: ArrayLike<number>): number {
    const prefer = this.limbChoice !== 'auto' && this.character.limbs.some((l) => limbRole(l.name) === this.limbChoice) ? this.limbChoice : 'auto';
    const limb = chooseLimb(this.character, p, { prefer });
    return limb >= 0 ? limb : this.nearestArm(p);
  }

  /**
   * Sends a limb to an object (both arms when `both`, or when the object is
   * marked large), or releases it if it is already the target.
   */
  clickObject(o: SceneObject, both = false): void {
    if (o.limbs.length) {
      this.releaseLimb(o.limbs[0]);
      return;
    }
    const grip = both || o.spec.large ? twoHandGrip(this.character, o.spec.position, 0.8 * o.spec.radius) : null;
    const limbs = grip ? grip.limbs : [this.limbFor(o.spec.position)];
    // The limbs let go of what they held and go straight for the new object.
    for (const other of this.objects) if (other.limbs.some((l) => limbs.includes(l))) this.releaseLimb(other.limbs.find((l) => limbs.includes(l))!);
    o.limbs = limbs.slice();
    o.limb = limbs[0];
    o.held = false;
    limbs.forEach((limb, k) => {
      this.groundTargets[limb] = null;
      this.character.reach(limb, grip ? grip.targets[k] : o.spec.position);
    });
    this.focusLimb = limbs[0];
    this.scenario = { target: grip ? [...grip.targets[0]] : [...o.spec.position], limb: limbs[0], what: o.spec.name };
  }

  /** The object under the pointer (client CSS px), or null. */
  objectAt(clientX: number, clientY: number): SceneObject | null {
    this.pointerRay(clientX, clientY);
    const hits = this.raycaster.intersectObjects(this.objects.map((o) => o.group), true);
    for (const h of hits) {
      let n: THREE.Object3D | null = h.object;
      while (n && n.userData.objectName === undefined) n = n.parent;
      const o = n ? this.objects.find((x) => x.spec.name === n!.userData.objectName) : undefined;
      if (o) return o;
    }
    return null;
  }

  /** Starts dragging the held object under the pointer (its arm follows); false when there is none. */
  startDrag(clientX: number, clientY: number): boolean {
    const o = this.objectAt(clientX, clientY);
    if (!o || !this.grabber.holds(o)) return false;
    return this.grabber.startDrag(o, this.character, this.stage.camera, this.ndc.x, this.ndc.y);
  }

  dragTo(clientX: number, clientY: number): void {
    this.pointerRay(clientX, clientY);
    this.grabber.dragTo(this.character, this.stage.camera, this.ndc.x, this.ndc.y);
  }

  private pointerRay(clientX: number, clientY: number): void {
    const rect = this.stage.renderer.domElement.getBoundingClientRect();
    this.ndc.set(((clientX - rect.left) / rect.width) * 2 - 1, -((clientY - rect.top) / rect.height) * 2 + 1);
    this.raycaster.setFromCamera(this.ndc, this.stage.camera);
  }

  clickGround(point: THREE.Vector3): void {
    if (this.character.limbs.some((l) => l.target !== null)) {
      this.releaseAll();
      return;
    }
    const p: Vec3 = [point.x, this.groundY + 0.03 * this.height, point.z];
    const limb = this.limbFor(p);
    this.groundTargets[limb] = p;
    this.character.reach(limb, p);
    this.focusLimb = limb;
    this.scenario = { target: [...p], limb, what: 'ground' };
  }

  /** What is under client (CSS px) coordinates: an object, else a point of the ground, else nothing. Acts on nothing. */
  pick(clientX: number, clientY: number): { object: SceneObject } | { ground: THREE.Vector3 } | null {
    const o = this.objectAt(clientX, clientY); // also casts the pointer's ray
    if (o) return { object: o };
    const g = this.raycaster.intersectObject(this.stage.ground, false)[0];
    return g ? { ground: g.point.clone() } : null;
  }

  /** Handles a click at client (CSS px) coordinates: picks an object (both arms with `both`), else the ground. */
  clickAt(clientX: number, clientY: number, both = false): string {
    const p = this.pick(clientX, clientY);
    if (p && 'object' in p) {
      this.clickObject(p.object, both);
      return p.object.spec.name;
    }
    if (p && 'ground' in p) {
      this.clickGround(p.ground);
      return 'ground';
    }
    return 'none';
  }

  /**
   * Advances the simulation by `dt` seconds in steps of at most SIM_STEP, each
   * sampled into the chart: on a slow renderer (a drawn frame every 0.25 s)
   * the release, the squash and the rebound are all simulated and charted,
   * and the springs never lose time to their sub-step cap (maxSubSteps x
   * fixedStep = 1/15 s per update).
   */
  private simulate(dt: number): void {
    const c = this.character;
    const n = Math.max(1, Math.ceil(dt / SIM_STEP - 1e-9));
    for (let k = 0; k < n; k++) {
      c.update(dt / n);
      if (k < n - 1) this.sampleChart();
    }
  }

  /** One chart sample of the focused limb: its stretch and the hand's distance to its target. */
  private sampleChart(): void {
    const c = this.character, f = this.focusLimb, limb = c.limbs[f];
    let dist = NaN;
    if (limb && limb.target) {
      const h = c.handPosition(this.tmp2, f);
      dist = Math.hypot(h[0] - limb.target[0], h[1] - limb.target[1], h[2] - limb.target[2]);
    }
    this.overlay.maxStretch = c.options.maxStretch;
    this.overlay.push(c.simTime, limb ? limb.stretch : 1, dist);
  }

  /** One frame: simulation (unless paused), views, overlay, render. `now` in ms (requestAnimationFrame time). */
  frame(now: number): void {
    const realDt = this.lastNow < 0 ? 1 / 60 : Math.max(0, (now - this.lastNow) / 1000);
    this.lastNow = now;
    this.frameMs += (Math.min(realDt, 1) * 1000 - this.frameMs) * 0.1;
    this.simulateFrame(Math.min(realDt, MAX_FRAME_DT));
    this.draw(now);
  }

  /**
   * Runs `frames` frames at once as the frame loop would run them (the
   * simulation advances unless paused; a pending single step is taken, one per
   * frame), drawing none of them: the next drawn frame shows the result. A
   * frame's step is `fixedDt`, else 1/60 s (there is no real frame time to
   * pass). This is what `window.elasticFFD.advance` calls: the browser tests
   * drive simulated time with it (and Playwright's clock, which stops the loop)
   * instead of waiting for frames on the wall clock.
   */
  advance(frames: number): void {
    for (let i = 0; i < frames; i++) this.simulateFrame(1 / 60);
  }

  /**
   * The per-frame work that is not drawing: the simulation step, the chart's
   * sample, the damped camera. `realDt` (s, capped) is the step when there is
   * no fixed step and no single step.
   */
  private simulateFrame(realDt: number): void {
    this.frames++;
    const c = this.character;
    const stepping = this.pendingSteps > 0;
    if (!this.paused || stepping) {
      const dt = this.fixedDt ?? (stepping ? 1 / 60 : realDt);
      if (stepping) this.pendingSteps--;
      const t0 = performance.now();
      this.simulate(dt);
      const t1 = performance.now();
      this.updateMs += (t1 - t0 - this.updateMs) * 0.1;
      this.grabber.frame(c, dt * c.options.timeScale);
    }
    // The chart takes a sample per frame, drawn or not (simulate() adds one per extra sub-step).
    this.sampleChart();
    // The orbit controls are damped: the camera moves on a little each frame after a drag.
    this.stage.controls.update();
  }

  /** The drawing part of one frame: views, helpers, overlay, render. `now` in ms. */
  private draw(now: number): void {
    const c = this.character;
    if (this.view instanceof GPUCharacterMesh) {
      try {
        this.view.update(); // a lattice rebuild (degree, selection) re-lays the textures here, and may be refused
      } catch (e) {
        this.installCPUView();
        this.refuseGPU(e, 'stopped');
      }
    }
    if (this.view instanceof CharacterMesh) {
      const pv = this.poolView;
      if (pv && !pv.current) {
        // the lattices or the colliders were rebuilt (degree, selection; colliders on/off, margin):
        // the page's thread deforms until a new pool is ready (the pool pushes the reaching limbs'
        // vertices out of the colliders in its workers too, bit for bit the page's thread)
        this.dropPool();
        this.installCPUView();
        this.startPool();
      } else if (pv && this.view.source === pv) {
        try {
          if (pv.update()) { this.deform.runs = pv.runs; this.deform.lastMs = pv.lastMs; }
        } catch (e) {
          // a worker died (the pool's spin gave up): back to the page's thread, saying why
          this.dropPool();
          this.deform.reason = `the worker threads failed: ${e instanceof Error ? e.message : String(e)}`;
          this.installCPUView();
          this.onNotice?.(`${c.vertexCount} vertices on one thread: ${this.deform.reason}`, 'error');
        }
      }
      this.view.sync();
    }
    this.editor?.frame();
    if (this.latticeHelper.visible) this.latticeHelper.update();
    if (this.boneHelper.visible) this.boneHelper.update();
    if (this.targetHelper.object.visible) this.targetHelper.update();
    for (const o of this.objects) styleSceneObject(o, now / 1000);
    this.onFrameDrawn?.();
    const st = this.stats;
    st.fps = 1000 / Math.max(1e-3, this.frameMs);
    st.frameMs = this.frameMs;
    st.updateMs = this.updateMs;
    st.vertices = c.positions.length / 3;
    st.deformedVertices = c.deformedVertexCount;
    st.lattices = c.lattices.length;
    st.simTime = c.simTime;
    st.paused = this.paused;
    st.characterName = this.characterName;
    st.path = this.renderPath;
    st.deformThreads = this.deform.parts;
    const d = this.deform;
    st.deformNote = d.path === 'starting' ? 'starting workers' : !d.reason ? null : !d.crossOriginIsolated ? 'page not cross-origin isolated' : 'workers failed';
    this.overlay.update(st, now);
    this.stage.renderer.render(this.stage.scene, this.stage.camera);
  }

  /** Screen position (CSS px, viewport) of a world point; NaN when behind the camera. */
  screenOf(p: ArrayLike<number>): [number, number] {
    const rect = this.stage.renderer.domElement.getBoundingClientRect();
    const v = this.v3.set(p[0], p[1], p[2]).project(this.stage.camera);
    if (v.z > 1) return [NaN, NaN];
    return [rect.left + ((v.x + 1) / 2) * rect.width, rect.top + ((1 - v.y) / 2) * rect.height];
  }
}
