/**
 * The web app in a real browser (Chromium, WebGL2 on SwiftShader), driven
 * with real mouse clicks at the objects' screen positions reported by
 * `window.elasticFFD.state()`. One server, one browser (the run's shared ones,
 * test/helpers/browser.ts), one page for the whole file. The page runs with
 * `?dt=0.05` (a fixed simulated step per frame) and `?aa=0` (no antialiasing,
 * for speed), and it is driven: Playwright's clock is paused, so the app draws
 * no frame and fires no timer by itself; the tests run frames with `step` and
 * `waitForState` (the app's `window.elasticFFD.advance` and one frame of its
 * own loop), so what they see does not depend on how fast SwiftShader renders
 * or how loaded the machine is, and every wait is bounded in simulated time.
 * Distances are scaled to the character: 2 cm on a 1.6 m character is
 * height / 80. Screenshots of each moment go to test-output/.
 *
 * The GPU path (Display toggle, `?gpu=1`) is checked against the CPU path
 * image for image: the same paused pose screenshotted on both (the page's own
 * overlay elements hidden), compared pixel by pixel.
 *
 * The Forces folder (gravity, wind, body colliders, a poke) runs last on the
 * main page, on the built-in character (issue 10, app/forces.ts).
 *
 * The Bake folder's downloads are captured with Playwright and checked with
 * the Khronos glTF validator and by reading the GLB's JSON chunk. The paused
 * tab coming back runs on a second page (real frame times: the frame time the
 * paused clock gives it) in the same browser.
 */
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import { existsSync } from 'node:fs';
import { createRequire } from 'node:module';
import { join } from 'node:path';
import type { Download, Page } from 'playwright-core';
import { browserAvailable, canvasShot, diffImages, openApp, pumpUntil, screenshot, state, step, waitForState, type RgbaImage, type Session } from '../helpers/browser.ts';
import { HAVE_MODELS, MODELS_DIR } from '../io/models.ts';
import type { AppState, ObjectState } from '../../app/inspect.ts';
import { MAX_FRAME_DT } from '../../app/params.ts';
import { SCENARIO_DEFAULTS } from '../../src/core/character/scenario.ts';

/** The Khronos validator (npm gltf-validator ships no type declarations), loaded as test/bake/bake.test.ts does. */
interface ValidatorReport { issues: { numErrors: number; numWarnings: number; messages: { code: string; pointer: string; severity: number; message: string }[] } }
const { validateBytes } = createRequire(import.meta.url)('gltf-validator') as { validateBytes(data: Uint8Array, options?: { maxIssues?: number }): Promise<ValidatorReport> };

/** The JSON chunk of a GLB (glTF 2.0 binary: 12-byte header, then a JSON chunk), parsed. */
interface GltfJson {
  /** The bake's record (top-level `extras`, where gltf-transform writes the root's extras). */
  extras?: { elasticFFD?: { scenario: { target: number[]; limb: string; hold: number; duration: number; fps: number }; summary: { reached: boolean } } };
  accessors: { count: number; max?: number[]; min?: number[] }[];
  meshes: { primitives: { targets?: unknown[]; material?: number }[]; extras?: { targetNames?: string[] } }[];
  animations?: { name?: string; channels: { sampler: number; target: { node?: number; path: string } }[]; samplers: { input: number; output: number }[] }[];
  materials?: { name?: string; pbrMetallicRoughness?: { baseColorTexture?: { index: number } } }[];
  textures?: unknown[];
  images?: unknown[];
}
function glbJson(bytes: Uint8Array): GltfJson {
  const v = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  if (v.getUint32(0, true) !== 0x46546c67) throw new Error('not a GLB: no "glTF" magic');
  if (v.getUint32(4, true) !== 2) throw new Error(`GLB version ${v.getUint32(4, true)}`);
  if (v.getUint32(8, true) !== bytes.byteLength) throw new Error(`GLB length field ${v.getUint32(8, true)} != file size ${bytes.byteLength}`);
  const len = v.getUint32(12, true);
  if (v.getUint32(16, true) !== 0x4e4f534a) throw new Error('first GLB chunk is not JSON');
  return JSON.parse(new TextDecoder().decode(bytes.subarray(20, 20 + len))) as GltfJson;
}

/** Reads a captured download's bytes (a stream: `path()` is not available from the shared browser, which is connected to). */
async function downloadedBytes(d: Download): Promise<Uint8Array> {
  const chunks: Buffer[] = [];
  for await (const c of await d.createReadStream()) chunks.push(c as Buffer);
  return new Uint8Array(Buffer.concat(chunks));
}

/** Every number in a limb's state is finite (hand, target, stretch, rest data). */
function limbsFinite(st: AppState): boolean {
  return st.limbs.every((l) => [...l.hand, ...(l.target ?? []), l.stretch, ...l.chainRoot, l.restReach, l.maxReach].every(Number.isFinite)) && Number.isFinite(st.simTime);
}

const d = browserAvailable ? describe : describe.skip;

