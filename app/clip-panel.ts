/**
 * The panel's Animation folder: the clip picker (every clip of the loaded
 * model, or none), its speed, the cross-fade time of the next change, and a
 * pause of the clip's clock alone (the reach and the springs go on). Clicks
 * reach on top of whatever plays. Rebuilt on each character change.
 */
import type GUI from 'lil-gui';
import type { Controller } from 'lil-gui';
import type { ElasticApp } from './app.ts';

const NONE = '(none: rest pose)';

export function addClipFolder(gui: GUI, app: ElasticApp): () => void {
  const folder = gui.addFolder('Animation');
  folder.domElement.id = 'clip-panel';
  const ui = { clip: NONE, speed: 1, crossFade: 0.25, hold: false };
  let picker: Controller | null = null;
  const report = (e: unknown): void => {
    window.dispatchEvent(new CustomEvent('elastic-ffd:error', { detail: e instanceof Error ? e.message : String(e) }));
  };
  const pick = (name: string): void => {
    try {
      const c = app.character;
      if (name === NONE) c.stop(ui.crossFade);
      else c.play(name, { crossFade: ui.crossFade, speed: ui.speed });
      ui.hold = false;
      hold.updateDisplay();
    } catch (e) { report(e); }
  };
  const speed = folder.add(ui, 'speed', -2, 2, 0.05).name('speed').onChange((v: number) => {
    try { app.character.setClipSpeed(v); } catch (e) { report(e); }
  });
  folder.add(ui, 'crossFade', 0, 2, 0.05).name('cross-fade (s)');
  const hold = folder.add(ui, 'hold').name('freeze clip').onChange((v: boolean) => (v ? app.character.pause() : app.character.resume()));

  /** Reads the current character's clips and state into the controls. */
  return () => {
    const c = app.character;
    picker?.destroy();
    ui.clip = c.clip ?? NONE;
    picker = folder.add(ui, 'clip', [NONE, ...c.clips.map((k) => k.name)]).name(`clip (${c.clips.length})`).onChange(pick);
    picker.domElement.classList.add('clip-picker');
    ui.speed = c.clipSpeed;
    ui.hold = c.paused;
    speed.updateDisplay();
    hold.updateDisplay();
  };
}
