// The layering rule of the project: src/core imports nothing of three.js, the
// DOM or Node; src/three imports nothing of app/ or cli/. Checked on the source
// text of every file, so a new file cannot slip past.
import { describe, expect, it } from 'vitest';
import { readdirSync, readFileSync, statSync } from 'node:fs';
import { join, relative } from 'node:path';

const root = join(import.meta.dirname, '..');

function sources(dir: string): string[] {
  const out: string[] = [];
  for (const name of readdirSync(dir)) {
    const p = join(dir, name);
    if (statSync(p).isDirectory()) out.push(...sources(p));
    else if (/\.(ts|js|mjs)$/.test(name)) out.push(p);
  }
  return out;
}

function importsOf(text: string): string[] {
  const re = /(?:import|export)[^'"`;]*?from\s*['"]([^'"]+)['"]|import\s*\(\s*['"]([^'"]+)['"]\s*\)|require\(\s*['"]([^'"]+)['"]\s*\)/g;
  const found: string[] = [];
  for (const m of text.matchAll(re)) found.push(m[1] ?? m[2] ?? m[3]);
  return found;
}

const NODE_BUILTINS = new Set(['fs', 'path', 'os', 'url', 'child_process', 'worker_threads', 'crypto', 'util', 'stream', 'buffer', 'process', 'events', 'zlib', 'http', 'net', 'perf_hooks', 'module', 'v8', 'assert']);

describe('architecture', () => {
  it('src/core imports nothing of three.js, the DOM or Node', () => {
    const bad: string[] = [];
    for (const file of sources(join(root, 'src/core'))) {
      const text = readFileSync(file, 'utf8');
      for (const spec of importsOf(text)) {
        const relativeOk = spec.startsWith('.') && !spec.includes('/three/') && !spec.includes('/io/');
        if (!relativeOk) bad.push(`${relative(root, file)} imports '${spec}'`);
        if (spec.startsWith('node:') || NODE_BUILTINS.has(spec)) bad.push(`${relative(root, file)} imports Node '${spec}'`);
      }
      // Globals of the DOM or Node used directly
      const code = text.replace(/\/\*[\s\S]*?\*\//g, '').replace(/\/\/.*$/gm, '');
      for (const g of ['document', 'window', 'process', 'Buffer', 'require']) {
        // the global itself, not a longer name that ends with it (ArrayBuffer.isView is fine)
        if (new RegExp(`(?<![\\w$.])${g}\\s*[.(]`).test(code)) bad.push(`${relative(root, file)} uses ${g}`);
      }
    }
    expect(bad).toEqual([]);
  });

  it('src/three uses only src/core and three.js, never app/ or cli/', () => {
    const bad: string[] = [];
    for (const file of sources(join(root, 'src/three'))) {
      for (const spec of importsOf(readFileSync(file, 'utf8'))) {
        if (spec.includes('/app/') || spec.includes('/cli/') || spec.startsWith('node:')) bad.push(`${relative(root, file)} imports '${spec}'`);
      }
    }
    expect(bad).toEqual([]);
  });
});
