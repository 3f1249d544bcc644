/**
 * Issue 11 in the browser (Chromium, WebGL2 on SwiftShader): the default view
 * tells the story. One page at 1280x800 with `?dt=0.05&aa=0` (a fixed
 * simulated step per frame), driven: Playwright's clock is paused and the
 * waits run frames themselves (test/helpers/browser.ts), so what the tests
 * see is in simulated time only, whatever SwiftShader's speed or the load.
 * - the default view: objects beside the character (none on screen over the
 *   torso), labelled near / stretch / out of reach, a cursor and a hint that
 *   say what a click does; screenshot test-output/story-default-view.png;
 * - clicking the object that needs the most stretch: the forearm, elbow to
 *   hand joint on screen (state().limbs[i].joints), is >= 1.5x its rest
 *   length; screenshot test-output/story-stretched-reach.png;
 * - after the release the readout and the chart go below 1 (the squash);
 * - "show control points" is only enabled while the lattices are shown;
 * - a .gltf without its .bin is reported as the CLI reports it.
 */
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import { readFileSync } from 'node:fs';
import { browserAvailable, openApp, screenshot, state, waitForState, type Session } from '../helpers/browser.ts';
import { HAVE_MODELS, MODELS_DIR } from '../io/models.ts';
import type { AppState, LimbState } from '../../app/inspect.ts';

const d = browserAvailable ? describe : describe.skip;

/** Screen length of the limb's forearm: elbow (the chain's next-to-last joint) to hand (the last). */
function forearmOnScreen(l: LimbState): number {
  const j = l.joints, a = j[j.length - 2].screen, b = j[j.length - 1].screen;
  return Math.hypot(a[0] - b[0], a[1] - b[1]);
}

