/**
 * Entry of the web app: builds the stage, the built-in character, the panel,
 * the overlay, picking, file drop and the `window.elasticFFD` inspector, then
 * runs the frame loop. See docs/app.md.
 */
import { BUILTIN_RIG, createBuiltinCharacter, Character, initWasmKernels } from 'elastic-ffd/core';
import { CLICK_SLOP_PX, ElasticApp } from './app.ts';
import { BakeController } from './bake.ts';
import { checkGltfBytes } from './gltf-check.ts';
import { createInspector, type Inspector } from './inspect.ts';
import { ObjectLabels } from './labels.ts';
import { RenderQuality, isSoftwareRenderer } from './quality.ts';
import { MessageBar, Overlay } from './overlay.ts';
import { createPanel } from './panel.ts';
import { ForcesUI } from './forces.ts';
import { parseParams } from './params.ts';
import { createStage } from './stage.ts';
import { RigEditor } from './editor.ts';

declare global {
  interface Window {
    elasticFFD: Inspector;
  }
}

const container = document.getElementById('app')!;
const message = new MessageBar(document.body);
message.element.addEventListener('click', () => message.clear());
const status = { ready: false, loading: false };
const { params, errors } = parseParams(location.search);

function describe(e: unknown): string {
  return e instanceof Error ? e.message : String(e);
}

