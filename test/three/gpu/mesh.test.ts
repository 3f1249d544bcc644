/**
 * GPUCharacterMesh in Node (no WebGL): the geometry it builds, the material
 * patch applied to three.js's own vertex shaders of every built-in mesh
 * material, what it leaves alone (the caller's materials), rebuilds and
 * dispose. Compiling and drawing are checked in Chromium (browser.test.ts).
 */
import { describe, expect, it } from 'vitest';
import * as THREE from 'three';
import { BUILTIN_RIG, createBuiltinCharacter } from '../../../src/core/builtin/index.ts';
import { Character } from '../../../src/core/character/character.ts';
import { GPUCharacterMesh } from '../../../src/three/gpu/gpu-character-mesh.ts';
import { UPLOAD_LAYOUT } from '../../../src/three/gpu/pack.ts';
import { spreadWeights } from './rigs.ts';

/** What three.js hands onBeforeCompile, for the ShaderLib entry `lib`. */
function shaderOf(lib: keyof typeof THREE.ShaderLib) {
  const s = THREE.ShaderLib[lib];
  return { vertexShader: s.vertexShader, fragmentShader: s.fragmentShader, uniforms: THREE.UniformsUtils.clone(s.uniforms) } as unknown as THREE.WebGLProgramParametersWithUniforms;
}

function compileWith(m: THREE.Material, lib: keyof typeof THREE.ShaderLib) {
  const shader = shaderOf(lib);
  m.onBeforeCompile(shader, null as unknown as THREE.WebGLRenderer);
  return shader;
}

