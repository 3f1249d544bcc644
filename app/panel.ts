/**
 * The control panel (lil-gui). Controls of Character options take their range,
 * step, labels and tooltip from the options schema (src/core/options/). Folders: dynamics (frequency, damping, integrator,
 * maximum stretch, volume preservation), lattices (degree per axis: rebuilds
 * them; vertex selection mode), display toggles, time (slow motion, pause,
 * single step, reset; the GPU path toggle), the clip picker (clip-panel.ts), loading a .glb file, and baking the current scenario
 * to a .glb download (bake.ts).
 */
import GUI from 'lil-gui';
import { type CharacterOptions, CHARACTER_OPTIONS, MAX_DEGREE, type OptionSpec } from 'elastic-ffd/core';
import type { ElasticApp } from './app.ts';
import type { BakeSettings } from './bake.ts';
import { addClipFolder } from './clip-panel.ts';

export interface PanelHooks {
  /** Opens the file picker. */
  pickFile(): void;
  /** Reloads the built-in character. */
  builtin(): void;
  /** Bakes the current scenario and downloads it (BakeController.bake). */
  bake(): void;
  /** The Bake folder's values (hold, duration, fps), edited in place. */
  bakeSettings: BakeSettings;
}

export function createPanel(app: ElasticApp, hooks: PanelHooks): GUI {
  const gui = new GUI({ title: 'elastic-ffd' });
  gui.domElement.id = 'panel';
  const ui = {
    frequency: 0, dampingRatio: 0, integrator: 'verlet' as CharacterOptions['integrator'], maxStretch: 0, volumePreservation: true,
    along: 3, across1: 2, across2: 2, selection: 'rig' as CharacterOptions['selection'],
    slowMotion: 1,
  };
  const set = (o: Partial<CharacterOptions>) => {
    try {
      app.character.setOptions(o);
    } catch (e) {
      window.dispatchEvent(new CustomEvent('elastic-ffd:error', { detail: e instanceof Error ? e.message : String(e) }));
    }
  };

  // Controls of Character options come from the options schema (src/core/options/character.ts):
  // slider range, step, labels of an enum's values, the label and the tooltip.
  type Key = 'frequency' | 'dampingRatio' | 'integrator' | 'maxStretch' | 'volumePreservation' | 'selection' | 'timeScale';
  const option = (folder: GUI, key: Key, uiKey: keyof typeof ui = key as keyof typeof ui) => {
    const s = CHARACTER_OPTIONS[key] as OptionSpec;
    let c;
    if (s.type === 'enum') c = folder.add(ui, uiKey, Object.fromEntries(s.values.map((v, i) => [s.labels?.[i] ?? v, v])));
    else if (s.type === 'number' || s.type === 'integer') {
      const r = s.ui ?? { min: s.min ?? 0, max: s.max ?? 1, step: 0.01 };
      c = folder.add(ui, uiKey, r.min, r.max, r.step);
    } else c = folder.add(ui, uiKey);
    c.domElement.title = s.doc;
    return c.name(s.label ?? key).onChange((v: never) => set({ [key]: v }));
  };

  const dyn = gui.addFolder('Dynamics');
  const cFreq = option(dyn, 'frequency');
  const cDamp = option(dyn, 'dampingRatio');
  const cInt = option(dyn, 'integrator');
  const cMax = option(dyn, 'maxStretch');
  const cVol = option(dyn, 'volumePreservation');
  dyn.add({ place: () => app.placeObjects() }, 'place').name('re-place objects for this stretch');

  const lat = gui.addFolder('Lattices');
  const degree = () => set({ degree: [ui.along, ui.across1, ui.across2] });
  const cAlong = lat.add(ui, 'along', 1, MAX_DEGREE, 1).name('degree along bone').onFinishChange(degree);
  const cA1 = lat.add(ui, 'across1', 1, MAX_DEGREE, 1).name('degree across (1)').onFinishChange(degree);
  const cA2 = lat.add(ui, 'across2', 1, MAX_DEGREE, 1).name('degree across (2)').onFinishChange(degree);
  const cSel = option(lat, 'selection');

  const show = gui.addFolder('Display');
  const d = app.display;
  // The control points are drawn with the lattices: that toggle does something only while they are shown.
  const points = { enable: (_on: boolean) => {} };
  show.add(d, 'lattices').name('show lattices').onChange(() => { points.enable(d.lattices); app.applyDisplay(); });
  const cPoints = show.add(d, 'controlPoints').name('show control points').onChange(() => app.applyDisplay());
  points.enable = (on) => { cPoints.enable(on); };
  points.enable(d.lattices);
  show.add(d, 'skeleton').name('show skeleton').onChange(() => app.applyDisplay());
  show.add(d, 'targets').name('show IK targets').onChange(() => app.applyDisplay());
  show.add(d, 'wireframe').name('wireframe').onChange(() => app.applyDisplay());
  // listen(): the app turns it back off when the GPU path cannot be used (the reason goes to #message).
  show.add(d, 'gpu').name('GPU path (vertex shader)').listen().onChange((v: boolean) => app.setRenderPath(v ? 'gpu' : 'cpu'));

  const time = gui.addFolder('Time');
  const cSlow = option(time, 'timeScale', 'slowMotion');
  time.add(app, 'paused').name('pause').listen();
  time.add({ step: () => app.step() }, 'step').name('single step');
  time.add({ release: () => app.releaseAll() }, 'release').name('release all');
  time.add({ reset: () => { app.releaseAll(); app.character.reset(); } }, 'reset').name('reset pose');

  const refreshClips = addClipFolder(gui, app);

  const file = gui.addFolder('Character');
  file.add(hooks, 'pickFile').name('load .glb file…');
  file.add(hooks, 'builtin').name('built-in character');

  const bake = gui.addFolder('Bake');
  bake.add(hooks.bakeSettings, 'hold', 0, 20, 0.1).name('hold (s)');
  bake.add(hooks.bakeSettings, 'duration', 0.5, 30, 0.1).name('duration (s)');
  bake.add(hooks.bakeSettings, 'fps', 1, 120, 1).name('fps');
  bake.add(hooks, 'bake').name('download scenario as .glb');

  /** Reads the current character's options into the controls. */
  const refresh = () => {
    const o = app.character.options;
    ui.frequency = o.frequency;
    ui.dampingRatio = o.dampingRatio;
    ui.integrator = o.integrator;
    ui.maxStretch = o.maxStretch;
    ui.volumePreservation = o.volumePreservation;
    ui.selection = o.selection;
    ui.slowMotion = o.timeScale;
    const first = app.character.lattices[0];
    const dg = o.degree ?? (first ? first.volume.degree : [3, 2, 2]);
    ui.along = dg[0];
    ui.across1 = dg[1];
    ui.across2 = dg[2];
    for (const c of [cFreq, cDamp, cInt, cMax, cVol, cAlong, cA1, cA2, cSel, cSlow]) c.updateDisplay();
    refreshClips();
  };
  refresh();
  app.onCharacterChanged = refresh;
  return gui;
}