const dist = (a: number[], b: number[]) => Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);

// Generous per-test limits: they are safety nets for a loaded machine (the steps are bounded in
// simulated frames; what takes wall time is SwiftShader drawing and the bake worker's CPU work).
d('web app in Chromium', { timeout: 240_000 }, () => {
  let s: Session;
  let scale = 1; // model units per "1.6 m"

  beforeAll(async () => {
    s = await openApp('?dt=0.05&aa=0', { width: 1000, height: 700 }, { driven: true });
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
    // An info message clears itself after 5 s of page time, which a driven page may never
    // reach: dismiss it (a click) so that it does not cover the spot.
    if (st.message) await s.page.locator('#message').click();
    // The spot: left of the character near the bottom, where the 3D view is not covered by a panel.
    const [x, y] = await s.page.evaluate(([w, h]) => {
      for (let yy = 0.92 * h; yy > 0.6 * h; yy -= 8) if (document.elementFromPoint(0.12 * w, yy) instanceof HTMLCanvasElement) return [0.12 * w, yy];
      return [0.12 * w, 0.92 * h];
    }, [st.viewport.width, st.viewport.height]);
    await s.page.mouse.click(x, y);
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

  const gpuToggle = () => s.page.getByRole('checkbox', { name: 'GPU path (vertex shader)' });
  const pauseBox = () => s.page.getByRole('checkbox', { name: 'pause' });

  /** Types a degree along the bone into the panel and waits for the rebuild. */
  async function setDegreeAlong(n: number): Promise<AppState> {
    const along = s.page.getByRole('textbox', { name: 'degree along bone' });
    await along.fill(String(n));
    await along.press('Enter');
    return waitForState<AppState>(s.page, (x) => (x.options.degree as number[] | null)?.[0] === n, `lattices rebuilt at degree ${n} along the bone`);
  }

  /**
   * Screenshots of one paused pose on the current path, then on the other one
   * (switched with the Display toggle), each taken a few frames after the
   * state settled. Returns both images and the states they were taken at.
   */
  async function bothPaths(name: string): Promise<{ first: RgbaImage; second: RgbaImage; a: AppState; b: AppState }> {
    const p = s.page;
    if (!(await state<AppState>(p)).paused) await pauseBox().click();
    const paused = await waitForState<AppState>(p, (x) => x.paused, 'paused');
    const a = await waitForState<AppState>(p, (x) => x.frames > paused.frames + 2, 'frames while paused');
    const first = await canvasShot(p, `${name}-${a.render.path}`);
    await gpuToggle().click();
    const switched = await waitForState<AppState>(p, (x) => x.render.path !== a.render.path, 'the other path');
    const b = await waitForState<AppState>(p, (x) => x.frames > switched.frames + 2, 'frames on the other path');
    const second = await canvasShot(p, `${name}-${b.render.path}`);
    return { first, second, a, b };
  }

  /** The GPU and the CPU images of one pose: at most 1 pixel in 10,000 differs by more than 8 of 255 in a channel. */
  function expectSameImage(first: RgbaImage, second: RgbaImage): void {
    const d = diffImages(first, second, 8);
    expect(first.width).toBeGreaterThan(0);
    expect(d.differing).toBeLessThanOrEqual(Math.floor(d.pixels * 1e-4));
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
    expect(st.render.path).toBe('cpu');
    expect(st.options.cpuDeform).toBe(true);
    // Served with COOP/COEP (app/vite.config.ts): cross-origin isolated, SharedArrayBuffer there, and everything loaded.
    expect(await s.page.evaluate(() => [crossOriginIsolated, typeof SharedArrayBuffer])).toEqual([true, 'function']);
    await screenshot(s.page, 'app-start');
    expect(s.errors).toEqual([]);
  });

  // (moved from test/app/pool.test.ts, which opened a page of its own for it: this page is the
  // same default built-in character on the same isolated server with the default workers option)
  it('the default built-in character (2,682 vertices) stays on the page\'s thread, with no reason to give', async () => {
    const st = await step<AppState>(s.page, 2);
    expect(st.vertices).toBe(2682);
    expect(st.deform).toMatchObject({ path: 'single', parts: 1, reason: null, crossOriginIsolated: true, minVertices: 50_000 });
    expect(await s.page.evaluate(() => (window as unknown as { elasticFFD: { deformCheck(): unknown } }).elasticFFD.deformCheck())).toBeNull();
  });

  it('the Bake folder starts at the scenario defaults; with no target yet the button says so and downloads nothing', async () => {
    const p = s.page;
    // lil-gui number controllers are a text box and a slider, named by their label.
    expect(Number(await p.getByRole('textbox', { name: 'hold (s)' }).inputValue())).toBe(SCENARIO_DEFAULTS.hold);
    expect(Number(await p.getByRole('textbox', { name: 'duration (s)' }).inputValue())).toBe(SCENARIO_DEFAULTS.duration);
    expect(Number(await p.getByRole('textbox', { name: 'fps' }).inputValue())).toBe(SCENARIO_DEFAULTS.fps);
    const downloads: Download[] = [];
    const onDownload = (d: Download) => downloads.push(d);
    p.on('download', onDownload);
    try {
      const before = await state<AppState>(p);
      expect(before.limbs.every((l) => l.target === null)).toBe(true);
      await p.getByRole('button', { name: 'download scenario as .glb' }).click();
      const st = await waitForState<AppState>(p, (x) => /Nothing to bake/.test(x.message?.text ?? ''), 'the no-target message');
      expect(st.message!.text).toMatch(/click an object/);
      // Give a download every chance to appear: ten more frames.
      await waitForState<AppState>(p, (x) => x.frames > st.frames + 10, 'ten more frames');
      expect(downloads).toEqual([]);
      expect((await state<AppState>(p)).lastBake).toBeNull();
    } finally {
      p.off('download', onDownload);
    }
  });

  it('an orbit drag that starts on an object is not a click', async () => {
    const o = object(await state<AppState>(s.page), 'apple');
    await s.page.mouse.move(o.screen[0], o.screen[1]);
    await s.page.mouse.down();
    await s.page.mouse.move(o.screen[0] + 15, o.screen[1] + 4, { steps: 4 });
    await s.page.mouse.move(o.screen[0] + 30, o.screen[1] + 8, { steps: 4 });
    await s.page.mouse.up();
    const up = await state<AppState>(s.page);
    expect(up.limbs.every((l) => l.target === null)).toBe(true);
    // The orbit controls are damped: frames carry the camera on (by a factor 0.88 a
    // frame), then it stops; 300 frames leave less than 1e-16 of the drag to come.
    const after = await step<AppState>(s.page, 300);
    expect(after.limbs.every((l) => l.target === null)).toBe(true);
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

  /**
   * Clicks the Bake button and returns the captured download, the state once
   * the bake is done, and the simulated time the live character advanced
   * between the click and the download. No frame runs meanwhile (a worker bake
   * needs none), unless `pumpClock`: a bake on the page waits for a page timer
   * (to let its message paint), so the page's clock is run, a frame at a time,
   * until the download comes.
   */
  async function bakeDownload(p: Page, pumpClock = false): Promise<{ download: Download; bytes: Uint8Array; st: AppState; simDuring: number }> {
    const before = await state<AppState>(p);
    const downloaded = p.waitForEvent('download', { timeout: 200_000 }); // the worker's bake is real CPU work
    await p.getByRole('button', { name: 'download scenario as .glb' }).click();
    const download = pumpClock ? await pumpUntil(p, downloaded) : await downloaded;
    const atDownload = await state<AppState>(p);
    const bytes = await downloadedBytes(download);
    const st = await waitForState<AppState>(p, (x) => x.lastBake?.status === 'done' && x.lastBake.fileName === download.suggestedFilename() && x.lastBake.bytes === bytes.byteLength, 'the bake done', { timeoutMs: 200_000 });
    return { download, bytes, st, simDuring: atDownload.simTime - before.simTime };
  }

  it('a stretched reach baked from the panel: a valid .glb of this target and limb, with animation and morph targets, while the live arm keeps holding', async () => {
    const p = s.page;
    // Shorter than the defaults (fewer frames to bake): 1 s held, 3 s in all, 30 keys per second.
    for (const [name, value] of [['hold (s)', '1'], ['duration (s)', '3'], ['fps', '30']] as const) {
      const box = p.getByRole('textbox', { name });
      await box.fill(value);
      await box.press('Enter');
    }
    await clickObject('gem');
    const held = await waitForState<AppState>(p, (x) => object(x, 'gem').held, 'the gem held', 90_000);
    const gem = object(held, 'gem');
    const limb = gem.targetedBy!;
    const { download, bytes, st, simDuring } = await bakeDownload(p);
    expect(download.suggestedFilename()).toBe('elastic-ffd-built-in-character.glb');
    const b = st.lastBake!;
    expect(b.bytes).toBe(bytes.byteLength);
    expect(b.inWorker).toBe(true);
    expect(st.message!.text).toMatch(new RegExp(`Baked ${limb.replace('.', '\\.')} reaching for the gem: ${b.frames} frames, ${b.morphTargets} morph targets, [\\d,]+ kB`));

    // The Khronos validator: no errors.
    const report = await validateBytes(bytes, { maxIssues: 20 });
    expect(report.issues.messages.filter((m) => m.severity === 0).map((m) => `${m.code} ${m.pointer}: ${m.message}`)).toEqual([]);
    expect(report.issues.numErrors).toBe(0);

    // What the file says: the scenario of this click, at the panel's settings.
    const json = glbJson(bytes);
    const sc = json.extras!.elasticFFD!.scenario;
    expect(sc.limb).toBe(limb);
    expect(dist(sc.target, gem.position)).toBeLessThan(1e-6 * scale);
    expect([sc.hold, sc.duration, sc.fps]).toEqual([1, 3, 30]);
    // The scenario's animation first, with a key per frame (3 s at 30 fps: 91 keys, 0 to 3 s), bone channels
    // and morph weights; then the built-in character's own clips, unchanged.
    expect(json.animations!.map((a) => a.name)).toEqual(['reach', ...st.animation.clips]);
    const anim = json.animations![0];
    const input = json.accessors[anim.samplers[0].input];
    expect(input.count).toBe(3 * 30 + 1);
    expect(input.max![0]).toBeCloseTo(3, 5);
    expect(b.frames).toBe(input.count);
    expect(anim.channels.some((c) => c.target.path === 'rotation')).toBe(true);
    expect(anim.channels.some((c) => c.target.path === 'weights')).toBe(true);
    const targets = json.meshes[0].primitives[0].targets ?? [];
    expect(targets.length).toBeGreaterThan(0);
    expect(targets.length).toBe(b.morphTargets);
    expect(json.extras!.elasticFFD!.summary.reached).toBe(true);

    // The live character was not used for the bake: no frame ran while the worker baked (the
    // page's clock is paused), and its simulated time did not move; it still holds the gem.
    expect(simDuring).toBe(0);
    const after = object(st, 'gem');
    expect(after.held).toBe(true);
    expect(after.targetedBy).toBe(limb);
    const l = st.limbs.find((x) => x.name === limb)!;
    expect(dist(l.hand, gem.position)).toBeLessThan(0.02 * scale);
    await clickObject('gem');
    await waitAtRest(limb, `${limb} back at rest`);
  });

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
    // The built-in rig: 3 lattices of degree (4, 2, 2) (LATTICE_RIG_DEFAULTS): 5*3*3 = 45 points and
    // 4*3*3 + 5*2*3 + 5*3*2 = 96 edges each.
    expect(st.lattices).toBe(3);
    expect(st.latticePoints).toBe(3 * 45);
    expect(st.render.lines - linesBefore).toBe(3 * 96);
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
    // Degree along the bone 4 -> 5, typed into the panel: 6*3*3 = 54 points per lattice.
    const along = s.page.getByRole('textbox', { name: 'degree along bone' });
    await along.fill('5');
    await along.press('Enter');
    const rebuilt = await waitForState<AppState>(s.page, (x) => x.latticePoints === 3 * 54, 'lattices rebuilt at degree 5', 30_000);
    expect((rebuilt.options.degree as number[])[0]).toBe(5);
    expect(rebuilt.render.points).toBe(3 * 54);
    await along.fill('4');
    await along.press('Enter');
    await waitForState<AppState>(s.page, (x) => x.latticePoints === 3 * 45, 'lattices back at degree 4', 30_000);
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

  it('the GPU path (Display toggle): the core stops deforming, a lattice rebuild and a stretched reach work, and the paused pose draws the same image as the CPU path', async () => {
    const p = s.page;
    await gpuToggle().click();
    const on = await waitForState<AppState>(p, (x) => x.render.path === 'gpu', 'the GPU path');
    expect(on.display.gpu).toBe(true);
    expect(on.options.cpuDeform).toBe(false);
    expect(on.render.gpuError).toBeNull();
    expect(on.message?.kind ?? null).not.toBe('error');
    // A rebuild of the lattices while the GPU view draws them: degree 4 -> 5 along the bone.
    const rebuilt = await setDegreeAlong(5);
    expect(rebuilt.render.path).toBe('gpu');
    // The gem, clicked as on the CPU path, is reached by stretching.
    await clickObject('gem');
    const held = await waitForState<AppState>(p, (x) => object(x, 'gem').held, 'the gem held on the GPU path', 90_000);
    const later = await waitForState<AppState>(p, (x) => x.simTime > held.simTime + 1, 'one more simulated second');
    const gem = object(later, 'gem');
    const limb = later.limbs.find((l) => l.name === gem.targetedBy)!;
    expect(limb.stretch).toBeGreaterThan(1.3);
    expect(dist(limb.hand, gem.position)).toBeLessThan(0.02 * scale);
    expect(later.render.path).toBe('gpu');
    // The same paused pose on both paths: the vertex shader against the core's CPU deformation.
    const { first, second, a, b } = await bothPaths('stretched-gem');
    expect([a.render.path, b.render.path]).toEqual(['gpu', 'cpu']);
    expect(b.options.cpuDeform).toBe(true);
    expect(b.simTime).toBe(a.simTime);
    expectSameImage(first, second);
    // Back as it was: degree 4 (the default), running, the gem let go.
    await setDegreeAlong(4);
    await pauseBox().click();
    await waitForState<AppState>(p, (x) => !x.paused, 'running');
    await clickObject('gem');
    await waitAtRest(limb.name, `${limb.name} back at rest`);
  });

  it('when the GPU path fails (here a driver that refuses its shader, simulated by WebGL2 shaderSource) the app says why and stays on the CPU path', async () => {
    const p = s.page;
    // Every shader holding the deformation chunk gets a preprocessor #error: the real compile fails.
    await p.evaluate(() => {
      const proto = WebGL2RenderingContext.prototype as unknown as { shaderSource(sh: WebGLShader, src: string): void; effdTestOriginal?: (sh: WebGLShader, src: string) => void };
      const original = proto.shaderSource;
      proto.effdTestOriginal = original;
      proto.shaderSource = function (this: WebGL2RenderingContext, sh: WebGLShader, src: string) {
        original.call(this, sh, src.includes('effdDeform') ? src.replace(/^(#version[^\n]*\n)/, '$1#error simulated driver refusal\n') : src);
      };
    });
    try {
      await gpuToggle().click();
      const st = await waitForState<AppState>(p, (x) => x.message?.kind === 'error' && /GPU path/.test(x.message.text), 'the GPU refusal in #message');
      expect(st.message!.text).toMatch(/GPU path cannot be used, drawing on the CPU path/);
      expect(st.message!.text).toMatch(/simulated driver refusal/);
      expect(st.render.path).toBe('cpu');
      expect(st.render.gpuError).toMatch(/does not compile/);
      expect(st.display.gpu).toBe(false);
      await step(p); // lil-gui's listen() shows display.gpu on the next animation frame
      expect(await gpuToggle().isChecked()).toBe(false);
      expect(st.options.cpuDeform).toBe(true);
      expect(await p.locator('#message').isVisible()).toBe(true);
      await waitForState<AppState>(p, (x) => x.frames > st.frames + 3 && x.simTime > st.simTime, 'frames after the refusal');
    } finally {
      await p.evaluate(() => {
        const proto = WebGL2RenderingContext.prototype as unknown as { shaderSource: unknown; effdTestOriginal?: unknown };
        if (proto.effdTestOriginal) proto.shaderSource = proto.effdTestOriginal;
        delete proto.effdTestOriginal;
      });
    }
    await screenshot(p, 'gpu-refused');
    await p.locator('#message').click(); // dismissed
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

  it('the built-in character plays its idle; the clip picker lists every clip, plays the one picked, and a click reaches on top of it', async () => {
    const p = s.page;
    const st0 = await state<AppState>(p);
    expect(st0.animation.clips).toEqual(['idle', 'walk', 'wave']);
    expect(st0.animation.clip).toBe('idle');
    const picker = p.locator('#clip-panel select');
    expect(await picker.locator('option').allTextContents()).toEqual(['(none: rest pose)', 'idle', 'walk', 'wave']);
    await picker.selectOption('walk');
    const w0 = await waitForState<AppState>(p, (x) => x.animation.clip === 'walk' && x.animation.time > 0.5, 'walking');
    // simulated time moves the clip's clock; a quarter of a second later the hands are elsewhere
    const w1 = await waitForState<AppState>(p, (x) => x.simTime > w0.simTime + 0.25, 'a quarter second of walk');
    expect(w1.animation.time).toBeGreaterThan(w0.animation.time);
    expect(dist(w1.limbs[0].hand, w0.limbs[0].hand)).toBeGreaterThan(1e-3 * scale);
    // a click while walking: the far gem is reached and held on top of the walk
    await clickObject('gem');
    const held = await waitForState<AppState>(p, (x) => object(x, 'gem').held, 'the gem held while walking', 90_000);
    const gem = object(held, 'gem');
    const limb = held.limbs.find((l) => l.name === gem.targetedBy)!;
    expect(limb.weight).toBe(1);
    expect(held.animation.clip).toBe('walk');
    const later = await waitForState<AppState>(p, (x) => x.simTime > held.simTime + 1, 'a second of holding while walking');
    expect(dist(later.limbs.find((l) => l.name === limb.name)!.hand, gem.position)).toBeLessThan(0.02 * scale);
    // (the release handing the arm back to the clip is checked in the core: test/core/character/layering.test.ts)
    await picker.selectOption('idle');
    await waitForState<AppState>(p, (x) => x.animation.clip === 'idle', 'idle again');
  }, 150_000);

  const cesium = join(MODELS_DIR, 'CesiumMan.glb');
  (HAVE_MODELS && existsSync(cesium) ? it : it.skip)('a real .glb (CesiumMan) loads, is auto-rigged, and reaches like the built-in one', async () => {
    await s.page.setInputFiles('#file-input', cesium);
    const st = await waitForState<AppState>(s.page, (x) => x.characterName === 'CesiumMan' && !x.loading, 'CesiumMan loaded', 120_000);
    expect(st.vertices).toBe(3273);
    expect(st.limbs.filter((l) => l.arm).length).toBe(2);
    expect(st.objects.length).toBeGreaterThanOrEqual(6);
    const k = st.height / 1.6;
    // The view is framed on the new character (the damped orbit controls may
    // carry it on for a few frames): click once the object's screen position
    // stopped moving from one frame to the next.
    let near = st.objects.find((o) => o.kind === 'near')!;
    for (let tries = 0; tries < 50; tries++) {
      const again = (await step<AppState>(s.page)).objects.find((o) => o.name === near.name)!;
      const still = Math.hypot(again.screen[0] - near.screen[0], again.screen[1] - near.screen[1]) < 0.5;
      near = again;
      if (still) break;
    }
    await s.page.mouse.click(near.screen[0], near.screen[1]);
    const held = await waitForState<AppState>(s.page, (x) => x.objects.find((o) => o.name === near.name)!.held, `${near.name} held by CesiumMan`);
    const limb = held.limbs.find((l) => l.name === held.objects.find((o) => o.name === near.name)!.targetedBy)!;
    expect(dist(limb.hand, near.position)).toBeLessThan(0.02 * k);
    await screenshot(s.page, 'cesium-man');
    // Its bake carries the file's textured material (read again from the dropped bytes with gltf-transform).
    const { download, bytes, st: baked } = await bakeDownload(s.page);
    expect(download.suggestedFilename()).toBe('elastic-ffd-CesiumMan.glb');
    expect(baked.lastBake!.withDocument).toBe(true);
    expect((await validateBytes(bytes, { maxIssues: 20 })).issues.numErrors).toBe(0);
    const json = glbJson(bytes);
    expect(json.extras!.elasticFFD!.scenario.limb).toBe(limb.name);
    expect(json.animations!.length).toBe(1 + baked.animation.clips.length); // the scenario, then CesiumMan's own clip
    expect(json.meshes[0].primitives[0].targets!.length).toBeGreaterThan(0);
    const mat = json.materials![json.meshes[0].primitives[0].material!];
    expect(mat.pbrMetallicRoughness?.baseColorTexture).toBeDefined();
    expect(json.images!.length).toBeGreaterThan(0);
  }, 240_000);

  (HAVE_MODELS && existsSync(cesium) ? it : it.skip)('CesiumMan on the GPU path: its textured material patched, the same image as the CPU path, and the path kept across character changes', async () => {
    const p = s.page;
    expect((await state<AppState>(p)).characterName).toBe('CesiumMan');
    // The paused pose (an arm on the object it holds) on the CPU path, then on the GPU path.
    const { first, second, a, b } = await bothPaths('cesium-man');
    expect([a.render.path, b.render.path]).toEqual(['cpu', 'gpu']);
    expect(b.options.cpuDeform).toBe(false);
    expectSameImage(first, second);
    await pauseBox().click();
    // The built-in character from the panel, then the file again: the GPU path stays chosen and draws each.
    await p.getByRole('button', { name: 'built-in character' }).click();
    const builtin = await waitForState<AppState>(p, (x) => /built-in/.test(x.characterName), 'the built-in character');
    expect(builtin.render.path).toBe('gpu');
    expect(builtin.options.cpuDeform).toBe(false);
    await p.setInputFiles('#file-input', cesium);
    const again = await waitForState<AppState>(p, (x) => x.characterName === 'CesiumMan' && !x.loading, 'CesiumMan loaded again', 120_000);
    expect(again.render.path).toBe('gpu');
    expect(again.options.cpuDeform).toBe(false);
    expect(again.message?.kind).toBe('info'); // "Loaded CesiumMan.glb: ..." with nothing refused
    const drawn = await waitForState<AppState>(p, (x) => x.frames > again.frames + 2 && x.simTime > again.simTime, 'frames of CesiumMan on the GPU path');
    expect(drawn.render.triangles).toBeGreaterThan(4000);
    await screenshot(p, 'cesium-man-gpu-reloaded');
    await gpuToggle().click();
    await waitForState<AppState>(p, (x) => x.render.path === 'cpu' && x.options.cpuDeform === true, 'back on the CPU path');
  }, 240_000);

  // The Forces folder (issue 10, app/forces.ts), on this page once the tests above are done with it (it
  // had a page of its own in test/app/forces.test.ts): the built-in character again (through the panel's
  // own button when CesiumMan is loaded), no message over the view, gravity, wind and colliders off as at
  // the start (no test above touches them), and it runs last on this page, so what it turns on stays.
  it('the Forces folder: gravity, wind and colliders toggles set the options; colliders are drawn; shift-click pokes', async () => {
    const p = s.page;
    const errorsBefore = s.errors.length; // (the bad-file tests above logged theirs on purpose)
    if (!/built-in/.test((await state<AppState>(p)).characterName)) {
      await p.getByRole('button', { name: 'built-in character' }).click();
      await waitForState<AppState>(p, (x) => /built-in/.test(x.characterName) && !x.loading, 'the built-in character');
    }
    const st0 = await state<AppState>(p);
    if (st0.message) await p.locator('#message').click();
    expect(st0.options).toMatchObject({ gravity: [0, 0, 0], colliders: 'none' });
    expect(st0.render.path).toBe('cpu');
    const box = (name: string) => p.getByRole('checkbox', { name, exact: true });
    await box('gravity').click();
    let st = await waitForState<AppState>(p, (x) => (x.options.gravity as number[])[1] === -9.81, 'gravity on');
    expect(st.options.gravity).toEqual([0, -9.81, 0]);
    await box('wind').click();
    st = await waitForState<AppState>(p, (x) => (x.options.wind as number[])[0] > 0, 'wind on');
    expect(st.options.colliders).toBe('none');
    await box('body colliders').click();
    st = await waitForState<AppState>(p, (x) => x.options.colliders === 'auto', 'colliders on');
    const before = (await waitForState<AppState>(p, (x) => x.frames > st.frames + 2, 'frames')).render.triangles;
    await box('show colliders').click();
    const f0 = (await state<AppState>(p)).frames;
    const shown = await waitForState<AppState>(p, (x) => x.frames > f0 + 2, 'frames with colliders shown');
    expect(shown.render.triangles).toBeGreaterThan(before);
    await screenshot(p, 'app-colliders');
    // a shift-click on an arm, 70% of the way from its shoulder to its hand (the forearm)
    const arm = st.limbs.find((l) => l.arm)!;
    const onArm = arm.chainRoot.map((r, a) => r + 0.7 * (arm.hand[a] - r)) as [number, number, number];
    const [x, y] = await p.evaluate((q) => (window as any).elasticFFD.screenOf(q), onArm);
    // (the targets the limbs hold now: without ../shared/models the page still has the built-in character of
    // the tests above, a limb holding what it reached for; with them it is a fresh one, no targets)
    const targetsBefore = (await state<AppState>(p)).limbs.map((l) => l.target);
    await p.keyboard.down('Shift');
    await p.mouse.click(x, y);
    await p.keyboard.up('Shift');
    const f1 = (await state<AppState>(p)).frames;
    const after = await waitForState<AppState>(p, (x) => x.frames > f1 + 5, 'frames after the poke');
    expect(after.limbs.map((l) => l.target)).toEqual(targetsBefore); // a poke is not a reach: no limb's target changes
    expect(after.limbs.every((l) => l.hand.every(Number.isFinite))).toBe(true);
    // the GPU path keeps the colliders (its vertex shader pushes the reaching arm out: docs/gpu.md)
    const gpu = p.getByRole('checkbox', { name: 'GPU path (vertex shader)' });
    await gpu.click();
    const g = await waitForState<AppState>(p, (x) => x.render.path === 'gpu', 'the GPU path with the colliders on');
    expect(g.render.gpuError).toBeNull();
    expect(g.options.colliders).toBe('auto');
    await box('body colliders').click(); // a colliders rebuild on the GPU path re-lays its attribute, no refusal
    const off = await waitForState<AppState>(p, (x) => x.options.colliders === 'none' && x.frames > g.frames + 2, 'colliders off on the GPU path');
    expect(off.render).toMatchObject({ path: 'gpu', gpuError: null });
    await gpu.click();
    await waitForState<AppState>(p, (x) => x.render.path === 'cpu', 'the CPU path again');
    expect(s.errors.slice(errorsBefore)).toEqual([]);
  }, 180_000);

  it('without module workers the bake runs on the page and downloads the same kind of file (on the GPU path, ?gpu=1)', async () => {
    // A page where Worker does not exist (as in an old or locked-down browser), started
    // on the GPU path: the live character does not deform on the CPU, the bake must.
    const q = await s.openPage('?dt=0.05&aa=0&gpu=1', {
      driven: true,
      beforeLoad: async (page) => {
        await page.addInitScript(() => {
          delete (globalThis as { Worker?: unknown }).Worker;
        });
      },
    });
    try {
      const p = q.page;
      expect(await p.evaluate(() => typeof Worker)).toBe('undefined');
      const st0 = await state<AppState>(p);
      expect(st0.render.path).toBe('gpu');
      expect(st0.display.gpu).toBe(true);
      expect(st0.options.cpuDeform).toBe(false);
      expect(await p.getByRole('checkbox', { name: 'GPU path (vertex shader)' }).isChecked()).toBe(true);
      for (const [name, value] of [['duration (s)', '1.5'], ['fps', '20']] as const) {
        const box = p.getByRole('textbox', { name });
        await box.fill(value);
        await box.press('Enter');
      }
      const o = object(await state<AppState>(p), 'apple');
      await p.mouse.click(o.screen[0], o.screen[1]);
      await waitForState<AppState>(p, (x) => object(x, 'apple').targetedBy !== null, 'the apple targeted');
      const { bytes, st } = await bakeDownload(p, true);
      expect(st.lastBake!.inWorker).toBe(false);
      expect(st.render.path).toBe('gpu');
      expect((await validateBytes(bytes, { maxIssues: 20 })).issues.numErrors).toBe(0);
      const json = glbJson(bytes);
      expect(json.accessors[json.animations![0].samplers[0].input].count).toBe(1.5 * 20 + 1);
      expect(json.extras!.elasticFFD!.scenario.target).toEqual(o.position);
      // The same scenario baked again on the CPU path gives the same file, byte for byte: the bake
      // deforms its own fresh Character on the CPU whichever path draws the live one.
      await p.getByRole('checkbox', { name: 'GPU path (vertex shader)' }).click();
      await waitForState<AppState>(p, (x) => x.render.path === 'cpu' && x.options.cpuDeform === true, 'the CPU path');
      const again = await bakeDownload(p, true);
      expect(again.bytes.byteLength).toBe(bytes.byteLength);
      expect(Buffer.compare(Buffer.from(again.bytes), Buffer.from(bytes))).toBe(0);
      expect(q.errors).toEqual([]);
    } finally {
      await q.close();
    }
  }, 240_000);

  it('a paused tab coming back: one frame sees a 10 s gap while an arm is stretched, and the arm goes on reaching, holding and springing back', async () => {
    // A second page with real frame times (no ?dt=): each frame of its loop passes the time
    // since the last one on the page's clock, which is Playwright's and paused (a driven
    // page): a frame the test runs sees 16 ms. A pending animation frame is what a hidden
    // tab has; fastForward then fires it once, 10 s later, as the first frame of a tab
    // coming back sees it.
    // A smaller view than the main page's (this test draws a frame every few simulated
    // frames), without the panel (which would cover the gem at this size).
    const q = await s.openPage('?aa=0&ui=0', { viewport: { width: 640, height: 450 }, driven: true });
    try {
      const p = q.page;
      const st0 = await state<AppState>(p);
      const k = st0.height / 1.6;
      const maxStretch = st0.options.maxStretch as number;
      const bound = 1 + 1.6 * (maxStretch - 1);
      const sane = (x: AppState) => limbsFinite(x) && x.limbs.every((l) => l.stretch <= bound);
      const o = object(st0, 'gem');
      await p.mouse.click(o.screen[0], o.screen[1]);
      const held = await waitForState<AppState>(p, (x) => object(x, 'gem').held, 'the gem held', { framesPerPoll: 15, maxFrames: 1200 });
      const limb = object(held, 'gem').targetedBy!;

      /** Lets one frame see a 10 s gap; returns the states around that frame. */
      const gap = async () => {
        const a = await state<AppState>(p);
        await p.clock.fastForward('00:10');
        const b = await state<AppState>(p);
        return { a, b };
      };
      const sampled = { framesPerPoll: 6, maxFrames: 1200 }; // a state every 0.1 simulated second

      // While held, fully stretched.
      const g1 = await gap();
      expect(g1.a.limbs.find((l) => l.name === limb)!.stretch).toBeGreaterThan(1.3);
      expect(g1.b.frames).toBe(g1.a.frames + 1); // exactly one frame
      // That frame passed the simulation the longest step the app allows (the gap was far longer).
      expect(g1.b.simTime - g1.a.simTime).toBeCloseTo(MAX_FRAME_DT, 9);
      expect(sane(g1.b)).toBe(true);
      // Still holding: the hand back on the gem after one more simulated second, every state sane on the way.
      let worst = 0;
      const later = await waitForState<AppState>(p, (x) => {
        if (!sane(x)) throw new Error(`non-finite or runaway state after the gap: ${JSON.stringify(x.limbs)}`);
        worst = Math.max(worst, ...x.limbs.map((l) => l.stretch));
        return x.simTime > g1.b.simTime + 1;
      }, 'one simulated second after the gap', sampled);
      expect(object(later, 'gem').held).toBe(true);
      expect(object(later, 'gem').targetedBy).toBe(limb);
      expect(dist(later.limbs.find((l) => l.name === limb)!.hand, o.position)).toBeLessThan(0.02 * k);

      // Released, and the gap comes while the arm is springing back.
      await p.mouse.click(o.screen[0], o.screen[1]);
      await waitForState<AppState>(p, (x) => x.limbs.find((l) => l.name === limb)!.target === null, 'released');
      const g2 = await gap();
      expect(g2.b.simTime - g2.a.simTime).toBeCloseTo(MAX_FRAME_DT, 9);
      expect(sane(g2.b)).toBe(true);
      const t0 = g2.b.simTime;
      const rest = await waitForState<AppState>(p, (x) => {
        if (!sane(x)) throw new Error(`non-finite or runaway state after the gap: ${JSON.stringify(x.limbs)}`);
        worst = Math.max(worst, ...x.limbs.map((l) => l.stretch));
        const l = x.limbs.find((q2) => q2.name === limb)!;
        return Math.abs(l.stretch - 1) < 0.01 && dist(l.hand, l.restHand) < 0.01 * k;
      }, `${limb} back at rest after the gap`, sampled);
      expect(rest.simTime - t0).toBeLessThan(3);
      expect(worst).toBeLessThanOrEqual(bound);
      expect(q.errors).toEqual([]);
      await screenshot(p, 'after-background-gap');
    } finally {
      await q.close();
    }
  }, 240_000);
});
