// The layering rule of the project (docs/design.md), as a checker that walks
// the import graph. Each layer has the folders it may reach and the packages it
// may import; the walk starts at every file of a layer and follows local
// imports transitively, so a file of src/three that imports a src/core file
// that imports src/io (which uses node:fs) is refused with the whole chain.
// Specifiers come from TypeScript's own pre-processor (static imports,
// `export ... from`, `import type`, dynamic `import()`), not a regular
// expression. The package's self-reference (`elastic-ffd/core`) is resolved
// through package.json `exports` like any local file.
import { existsSync, readdirSync, readFileSync, statSync } from 'node:fs';
import { builtinModules } from 'node:module';
import { dirname, join, relative, resolve } from 'node:path';
import ts from 'typescript';

export type Layer = 'core' | 'three' | 'io' | 'bake' | 'parallel' | 'app' | 'cli' | 'bench' | 'test' | 'scripts' | 'other';

export interface LayerRule {
  /** Folders (layers) this layer's files may reach, transitively. */
  reach: Layer[];
  /** May it import this package (a bare specifier, `node:` included)? */
  pkg(spec: string): boolean;
}

const NODE = new Set(builtinModules);
export const isNodeBuiltin = (spec: string): boolean => spec.startsWith('node:') || NODE.has(spec.split('/')[0]);
const pkgName = (spec: string): string => (spec.startsWith('@') ? spec.split('/').slice(0, 2).join('/') : spec.split('/')[0]);

/** The rules, given the project's package.json (its own npm dependencies). */
export function projectRules(pkgJson: { dependencies?: Record<string, string> }): Partial<Record<Layer, LayerRule>> {
  const deps = new Set(Object.keys(pkgJson.dependencies ?? {}));
  return {
    // core: pure TypeScript, no package at all (three, DOM or Node).
    core: { reach: ['core'], pkg: () => false },
    // three: the core and three.js (a peer dependency), nothing of Node.
    three: { reach: ['core', 'three'], pkg: (s) => pkgName(s) === 'three' },
    // io: the core, Node and the package's own dependencies (gltf-transform).
    io: { reach: ['core', 'io'], pkg: (s) => isNodeBuiltin(s) || deps.has(pkgName(s)) },
    // bake: the core and gltf-transform, nothing of Node (it runs in the browser too).
    bake: { reach: ['core', 'bake'], pkg: (s) => !isNodeBuiltin(s) && deps.has(pkgName(s)) },
    // parallel: the deform pool's thread adapters (Node's worker_threads): the core and Node, no package.
    parallel: { reach: ['core', 'parallel'], pkg: (s) => isNodeBuiltin(s) },
    // app runs in the browser: nothing of Node (so not src/io), nothing of cli/ or bench/.
    app: { reach: ['core', 'three', 'bake', 'app'], pkg: (s) => !isNodeBuiltin(s) },
    cli: { reach: ['core', 'three', 'io', 'bake', 'parallel', 'cli', 'bench'], pkg: () => true },
    bench: { reach: ['core', 'three', 'io', 'bake', 'parallel', 'bench'], pkg: () => true },
  };
}

/** Node-side files of app/ (the dev server and Vite's config), exempt from the browser rule. */
export const APP_NODE_FILES = ['app/serve.mjs', 'app/vite.config.ts'];

export function layerOf(rel: string): Layer {
  const r = rel.split('\\').join('/');
  if (r.startsWith('src/core/')) return 'core';
  if (r.startsWith('src/three/')) return 'three';
  if (r.startsWith('src/io/')) return 'io';
  if (r.startsWith('src/bake/')) return 'bake';
  if (r.startsWith('src/parallel/')) return 'parallel';
  for (const l of ['app', 'cli', 'bench', 'test', 'scripts'] as const) if (r.startsWith(`${l}/`)) return l;
  return 'other';
}

/**
 * Specifiers of the imports that exist at run time: not `import type`,
 * `export type ... from`, nor an import whose every named binding is
 * `type X` (TypeScript and esbuild erase those).
 */
export function valueImportsOf(text: string): string[] {
  // The same text always has the same imports: parsed once per run (the cycle
  // check and its four planted variants read the same ~200 files).
  let out = valueImportsCache.get(text);
  if (!out) valueImportsCache.set(text, (out = parseValueImports(text)));
  return [...out];
}
const valueImportsCache = new Map<string, readonly string[]>();

