/**
 * Browser test harness: starts the app the way `npm start` does
 * (`node app/serve.mjs --port 0`, reading the printed URL) and drives Debian's
 * Chromium through playwright-core (WebGL2 on SwiftShader: no GPU needed).
 * Never downloads a browser: when /usr/bin/chromium (or $CHROMIUM) is missing,
 * `browserAvailable` is false and the browser tests skip with a notice.
 *
 * Shared: under vitest, one Chromium and one app server serve every test file
 * of a run (test/helpers/browser-global.ts starts them on first use, in
 * vitest's main process, and stops them at the end); each file, and each page
 * it opens, gets its own browser context. Outside vitest each `openApp` /
 * `sharedBrowser` call launches its own.
 *
 * Simulated time: an app page opened with `driven: true` is *driven*. Playwright's clock is
 * installed and paused before the app loads (the app's first frames then
 * run on the paused clock, 16 ms of page time each), so nothing runs by
 * itself (no frames, no timers); the test moves the page on with `step(page,
 * n)` (n frames of the app's loop, `window.elasticFFD.advance` for all but the
 * last, which the loop draws) and `waitForState`, which steps a few frames
 * between polls and gives up after a budget of simulated seconds. Nothing
 * waits on the wall clock, and a loaded machine changes how long a test takes,
 * not what it sees.
 */
import { spawn, type ChildProcess } from 'node:child_process';
import { existsSync, mkdirSync } from 'node:fs';
import { join } from 'node:path';
import { inflateSync } from 'node:zlib';
import type { Browser, BrowserContext, Page } from 'playwright-core';

export const root = join(import.meta.dirname, '..', '..');
export const outputDir = join(root, 'test-output');
export const chromiumPath = process.env.CHROMIUM ?? '/usr/bin/chromium';
export const browserAvailable = existsSync(chromiumPath);
if (!browserAvailable) {
  console.warn(`[browser tests] SKIPPED: no Chromium at ${chromiumPath} (install Debian's chromium or set CHROMIUM=/path)`);
}

export const CHROMIUM_ARGS = [
  '--enable-unsafe-swiftshader',
  '--disable-background-networking',
  '--disable-component-update',
  '--disable-sync',
  '--disable-quic',
  '--use-gl=angle',
  '--use-angle=swiftshader',
];

export interface AppServer {
  url: string;
  /** The server process (null for the shared one, which this caller does not own). */
  process: ChildProcess | null;
  close(): Promise<void>;
}

/** Spawns `node app/serve.mjs --port 0` and resolves with the URL it prints. */
export function startApp(timeoutMs = 60_000): Promise<AppServer> {
  return new Promise((resolve, reject) => {
    const child = spawn(process.execPath, [join(root, 'app', 'serve.mjs'), '--port', '0', '--no-watch'], {
      cwd: root,
      env: { ...process.env, ELASTIC_FFD_QUIET: '1' },
      stdio: ['ignore', 'pipe', 'pipe'],
    });
    let out = '';
    const timer = setTimeout(() => {
      child.kill('SIGTERM');
      reject(new Error(`app server did not print its URL within ${timeoutMs} ms:\n${out}`));
    }, timeoutMs);
    const onData = (d: Buffer) => {
      out += d.toString();
      const m = /elastic-ffd app: (http:\/\/\S+)/.exec(out);
      if (m) {
        clearTimeout(timer);
        resolve({
          url: m[1],
          process: child,
          close: () =>
            new Promise<void>((done) => {
              if (child.exitCode !== null) return done();
              child.once('exit', () => done());
              child.kill('SIGTERM');
              setTimeout(() => child.kill('SIGKILL'), 5000).unref();
            }),
        });
      }
    };
    child.stdout!.on('data', onData);
    child.stderr!.on('data', onData);
    child.once('exit', (code) => {
      clearTimeout(timer);
      reject(new Error(`app server exited with code ${code}:\n${out}`));
    });
  });
}

