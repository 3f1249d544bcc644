// app/serve.mjs, what `npm start` runs: port from --port or PORT, the URL
// printed, the page served, bad arguments refused with a message.
import { describe, expect, it } from 'vitest';
import { spawn, spawnSync } from 'node:child_process';
import { join } from 'node:path';

const root = join(import.meta.dirname, '..', '..');
const serve = join(root, 'app', 'serve.mjs');

describe('app/serve.mjs', () => {
  it('refuses a bad port with a message naming the option', () => {
    const r = spawnSync(process.execPath, [serve, '--port', 'eighty'], { cwd: root, encoding: 'utf8', timeout: 20_000 });
    expect(r.status).toBe(2);
    expect(r.stderr).toMatch(/--port: expected an integer 0\.\.65535, got 'eighty'/);
    const u = spawnSync(process.execPath, [serve, '--colour'], { cwd: root, encoding: 'utf8', timeout: 20_000 });
    expect(u.status).toBe(2);
    expect(u.stderr).toMatch(/unknown argument '--colour'/);
  });

  it('takes the port from PORT, prints the URL and serves the app page', async () => {
    const child = spawn(process.execPath, [serve, '--no-watch'], { cwd: root, env: { ...process.env, PORT: '0', ELASTIC_FFD_QUIET: '1' } });
    try {
      const url = await new Promise<string>((resolve, reject) => {
        let out = '';
        const t = setTimeout(() => reject(new Error(`no URL printed:\n${out}`)), 30_000);
        const on = (d: Buffer) => {
          out += d.toString();
          const m = /elastic-ffd app: (http:\/\/127\.0\.0\.1:(\d+)\/)/.exec(out);
          if (m) {
            clearTimeout(t);
            resolve(m[1]);
          }
        };
        child.stdout.on('data', on);
        child.stderr.on('data', on);
        child.once('exit', (code) => reject(new Error(`exited with ${code}:\n${out}`)));
      });
      expect(Number(new URL(url).port)).toBeGreaterThan(0);
      const res = await fetch(url);
      const html = await res.text();
      expect(html).toMatch(/<title>elastic-ffd/);
      // Cross-origin isolation (SharedArrayBuffer): the page and what it loads carry COOP and COEP.
      expect(res.headers.get('cross-origin-opener-policy')).toBe('same-origin');
      expect(res.headers.get('cross-origin-embedder-policy')).toBe('require-corp');
      const worker = await fetch(new URL('bake-worker.ts', url));
      expect(worker.status).toBe(200);
      expect(worker.headers.get('cross-origin-embedder-policy')).toBe('require-corp');
      expect(html).toMatch(/main\.ts/);
    } finally {
      child.kill('SIGTERM');
    }
  });
});