describe('GPUCharacterMesh (Node)', () => {
  it('geometry: the bind pose as it is (shared arrays), skin and lattice attributes, identity matrix, no culling', () => {
    const ch = new Character(createBuiltinCharacter(), BUILTIN_RIG);
    const view = new GPUCharacterMesh(ch);
    const g = view.geometry;
    expect(g.getAttribute('position').array).toBe(ch.model.mesh.positions);
    expect(g.getAttribute('normal').array).toBe(ch.model.mesh.normals);
    expect(g.getIndex()!.array).toBe(ch.model.mesh.indices);
    expect(g.getAttribute('color').array).toBe(ch.model.mesh.colors);
    const j0 = g.getAttribute('effdJoints0') as THREE.InterleavedBufferAttribute;
    expect(j0.data.array).toBe(view.pack.joints);
    expect([j0.itemSize, j0.offset, j0.data.stride]).toEqual([4, 0, 8]);
    expect(g.getAttribute('effdJoints1')).toBeUndefined(); // 4 influences suffice for the built-in character
    expect(g.getAttribute('effdLattices').array).toBe(view.pack.latticeIds);
    expect(g.getAttribute('effdLatticeBlend').array).toBe(view.pack.latticeBlend);
    expect(view.mesh.matrixWorld.equals(new THREE.Matrix4())).toBe(true);
    expect(view.mesh.matrixAutoUpdate).toBe(false);
    expect(view.mesh.frustumCulled).toBe(false);
    expect(view.uniforms.effdSkin.value).toBe(view.pack.skinTexture);
    view.dispose();
  });

  it('eight influences: effdJoints1 / effdWeights1 are slots 4..7 of the same interleaved arrays', () => {
    const ch = new Character(spreadWeights(createBuiltinCharacter()), BUILTIN_RIG);
    const view = new GPUCharacterMesh(ch);
    const j1 = view.geometry.getAttribute('effdJoints1') as THREE.InterleavedBufferAttribute;
    const w1 = view.geometry.getAttribute('effdWeights1') as THREE.InterleavedBufferAttribute;
    expect(j1.offset).toBe(4);
    expect(w1.data.array).toBe(view.pack.weights);
    expect(w1.getX(5)).toBe(view.pack.weights[8 * 5 + 4]);
    const shader = compileWith(view.material as THREE.Material, 'standard');
    expect(shader.vertexShader).toMatch(/#define EFFD_INFLUENCES 8/);
  });

  it("patches every built-in mesh material's vertex shader, and clones the caller's materials", () => {
    const ch = new Character(createBuiltinCharacter(), BUILTIN_RIG);
    const kinds: [THREE.Material, keyof typeof THREE.ShaderLib][] = [
      [new THREE.MeshBasicMaterial(), 'basic'], [new THREE.MeshLambertMaterial(), 'lambert'], [new THREE.MeshPhongMaterial(), 'phong'],
      [new THREE.MeshStandardMaterial(), 'standard'], [new THREE.MeshPhysicalMaterial(), 'physical'], [new THREE.MeshToonMaterial(), 'toon'],
      [new THREE.MeshMatcapMaterial(), 'matcap'], [new THREE.MeshNormalMaterial(), 'normal'],
    ];
    const originals = kinds.map(([m]) => m);
    const ownHook = originals[3].onBeforeCompile;
    const view = new GPUCharacterMesh(ch, originals);
    const patched = view.material as THREE.Material[];
    expect(patched.length).toBe(kinds.length);
    patched.forEach((m, i) => {
      expect(m).not.toBe(originals[i]);
      expect(m.type).toBe(originals[i].type);
      expect(m.customProgramCacheKey()).not.toBe(originals[i].customProgramCacheKey());
      const shader = compileWith(m, kinds[i][1]);
      const vs = shader.vertexShader;
      expect(vs, m.type).toMatch(/void main\(\) \{\s*effdDeform\(\);/);
      expect(vs).not.toMatch(/#include <begin_vertex>/);
      expect(vs).not.toMatch(/#include <beginnormal_vertex>/);
      expect(vs).toMatch(/vec3 transformed = effdPosition;/);
      expect(vs.indexOf('void effdDeform()')).toBeLessThan(vs.indexOf('void main()'));
      expect(shader.uniforms.effdSkin.value).toBe(view.pack.skinTexture);
      expect(shader.uniforms.effdPoints.value).toBe(view.pack.pointTexture);
      // the original still compiles to three's own shader
      const plain = shaderOf(kinds[i][1]);
      originals[i].onBeforeCompile(plain, null as unknown as THREE.WebGLRenderer);
      expect(plain.vertexShader).toBe(THREE.ShaderLib[kinds[i][1]].vertexShader);
    });
    expect(originals[3].onBeforeCompile).toBe(ownHook);
    // groups pick the materials as in CharacterMesh
    expect(view.geometry.groups.length).toBe(ch.model.mesh.groups?.length ?? 0);
    // shadows: depth materials patched without normals
    const depth = compileWith(view.mesh.customDepthMaterial!, 'depth').vertexShader;
    const distance = compileWith(view.mesh.customDistanceMaterial!, 'distance').vertexShader;
    for (const vs of [depth, distance]) {
      expect(vs).toMatch(/#define EFFD_NO_NORMALS/);
      expect(vs).toMatch(/vec3 transformed = effdPosition;/);
    }
    // dispose: the clones and the depth materials, never the caller's
    const disposed: THREE.Material[] = [];
    for (const m of [...patched, view.mesh.customDepthMaterial!, view.mesh.customDistanceMaterial!, ...originals]) m.addEventListener('dispose', () => disposed.push(m));
    view.dispose();
    expect(disposed.length).toBe(patched.length + 2);
    for (const m of originals) expect(disposed).not.toContain(m);
  });

  it("chains the caller's own onBeforeCompile and cache key", () => {
    const ch = new Character(createBuiltinCharacter(), BUILTIN_RIG);
    const m = new THREE.MeshLambertMaterial();
    const calls: string[] = [];
    m.onBeforeCompile = (s) => { calls.push('own'); s.vertexShader = s.vertexShader.replace('#include <project_vertex>', '// own edit\n#include <project_vertex>'); };
    m.customProgramCacheKey = () => 'own-key';
    const view = new GPUCharacterMesh(ch, m);
    const p = view.material as THREE.Material;
    const vs = compileWith(p, 'lambert').vertexShader;
    expect(calls).toEqual(['own']);
    expect(vs).toMatch(/\/\/ own edit/);
    expect(vs).toMatch(/effdDeform\(\);/);
    expect(p.customProgramCacheKey()).toMatch(/own-key/);
  });

  it('a rebuild of the core lattices replaces the membership attributes and lattice textures', () => {
    const ch = new Character(createBuiltinCharacter(), BUILTIN_RIG);
    const view = new GPUCharacterMesh(ch);
    const before = view.geometry.getAttribute('effdLattices');
    const points = view.uniforms.effdPoints.value;
    ch.setOptions({ degree: [5, 2, 2] });
    ch.update(1 / 60);
    expect(view.update() & UPLOAD_LAYOUT).toBe(UPLOAD_LAYOUT);
    expect(view.geometry.getAttribute('effdLattices')).not.toBe(before);
    expect(view.geometry.getAttribute('effdLattices').array).toBe(view.pack.latticeIds);
    expect(view.uniforms.effdPoints.value).not.toBe(points);
    expect(view.uniforms.effdPoints.value).toBe(view.pack.pointTexture);
    expect(view.uniforms.effdFrames.value).toBe(view.pack.frameTexture);
  });
});