export async function launchBrowser(): Promise<Browser> {
  const { chromium } = await import('playwright-core');
  return chromium.launch({ executablePath: chromiumPath, headless: true, args: CHROMIUM_ARGS });
}

/** Where the shared browser and app server of this vitest run are asked for (browser-global.ts), or null outside vitest. */
async function brokerUrl(): Promise<string | null> {
  if (!process.env.VITEST || process.env.ELASTIC_FFD_OWN_BROWSER) return null;
  const { inject } = await import('vitest');
  return (inject as (k: string) => unknown)('elasticFFDBrowserBroker') as string | null ?? null;
}

async function ask(what: 'browser' | 'app'): Promise<string | null> {
  const url = await brokerUrl();
  if (!url) return null;
  const r = await fetch(`${url}/${what}`);
  const body = (await r.json()) as { value?: string; error?: string };
  if (!r.ok || !body.value) throw new Error(`shared ${what}: ${body.error ?? r.status}`);
  return body.value;
}

/**
 * The run's shared Chromium (connected over Playwright's protocol), or a new
 * one outside vitest. `close()` on it closes this caller's contexts and
 * disconnects; the shared browser itself stops at the end of the run.
 * Downloads: use `download.createReadStream()` or `saveAs()`, not
 * `download.path()` (not available over a connection).
 */
export async function sharedBrowser(): Promise<Browser> {
  const ws = await ask('browser');
  if (!ws) return launchBrowser();
  const { chromium } = await import('playwright-core');
  return chromium.connect(ws, { timeout: 60_000 });
}

/** The run's shared app server (`close()` leaves it running), or a new one outside vitest. */
export async function sharedApp(): Promise<AppServer> {
  const url = await ask('app');
  if (!url) return startApp();
  return { url, process: null, close: async () => {} };
}

export interface AppPage {
  /** Its own browser context (cookies, downloads, Playwright's clock are per context). */
  context: BrowserContext;
  page: Page;
  /** Console errors and page errors seen so far. */
  errors: string[];
  close(): Promise<void>;
}

/**
 * The device pixel ratio of every app page (its context's `deviceScaleFactor`)
 * unless a page asks for another: 0.5, the lowest the app's own RenderQuality
 * goes to on a slow renderer (app/quality.ts). Layout, clicks, the app's
 * screen positions and `viewport` stay in CSS pixels; the canvas draws a
 * quarter of the pixels, and screenshots are taken at that resolution. A drawn
 * frame is most of a browser test's CPU time: SwiftShader renders in
 * Chromium's GPU process, and a driven page's `advance` frames cost little.
 * Measured (CPU of the GPU process, the built-in character at 1000x700 CSS
 * px, ?dt=0.05&aa=0, 2-core AMD EPYC, load 7-10, 2026-12-18): 80-115 ms a
 * drawn frame at ratio 1, 3-6 ms an advance-only frame; at 500x350 (the
 * pixels of ratio 0.5) 40 ms. The image comparisons (GPU path against CPU
 * path, test/app/app.test.ts) count differing pixels as a share of the
 * image, which a sub-pixel shift of the mesh changes by the same share at
 * any resolution (edge pixels and image both scale with the square).
 */
export const PAGE_SCALE = 0.5;

export interface PageOptions {
  viewport?: { width: number; height: number };
  /** The page's device pixel ratio (default PAGE_SCALE). */
  deviceScaleFactor?: number;
  /** Runs on the new page before it loads the app (after the clock is installed on a driven page). */
  beforeLoad?: (page: Page) => Promise<void>;
  /**
   * Drive simulated time (default false, for the tests written against the
   * running page; test/app/app.test.ts opts in): Playwright's clock is installed
   * and paused before the app loads (its first four frames run on the paused clock); from then on
   * frames and timers run only when the test says (`step`, `waitForState`,
   * `page.clock.runFor` / `fastForward`). With false the page runs on the
   * wall clock (its own frame loop) and `waitForState` polls it.
   */
  driven?: boolean;
}

