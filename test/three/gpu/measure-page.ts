/**
 * Browser side of measure.ts: frame times of the CPU path (Character.update
 * with skinning + FFD, CharacterMesh.sync, render) against the GPU path
 * (Character.update without its skinning + FFD, GPUCharacterMesh.update,
 * render), each frame closed by a 1-pixel readPixels so that the renderer has
 * finished. The character reaches for a target that circles beyond its rest
 * reach, so IK, stretch and springs work every frame ('-idle': it stands
 * still, the lattices are at rest and the shader only skins).
 */
import * as THREE from 'three';
import { Character } from '../../../src/core/character/character.ts';
import { BUILTIN_RIG, createBuiltinCharacter, type BuiltinOptions } from '../../../src/core/builtin/index.ts';
import { CharacterMesh } from '../../../src/three/character-mesh.ts';
import { GPUCharacterMesh } from '../../../src/three/gpu/index.ts';

type Path = 'cpu' | 'gpu' | 'gpu+cpu' | 'cpu-idle' | 'gpu-idle';

function median(a: number[]): number {
  const s = [...a].sort((x, y) => x - y);
  return s[Math.floor(s.length / 2)];
}

function measurePath(renderer: THREE.WebGLRenderer, path: Path, model: Partial<BuiltinOptions>, frames: number, shadows: boolean) {
  const ch = new Character(createBuiltinCharacter(model), BUILTIN_RIG);
  const idle = path.endsWith('-idle');
  if (path === 'gpu' || path === 'gpu-idle') {
    // Emulates the hook the GPU path needs from the core (not there yet): skip the CPU skinning and lattices.
    (ch as unknown as { runSkinAndLattices: () => void }).runSkinAndLattices = () => {};
  }
  const material = new THREE.MeshStandardMaterial({ vertexColors: true, roughness: 0.6 });
  const cpuView = path.startsWith('cpu') ? new CharacterMesh(ch, material) : null;
  const gpuView = cpuView ? null : new GPUCharacterMesh(ch, material);
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0x202830);
  scene.add(new THREE.HemisphereLight(0xffffff, 0x404040, 1.0));
  const sun = new THREE.DirectionalLight(0xffffff, 2.0);
  sun.position.set(1.5, 3, 2);
  sun.castShadow = shadows;
  scene.add(sun);
  const ground = new THREE.Mesh(new THREE.PlaneGeometry(6, 6), new THREE.MeshStandardMaterial({ color: 0x808080 }));
  ground.rotation.x = -Math.PI / 2;
  ground.receiveShadow = true;
  scene.add(ground, (cpuView ?? gpuView)!.mesh);
  const size = renderer.getSize(new THREE.Vector2());
  const camera = new THREE.PerspectiveCamera(40, size.x / size.y, 0.05, 20);
  camera.position.set(0.4, 1.0, 3.6);
  camera.lookAt(0, 0.9, 0);
  const gl = renderer.getContext();
  const px = new Uint8Array(4);
  const root = ch.chainRoot([0, 0, 0], 0), r = 1.6 * ch.restReach(0);
  const target = new Float64Array(3);
  const upd: number[] = [], sync: number[] = [], draw: number[] = [], total: number[] = [];
  let t = 0;
  for (let f = 0; f < frames + 15; f++) {
    t += 1 / 60;
    target[0] = root[0] + r * Math.cos(t); target[1] = root[1] + 0.2 * Math.sin(3 * t); target[2] = root[2] + r * Math.abs(Math.sin(t));
    const t0 = performance.now();
    if (!idle) ch.reach(0, target);
    ch.update(1 / 60);
    const t1 = performance.now();
    if (cpuView) cpuView.sync(); else gpuView!.update();
    const t2 = performance.now();
    renderer.render(scene, camera);
    gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, px);
    const t3 = performance.now();
    if (f >= 15) { upd.push(t1 - t0); sync.push(t2 - t1); draw.push(t3 - t2); total.push(t3 - t0); }
  }
  cpuView?.dispose();
  gpuView?.dispose();
  return { path, vertices: ch.vertexCount, deformed: ch.deformedVertexCount, shadows, frames, updateMs: median(upd), syncMs: median(sync), renderMs: median(draw), frameMs: median(total) };
}

async function measure(options: { frames: number; width: number; height: number; models: Partial<BuiltinOptions>[] }) {
  const canvas = document.createElement('canvas');
  document.body.append(canvas);
  const renderer = new THREE.WebGLRenderer({ canvas, antialias: false });
  renderer.setPixelRatio(1);
  renderer.setSize(options.width, options.height, false);
  renderer.shadowMap.enabled = true;
  const gl = renderer.getContext() as WebGL2RenderingContext;
  const dbg = gl.getExtension('WEBGL_debug_renderer_info');
  const out = [];
  for (const model of options.models) {
    for (const shadows of [false, true]) {
      for (const path of ['cpu', 'gpu', 'gpu+cpu', 'cpu-idle', 'gpu-idle', 'cpu', 'gpu'] as Path[]) out.push({ model, ...measurePath(renderer, path, model, options.frames, shadows) });
    }
  }
  return { renderer: String(dbg ? gl.getParameter(dbg.UNMASKED_RENDERER_WEBGL) : gl.getParameter(gl.RENDERER)), size: [options.width, options.height], results: out };
}

(window as unknown as { gpuMeasure: unknown }).gpuMeasure = { measure, ready: true };
