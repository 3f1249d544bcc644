/**
 * Browser side of test/three/gpu/browser.test.ts (served by Vite from this
 * folder): `window.gpuTest.run()` builds the built-in character in stretched
 * poses, draws it with GPUCharacterMesh in WebGL2 (SwiftShader in the tests)
 * and returns, as plain data, what the shader computed (read back from a
 * float render target), what gpuReferenceVertex computes from the same
 * uploaded arrays, and the core's CPU output; plus a CPU-vs-GPU image
 * comparison and the shader error checks; and a pose whose reaching arm the
 * body colliders push out. The assertions are in the test.
 */
import * as THREE from 'three';
import { Character } from '../../../src/core/character/character.ts';
import { BUILTIN_RIG, createBuiltinCharacter } from '../../../src/core/builtin/index.ts';
import { CharacterMesh } from '../../../src/three/character-mesh.ts';
import { GPUCharacterMesh, checkDeformShader, gpuReferenceDeform, standaloneVertexShader } from '../../../src/three/gpu/index.ts';
import { overlappingRig, spreadWeights } from './rigs.ts';
import { pushPose, stretchPose } from './poses.ts';

interface ErrorInfo { name: string; where: string; message: string }
function errorInfo(e: unknown): ErrorInfo {
  const x = e as { name?: string; where?: string; message?: string };
  return { name: String(x?.name), where: String(x?.where), message: String(x?.message ?? e) };
}

function material(): THREE.MeshStandardMaterial {
  return new THREE.MeshStandardMaterial({ vertexColors: true, roughness: 0.6, metalness: 0 });
}

/** One character, one pose: GPU read-back, reference, core CPU output. */
function deformCase(renderer: THREE.WebGLRenderer, name: string, ch: Character) {
  const view = new GPUCharacterMesh(ch, material());
  view.update();
  const n = ch.vertexCount;
  const gpuP = new Float32Array(3 * n), gpuN = new Float32Array(3 * n), refP = new Float32Array(3 * n), refN = new Float32Array(3 * n);
  view.readBack(renderer, gpuP, gpuN);
  gpuReferenceDeform(refP, refN, view.pack);
  const boxes = ch.lattices.map((l) => Math.max(l.volume.size[0], l.volume.size[1], l.volume.size[2]));
  const out = {
    name, vertices: n, influences: view.pack.influences, maxLatticesPerVertex: view.pack.maxLatticesPerVertex, stretch: ch.limbs.map((l) => l.stretch),
    degrees: ch.lattices.map((l) => Array.from(l.volume.degree)), boxes,
    gpuP: Array.from(gpuP), gpuN: Array.from(gpuN), refP: Array.from(refP), refN: Array.from(refN),
    cpuP: Array.from(ch.positions), cpuN: Array.from(ch.normals),
  };
  view.dispose();
  return out;
}

/** Renders `object` (added to a lit scene with a ground that receives its shadow) into an 8-bit target. */
function snapshot(renderer: THREE.WebGLRenderer, object: THREE.Object3D | null, height: number, target: THREE.WebGLRenderTarget): Uint8Array {
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0x202830);
  scene.add(new THREE.HemisphereLight(0xffffff, 0x404040, 1.0));
  const sun = new THREE.DirectionalLight(0xffffff, 2.0);
  sun.position.set(1.5, 3, 2);
  sun.castShadow = true;
  sun.shadow.mapSize.set(512, 512);
  const c = sun.shadow.camera as THREE.OrthographicCamera;
  c.left = -2; c.right = 2; c.top = 2; c.bottom = -2; c.near = 0.1; c.far = 10;
  scene.add(sun);
  const ground = new THREE.Mesh(new THREE.PlaneGeometry(6, 6), new THREE.MeshStandardMaterial({ color: 0x808080 }));
  ground.rotation.x = -Math.PI / 2;
  ground.receiveShadow = true;
  scene.add(ground);
  if (object) scene.add(object);
  const camera = new THREE.PerspectiveCamera(40, target.width / target.height, 0.05, 20);
  camera.position.set(0.4, height * 0.6, 3.6);
  camera.lookAt(0, height * 0.55, 0);
  renderer.setRenderTarget(target);
  renderer.render(scene, camera);
  const px = new Uint8Array(4 * target.width * target.height);
  renderer.readRenderTargetPixels(target, 0, 0, target.width, target.height, px);
  renderer.setRenderTarget(null);
  if (object) scene.remove(object);
  ground.geometry.dispose();
  (ground.material as THREE.Material).dispose();
  return px;
}