/** Pages whose clock the tests drive (see PageOptions.driven). */
const drivenPages = new WeakSet<Page>();

/** True when `page` was opened driven (its clock paused, frames run only by `step`). */
export function isDriven(page: Page): boolean {
  return drivenPages.has(page);
}

/**
 * Stops the page's clock (`pauseAt` needs a moment still ahead of the page's
 * clock when the call arrives: retried further ahead).
 */
export async function pauseClock(page: Page): Promise<void> {
  for (let ahead = 50; ; ahead *= 2) {
    try {
      await page.clock.pauseAt(await page.evaluate((ms) => Date.now() + ms, ahead));
      return;
    } catch (e) {
      if (ahead > 5000 || !/to the past/.test(String(e))) throw e;
    }
  }
}

/** One frame of the app's own loop on a paused clock: the next animation frame (and any timer due within 16 ms) runs. */
async function loopFrame(page: Page): Promise<void> {
  await page.clock.runFor(16);
}

/**
 * Runs `frames` (>= 1) frames of the app on a driven page: all but the last
 * with `window.elasticFFD.advance` (simulated, not drawn), the last by the
 * app's own loop (simulated and drawn; timers due within its 16 ms of page
 * time fire too). Returns the state after it. On a page that is not driven,
 * waits until the page drew `frames` more frames.
 */
export async function step<T = any>(page: Page, frames = 1): Promise<T> {
  if (!Number.isInteger(frames) || frames < 1) throw new Error(`step: frames must be an integer >= 1, got ${frames}`);
  if (!drivenPages.has(page)) {
    const f0 = (await state<{ frames: number }>(page)).frames;
    return waitForState<T>(page, (s: any) => s.frames >= f0 + frames, `${frames} more frames`);
  }
  if (frames > 1) await page.evaluate((n) => (window as any).elasticFFD.advance(n), frames - 1);
  await loopFrame(page);
  return state<T>(page);
}

export async function openAppPage(browser: Browser, url: string, options: PageOptions = {}): Promise<AppPage> {
  const context = await browser.newContext({ viewport: options.viewport ?? { width: 1000, height: 700 }, deviceScaleFactor: options.deviceScaleFactor ?? PAGE_SCALE, acceptDownloads: true });
  try {
    const page = await context.newPage();
    const errors: string[] = [];
    page.on('pageerror', (e) => errors.push(`pageerror: ${e.message}`));
    page.on('console', (m) => {
      if (m.type() === 'error') errors.push(`console: ${m.text()}`);
    });
    const driven = options.driven ?? false;
    if (driven) {
      // Installed and paused before the document loads: from its first script on, page time
      // moves only when the harness says. (Paused at the load event instead, page time ran on
      // the wall clock while a loaded machine loaded the page: the notice the unisolated pool
      // page shows at start, which clears itself after 5 s of page time, was seen gone by the
      // test's first look, at load 13-16.)
      const t0 = Date.now();
      await page.clock.install({ time: t0 });
      await page.clock.pauseAt(t0 + 1000);
    }
    await options.beforeLoad?.(page);
    await page.goto(url, { waitUntil: 'load', timeout: 90_000 });
    // A reload under the tests would lose their state: report it.
    page.on('framenavigated', (f) => {
      if (f === page.mainFrame()) errors.push(`the page navigated or reloaded: ${f.url()}`);
    });
    if (driven) {
      // Paused before the document loaded (above; again here, 50 ms on): from there page time moves
      // only by the frames run here (16 ms each) until the app is ready and has drawn three
      // frames, so a loaded machine's slow first frames (shader compiles, a 74,482-vertex
      // deform on one thread) use up none of it. (Paused after three frames drawn on the wall
      // clock, the info notice a page shows at load, which clears itself after 5 s of page
      // time, was seen gone by the first test's first look on the pool's unisolated page.)
      // The app's asynchronous start (modules, WebAssembly, files) runs in real time: while it
      // is not ready, 50 ms of wall time pass between frames.
      await pauseClock(page);
      drivenPages.add(page);
      const t0 = Date.now();
      for (;;) {
        const st = await page.evaluate(() => { const x = (window as any).elasticFFD?.state(); return x ? { ready: x.ready as boolean, frames: x.frames as number } : null; });
        if (st?.ready && st.frames > 3) break;
        if (Date.now() - t0 > 90_000) throw new Error(`openAppPage: the app not ready with 3 frames drawn after 90 s (last state: ${JSON.stringify(st)})`);
        await loopFrame(page);
        if (!st?.ready) await new Promise((r) => setTimeout(r, 50));
      }
    } else {
      await page.waitForFunction(() => (window as any).elasticFFD?.state().ready === true && (window as any).elasticFFD.state().frames > 3, null, { timeout: 90_000, polling: 250 });
    }
    return { context, page, errors, close: () => context.close().catch(() => {}) };
  } catch (e) {
    await context.close().catch(() => {});
    throw e;
  }
}