function parseValueImports(text: string): string[] {
  const sf = ts.createSourceFile('x.ts', text, ts.ScriptTarget.ES2022, true);
  const out: string[] = [];
  const visit = (n: ts.Node): void => {
    if (ts.isImportDeclaration(n) && ts.isStringLiteral(n.moduleSpecifier)) {
      const c = n.importClause;
      const typeOnly = c !== undefined && (c.isTypeOnly || (!c.name && c.namedBindings !== undefined && ts.isNamedImports(c.namedBindings) && c.namedBindings.elements.length > 0 && c.namedBindings.elements.every((e) => e.isTypeOnly)));
      if (!typeOnly) out.push(n.moduleSpecifier.text);
    } else if (ts.isExportDeclaration(n) && n.moduleSpecifier && ts.isStringLiteral(n.moduleSpecifier)) {
      const typeOnly = n.isTypeOnly || (n.exportClause !== undefined && ts.isNamedExports(n.exportClause) && n.exportClause.elements.length > 0 && n.exportClause.elements.every((e) => e.isTypeOnly));
      if (!typeOnly) out.push(n.moduleSpecifier.text);
    } else if (ts.isCallExpression(n) && n.expression.kind === ts.SyntaxKind.ImportKeyword && n.arguments.length > 0 && ts.isStringLiteral(n.arguments[0])) {
      out.push(n.arguments[0].text);
    }
    ts.forEachChild(n, visit);
  };
  visit(sf);
  return out;
}

/** Import specifiers of a source text, in order. */
export function importsOf(text: string): string[] {
  return ts.preProcessFile(text, true, true).importedFiles.map((f) => f.fileName);
}

const SOURCE = /\.(ts|mts|js|mjs)$/;

export function sourcesUnder(dir: string): string[] {
  if (!existsSync(dir)) return [];
  const out: string[] = [];
  for (const name of readdirSync(dir)) {
    const p = join(dir, name);
    if (statSync(p).isDirectory()) out.push(...sourcesUnder(p));
    else if (SOURCE.test(name) && !name.endsWith('.d.ts')) out.push(p);
  }
  return out;
}

export interface CheckOptions {
  /** Extra or replaced files, by path relative to root (a planted import, in the self-test). */
  overlay?: Record<string, string>;
}

/** Every violation of the layering rule under `root`, as readable lines (empty: clean). */
export function checkLayers(root: string, opts: CheckOptions = {}): string[] {
  const overlay = new Map(Object.entries(opts.overlay ?? {}).map(([k, v]) => [resolve(root, k), v]));
  const exists = (p: string): boolean => overlay.has(p) || (existsSync(p) && statSync(p).isFile());
  const read = (p: string): string => overlay.get(p) ?? readFileSync(p, 'utf8');
  const pkgJson = JSON.parse(read(join(root, 'package.json'))) as { name?: string; dependencies?: Record<string, string>; exports?: Record<string, string> };
  const rules = projectRules(pkgJson);
  const rel = (p: string): string => relative(root, p).split('\\').join('/');

  /** A local file for a specifier, `null` for a package, `undefined` when it cannot be found. */
  const resolveSpec = (from: string, spec: string): string | null | undefined => {
    const bare = spec.split('?')[0];
    let base: string;
    if (bare.startsWith('.') || bare.startsWith('/')) base = resolve(dirname(from), bare);
    else if (pkgJson.name && (bare === pkgJson.name || bare.startsWith(`${pkgJson.name}/`))) {
      const key = `.${bare.slice(pkgJson.name.length)}`;
      const target = pkgJson.exports?.[key];
      if (typeof target !== 'string') return undefined;
      base = resolve(root, target);
    } else return null;
    const tries = [base, base.replace(/\.js$/, '.ts'), `${base}.ts`, join(base, 'index.ts')];
    return tries.find(exists);
  };

  const imports = new Map<string, { spec: string; target: string | null | undefined }[]>();
  const edges = (file: string) => {
    let e = imports.get(file);
    if (!e) {
      e = importsOf(read(file)).map((spec) => ({ spec, target: resolveSpec(file, spec) }));
      imports.set(file, e);
    }
    return e;
  };

  const starts = [...new Set([...sourcesUnder(join(root, 'src')), ...['app', 'cli', 'bench'].flatMap((d) => sourcesUnder(join(root, d))), ...overlay.keys()])];
  const bad = new Set<string>();
  for (const start of starts) {
    const layer = layerOf(rel(start));
    const rule = rules[layer];
    if (!rule || APP_NODE_FILES.includes(rel(start))) continue;
    // Depth-first walk from `start`, with the chain that led to each file.
    const seen = new Set<string>([start]);
    const stack: { file: string; chain: string[] }[] = [{ file: start, chain: [rel(start)] }];
    while (stack.length) {
      const { file, chain } = stack.pop()!;
      for (const { spec, target } of edges(file)) {
        const via = [...chain, `'${spec}'`].join(' -> ');
        if (target === undefined) bad.add(`${layer}: ${via}: cannot be resolved`);
        else if (target === null) {
          if (!rule.pkg(spec)) bad.add(`${layer}: ${via}: package not allowed in ${layer}`);
        } else {
          const tl = layerOf(rel(target));
          if (!rule.reach.includes(tl)) bad.add(`${layer}: ${via}: reaches ${tl} (${rel(target)})`);
          else if (!seen.has(target)) {
            seen.add(target);
            stack.push({ file: target, chain: [...chain, rel(target)] });
          }
        }
      }
    }
  }
  return [...bad].sort();
}

