/**
 * Measures the CPU time one app page open costs (a measurement script, not a
 * test: `npx tsx test/app/page-open-measure.ts [query] [pages]`, default
 * '?dt=0.05&aa=0' (app.test.ts's main page) and 3 pages). It starts the app
 * server and Chromium the way the tests do (test/helpers/browser.ts), opens
 * `pages` driven pages one after another, each in its own context and closed
 * before the next, and prints per page the CPU seconds (utime + stime of
 * every process under this one, reaped children included, from /proc) by
 * process kind: the app server (node), Chromium's browser process, its
 * renderers (counted under the zygote once a closed page's renderer has been
 * reaped), the GPU process (SwiftShader), the network service; plus this
 * process (Playwright's client). Also the number of requests the page made.
 * Linux only (/proc).
 *
 * Measured 2026-12-18 ~14:15 UTC (2-core AMD EPYC, load 5-7), the second and
 * third pages (the first also pays the server's transforms, ~0.9 s): 3.9-4.4 s
 * CPU a page, 125 requests: renderer ~1.6 s, GPU process ~1.0-1.2 s, browser
 * process ~0.5-0.8 s, network service ~0.2 s, server ~0.2 s, Playwright ~0.15 s.
 * The app's library pre-bundled by Vite (optimizeDeps.include of
 * elastic-ffd/core, /three, /bake, a server of its own) read 3.4-3.6 s a page
 * plus its server: the module requests are ~15% of a page open; the rest is
 * the app's own start in the renderer and SwiftShader's work.
 */
import { readdirSync, readFileSync } from 'node:fs';
import { launchBrowser, openAppPage, startApp } from '../helpers/browser.ts';

const HZ = 100; // USER_HZ: /proc/<pid>/stat counts clock ticks

interface Proc { ppid: number; cpu: number; kind: string }

function processes(): Map<number, Proc> {
  const m = new Map<number, Proc>();
  for (const d of readdirSync('/proc')) {
    if (!/^\d+$/.test(d)) continue;
    try {
      const s = readFileSync(`/proc/${d}/stat`, 'utf8');
      const close = s.lastIndexOf(')');
      let kind = s.slice(s.indexOf('(') + 1, close);
      const f = s.slice(close + 2).split(' ');
      const cmd = readFileSync(`/proc/${d}/cmdline`, 'utf8');
      const type = /--type=([\w-]+)/.exec(cmd), sub = /--utility-sub-type=([\w.-]+)/.exec(cmd);
      if (type) kind += `:${type[1]}`;
      if (sub) kind += `:${sub[1].split('.').pop()}`;
      // utime, stime, cutime, cstime: a reaped child's time is in exactly one live ancestor's cutime/cstime
      m.set(Number(d), { ppid: Number(f[1]), cpu: (Number(f[11]) + Number(f[12]) + Number(f[13]) + Number(f[14])) / HZ, kind });
    } catch { /* gone meanwhile */ }
  }
  return m;
}

/** CPU seconds by process kind of every process under this one. */
function cpuByKind(): Record<string, number> {
  const m = processes(), out: Record<string, number> = {};
  for (const [pid, p] of m) {
    let q = m.get(pid)?.ppid;
    while (q && q !== process.pid) q = m.get(q)?.ppid;
    if (q === process.pid) out[p.kind] = (out[p.kind] ?? 0) + p.cpu;
  }
  return out;
}

const query = process.argv[2] ?? '?dt=0.05&aa=0';
const pages = Number(process.argv[3] ?? 3);
const server = await startApp();
const browser = await launchBrowser();
try {
  for (let i = 0; i < pages; i++) {
    const before = cpuByKind(), self0 = process.cpuUsage(), t0 = performance.now();
    let requests = 0;
    const p = await openAppPage(browser, server.url + query, { driven: true, beforeLoad: async (page) => { page.on('request', () => requests++); } });
    await p.close();
    await new Promise((r) => setTimeout(r, 700)); // the closed page's renderer reaped
    const after = cpuByKind(), self = process.cpuUsage(self0);
    const by: Record<string, number> = { playwright: (self.user + self.system) / 1e6 };
    for (const k of Object.keys(after)) if (after[k] - (before[k] ?? 0) >= 0.01) by[k] = after[k] - (before[k] ?? 0);
    const total = Object.values(by).reduce((a, b) => a + b, 0);
    console.log(`page ${i}: ${total.toFixed(2)} s CPU, ${((performance.now() - t0) / 1000).toFixed(1)} s wall, ${requests} requests; ` +
      Object.entries(by).map(([k, v]) => `${k} ${v.toFixed(2)}`).join(', '));
  }
} finally {
  await browser.close();
  await server.close();
}