export interface Session {
  server: AppServer;
  browser: Browser;
  page: Page;
  /** Console errors and page errors seen so far. */
  errors: string[];
  /** Another page of the same server and browser, in its own context (close it when done). */
  openPage(query?: string, options?: PageOptions): Promise<AppPage>;
  close(): Promise<void>;
}

/**
 * One server, one browser, one page (reuse it across the tests of a file).
 * Under vitest the server and the browser are the run's shared ones (the page
 * has its own context); the page is driven when `options.driven` is true.
 */
export async function openApp(query = '', viewport = { width: 1000, height: 700 }, options: Omit<PageOptions, 'viewport'> = {}): Promise<Session> {
  const server = await sharedApp();
  let browser: Browser | null = null;
  try {
    browser = await sharedBrowser();
    const b = browser;
    const main = await openAppPage(b, server.url + query, { viewport, ...options });
    return {
      server,
      browser: b,
      page: main.page,
      errors: main.errors,
      openPage: (q = '', options = {}) => openAppPage(b, server.url + q, { viewport, ...options }),
      close: async () => {
        await b.close().catch(() => {});
        await server.close();
      },
    };
  } catch (e) {
    await browser?.close().catch(() => {});
    await server.close();
    throw e;
  }
}

/**
 * Runs a driven page's clock a frame (16 ms of page time) at a time until
 * `promise` settles, and returns its value: for work in the page that waits
 * on a page timer (an undriven page needs no pumping and just awaits it).
 * Bounded by `maxFrames` (default 2000); each frame is drawn, so keep it to
 * waits that need it.
 */
export async function pumpUntil<T>(page: Page, promise: Promise<T>, maxFrames = 2000): Promise<T> {
  let settled = false;
  const watched = promise.finally(() => (settled = true));
  watched.catch(() => {});
  if (!drivenPages.has(page)) return watched;
  for (let i = 0; i < maxFrames && !settled; i++) {
    await loopFrame(page);
    await Promise.race([watched.catch(() => {}), Promise.resolve()]);
  }
  if (!settled) throw new Error(`pumpUntil: not settled after ${maxFrames} frames of page time`);
  return watched;
}

export interface WaitOptions {
  /** Wall-clock safety net, ms (default 60 s): only for a page that hangs or work outside the page's clock (a worker, a file read). */
  timeoutMs?: number;
  /** Driven pages: frames run between polls (default 5: a quarter of a simulated second at `?dt=0.05`). */
  framesPerPoll?: number;
  /** Driven pages: give up after this many frames (default 400: 20 simulated seconds at `?dt=0.05`). */
  maxFrames?: number;
}

/**
 * Reads `window.elasticFFD.state()` until `predicate(state)` holds (the
 * predicate runs in Node) and returns that state. On a driven page the first
 * poll is the current state, and `framesPerPoll` frames run between polls
 * (`step`) up to `maxFrames` (none while the page waits on work outside its
 * clock: a file being loaded, its state says `loading`, or the deform pool's
 * workers starting, `deform.path` is 'starting'; the wait then polls it
 * without running frames);
 * otherwise it polls the running page every 200 ms.
 * The fourth argument may be the wall-clock timeout (ms) alone, as before.
 */