/** Direct uses of DOM or Node globals in src/core (the compiler checks too: src/core/tsconfig.json). */
export function coreGlobals(root: string, opts: CheckOptions = {}): string[] {
  const overlay = new Map(Object.entries(opts.overlay ?? {}).map(([k, v]) => [resolve(root, k), v]));
  const files = [...new Set([...sourcesUnder(join(root, 'src/core')), ...[...overlay.keys()].filter((p) => layerOf(relative(root, p)) === 'core')])];
  const bad: string[] = [];
  for (const file of files) {
    const text = overlay.get(file) ?? readFileSync(file, 'utf8');
    const code = text.replace(/\/\*[\s\S]*?\*\//g, '').replace(/\/\/.*$/gm, '');
    for (const g of ['document', 'window', 'process', 'Buffer', 'require', 'navigator', 'self']) {
      // the global itself, not a longer name that ends with it (ArrayBuffer.isView is fine)
      if (new RegExp(`(?<![\\w$.])${g}\\s*[.(\\[]`).test(code)) bad.push(`${relative(root, file)} uses ${g}`);
    }
  }
  return bad;
}

/**
 * Import cycles at run time among the project's files (src, app, cli,
 * bench): each strongly connected component of two or more files, as a
 * sorted list of paths. Type-only imports are erased by the compiler and do
 * not count (two classes that name each other's type are no cycle); a value
 * cycle means a helper lives in the wrong file.
 */
export function importCycles(root: string, opts: CheckOptions = {}): string[][] {
  const overlay = new Map(Object.entries(opts.overlay ?? {}).map(([k, v]) => [resolve(root, k), v]));
  const read = (p: string): string => overlay.get(p) ?? readFileSync(p, 'utf8');
  const exists = (p: string): boolean => overlay.has(p) || (existsSync(p) && statSync(p).isFile());
  const files = [...new Set([...['src', 'app', 'cli', 'bench'].flatMap((d) => sourcesUnder(join(root, d))), ...overlay.keys()])];
  const next = new Map<string, string[]>();
  for (const f of files) {
    const out: string[] = [];
    for (const spec of valueImportsOf(read(f))) {
      const bare = spec.split('?')[0];
      if (!bare.startsWith('.')) continue;
      const base = resolve(dirname(f), bare);
      const t = [base, base.replace(/\.js$/, '.ts'), `${base}.ts`, join(base, 'index.ts')].find(exists);
      if (t) out.push(t);
    }
    next.set(f, out);
  }
  // Tarjan's strongly connected components (iterative enough for this size: recursion depth = longest import chain)
  let index = 0;
  const idx = new Map<string, number>(), low = new Map<string, number>(), on = new Set<string>(), stack: string[] = [];
  const cycles: string[][] = [];
  const visit = (v: string): void => {
    idx.set(v, index); low.set(v, index); index++;
    stack.push(v); on.add(v);
    for (const w of next.get(v) ?? []) {
      if (!idx.has(w)) { visit(w); low.set(v, Math.min(low.get(v)!, low.get(w)!)); }
      else if (on.has(w)) low.set(v, Math.min(low.get(v)!, idx.get(w)!));
    }
    if (low.get(v) === idx.get(v)) {
      const comp: string[] = [];
      let w: string;
      do { w = stack.pop()!; on.delete(w); comp.push(w); } while (w !== v);
      if (comp.length > 1 || (next.get(v) ?? []).includes(v)) cycles.push(comp.map((p) => relative(root, p).split('\\').join('/')).sort());
    }
  };
  for (const f of files) if (!idx.has(f)) visit(f);
  return cycles;
}

/**
 * Imports of app/, cli/ and bench/ that reach into src/ by a path instead of
 * the package's public entries (`elastic-ffd/core`, `/three`, `/io`, `/bake`, `/parallel`):
 * what a user of the package cannot write is not used by its own front ends.
 */
export function deepImports(root: string, opts: CheckOptions = {}): string[] {
  const overlay = new Map(Object.entries(opts.overlay ?? {}).map(([k, v]) => [resolve(root, k), v]));
  const files = [...new Set([...['app', 'cli', 'bench'].flatMap((d) => sourcesUnder(join(root, d))), ...[...overlay.keys()].filter((p) => ['app', 'cli', 'bench'].includes(layerOf(relative(root, p))))])];
  const bad: string[] = [];
  for (const f of files) {
    for (const spec of importsOf(overlay.get(f) ?? readFileSync(f, 'utf8'))) {
      if (!spec.startsWith('.')) continue;
      const target = relative(root, resolve(dirname(f), spec)).split('\\').join('/');
      if (target.startsWith('src/')) bad.push(`${relative(root, f).split('\\').join('/')} imports '${spec}': use the public entry elastic-ffd/${layerOf(target)}`);
    }
  }
  return bad;
}