d('issue 11: the scene tells the story', () => {
  let s: Session;
  beforeAll(async () => {
    s = await openApp('?dt=0.05&aa=0', { width: 1280, height: 800 }, { driven: true });
    await waitForState<AppState>(s.page, (x) => x.ready && x.frames > 2 && x.objects.length > 0, 'the app drawing the built-in character');
  }, 180_000);
  afterAll(async () => { await s?.close(); });

  it('default view: objects beside the torso, labelled, none overlapping; the cursor and hint say what a click does', async () => {
    const st = await state<AppState>(s.page);
    // the chain joints are exposed, world and screen
    for (const l of st.limbs) {
      expect(l.joints.map((j) => j.name)).toEqual(['spine', 'chest', `shoulder.${l.name.slice(-1)}`, `upperarm.${l.name.slice(-1)}`, `forearm.${l.name.slice(-1)}`, `hand.${l.name.slice(-1)}`]);
      for (const j of l.joints) expect([...j.world, ...j.screen].every(Number.isFinite)).toBe(true);
    }
    // the torso on screen: between the two shoulders, from the shoulders down to the hips
    const sh = st.limbs.map((l) => l.joints[2].screen);
    const x0 = Math.min(sh[0][0], sh[1][0]), x1 = Math.max(sh[0][0], sh[1][0]);
    const top = Math.min(sh[0][1], sh[1][1]);
    const hip = st.limbs[0].joints[0].screen[1]; // the spine joint
    // (the large ball of the two-hand grip, issue 12, is meant to be held in front of the chest)
    for (const o of st.objects.filter((x) => x.name !== 'ball')) {
      const inTorso = o.screen[0] > x0 && o.screen[0] < x1 && o.screen[1] > top && o.screen[1] < hip + 0.5 * (hip - top);
      expect(inTorso, `${o.name} at ${o.screen} is in front of the torso (${x0}..${x1}, ${top}..${hip})`).toBe(false);
      // its pedestal (a pole down to the ground) does not cross the torso either: the object is beside it
      expect(o.screen[0] < x0 || o.screen[0] > x1, `${o.name}'s pole crosses the torso on screen`).toBe(true);
    }
    for (let i = 0; i < st.objects.length; i++) for (let k = 0; k < i; k++) {
      const a = st.objects[i], b = st.objects[k];
      expect(Math.hypot(a.position[0] - b.position[0], a.position[1] - b.position[1], a.position[2] - b.position[2])).toBeGreaterThan(2 * Math.max(a.radius, b.radius));
    }
    // labels
    const labels = await s.page.$$eval('.object-label', (els) => els.map((e) => ({ name: (e as HTMLElement).dataset.object, text: e.textContent, hidden: (e as HTMLElement).hidden })));
    expect(labels.length).toBe(st.objects.length);
    for (const o of st.objects) {
      const l = labels.find((x) => x.name === o.name)!;
      expect(l.hidden).toBe(false);
      expect(l.text).toBe(o.kind === 'near' ? 'near' : o.kind === 'stretch' ? `stretch ×${o.plannedStretch.toFixed(1)}` : 'out of reach');
    }
    // hover: the cursor and the hint
    const gem = st.objects.find((o) => o.kind === 'stretch')!;
    await s.page.mouse.move(gem.screen[0], gem.screen[1]);
    expect(await s.page.$eval('#viewport', (c) => (c as HTMLElement).style.cursor)).toBe('pointer');
    expect(await s.page.$eval('#click-hint', (e) => e.textContent)).toMatch(new RegExp(`^click: arm\\.[LR] reaches for the ${gem.name} \\(needs a stretch of about ×\\d\\.\\d\\)$`));
    await waitForState<AppState>(s.page, (x) => x.frames > st.frames + 1, 'a frame drawn after the hover');
    expect(await s.page.$eval(`.object-label[data-object="${gem.name}"]`, (e) => (e as HTMLElement).dataset.hover)).toBe('1');
    await s.page.mouse.move(st.viewport.width * 0.64, st.viewport.height * 0.9); // the ground, right of the character (the rig editor panel is bottom left)
    expect(await s.page.$eval('#viewport', (c) => (c as HTMLElement).style.cursor)).toBe('crosshair');
    expect(await s.page.$eval('#click-hint', (e) => e.textContent)).toMatch(/^click: reach toward this point of the ground/);
    await screenshot(s.page, 'story-default-view');
    // the chart has axis values
    const ms = st.options.maxStretch as number;
    expect(st.chart.axis.labels).toEqual([st.chart.axis.stretchLo.toFixed(1), "1", ((1 + ms) / 2).toFixed(1), ms.toFixed(1)]);
    expect(st.chart.axis.stretchLo).toBeLessThan(1);
  }, 120_000);

  it('the object that needs the most stretch: the forearm is >= 1.5x its rest length on screen; after release the readout and the chart show the squash', async () => {
    const st = await state<AppState>(s.page);
    const target = st.objects.filter((o) => o.kind === 'stretch').sort((a, b) => b.plannedStretch - a.plannedStretch)[0];
    const before = st.limbs.map(forearmOnScreen);
    await s.page.mouse.click(target.screen[0], target.screen[1]);
    const held = await waitForState<AppState>(s.page, (x) => x.objects.find((o) => o.name === target.name)!.held, `the hand on the ${target.name}`);
    const i = held.limbs.findIndex((l) => l.name === held.objects.find((o) => o.name === target.name)!.targetedBy);
    const t0 = held.simTime;
    const st2 = await waitForState<AppState>(s.page, (x) => x.simTime > t0 + 1, 'one second of holding (the wobble settles)');
    const ratio = forearmOnScreen(st2.limbs[i]) / before[i];
    console.log(`[story] ${target.name}: planned stretch ${target.plannedStretch.toFixed(2)}, stretch ${st2.limbs[i].stretch.toFixed(3)}, forearm on screen ${before[i].toFixed(1)} -> ${forearmOnScreen(st2.limbs[i]).toFixed(1)} px (x${ratio.toFixed(2)})`);
    expect(st2.limbs[i].stretch).toBeGreaterThan(1.5);
    expect(ratio).toBeGreaterThanOrEqual(1.5);
    await s.page.mouse.move(5, 5);
    await screenshot(s.page, 'story-stretched-reach');
    // release it (click it again): the spring-back squashes the forearm below its rest length
    const cur = await state<AppState>(s.page);
    const o = cur.objects.find((x) => x.name === target.name)!;
    await s.page.mouse.click(o.screen[0], o.screen[1]);
    const r0 = (await state<AppState>(s.page)).simTime;
    const after = await waitForState<AppState>(s.page, (x) => x.simTime > r0 + 1.2, 'the spring-back after the release');
    expect(after.chart.minStretch, 'the chart shows the squash').toBeLessThan(0.97);
    expect(after.chart.minStretch).toBeGreaterThanOrEqual(after.chart.axis.stretchLo); // and it is on the chart's axis
    // the chart holds every simulated step (dt 0.05: one sample a frame, none skipped)
    expect(after.chart.samples).toBeGreaterThanOrEqual(Math.floor((after.chart.to - after.chart.from) / 0.05));
  }, 180_000);

  it('"show control points" does something only while the lattices are shown', async () => {
    const points = s.page.getByRole('checkbox', { name: 'show control points' });
    const lattices = s.page.getByRole('checkbox', { name: 'show lattices' });
    expect(await lattices.isChecked()).toBe(false);
    expect(await points.isDisabled()).toBe(true);
    await lattices.check();
    expect(await points.isDisabled()).toBe(false);
    const st = await waitForState<AppState>(s.page, (x) => x.display.lattices && x.latticePoints > 0, 'lattices drawn with their points');
    expect(st.display.controlPoints).toBe(true);
    await lattices.uncheck();
    expect(await points.isDisabled()).toBe(true);
  });

  it.skipIf(!HAVE_MODELS)('a .gltf without its .bin: the cause, in the CLI\'s words; SimpleSkin\'s objects do not overlap', async () => {
    const json = JSON.parse(readFileSync(`${MODELS_DIR}/SimpleSkin.gltf`, 'utf8'));
    json.buffers[0].uri = 'SimpleSkin0.bin';
    await s.page.setInputFiles('#file-input', { name: 'SimpleSkin.gltf', mimeType: 'model/gltf+json', buffer: Buffer.from(JSON.stringify(json)) });
    const st = await waitForState<AppState>(s.page, (x) => x.message?.kind === 'error', 'the loader error');
    expect(st.message!.text).toContain("SimpleSkin.gltf: buffers[0].uri: cannot read buffer 'SimpleSkin0.bin'");
    expect(st.characterName).toBe('built-in character');
    // the real SimpleSkin (one limb, a 1 x 2 strip): six objects, apart
    await s.page.setInputFiles('#file-input', { name: 'SimpleSkin.glb', mimeType: 'model/gltf-binary', buffer: readFileSync(`${MODELS_DIR}/SimpleSkin.glb`) });
    const ss = await waitForState<AppState>(s.page, (x) => x.characterName === 'SimpleSkin' && x.objects.length > 0, 'SimpleSkin loaded');
    for (let i = 0; i < ss.objects.length; i++) for (let k = 0; k < i; k++) {
      const a = ss.objects[i], b = ss.objects[k];
      const dd = Math.hypot(a.position[0] - b.position[0], a.position[1] - b.position[1], a.position[2] - b.position[2]);
      expect(dd, `${a.name} and ${b.name}`).toBeGreaterThan(2 * Math.max(a.radius, b.radius));
    }
    await screenshot(s.page, 'story-simpleskin');
  }, 120_000);
});
