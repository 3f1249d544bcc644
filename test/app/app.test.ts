/**
 * The web app in a real browser (Chromium, WebGL2 on SwiftShader), driven
 * with real mouse clicks at the objects' screen positions reported by
 * `window.elasticFFD.state()`. One server, one browser, one page for the whole
 * file. The page runs with `?dt=0.05` (a fixed simulated step per frame, so
 * the simulation does not depend on how fast SwiftShader renders) and `?aa=0`
 * (no antialiasing, for speed). Distances are scaled to the character:
 * 2 cm on a 1.6 m character is height / 80.
 * Screenshots of each moment go to test-output/.
 */
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import { existsSync } from 'node:fs';
import { join } from 'node:path';
import { browserAvailable, openApp, screenshot, state, waitForState, type Session } from '../helpers/browser.ts';
import { HAVE_MODELS, MODELS_DIR } from '../io/models.ts';
import type { AppState, ObjectState } from '../../app/inspect.ts';

const d = browserAvailable ? describe : describe.skip;

const dist = (a: number[], b: number[]) => Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);

d('web app in Chromium', () => {
  let s: Session;
  let scale = 1; // model units per "1.6 m"

  beforeAll(async () => {
    s = await openApp('?dt=0.05&aa=0');
    const st = await state<AppState>(s.page);
    scale = st.height / 1.6;
  }, 180_000);

  afterAll(async () => {
    await s?.close();
  });

  const object = (st: AppState, name: string): ObjectState => {
    const o = st.objects.find((x) => x.name === name);
    if (!o) throw new Error(`no object '${name}' in ${st.objects.map((x) => x.name).join(', ')}`);
    return o;
  };

  async function clickObject(name: string): Promise<AppState> {
    const st = await state<AppState>(s.page);
    const o = object(st, name);
    await s.page.mouse.click(o.screen[0], o.screen[1]);
    return st;
  }

  /** Releases everything with a click on the ground (a spot left of the character, near the bottom). */
  async function clickGround(): Promise<void> {
    const st = await state<AppState>(s.page);
    await s.page.mouse.click(st.viewport.width * 0.12, st.viewport.height * 0.92);
  }

  async function waitAtRest(limb: string, what: string): Promise<number> {
    const t0 = (await state<AppState>(s.page)).simTime;
    const st = await waitForState<AppState>(
      s.page,
      (x) => {
        const l = x.limbs.find((q) => q.name === limb)!;
        return l.target === null && Math.abs(l.stretch - 1) < 0.01 && dist(l.hand, l.restHand) < 0.01 * scale;
      },
      what,
    );
    return st.simTime - t0;
  }

  it('starts: the built-in character, six objects on screen, drawn, no errors', async () => {
    const st = await state<AppState>(s.page);
    expect(st.characterName).toMatch(/built-in/);
    expect(st.vertices).toBeGreaterThan(1000);
    expect(st.lattices).toBeGreaterThan(0);
    expect(st.limbs.filter((l) => l.arm).length).toBe(2);
    expect(st.objects.length).toBeGreaterThanOrEqual(6);
    for (const k of ['near', 'stretch', 'beyond'] as const) expect(st.objects.some((o) => o.kind === k)).toBe(true);
    expect(st.objects.filter((o) => o.kind === 'stretch').length).toBeGreaterThanOrEqual(2);
    for (const o of st.objects) {
      expect(o.screen[0]).toBeGreaterThan(0);
      expect(o.screen[0]).toBeLessThan(st.viewport.width);
      expect(o.screen[1]).toBeGreaterThan(0);
      expect(o.screen[1]).toBeLessThan(st.viewport.height);
    }
    expect(st.render.triangles).toBeGreaterThan(1000);
    await screenshot(s.page, 'app-start');
    expect(s.errors).toEqual([]);
  });

  it('an orbit drag that starts on an object is not a click', async () => {
    const o = object(await state<AppState>(s.page), 'apple');
    await s.page.mouse.move(o.screen[0], o.screen[1]);
    await s.page.mouse.down();
    await s.page.mouse.move(o.screen[0] + 15, o.screen[1] + 4, { steps: 4 });
    await s.page.mouse.move(o.screen[0] + 30, o.screen[1] + 8, { steps: 4 });
    await s.page.mouse.up();
    const after = await state<AppState>(s.page);
    expect(after.limbs.every((l) => l.target === null)).toBe(true);
    // The camera moved: the apple is elsewhere on screen.
    expect(dist([...object(after, 'apple').screen, 0], [...o.screen, 0])).toBeGreaterThan(3);
  });

  it('a nearby object: the nearer arm reaches it without stretching, holds it, and lets go', async () => {
    const before = await clickObject('apple');
    const apple = object(before, 'apple');
    const st = await waitForState<AppState>(s.page, (x) => object(x, 'apple').held, 'the apple to be held');
    const by = object(st, 'apple').targetedBy!;
    // The nearer arm: the apple is on the character's left (+X).
    expect(apple.position[0]).toBeGreaterThan(0);
    expect(by).toBe('arm.L');
    const limb = st.limbs.find((l) => l.name === by)!;
    expect(dist(limb.hand, apple.position)).toBeLessThan(0.02 * scale);
    expect(limb.stretch).toBeLessThan(1.05);
    await screenshot(s.page, 'reach-near');
    // Clicking it again releases it.
    await clickObject('apple');
    const t = await waitAtRest(by, 'the left arm back at rest');
    expect(t).toBeLessThan(3);
  });

  for (const name of ['gift', 'gem']) {
    it(`a far object (${name}) is reached only by stretching; a ground click releases it and the arm springs back within 3 s`, async () => {
      await clickObject(name);
      const st = await waitForState<AppState>(s.page, (x) => object(x, name).held, `the ${name} to be held`, 90_000);
      const o = object(st, name);
      const limb = st.limbs.find((l) => l.name === o.targetedBy)!;
      // Let the springs settle a little, then measure.
      const t0 = st.simTime;
      const later = await waitForState<AppState>(s.page, (x) => x.simTime > t0 + 1, 'one more simulated second');
      const l2 = later.limbs.find((l) => l.name === limb.name)!;
      expect(l2.stretch).toBeGreaterThan(1.3);
      expect(dist(l2.hand, o.position)).toBeLessThan(0.02 * scale);
      // Without stretch it could not get there: the target is beyond the chain's rest reach.
      expect(dist(o.position, l2.chainRoot)).toBeGreaterThan(l2.restReach);
      await screenshot(s.page, `reach-stretch-${name}`);
      await clickGround();
      const t = await waitAtRest(limb.name, `${limb.name} back at rest`);
      expect(t).toBeLessThan(3);
    });
  }

  it('the object beyond maximum stretch is not reached: the arm stops fully stretched', async () => {
    const st0 = await clickObject('balloon');
    const o = object(st0, 'balloon');
    expect(o.kind).toBe('beyond');
    const t0 = st0.simTime;
    const st = await waitForState<AppState>(s.page, (x) => x.simTime > t0 + 2, 'two simulated seconds', 90_000);
    const ob = object(st, 'balloon');
    expect(ob.targetedBy).not.toBeNull();
    expect(ob.held).toBe(false);
    const limb = st.limbs.find((l) => l.name === ob.targetedBy)!;
    const maxStretch = st.options.maxStretch as number;
    expect(limb.stretch).toBeGreaterThan(0.97 * maxStretch);
    expect(limb.stretch).toBeLessThanOrEqual(maxStretch * 1.01); // springs may still ring a little
    expect(dist(limb.hand, o.position)).toBeGreaterThan(0.05 * scale);
    // It points at it: the hand is on the segment from the chain root toward the balloon, nearly.
    const root = limb.chainRoot;
    const toTarget = [o.position[0] - root[0], o.position[1] - root[1], o.position[2] - root[2]];
    const toHand = [limb.hand[0] - root[0], limb.hand[1] - root[1], limb.hand[2] - root[2]];
    const cos = (toTarget[0] * toHand[0] + toTarget[1] * toHand[1] + toTarget[2] * toHand[2]) / (Math.hypot(...toTarget) * Math.hypot(...toHand));
    expect(cos).toBeGreaterThan(0.95);
    await screenshot(s.page, 'reach-beyond');
    await clickGround();
    await waitAtRest(limb.name, `${limb.name} back at rest`);
  });

  it('the lattice toggle draws the lattices; a new degree in the panel rebuilds them', async () => {
    const before = await state<AppState>(s.page);
    expect(before.display.lattices).toBe(false);
    const linesBefore = before.render.lines;
    await s.page.getByRole('checkbox', { name: 'show lattices' }).click();
    // renderer.info of the last frame: the lattice edges are line segments, the control points points.
    const st = await waitForState<AppState>(s.page, (x) => x.display.lattices && x.render.lines > linesBefore, 'lattice lines drawn');
    // The built-in rig: 3 lattices of degree (3, 2, 2): 4*3*3 = 36 points and 3*3*3 + 4*2*3 + 4*3*2 = 75 edges each.
    expect(st.lattices).toBe(3);
    expect(st.latticePoints).toBe(3 * 36);
    expect(st.render.lines - linesBefore).toBe(3 * 75);
    expect(st.render.points).toBe(st.latticePoints);
    await screenshot(s.page, 'lattices');
    // With the lattices shown, the left arm stretches for the gem: the forearm's lattice
    // follows (its control points move, coloured by displacement).
    await clickObject('gem');
    await waitForState<AppState>(s.page, (x) => object(x, 'gem').held, 'the gem held');
    const t1 = (await state<AppState>(s.page)).simTime;
    await waitForState<AppState>(s.page, (x) => x.simTime > t1 + 1, 'a simulated second');
    await screenshot(s.page, 'lattices-stretched');
    await clickObject('gem');
    await waitAtRest('arm.L', 'the left arm back at rest');
    // Degree along the bone 3 -> 5, typed into the panel: 6*3*3 = 54 points per lattice.
    const along = s.page.getByRole('textbox', { name: 'degree along bone' });
    await along.fill('5');
    await along.press('Enter');
    const rebuilt = await waitForState<AppState>(s.page, (x) => x.latticePoints === 3 * 54, 'lattices rebuilt at degree 5', 30_000);
    expect((rebuilt.options.degree as number[])[0]).toBe(5);
    expect(rebuilt.render.points).toBe(3 * 54);
    await along.fill('3');
    await along.press('Enter');
    await waitForState<AppState>(s.page, (x) => x.latticePoints === 3 * 36, 'lattices back at degree 3', 30_000);
    await s.page.getByRole('checkbox', { name: 'show lattices' }).click();
    await waitForState<AppState>(s.page, (x) => !x.display.lattices && x.render.lines === linesBefore, 'lattices hidden');
  });

  it('pauses, steps one frame at a time, and resumes', async () => {
    await s.page.getByRole('checkbox', { name: 'pause' }).click();
    const p = await waitForState<AppState>(s.page, (x) => x.paused, 'paused');
    const t = (await waitForState<AppState>(s.page, (x) => x.frames > p.frames + 3, 'frames while paused')).simTime;
    expect(t).toBe(p.simTime); // frames go on, simulated time does not
    await s.page.getByRole('button', { name: 'single step' }).click();
    const stepped = await waitForState<AppState>(s.page, (x) => x.simTime > t, 'one step');
    expect(stepped.simTime - t).toBeCloseTo(stepped.fixedDt ?? 1 / 60, 9);
    await s.page.getByRole('checkbox', { name: 'pause' }).click();
    const go = await waitForState<AppState>(s.page, (x) => !x.paused && x.simTime > stepped.simTime, 'running again');
    expect(go.paused).toBe(false);
  });

  it('follows a resize of the window', async () => {
    await s.page.setViewportSize({ width: 700, height: 500 });
    const st = await waitForState<AppState>(s.page, (x) => x.viewport.width === 700 && x.viewport.height === 500, 'the canvas resized');
    for (const o of st.objects) {
      expect(o.screen[0]).toBeGreaterThan(0);
      expect(o.screen[0]).toBeLessThan(700);
    }
    const size = await s.page.evaluate(() => {
      const c = document.querySelector('#app canvas') as HTMLCanvasElement;
      return [c.width, c.height, devicePixelRatio];
    });
    expect(size[0]).toBe(Math.round(700 * Math.min(size[2], 2)));
    expect(size[1]).toBe(Math.round(500 * Math.min(size[2], 2)));
    await s.page.setViewportSize({ width: 1000, height: 700 });
    await waitForState<AppState>(s.page, (x) => x.viewport.width === 1000, 'the canvas resized back');
  });

  it('a bad file dropped on the page shows a message, and the app keeps running', async () => {
    const before = await state<AppState>(s.page);
    await s.page.evaluate(() => {
      const bytes = new Uint8Array(256);
      for (let i = 0; i < bytes.length; i++) bytes[i] = (i * 73 + 11) & 255;
      const dt = new DataTransfer();
      dt.items.add(new File([bytes], 'bad.glb', { type: 'model/gltf-binary' }));
      const canvas = document.querySelector('#app canvas')!;
      canvas.dispatchEvent(new DragEvent('dragenter', { dataTransfer: dt, bubbles: true, cancelable: true }));
      canvas.dispatchEvent(new DragEvent('drop', { dataTransfer: dt, bubbles: true, cancelable: true }));
    });
    const st = await waitForState<AppState>(s.page, (x) => x.message?.kind === 'error', 'an error message');
    expect(st.message!.text).toMatch(/bad\.glb/);
    expect(st.message!.text).toMatch(/not a glTF file/);
    expect(await s.page.locator('#message').isVisible()).toBe(true);
    expect(st.characterName).toBe(before.characterName);
    await waitForState<AppState>(s.page, (x) => x.frames > st.frames + 5 && x.simTime > st.simTime, 'more frames');
    await screenshot(s.page, 'bad-file');
  });

  it('a glTF file with nothing to animate shows why, and keeps the character', async () => {
    const before = await state<AppState>(s.page);
    // Valid glTF 2.0, one empty node: no mesh, no skin.
    const gltf = JSON.stringify({ asset: { version: '2.0' }, scene: 0, scenes: [{ nodes: [0] }], nodes: [{ name: 'empty' }] });
    await s.page.setInputFiles('#file-input', { name: 'empty.gltf', mimeType: 'model/gltf+json', buffer: Buffer.from(gltf) });
    const st = await waitForState<AppState>(s.page, (x) => x.message?.kind === 'error' && /empty\.gltf/.test(x.message.text) && !x.loading, 'an error message for empty.gltf');
    expect(st.message!.text).toMatch(/Cannot use empty\.gltf/);
    expect(st.characterName).toBe(before.characterName);
    expect(st.vertices).toBe(before.vertices);
    await waitForState<AppState>(s.page, (x) => x.frames > st.frames + 5, 'more frames');
  });

  const cesium = join(MODELS_DIR, 'CesiumMan.glb');
  (HAVE_MODELS && existsSync(cesium) ? it : it.skip)('a real .glb (CesiumMan) loads, is auto-rigged, and reaches like the built-in one', async () => {
    await s.page.setInputFiles('#file-input', cesium);
    const st = await waitForState<AppState>(s.page, (x) => x.characterName === 'CesiumMan' && !x.loading, 'CesiumMan loaded', 30_000);
    expect(st.vertices).toBe(3273);
    expect(st.limbs.filter((l) => l.arm).length).toBe(2);
    expect(st.objects.length).toBeGreaterThanOrEqual(6);
    const k = st.height / 1.6;
    const near = st.objects.find((o) => o.kind === 'near')!;
    await s.page.mouse.click(near.screen[0], near.screen[1]);
    const held = await waitForState<AppState>(s.page, (x) => x.objects.find((o) => o.name === near.name)!.held, `${near.name} held by CesiumMan`);
    const limb = held.limbs.find((l) => l.name === held.objects.find((o) => o.name === near.name)!.targetedBy)!;
    expect(dist(limb.hand, near.position)).toBeLessThan(0.02 * k);
    await screenshot(s.page, 'cesium-man');
  }, 120_000);
});
