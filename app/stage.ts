/**
 * The stage: renderer, scene, camera with OrbitControls, lights, ground and
 * blob shadows. Sized from the character's height so any model scale frames
 * the same way. Resizing and high-DPI screens: the pixel ratio is
 * min(devicePixelRatio, 2), and `resize()` follows the canvas' CSS size.
 */
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { defaultView } from './camera.ts';

export interface Stage {
  renderer: THREE.WebGLRenderer;
  scene: THREE.Scene;
  camera: THREE.PerspectiveCamera;
  controls: OrbitControls;
  ground: THREE.Mesh;
  /** Frames the camera on a character of this height (world units) standing at (cx, groundY, cz). */
  frame(height: number, groundY: number, cx: number, cz: number): void;
  resize(): void;
  /** Scale of the pixel ratio (1: min(devicePixelRatio, 2)); quality.ts lowers it on slow renderers. */
  pixelScale: number;
  /** A soft round shadow on the ground (a textured quad), radius in world units. */
  blobShadow(radius: number): THREE.Mesh;
}

export function createStage(container: HTMLElement, antialias = true): Stage {
  const renderer = new THREE.WebGLRenderer({ antialias, preserveDrawingBuffer: false });
  renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
  renderer.outputColorSpace = THREE.SRGBColorSpace;
  renderer.domElement.id = 'viewport';
  container.appendChild(renderer.domElement);

  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0xbfe3f5);
  scene.fog = new THREE.Fog(0xbfe3f5, 12, 40);

  const camera = new THREE.PerspectiveCamera(45, 1, 0.01, 200);
  const controls = new OrbitControls(camera, renderer.domElement);
  controls.enableDamping = true;
  controls.dampingFactor = 0.12;

  scene.add(new THREE.HemisphereLight(0xffffff, 0x8a7a66, 1.6));
  const sun = new THREE.DirectionalLight(0xffffff, 2.2);
  sun.position.set(2, 5, 4);
  scene.add(sun);

  const groundMaterial = new THREE.MeshStandardMaterial({ color: 0xe9e4d8, roughness: 0.95 });
  const ground = new THREE.Mesh(new THREE.CircleGeometry(1, 96), groundMaterial);
  ground.rotation.x = -Math.PI / 2;
  ground.name = 'ground';
  scene.add(ground);
  const grid = new THREE.GridHelper(1, 20, 0xc9c2b0, 0xd8d2c2);
  grid.name = 'grid';
  scene.add(grid);

  // One shared radial-gradient texture for all blob shadows.
  const c = document.createElement('canvas');
  c.width = c.height = 64;
  const g = c.getContext('2d')!;
  const grad = g.createRadialGradient(32, 32, 0, 32, 32, 32);
  grad.addColorStop(0, 'rgba(0,0,0,0.45)');
  grad.addColorStop(1, 'rgba(0,0,0,0)');
  g.fillStyle = grad;
  g.fillRect(0, 0, 64, 64);
  const shadowTexture = new THREE.CanvasTexture(c);
  const shadowMaterial = new THREE.MeshBasicMaterial({ map: shadowTexture, transparent: true, depthWrite: false });
  const shadowGeometry = new THREE.PlaneGeometry(2, 2).rotateX(-Math.PI / 2);

  let groundLevel = 0;
  const stage: Stage = {
    renderer,
    scene,
    camera,
    controls,
    ground,
    pixelScale: 1,
    frame(height, groundY, cx, cz) {
      groundLevel = groundY;
      const h = height > 0 ? height : 1;
      ground.scale.setScalar(12 * h);
      ground.position.set(cx, groundY, cz);
      grid.scale.setScalar(8 * h);
      grid.position.set(cx, groundY + 0.001 * h, cz);
      scene.fog = new THREE.Fog(0xbfe3f5, 7 * h, 20 * h);
      camera.near = 0.01 * h;
      camera.far = 60 * h;
      const view = defaultView(h, groundY, cx, cz); // camera.ts: the reaching arm across the screen
      camera.position.set(...view.position);
      controls.target.set(...view.target);
      controls.minDistance = 0.3 * h;
      controls.maxDistance = 12 * h;
      controls.maxPolarAngle = Math.PI * 0.495;
      camera.updateProjectionMatrix();
      controls.update();
    },
    resize() {
      const el = renderer.domElement.parentElement ?? document.body;
      const w = Math.max(1, el.clientWidth), h = Math.max(1, el.clientHeight);
      renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2) * stage.pixelScale);
      renderer.setSize(w, h, true);
      camera.aspect = w / h;
      camera.updateProjectionMatrix();
    },
    blobShadow(radius) {
      const m = new THREE.Mesh(shadowGeometry, shadowMaterial);
      m.scale.setScalar(radius);
      m.position.y = groundLevel + 0.002 * radius;
      m.renderOrder = 1;
      m.name = 'blob-shadow';
      return m;
    },
  };
  stage.resize();
  return stage;
}
