// The layering rule of the project (docs/design.md): imports flow one way,
// app/, cli/, bench/ -> src/three/, src/io/ -> src/core/. The checker
// (test/helpers/layers.ts) walks the import graph transitively from every file
// of every layer; the self-tests below show it failing on planted violations,
// so a pass means something.
import { describe, expect, it } from 'vitest';
import { mkdirSync, mkdtempSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { dirname, join } from 'node:path';
import { checkLayers, coreGlobals, deepImports, importCycles, importsOf } from './helpers/layers.ts';

const root = join(import.meta.dirname, '..');

/** A small project on disk: package.json and the given files. */
function fixture(files: Record<string, string>): { dir: string; done(): void } {
  const dir = mkdtempSync(join(tmpdir(), 'effd-arch-'));
  const all: Record<string, string> = {
    'package.json': JSON.stringify({ name: 'elastic-ffd', dependencies: { '@gltf-transform/core': '*' }, exports: { './core': './src/core/index.ts', './io': './src/io/gltf.ts', './bake': './src/bake/index.ts' } }),
    ...files,
  };
  for (const [p, text] of Object.entries(all)) {
    mkdirSync(dirname(join(dir, p)), { recursive: true });
    writeFileSync(join(dir, p), text);
  }
  return { dir, done: () => rmSync(dir, { recursive: true, force: true }) };
}

const CLEAN = {
  'src/core/index.ts': "export * from './math.ts';\n",
  'src/core/math.ts': 'export const one = 1;\n',
  'src/three/mesh.ts': "import * as THREE from 'three';\nimport { one } from '../core/math.ts';\nexport const m = new THREE.Object3D(), o = one;\n",
  'src/io/gltf.ts': "import { readFile } from 'node:fs/promises';\nimport { Document } from '@gltf-transform/core';\nimport { one } from '../core/index.ts';\nexport { readFile, Document, one };\n",
  'app/main.ts': "import { one } from 'elastic-ffd/core';\nimport { m } from '../src/three/mesh.ts';\nexport { one, m };\n",
  'cli/main.ts': "import { readFile } from '../src/io/gltf.ts';\nimport { x } from '../bench/harness.ts';\nexport { readFile, x };\n",
  'bench/harness.ts': "export const x = 2;\n",
};

describe('architecture', () => {
  it('the project keeps every layer rule (transitively)', () => {
    expect(checkLayers(root)).toEqual([]);
  });

  it('app/, cli/ and bench/ use the public entries (elastic-ffd/core, /three, /io, /bake, /parallel), no deep path into src/', () => {
    expect(deepImports(root)).toEqual([]);
  });

  it('the deep-import check fails on a planted deep import', () => {
    const bad = deepImports(root, { overlay: { 'cli/__planted.ts': "import { autoRig } from '../src/core/rig/autorig.ts';\nexport { autoRig };\n" } });
    expect(bad).toEqual(["cli/__planted.ts imports '../src/core/rig/autorig.ts': use the public entry elastic-ffd/core"]);
  });

  it('no import cycles (a helper in the wrong file makes one)', () => {
    expect(importCycles(root)).toEqual([]);
  });

  it('the cycle check fails on a planted cycle, and not on a type-only one', () => {
    const bad = importCycles(root, { overlay: { 'bench/suite.ts': "import { BENCH_DEFAULTS } from './harness.ts';\nexport const x = BENCH_DEFAULTS;\n" } });
    expect(bad.some((c) => c.includes('bench/harness.ts') && c.includes('bench/suite.ts'))).toBe(true);
    for (const typeOnly of ["import type { BenchOptions } from './harness.ts';\n", "import { type BenchOptions } from './harness.ts';\n", "export type { BenchOptions } from './harness.ts';\n"]) {
      expect(importCycles(root, { overlay: { 'bench/suite.ts': `${typeOnly}export const x = 1;\n` } }), typeOnly).toEqual([]);
    }
  });

  it('src/core uses no DOM or Node global directly', () => {
    expect(coreGlobals(root)).toEqual([]);
  });

  describe('the checker fails on a planted violation', () => {
    it('passes a clean fixture', () => {
      const f = fixture(CLEAN);
      try {
        expect(checkLayers(f.dir)).toEqual([]);
      } finally {
        f.done();
      }
    });

    it.each([
      ['core imports three', 'src/core/bad.ts', "import * as THREE from 'three';\n", /core: src\/core\/bad\.ts -> 'three': package not allowed/],
      ['core imports Node', 'src/core/bad.ts', "import { readFileSync } from 'fs';\n", /core: .*'fs': package not allowed/],
      ['core reaches io', 'src/core/bad.ts', "export { readFile } from '../io/gltf.ts';\n", /core: .*reaches io/],
      ['core imports type of three', 'src/core/bad.ts', "import type { Object3D } from 'three';\nexport type O = Object3D;\n", /core: .*'three'/],
      ['core dynamic import of app', 'src/core/bad.ts', "export const f = () => import('../../app/main.ts');\n", /core: .*reaches app/],
      ['three reaches io (which uses node:fs): the chain is named', 'src/three/bad.ts', "export { readFile } from '../io/gltf.ts';\n", /three: src\/three\/bad\.ts -> '..\/io\/gltf\.ts': reaches io/],
      ['three imports Node', 'src/three/bad.ts', "import { join } from 'node:path';\n", /three: .*'node:path': package not allowed/],
      ['io imports three', 'src/io/bad.ts', "import * as THREE from 'three';\n", /io: .*'three': package not allowed/],
      ['io reaches cli', 'src/io/bad.ts', "import '../../cli/main.ts';\n", /io: .*reaches cli/],
      ['app (browser) reaches io (Node)', 'app/bad.ts', "export { readFile } from '../src/io/gltf.ts';\n", /app: app\/bad\.ts -> '..\/src\/io\/gltf\.ts': reaches io/],
      ['bench reaches app', 'bench/bad.ts', "import '../app/main.ts';\n", /bench: .*reaches app/],
      ['the bake imports Node', 'src/bake/bad.ts', "import { readFile } from 'node:fs/promises';\n", /bake: .*'node:fs\/promises': package not allowed/],
      ['the bake reaches io', 'src/bake/bad.ts', "export * from '../io/gltf.ts';\n", /bake: .*reaches io/],
      ['the thread adapters reach three', 'src/parallel/bad.ts', "export * from '../three/mesh.ts';\n", /parallel: .*reaches three/],
      ['the thread adapters import a package', 'src/parallel/bad.ts', "import { Document } from '@gltf-transform/core';\nexport { Document };\n", /parallel: .*package not allowed/],
      ['app reaches io (Node) through the package entry', 'app/bad.ts', "export * from 'elastic-ffd/io';\n", /app: app\/bad\.ts -> 'elastic-ffd\/io': reaches io/],
      ['an import that does not resolve', 'src/core/bad.ts', "import './missing.ts';\n", /cannot be resolved/],
    ])('%s', (_name, path, text, expected) => {
      const f = fixture({ ...CLEAN, [path]: text });
      try {
        const bad = checkLayers(f.dir);
        expect(bad.length).toBeGreaterThan(0);
        expect(bad.join('\n')).toMatch(expected);
      } finally {
        f.done();
      }
    });

    it('a transitive violation through a core file is caught (three -> core -> io)', () => {
      const f = fixture({ ...CLEAN, 'src/core/math.ts': "export const one = 1;\nexport { readFile } from '../io/gltf.ts';\n" });
      try {
        const bad = checkLayers(f.dir).join('\n');
        expect(bad).toMatch(/three: src\/three\/mesh\.ts -> src\/core\/math\.ts -> '..\/io\/gltf\.ts': reaches io/);
      } finally {
        f.done();
      }
    });

    it('on the real tree: a planted src/three file importing src/io/gltf.ts fails', () => {
      const bad = checkLayers(root, { overlay: { 'src/three/__planted.ts': "import { loadGltf } from '../io/gltf.ts';\nexport { loadGltf };\n" } });
      expect(bad.join('\n')).toMatch(/three: src\/three\/__planted\.ts -> '..\/io\/gltf\.ts': reaches io/);
    });

    it('DOM and Node globals in core are caught', () => {
      const bad = coreGlobals(root, { overlay: { 'src/core/__planted.ts': 'export const w = () => window.innerWidth + process.pid;\n// document.body in a comment is fine\n' } });
      expect(bad).toEqual(['src/core/__planted.ts uses window', 'src/core/__planted.ts uses process']);
    });

    it('reads every kind of import specifier', () => {
      const text = "import a from './a.ts';\nimport type { B } from './b.ts';\nexport * from './c.ts';\nexport { d } from './d.ts';\nconst e = await import('./e.ts');\nimport './f.ts';\n";
      expect(importsOf(text)).toEqual(['./a.ts', './b.ts', './c.ts', './d.ts', './e.ts', './f.ts']);
    });
  });
});