async function start(): Promise<void> {
  // The WebAssembly SIMD kernels: Chromium's main thread refuses to compile
  // them synchronously, so the jobs would run the JS kernels until this has
  // resolved. Where WebAssembly SIMD is missing it resolves to null and the
  // JS kernels run (src/core/wasm/runtime.ts).
  await initWasmKernels().catch(() => null);
  let stage;
  try {
    // A software renderer (SwiftShader, llvmpipe) draws 1-5 fps at 1280x800 with
    // antialiasing: start without it there (quality.ts), unless ?aa= says otherwise.
    // ?aa= given: the drawing quality is as asked, fixed (no adaptation either; the browser tests use it).
    const fixedQuality = new URLSearchParams(location.search).has('aa');
    const aa = fixedQuality ? params.antialias : params.antialias && !isSoftwareRenderer();
    stage = createStage(container, aa);
  } catch (e) {
    message.show(`WebGL2 is not available in this browser: ${describe(e)}`, 'error');
    return;
  }
  const overlay = new Overlay(document.body);
  const app = new ElasticApp(stage, overlay);
  app.fixedDt = params.fixedDt;
  app.paused = params.paused;
  app.display.gpu = params.gpu; // setCharacter then tries the GPU path
  app.poolChoice = params.pool; // worker threads for big characters (deform-pool.ts)
  app.poolWorkers = params.workers;
  app.onNotice = (text, kind) => message.show(text, kind);
  const baker = new BakeController(app, message);
  const inspector = createInspector(app, message, status, baker);
  Object.defineProperty(window, 'elasticFFD', { value: inspector, writable: false, configurable: false, enumerable: true });

  // ?segments= / ?forearmRings=: the built-in mesh's density (createBuiltinCharacter checks them)
  let builtinOptions = params.builtin;
  const loadBuiltin = () => {
    let model;
    try {
      model = createBuiltinCharacter(builtinOptions);
    } catch (e) {
      message.show(`${describe(e)}; using the default built-in character`, 'error');
      builtinOptions = {};
      model = createBuiltinCharacter();
    }
    app.setCharacter(new Character(model, BUILTIN_RIG), 'built-in character');
  };
  loadBuiltin();

  // ---- files: drop on the page, or the file input
  const input = document.getElementById('file-input') as HTMLInputElement;
  const dropZone = document.getElementById('drop-zone')!;
  const loadFile = async (file: File) => {
    if (status.loading) return;
    status.loading = true;
    message.show(`Loading ${file.name}…`, 'info');
    try {
      const bytes = await file.arrayBuffer();
      checkGltfBytes(bytes, file.name);
      const { characterFromFile } = await import('./loader.ts');
      const loaded = await characterFromFile(bytes, file.name);
      const gpu = app.display.gpu;
      app.setCharacter(loaded.character, loaded.name, loaded.materials, { file: { name: file.name, bytes } });
      const c = loaded.character;
      const text = `Loaded ${file.name}: ${c.positions.length / 3} vertices, ${c.lattices.length} lattices, ${c.limbs.length} reaching limbs.`;
      const notes = [...loaded.notes];
      if (gpu && app.renderPath !== 'gpu') notes.push(`GPU path cannot be used for it, drawing on the CPU path: ${app.gpuError ?? 'unknown reason'}`);
      message.show(notes.length ? `${text}\n${notes.join('\n')}` : text, notes.length ? 'error' : 'info');
    } catch (e) {
      console.error(e);
      message.show(`Cannot use ${file.name}: ${describe(e)}\nThe previous character is still here.`, 'error');
    } finally {
      status.loading = false;
      input.value = '';
    }
  };
  input.addEventListener('change', () => {
    const f = input.files?.[0];
    if (f) void loadFile(f);
  });
  let dragDepth = 0;
  window.addEventListener('dragenter', (e) => {
    e.preventDefault();
    dragDepth++;
    dropZone.hidden = false;
  });
  window.addEventListener('dragleave', () => {
    dragDepth = Math.max(0, dragDepth - 1);
    if (dragDepth === 0) dropZone.hidden = true;
  });
  window.addEventListener('dragover', (e) => e.preventDefault());
  window.addEventListener('drop', (e) => {
    e.preventDefault();
    dragDepth = 0;
    dropZone.hidden = true;
    const f = e.dataTransfer?.files?.[0];
    if (f) void loadFile(f);
    else message.show('Nothing to load: drop a .glb file.', 'error');
  });

  let gui: ReturnType<typeof createPanel> | null = null;
  let editor: RigEditor | null = null;
  if (params.ui) {
    gui = createPanel(app, {
      pickFile: () => input.click(),
      builtin: () => {
        const gpu = app.display.gpu;
        loadBuiltin();
        if (!(gpu && app.renderPath !== 'gpu')) message.show('Built-in character.', 'info'); // else the GPU refusal stays shown
      },
      bake: () => void baker.bake(),
      bakeSettings: baker.settings,
    });
    editor = new RigEditor(app, { notice: (text, kind) => message.show(text, kind) });
    const panelRefresh = app.onCharacterChanged;
    const ed = editor;
    app.onCharacterChanged = () => { panelRefresh?.(); ed.sync(); };
  }
  app.editor = editor;
  window.addEventListener('elastic-ffd:error', (e) => message.show(String((e as CustomEvent).detail), 'error'));
  // ---- gravity, wind, pokes and colliders (issue 10: forces.ts)
  const forces = new ForcesUI(app, gui);
  const panelRefresh = app.onCharacterChanged;
  app.onCharacterChanged = () => { panelRefresh?.(); forces.apply(); };
  forces.apply();

  // ---- picking: a click is a pointer that moved < CLICK_SLOP_PX; more is an orbit drag,
  // or, starting on an object a hand holds, a carry (the arm follows the pointer).
  // Shift-click sends both arms (shift-click on the character pokes it). While the rig editor paints, the pointer paints.
  const canvas = stage.renderer.domElement;
  let down: { x: number; y: number; id: number; carry: boolean } | null = null;
  canvas.addEventListener('pointerdown', (e) => {
    if (e.button !== 0) return;
    if (editor?.pointerDown(e)) return;
    const carry = app.startDrag(e.clientX, e.clientY);
    if (carry) stage.controls.enabled = false;
    down = { x: e.clientX, y: e.clientY, id: e.pointerId, carry };
  });
  canvas.addEventListener('pointermove', (e) => {
    if (editor?.pointerMove(e)) return;
    if (down?.carry && e.pointerId === down.id) app.dragTo(e.clientX, e.clientY);
  });
  canvas.addEventListener('pointerup', (e) => {
    if (editor?.pointerUp(e)) return;
    if (!down || e.pointerId !== down.id) return;
    const moved = Math.hypot(e.clientX - down.x, e.clientY - down.y);
    if (down.carry) { app.grabber.endDrag(); stage.controls.enabled = true; }
    down = null;
    // shift-click on the character itself (no object in front) pokes it (forces.ts); elsewhere it sends both arms
    if (moved < CLICK_SLOP_PX && !(e.shiftKey && forces.pokeAt(e.clientX, e.clientY))) app.clickAt(e.clientX, e.clientY, e.shiftKey);
  });
  canvas.addEventListener('pointercancel', () => {
    if (down?.carry) { app.grabber.endDrag(); stage.controls.enabled = true; }
    down = null;
  });

  // ---- labels, hover and the cursor: what a click will do (labels.ts)
  const labels = new ObjectLabels(document.body, app);
  const quality = new URLSearchParams(location.search).has('aa') ? null : new RenderQuality(stage);
  app.onFrameDrawn = () => { labels.update(); quality?.frame(performance.now()); };
  canvas.addEventListener('pointermove', (e) => { if (!down) labels.pointer(canvas, e.clientX, e.clientY); });
  canvas.addEventListener('pointerleave', () => labels.leave(canvas));

  // ---- resize and high-DPI
  const onResize = () => stage.resize();
  window.addEventListener('resize', onResize);
  new ResizeObserver(onResize).observe(container);

  for (const e of errors) message.show(e, 'error');
  if (params.model) {
    fetch(params.model)
      .then((r) => {
        if (!r.ok) throw new Error(`HTTP ${r.status}`);
        return r.blob();
      })
      .then((b) => loadFile(new File([b], params.model!.split('/').pop() || 'model.glb')))
      .catch((e) => message.show(`Cannot fetch ${params.model}: ${describe(e)}`, 'error'));
  }

  let failed = false;
  stage.renderer.setAnimationLoop((now) => {
    if (failed) return;
    try {
      app.frame(now);
      forces.update();
      status.ready = true;
    } catch (e) {
      failed = true;
      console.error(e);
      message.show(`The simulation stopped: ${describe(e)}`, 'error');
    }
  });
}

void start();
