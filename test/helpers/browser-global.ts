/**
 * vitest globalSetup: one Chromium and one app server for every browser test
 * file of a run, started on first use only (a run without browser tests starts
 * nothing). Runs in vitest's main process: a small HTTP endpoint on loopback
 * answers `/browser` (a Playwright `launchServer` WebSocket endpoint) and `/app`
 * (the URL of `node app/serve.mjs --port 0 --no-watch`); its address reaches
 * the test files as `inject('elasticFFDBrowserBroker')` (test/helpers/browser.ts).
 * Both stop at the end of the run. Set ELASTIC_FFD_OWN_BROWSER=1 to have each
 * file launch its own instead.
 */
import { createServer, type Server } from 'node:http';
import type { BrowserServer } from 'playwright-core';
import type { TestProject } from 'vitest/node';
import { browserAvailable, CHROMIUM_ARGS, chromiumPath, startApp, type AppServer } from './browser.ts';

declare module 'vitest' {
  interface ProvidedContext {
    elasticFFDBrowserBroker: string | null;
  }
}

let http: Server | null = null;
let browser: Promise<BrowserServer> | null = null;
let app: Promise<AppServer> | null = null;

function launch(): Promise<BrowserServer> {
  return import('playwright-core').then(({ chromium }) => chromium.launchServer({ executablePath: chromiumPath, headless: true, args: CHROMIUM_ARGS }));
}

export async function setup(project: TestProject): Promise<void> {
  if (!browserAvailable) {
    project.provide('elasticFFDBrowserBroker', null);
    return;
  }
  http = createServer((req, res) => {
    const answer = (p: Promise<string>) =>
      p.then(
        (value) => { res.writeHead(200, { 'content-type': 'application/json' }); res.end(JSON.stringify({ value })); },
        (e: unknown) => { res.writeHead(500, { 'content-type': 'application/json' }); res.end(JSON.stringify({ error: String(e) })); },
      );
    if (req.url === '/browser') {
      browser ??= launch();
      browser.catch(() => (browser = null)); // a failed launch is tried again by the next asker
      void answer(browser.then((b) => b.wsEndpoint()));
    } else if (req.url === '/app') {
      app ??= startApp();
      app.catch(() => (app = null));
      void answer(app.then((a) => a.url));
    } else {
      res.writeHead(404);
      res.end();
    }
  });
  await new Promise<void>((resolve) => http!.listen(0, '127.0.0.1', resolve));
  const address = http.address();
  const port = typeof address === 'object' && address ? address.port : 0;
  project.provide('elasticFFDBrowserBroker', `http://127.0.0.1:${port}`);
}

export async function teardown(): Promise<void> {
  await new Promise<void>((resolve) => (http ? http.close(() => resolve()) : resolve()));
  const b = await browser?.catch(() => null);
  await b?.close().catch(() => {});
  const a = await app?.catch(() => null);
  await a?.close();
}