function imageCase(renderer: THREE.WebGLRenderer) {
  const ch = new Character(createBuiltinCharacter(), BUILTIN_RIG);
  stretchPose(ch);
  const height = 1.6;
  const target = new THREE.WebGLRenderTarget(320, 240, { type: THREE.UnsignedByteType });
  const cpu = new CharacterMesh(ch, material());
  const gpu = new GPUCharacterMesh(ch, material());
  gpu.update();
  const empty = snapshot(renderer, null, height, target);
  const a = snapshot(renderer, cpu.mesh, height, target);
  const b = snapshot(renderer, gpu.mesh, height, target);
  let covered = 0, differing = 0, maxDiff = 0, sumDiff = 0;
  for (let p = 0; p < a.length; p += 4) {
    let bg = 0, d = 0;
    for (let c = 0; c < 3; c++) { bg = Math.max(bg, Math.abs(a[p + c] - empty[p + c])); d = Math.max(d, Math.abs(a[p + c] - b[p + c])); }
    if (bg > 0) covered++; // the character or its shadow
    if (d > 16) differing++;
    maxDiff = Math.max(maxDiff, d);
    sumDiff += d;
  }
  // Also: the patched material compiles cleanly through three.js for this scene.
  let compileError: ErrorInfo | null = null;
  const scene = new THREE.Scene();
  scene.add(new THREE.DirectionalLight(0xffffff, 1), gpu.mesh);
  try { gpu.compile(renderer, scene, new THREE.PerspectiveCamera()); } catch (e) { compileError = errorInfo(e); }
  // Leave the GPU character on the canvas for the screenshot.
  renderer.setSize(320, 240, false);
  const show = new THREE.Scene();
  show.background = new THREE.Color(0x202830);
  show.add(new THREE.HemisphereLight(0xffffff, 0x404040, 1.0), gpu.mesh);
  const cam = new THREE.PerspectiveCamera(40, 320 / 240, 0.05, 20);
  cam.position.set(0.4, height * 0.6, 3.6);
  cam.lookAt(0, height * 0.55, 0);
  renderer.render(show, cam);
  cpu.dispose();
  target.dispose();
  return { pixels: a.length / 4, covered, differing, maxDiff, meanDiff: sumDiff / (a.length / 4), compileError };
}

function shaderErrors(renderer: THREE.WebGLRenderer) {
  const gl = renderer.getContext() as WebGL2RenderingContext;
  let good: ErrorInfo | null = null, broken: ErrorInfo | null = null, material: ErrorInfo | null = null;
  try { checkDeformShader(gl); } catch (e) { good = errorInfo(e); }
  // A deliberate mistake on one line of the stand-alone shader: the error must name it.
  try { checkDeformShader(gl, standaloneVertexShader({ influences: 4, normals: true }, 'gl_Position = vec4(effdPosition, 1.0) * effdNotDeclared;')); } catch (e) { broken = errorInfo(e); }
  // A material whose own onBeforeCompile breaks the shader: compile() must throw, naming the material.
  const ch = new Character(createBuiltinCharacter(), BUILTIN_RIG);
  const bad = new THREE.MeshLambertMaterial({ name: 'broken-on-purpose' });
  bad.onBeforeCompile = (s) => { s.vertexShader = s.vertexShader.replace('#include <project_vertex>', 'effdNotDeclared = 1.0;\n#include <project_vertex>'); };
  const view = new GPUCharacterMesh(ch, bad);
  const scene = new THREE.Scene();
  scene.add(view.mesh);
  try { view.compile(renderer, scene, new THREE.PerspectiveCamera()); } catch (e) { material = errorInfo(e); }
  view.dispose();
  return { good, broken, material };
}

async function run() {
  const canvas = document.createElement('canvas');
  document.body.append(canvas);
  const renderer = new THREE.WebGLRenderer({ canvas, antialias: false });
  renderer.setPixelRatio(1);
  renderer.setSize(320, 240, false);
  renderer.shadowMap.enabled = true;
  const gl = renderer.getContext() as WebGL2RenderingContext;
  const dbg = gl.getExtension('WEBGL_debug_renderer_info');
  const info = {
    webgl2: typeof WebGL2RenderingContext !== 'undefined' && gl instanceof WebGL2RenderingContext,
    renderer: String(dbg ? gl.getParameter(dbg.UNMASKED_RENDERER_WEBGL) : gl.getParameter(gl.RENDERER)),
  };
  const errors = shaderErrors(renderer);

  const builtin = new Character(createBuiltinCharacter(), BUILTIN_RIG);
  stretchPose(builtin);
  const overlapping = new Character(createBuiltinCharacter(), overlappingRig(), { degree: [8, 2, 3] });
  stretchPose(overlapping);
  const eight = new Character(spreadWeights(createBuiltinCharacter()), BUILTIN_RIG);
  stretchPose(eight);
  const cases = [
    deformCase(renderer, 'built-in character, both arms stretched', builtin),
    deformCase(renderer, 'overlapping lattices, degree [8, 2, 3]', overlapping),
    deformCase(renderer, 'eight influences per vertex', eight),
  ];
  // the body colliders' push (issue 10): the left arm pressed into the torso
  const pushed = new Character(createBuiltinCharacter(), BUILTIN_RIG, { colliders: 'auto' });
  const limb = pushPose(pushed);
  const push = { ...deformCase(renderer, 'left arm pushed out of the body colliders', pushed), depthBefore: pushed.collision!.limbs[limb]!.depthBefore, colliders: pushed.collision!.colliders.count };
  const image = imageCase(renderer);
  return { info, errors, cases, push, image };
}

(window as unknown as { gpuTest: unknown }).gpuTest = { run, ready: true };
