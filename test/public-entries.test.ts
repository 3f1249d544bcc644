// The package's public entries (package.json `exports`) used as a user would:
// this file imports nothing but `elastic-ffd/*`, and runs the README's library
// examples as they are written (in a child tsx process inside the package, so
// that the self-reference resolves through `exports` like an installed copy).
import { describe, expect, it } from 'vitest';
import { spawnSync } from 'node:child_process';
import { existsSync, mkdirSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';
import * as bake from 'elastic-ffd/bake';
import * as core from 'elastic-ffd/core';
import * as io from 'elastic-ffd/io';
import * as parallel from 'elastic-ffd/parallel';
import * as three from 'elastic-ffd/three';
import { HAVE_MODELS, modelPath } from './io/models.ts';

const root = join(import.meta.dirname, '..');
const pkg = JSON.parse(readFileSync(join(root, 'package.json'), 'utf8')) as { exports: Record<string, string> };

/** The ```ts blocks of the README's "## The library" section, in order. */
function readmeLibraryBlocks(): string[] {
  const text = readFileSync(join(root, 'README.md'), 'utf8');
  const start = text.indexOf('## The library');
  const section = text.slice(start, text.indexOf('\n## ', start + 5));
  return [...section.matchAll(/```ts\n([\s\S]*?)```/g)].map((m) => m[1]);
}

/** Runs a module text with tsx from test-output/ (inside the package); returns its output. */
function runModule(name: string, text: string): { status: number | null; out: string } {
  const dir = join(root, 'test-output');
  mkdirSync(dir, { recursive: true });
  const file = join(dir, `${name}-${process.pid}.mts`);
  writeFileSync(file, text);
  try {
    const tsx = join(root, 'node_modules', 'tsx', 'dist', 'cli.mjs');
    const r = spawnSync(process.execPath, [tsx, file], { cwd: root, encoding: 'utf8', timeout: 120_000 });
    return { status: r.status, out: r.stdout + r.stderr };
  } finally {
    rmSync(file, { force: true });
  }
}

describe('public entries', () => {
  it('package.json exports core, three, io, bake and parallel, each to a file that exists', () => {
    expect(Object.keys(pkg.exports).sort()).toEqual(['./bake', './core', './io', './parallel', './three']);
    for (const target of Object.values(pkg.exports)) expect(existsSync(join(root, target)), target).toBe(true);
  });

  it('each entry carries what its docs name', () => {
    for (const k of ['Character', 'createBuiltinCharacter', 'BUILTIN_RIG', 'SpringSystem', 'solveCCD', 'FFDJob', 'CHARACTER_DEFAULTS', 'CHARACTER_OPTIONS', 'MAX_DEGREE', 'mat3', 'runScenario', 'autoRig', 'parseRig']) {
      expect(core, k).toHaveProperty(k);
    }
    for (const k of ['CharacterMesh', 'GPUCharacterMesh', 'LatticeHelper', 'BoneHelper', 'TargetHelper', 'modelFromThree', 'gpuReferenceVertex']) expect(three, k).toHaveProperty(k);
    for (const k of ['loadGltfCharacter', 'readRigFile']) expect(io, k).toHaveProperty(k);
    for (const k of ['bakeScenario', 'bakeToGLB', 'BAKE_DEFAULTS']) expect(bake, k).toHaveProperty(k);
    expect(parallel).toHaveProperty('createNodeDeformPool');
  });

  it('elastic-ffd/parallel: a pool made through the entry (1 worker thread) gives the single-thread output, bit for bit', async () => {
    const model = core.createBuiltinCharacter();
    const single = new core.Character(model, core.BUILTIN_RIG), split = new core.Character(model, core.BUILTIN_RIG, { cpuDeform: false });
    const pool = await parallel.createNodeDeformPool(split, { workers: 1, minVertices: 0 });
    try {
      expect(pool.threads).toBe(2);
      expect(pool.parts).toBe(2); // the deprecated old name of threads still answers
      const target = single.handPosition(new Float64Array(3), 0);
      target[0] += 0.3; target[1] += 0.3;
      for (const c of [single, split]) c.reach(0, target);
      for (let f = 0; f < 30; f++) {
        single.update(1 / 60); split.update(1 / 60); pool.update();
      }
      expect(Buffer.from(pool.positions.buffer, 0, pool.positions.byteLength).equals(Buffer.from(single.positions.buffer, single.positions.byteOffset, single.positions.byteLength))).toBe(true);
      expect(Buffer.from(pool.normals.buffer, 0, pool.normals.byteLength).equals(Buffer.from(single.normals.buffer, single.normals.byteOffset, single.normals.byteLength))).toBe(true);
    } finally {
      pool.close();
    }
  });

  it("the README's examples import only the public entries", () => {
    const blocks = readmeLibraryBlocks();
    expect(blocks.length).toBeGreaterThanOrEqual(2);
    for (const b of blocks) {
      for (const m of b.matchAll(/from '([^']+)'/g)) expect(m[1], b).toMatch(/^elastic-ffd\/(core|three|io|bake)$|^three$/);
    }
  });

  it("the README's library example runs as written (built-in character, three.js view, a reach)", () => {
    const [example] = readmeLibraryBlocks();
    // what the snippet takes from its surroundings: a material, a scene, a point, a frame time
    const prelude = `import * as THREE from 'three';\nconst material = new THREE.MeshStandardMaterial();\nconst scene = new THREE.Scene();\nconst point = [0.55, 1.35, 0.35];\nconst dt = 1 / 60;\n`;
    const loop = example.replace('// each frame:\n', 'for (let f = 0; f < 90; f++) {\n').replace(/(view\.sync\(\);[^\n]*\n)/, '$1}\n');
    const check = `
const hand = new Float64Array(3);
character.handPosition(hand, character.nearestLimb(point));
const d = Math.hypot(hand[0] - point[0], hand[1] - point[1], hand[2] - point[2]);
if (!(scene.children.includes(view.mesh))) throw new Error('the mesh is not in the scene');
if (!(character.limbs.some((l) => l.stretch > 1.01))) throw new Error('no limb stretched');
console.log('README example ok: hand ' + d.toFixed(3) + ' from the point');
`;
    const r = runModule('readme-library', prelude + loop + check);
    expect(r.out).toMatch(/README example ok/);
    expect(r.status).toBe(0);
  }, 150_000);

  it.skipIf(!HAVE_MODELS)("the README's own-character example runs on a real glTF (CesiumMan)", () => {
    const [, own] = readmeLibraryBlocks();
    const text = `import { Character } from 'elastic-ffd/core';\n${own.replace("'hero.glb'", JSON.stringify(modelPath('CesiumMan.glb')))}\nconsole.log('own character ok: ' + hero.limbs.map((l) => l.name).join(', '));\n`;
    const r = runModule('readme-own', text);
    expect(r.out).toMatch(/own character ok: arm/);
    expect(r.status).toBe(0);
  }, 150_000);
  if (!HAVE_MODELS) it.skip('real-model README example: /work/shared/models is absent', () => {});
});
