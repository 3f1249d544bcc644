/**
 * Issue 12 in a real browser: the rig editor (make a leg elastic, change a
 * lattice degree, paint a selection, save the rig, reload it, reach with it;
 * the saved file is the CLI's rig: same lattices from `inspect --rig`), a
 * two-hand reach of the large ball, and grab / carry / release of an object
 * with real mouse drags. The page runs with a fixed simulated step per
 * frame (`?dt=0.05`) and is driven (Playwright's clock paused; the waits and
 * `step` run its frames), so nothing depends on how fast SwiftShader draws.
 * Distances scale with the character: 2 cm on a 1.6 m character.
 */
import { afterAll, beforeAll, describe, expect, it, vi } from 'vitest';
import { mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { browserAvailable, openApp, screenshot, state, step, waitForState, type Session } from '../helpers/browser.ts';
import type { AppState } from '../../app/inspect.ts';
import { main } from '../../cli/main.ts';
import { createBuiltinCharacter } from '../../src/core/builtin/index.ts';
import { formatRig } from '../../src/core/rig/rig-format.ts';
import { parseRig } from '../../src/core/rig/rigfile.ts';

const d = browserAvailable ? describe : describe.skip;
const dist = (a: number[], b: number[]) => Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);

d('authoring in the app (Chromium)', () => {
  let s: Session;
  let scale = 1;
  let dir: string;

  beforeAll(async () => {
    dir = mkdtempSync(join(tmpdir(), 'effd-author-'));
    s = await openApp('?dt=0.05&aa=0', undefined, { driven: true });
    const st = await state<AppState>(s.page);
    scale = st.height / 1.6;
    expect(st.kernels).toBe('wasm'); // main.ts compiles the WebAssembly SIMD kernels before the first character
    await s.page.locator('#rig-editor > .lil-title').click(); // open the editor's panel
    await step(s.page, 3); // lil-gui opens a folder over two animation frames (the page's, paused but for step)
  }, 180_000);

  afterAll(async () => {
    await s?.close();
    if (dir) rmSync(dir, { recursive: true, force: true });
  });

  /** The message bar may cover the middle of the scene: dismiss it (a click on it does) before clicking there. */
  async function clearMessage(): Promise<void> {
    // An info message hides itself after 5 s of page time (a driven page's clock moves 16 ms a drawn frame).
    const m = s.page.locator('#message');
    if (await m.isVisible()) await m.click({ timeout: 2000 }).catch(() => {});
  }
  const select = (name: string, value: string) => s.page.getByRole('combobox', { name }).selectOption(value);
  const button = (name: string) => s.page.getByRole('button', { name, exact: true }).click();

  it('makes a leg elastic, changes its lattice degree, paints its selection, saves, reloads and reaches with it', { timeout: 150_000 }, async () => {
    await s.page.getByRole('checkbox', { name: 'edit the rig' }).check();
    await select('new limb: from bone', 'thigh.L');
    await select('down to bone', 'foot.L');
    await select('stretching bone', 'shin.L');
    await button('add limb');
    let st = await waitForState<AppState>(s.page, (x) => x.limbs.some((l) => l.name === 'foot.L'), 'the new leg limb');
    expect(st.editor!.rig.limbs.find((l) => l.name === 'foot.L')).toEqual({ name: 'foot.L', chain: ['thigh.L', 'shin.L', 'foot.L'], elastic: ['shin.L'] });

    await select('lattice on bone', 'shin.L');
    const along = s.page.getByRole('textbox', { name: 'lattice degree along' });
    await along.fill('4');
    await along.press('Enter');
    st = await waitForState<AppState>(s.page, (x) => x.editor!.rig.lattices.find((l) => l.bone === 'shin.L')?.degree[0] === 4, 'the shin lattice at degree 4 along');

    // Paint: erase with the brush at the middle of the shin's selection.
    const before = st.editor!.lattices.find((l) => l.bone === 'shin.L')!;
    await s.page.getByRole('checkbox', { name: 'paint vertices' }).check();
    await s.page.getByRole('checkbox', { name: 'brush erases' }).check();
    await clearMessage();
    await s.page.mouse.move(before.screen[0], before.screen[1]);
    await s.page.mouse.down();
    await s.page.mouse.move(before.screen[0] + 6, before.screen[1] + 6, { steps: 3 });
    await s.page.mouse.up();
    st = await waitForState<AppState>(s.page, (x) => (x.editor!.lattices.find((l) => l.bone === 'shin.L')?.vertices ?? 0) < before.vertices, 'fewer vertices on the shin after erasing');
    const painted = st.editor!.rig.lattices.find((l) => l.bone === 'shin.L')!;
    expect(painted.selection.mode).toBe('list');
    await s.page.getByRole('checkbox', { name: 'brush erases' }).uncheck();
    await s.page.getByRole('checkbox', { name: 'paint vertices' }).uncheck();
    await screenshot(s.page, 'app-editor-leg');

    // Save: the download is the rig file; it passes the CLI's schema check and is byte-stable.
    const [download] = await Promise.all([s.page.waitForEvent('download'), button('save rig.json')]);
    const file = join(dir, 'rig.json');
    await download.saveAs(file);
    const text = readFileSync(file, 'utf8');
    const model = createBuiltinCharacter();
    const parsed = parseRig(JSON.parse(text), { names: model.skeleton.names, parents: model.skeleton.parents }, file, { vertexCount: model.mesh.positions.length / 3 });
    expect(formatRig(parsed)).toBe(text);
    // ... and the CLI builds the same character from it: the same lattices with the same vertex counts.
    const out: string[] = [];
    const log = vi.spyOn(console, 'log').mockImplementation((...a) => { out.push(a.join(' ')); });
    try {
      expect(await main(['inspect', '--rig', file, '--json'])).toBe(0);
    } finally {
      log.mockRestore();
    }
    const cli = JSON.parse(out.join('\n')) as { lattices: { bone: string; vertices: number }[] };
    expect(cli.lattices.map((l) => [l.bone, l.vertices])).toEqual(st.editor!.lattices.map((l) => [l.bone, l.vertices]));

    // Reload: the built-in character (its own rig), then the saved file through the file chooser.
    await button('built-in character');
    await waitForState<AppState>(s.page, (x) => !x.limbs.some((l) => l.name === 'foot.L'), 'the built-in rig back');
    const [chooser] = await Promise.all([s.page.waitForEvent('filechooser'), button('load rig.json…')]);
    await chooser.setFiles(file);
    st = await waitForState<AppState>(s.page, (x) => x.limbs.some((l) => l.name === 'foot.L') && x.editor!.rig.lattices.find((l) => l.bone === 'shin.L')?.degree[0] === 4, 'the saved rig loaded');
    expect(st.editor!.lattices.map((l) => [l.bone, l.vertices])).toEqual(cli.lattices.map((l) => [l.bone, l.vertices]));

    // Reach with it: 'a click sends' legs; click the ground ahead of the left foot.
    await select('a click sends', 'legs');
    const leg = st.limbs.find((l) => l.name === 'foot.L')!;
    const ground: number[] = [leg.chainRoot[0] + 0.05 * scale, st.groundY, leg.chainRoot[2] + 0.55 * leg.restReach];
    const screen = await s.page.evaluate((p) => (window as any).elasticFFD.screenOf(p), ground) as [number, number];
    await clearMessage();
    await s.page.mouse.click(screen[0], screen[1]);
    st = await waitForState<AppState>(s.page, (x) => {
      const l = x.limbs.find((q) => q.name === 'foot.L')!;
      return l.target !== null && dist(l.hand, l.target) < 0.02 * scale;
    }, 'the leg reaching the ground point');
    await screenshot(s.page, 'app-editor-leg-reach');
    await button('release all');
  });

  it('reaches the large ball with both hands, each at its side, both arms stretched', async () => {
    await button('built-in character');
    // a frame drawn with the new objects: the click picks what the last drawn frame placed (a driven page draws only when stepped)
    await step(s.page, 1);
    let st = await waitForState<AppState>(s.page, (x) => x.objects.some((o) => o.name === 'ball') && x.limbs.every((l) => l.target === null), 'the ball on its stand');
    const ball = st.objects.find((o) => o.name === 'ball')!;
    await clearMessage();
    await s.page.mouse.click(ball.screen[0], ball.screen[1]);
    st = await waitForState<AppState>(s.page, (x) => x.objects.find((o) => o.name === 'ball')!.held, 'both hands on the ball');
    const held = st.objects.find((o) => o.name === 'ball')!;
    expect(held.limbs.sort()).toEqual(['arm.L', 'arm.R']);
    for (const name of ['arm.L', 'arm.R']) {
      const l = st.limbs.find((q) => q.name === name)!;
      expect(dist(l.hand, l.target!)).toBeLessThan(0.02 * scale);
      expect(l.stretch).toBeGreaterThan(1.1);
      // each hand on its own side of the ball (the left one on +X)
      expect(Math.sign(l.hand[0] - ball.position[0])).toBe(name === 'arm.L' ? 1 : -1);
    }
    await screenshot(s.page, 'app-two-hands');
    await s.page.mouse.click(ball.screen[0], ball.screen[1]); // release
    await waitForState<AppState>(s.page, (x) => x.limbs.every((l) => l.target === null), 'the ball released');
  });

  it('grabs the gem, carries it along a drag with the hand on it, and lets it go home', async () => {
    let st = await state<AppState>(s.page);
    const gem = st.objects.find((o) => o.name === 'gem')!;
    await clearMessage();
    await s.page.mouse.click(gem.screen[0], gem.screen[1]);
    st = await waitForState<AppState>(s.page, (x) => x.objects.find((o) => o.name === 'gem')!.held, 'the gem in the hand');
    const limb = st.objects.find((o) => o.name === 'gem')!.targetedBy!;
    // Drag it: pointer down on the held gem, move in small steps, checking the hand stays on it.
    const start = st.objects.find((o) => o.name === 'gem')!.screen;
    await s.page.mouse.move(start[0], start[1]);
    await s.page.mouse.down();
    let worst = 0;
    for (let k = 1; k <= 12; k++) {
      await s.page.mouse.move(start[0] - 6 * k, start[1] + 3 * k);
      const x = await step<AppState>(s.page, 2); // two frames (0.1 s) of the carry after each move
      const o = x.objects.find((q) => q.name === 'gem')!;
      const h = x.limbs.find((q) => q.name === limb)!.hand;
      worst = Math.max(worst, dist(h, o.current));
    }
    await s.page.mouse.up();
    st = await waitForState<AppState>(s.page, (x) => {
      const l = x.limbs.find((q) => q.name === limb)!;
      return dist(l.hand, l.target!) < 0.02 * scale;
    }, 'the hand at the carried goal');
    const carried = st.objects.find((o) => o.name === 'gem')!;
    expect(worst).toBeLessThan(0.02 * scale); // the object rides on the hand all along
    expect(dist(carried.current, carried.position)).toBeGreaterThan(0.05 * scale); // it moved off its stand
    expect(st.limbs.find((q) => q.name === limb)!.target![0]).toBeLessThan(gem.position[0]); // dragged left on screen: -X
    await screenshot(s.page, 'app-carry');
    // Release: a click on the held gem; it goes back to its stand, the arm springs back.
    const now = st.objects.find((o) => o.name === 'gem')!.screen;
    await s.page.mouse.click(now[0], now[1]);
    st = await waitForState<AppState>(s.page, (x) => {
      const o = x.objects.find((q) => q.name === 'gem')!;
      return !o.held && o.limbs.length === 0 && dist(o.current, o.position) < 1e-6 * scale;
    }, 'the gem back on its stand');
    expect(st.limbs.find((q) => q.name === limb)!.target).toBeNull();
  });

  it('saved a rig and vertex list the CLI reads (a vertex list file round-trip)', async () => {
    await select('lattice on bone', 'forearm.L');
    const [download] = await Promise.all([s.page.waitForEvent('download'), button('save vertex list')]);
    const file = join(dir, 'forearm.L.vertices.json');
    await download.saveAs(file);
    const list = JSON.parse(readFileSync(file, 'utf8')) as { bone: string; vertices: number[] };
    const st = await state<AppState>(s.page);
    expect(list.bone).toBe('forearm.L');
    expect(list.vertices.length).toBe(st.editor!.lattices.find((l) => l.bone === 'forearm.L')!.vertices);
    writeFileSync(join(dir, 'rig-list.json'), JSON.stringify({ limbs: st.editor!.rig.limbs, lattices: [{ bone: 'forearm.L', selection: { mode: 'list', file: 'forearm.L.vertices.json' } }] }));
    const out: string[] = [];
    const log = vi.spyOn(console, 'log').mockImplementation((...a) => { out.push(a.join(' ')); });
    try {
      expect(await main(['inspect', '--rig', join(dir, 'rig-list.json'), '--json'])).toBe(0);
    } finally {
      log.mockRestore();
    }
    expect(JSON.parse(out.join('\n')).lattices.find((l: { bone: string }) => l.bone === 'forearm.L').vertices).toBe(list.vertices.length);
  });
});