/** The page waits on work outside its clock: a file loading, or the deform pool's workers starting (app/app.ts DeformState). */
function outsideClock(st: unknown): boolean {
  const x = st as { loading?: unknown; deform?: { path?: unknown } } | null;
  return x?.loading === true || x?.deform?.path === 'starting';
}

export async function waitForState<T = any>(page: Page, predicate: (s: T) => boolean, what: string, options: number | WaitOptions = {}): Promise<T> {
  const o: WaitOptions = typeof options === 'number' ? { timeoutMs: options } : options;
  const timeoutMs = o.timeoutMs ?? 60_000;
  const driven = drivenPages.has(page);
  const perPoll = o.framesPerPoll ?? 5;
  const maxFrames = o.maxFrames ?? 400;
  const t0 = Date.now();
  let ran = 0;
  let last = await state<T>(page);
  for (;;) {
    if (predicate(last)) return last;
    if (Date.now() - t0 > timeoutMs || (driven && ran >= maxFrames)) break;
    if (driven && outsideClock(last)) {
      // A file being loaded (the page reads it and imports the loader from the
      // server) or the pool's workers starting (modules, WebAssembly, their
      // 'ready' messages): work outside the page's clock, done when it is done.
      // No frames run and none are counted until it is in, so a slow machine
      // cannot use up the frame budget of the wait that follows it, and the
      // frames that would be drawn meanwhile (a 74,482-vertex character's, on
      // SwiftShader) do not take the CPU from the workers starting.
      await new Promise((r) => setTimeout(r, 50));
      last = await state<T>(page);
    } else if (driven) {
      last = await step<T>(page, perPoll);
      ran += perPoll;
    } else {
      await new Promise((r) => setTimeout(r, 200));
      last = await state<T>(page);
    }
  }
  const l = last as { message?: unknown; simTime?: number; frames?: number } | undefined;
  const why = driven && ran >= maxFrames ? `${ran} frames` : `${timeoutMs} ms`;
  throw new Error(
    `gave up after ${why} waiting for ${what}; message: ${JSON.stringify(l?.message)}, simTime ${l?.simTime}, frames ${l?.frames}; ` +
      `last state: ${JSON.stringify(last)?.slice(0, 3000)}`,
  );
}

export function state<T = any>(page: Page): Promise<T> {
  return page.evaluate(() => (window as any).elasticFFD.state()) as Promise<T>;
}

export async function screenshot(page: Page, name: string): Promise<string> {
  mkdirSync(outputDir, { recursive: true });
  const path = join(outputDir, `${name}.png`);
  await page.screenshot({ path });
  return path;
}

/** An 8-bit RGBA image: 4 bytes per pixel, rows top to bottom. */
export interface RgbaImage {
  width: number;
  height: number;
  data: Uint8Array;
}

/**
 * Decodes a PNG as Chromium's screenshots write it (PNG spec, ISO/IEC 15948:
 * 8 bits per channel, colour type 2 (RGB) or 6 (RGBA), not interlaced) into
 * RGBA; anything else throws. Chunks: IHDR, the IDAT stream (zlib), per-row
 * filters 0-4 undone with the spec's Paeth predictor.
 */
export function decodePng(png: Uint8Array): RgbaImage {
  const sig = [0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a];
  if (!sig.every((b, i) => png[i] === b)) throw new Error('decodePng: not a PNG (signature)');
  const view = new DataView(png.buffer, png.byteOffset, png.byteLength);
  let width = 0, height = 0, colorType = -1;
  const idat: Uint8Array[] = [];
  for (let o = 8; o + 8 <= png.length; ) {
    const len = view.getUint32(o);
    const type = String.fromCharCode(png[o + 4], png[o + 5], png[o + 6], png[o + 7]);
    const body = png.subarray(o + 8, o + 8 + len);
    if (type === 'IHDR') {
      width = view.getUint32(o + 8);
      height = view.getUint32(o + 12);
      const depth = body[8], interlace = body[12];
      colorType = body[9];
      if (depth !== 8 || (colorType !== 2 && colorType !== 6) || interlace !== 0) {
        throw new Error(`decodePng: bit depth ${depth}, colour type ${colorType}, interlace ${interlace}: only 8-bit RGB / RGBA, not interlaced`);
      }
    } else if (type === 'IDAT') idat.push(body);
    else if (type === 'IEND') break;
    o += 12 + len;
  }
  const raw = new Uint8Array(inflateSync(Buffer.concat(idat)));
  const bpp = colorType === 6 ? 4 : 3, stride = width * bpp;
  if (raw.length !== height * (stride + 1)) throw new Error(`decodePng: ${raw.length} bytes of image data, expected ${height * (stride + 1)}`);
  const cur = new Uint8Array(stride), prev = new Uint8Array(stride);
  const data = new Uint8Array(4 * width * height);
  for (let y = 0; y < height; y++) {
    const f = raw[y * (stride + 1)], row = raw.subarray(y * (stride + 1) + 1, (y + 1) * (stride + 1));
    for (let i = 0; i < stride; i++) {
      const a = i >= bpp ? cur[i - bpp] : 0, b = prev[i], c = i >= bpp ? prev[i - bpp] : 0;
      let p: number;
      if (f === 0) p = 0;
      else if (f === 1) p = a;
      else if (f === 2) p = b;
      else if (f === 3) p = (a + b) >> 1;
      else if (f === 4) {
        const q = a + b - c, pa = Math.abs(q - a), pb = Math.abs(q - b), pc = Math.abs(q - c);
        p = pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
      } else throw new Error(`decodePng: row ${y}: unknown filter ${f}`);
      cur[i] = (row[i] + p) & 255;
    }
    for (let x = 0; x < width; x++) {
      const s = x * bpp, d = 4 * (y * width + x);
      data[d] = cur[s]; data[d + 1] = cur[s + 1]; data[d + 2] = cur[s + 2]; data[d + 3] = bpp === 4 ? cur[s + 3] : 255;
    }
    prev.set(cur);
  }
  return { width, height, data };
}

/** Pixels of two same-sized images whose largest channel difference exceeds `threshold` (0-255), and that largest difference. */
export function diffImages(a: RgbaImage, b: RgbaImage, threshold: number): { differing: number; maxDiff: number; pixels: number } {
  if (a.width !== b.width || a.height !== b.height) throw new Error(`diffImages: ${a.width}x${a.height} vs ${b.width}x${b.height}`);
  let differing = 0, maxDiff = 0;
  for (let i = 0; i < a.data.length; i += 4) {
    const d = Math.max(Math.abs(a.data[i] - b.data[i]), Math.abs(a.data[i + 1] - b.data[i + 1]), Math.abs(a.data[i + 2] - b.data[i + 2]), Math.abs(a.data[i + 3] - b.data[i + 3]));
    if (d > threshold) differing++;
    if (d > maxDiff) maxDiff = d;
  }
  return { differing, maxDiff, pixels: a.width * a.height };
}

/** The page's own elements drawn over the 3D view (stats, chart, panel, hint, message), hidden for `canvasShot`. */
export const OVERLAY_ELEMENTS_HIDDEN = '#overlay, #panel, #hint, #message, .lil-gui { visibility: hidden !important; }';

/**
 * A screenshot of the 3D view alone (the page's overlay elements hidden for
 * the shot only), saved as test-output/<name>.png and decoded.
 */
export async function canvasShot(page: Page, name: string): Promise<RgbaImage> {
  mkdirSync(outputDir, { recursive: true });
  const png = await page.screenshot({ path: join(outputDir, `${name}.png`), style: OVERLAY_ELEMENTS_HIDDEN });
  return decodePng(new Uint8Array(png));
}
