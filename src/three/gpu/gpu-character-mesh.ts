/**
 * GPUCharacterMesh: draws a core Character with the skinning and the
 * bone-lattice FFD evaluated per vertex in the vertex shader (the paper's
 * future work, after Chua & Neumann 2000: Bézier deformation on the graphics
 * card, the way skinning is done there). The CPU still runs IK, springs and
 * hierarchy offsets (`Character.update`); `update()` then hands the GPU only
 * the skin matrices, the lattice frames and the control points that changed
 * (GPUDeformPack), a few kB a frame, instead of every vertex.
 *
 * Design note.
 * - The geometry holds the bind pose, static: `position` and `normal` are
 *   the model's own arrays (bind space, no copy), plus joints and weights
 *   (two vec4 pairs over one interleaved copy normalised as the core does)
 *   and the lattice membership (two vec4: ids, blend weights). Nothing per
 *   vertex is uploaded after the first frame.
 * - Materials: each given material is cloned (a patch must not leak into
 *   other meshes sharing it) and patched with `onBeforeCompile`: the
 *   deformation chunk (shader.ts) runs first in main and `begin_vertex` /
 *   `beginnormal_vertex` read its world-space results. Any built-in mesh
 *   material works (Basic, Lambert, Phong, Standard, Physical, Toon, Normal,
 *   Matcap); shadows use patched depth and distance materials. Tangents
 *   (normal maps with a `tangent` attribute) are not deformed.
 * - The mesh's matrix is the identity (the shader's output is world space).
 * - Frustum culling is off: the bind-pose bounds do not contain the posed,
 *   stretched character, and bounds that do would have to be computed from
 *   the deformed vertices, which only the GPU has. Raycasting the mesh would
 *   hit the bind pose, so `mesh.raycast` does nothing (pick with the CPU
 *   positions or `readBack`).
 * - `update()` allocates nothing (see GPUDeformPack); a rebuild of the
 *   core's lattices (new degree or selection) or of its colliders replaces
 *   the membership attributes and the lattice textures once.
 * - Body colliders (issue 10): the shader pushes the vertices of a reaching
 *   limb out of them (shader.ts `effdPush`), from uniforms (at most
 *   GPU_MAX_COLLIDERS colliders) and one attribute (the vertex's limb and
 *   the colliders it ignores).
 */
import * as THREE from 'three';
import { ElasticFFDError } from '../../core/errors.ts';
import { GPUDeformPack, UPLOAD_LAYOUT, type GPUDeformPackOptions } from './pack.ts';
import { deformChunk, patchVertexShader, checkDeformShader, standaloneVertexShader } from './shader.ts';
import { GPU_MAX_LATTICES_PER_VERTEX, type GPUCharacterView } from './layout.ts';

export interface GPUCharacterMeshOptions extends GPUDeformPackOptions {
  /** Cast shadows (with patched depth / distance materials). */
  castShadow: boolean;
}

export const GPU_CHARACTER_MESH_DEFAULTS: Readonly<GPUCharacterMeshOptions> = Object.freeze({ textureWidth: 256, castShadow: true });

/** Uniforms shared by every material this mesh patches (the textures are swapped on a rebuild). */
interface DeformUniforms {
  effdSkin: THREE.IUniform<THREE.Texture>;
  effdFrames: THREE.IUniform<THREE.Texture>;
  effdPoints: THREE.IUniform<THREE.Texture>;
  [name: string]: THREE.IUniform;
}

interface ReadBack {
  target: THREE.WebGLRenderTarget;
  width: number;
  height: number;
  scene: THREE.Scene;
  material: THREE.ShaderMaterial;
  camera: THREE.Camera;
  buffer: Float32Array;
}

const CACHE_KEY = 'elastic-ffd-gpu-1';

export class GPUCharacterMesh {
  readonly mesh: THREE.Mesh;
  readonly geometry: THREE.BufferGeometry;
  /** The patched clones of the given materials (or the default one); disposed by dispose(). */
  readonly material: THREE.Material | THREE.Material[];
  readonly pack: GPUDeformPack;
  readonly options: GPUCharacterMeshOptions;
  readonly uniforms: DeformUniforms;
  private readonly depthMaterials: THREE.Material[] = [];
  private readback: ReadBack | null = null;
  private layoutVersion = -1;
  private readonly character: GPUCharacterView;

  constructor(character: GPUCharacterView, material?: THREE.Material | THREE.Material[], options: Partial<GPUCharacterMeshOptions> = {}) {
    this.options = { ...GPU_CHARACTER_MESH_DEFAULTS, ...options };
    this.character = character;
    this.pack = new GPUDeformPack(character, { textureWidth: this.options.textureWidth });
    const pack = this.pack;
    const mesh = character.model.mesh;
    this.uniforms = {
      effdSkin: { value: pack.skinTexture },
      effdFrames: { value: pack.frameTexture },
      effdPoints: { value: pack.pointTexture },
      // the body colliders' push (issue 10; shader.ts effdPush): count 0 = none
      effdColliderA: { value: pack.colliderA },
      effdColliderB: { value: pack.colliderB },
      effdColliderCount: { value: pack.colliderCount },
      effdCollideMargin: { value: pack.collideMargin },
      effdLimbsOn: { value: pack.limbsOn },
    };

    const g = new THREE.BufferGeometry();
    g.setIndex(new THREE.BufferAttribute(mesh.indices, 1));
    g.setAttribute('position', new THREE.BufferAttribute(pack.bindPositions, 3)); // bind space
    g.setAttribute('normal', new THREE.BufferAttribute(pack.bindNormals, 3));
    if (mesh.colors) g.setAttribute('color', new THREE.BufferAttribute(mesh.colors, 3));
    if (mesh.uvs) g.setAttribute('uv', new THREE.BufferAttribute(mesh.uvs, 2));
    const joints = new THREE.InterleavedBuffer(pack.joints, 8);
    const weights = new THREE.InterleavedBuffer(pack.weights, 8);
    g.setAttribute('effdJoints0', new THREE.InterleavedBufferAttribute(joints, 4, 0));
    g.setAttribute('effdWeights0', new THREE.InterleavedBufferAttribute(weights, 4, 0));
    if (pack.influences === 8) {
      g.setAttribute('effdJoints1', new THREE.InterleavedBufferAttribute(joints, 4, 4));
      g.setAttribute('effdWeights1', new THREE.InterleavedBufferAttribute(weights, 4, 4));
    }
    if (mesh.groups && Array.isArray(material) && material.length > 0) {
      for (const gr of mesh.groups) g.addGroup(gr.start, gr.count, gr.material >= 0 && gr.material < material.length ? gr.material : material.length - 1);
    }
    this.geometry = g;
    this.bindLayout();

    const base = material ?? new THREE.MeshStandardMaterial({
      color: mesh.colors ? 0xffffff : 0xf0a060,
      vertexColors: mesh.colors !== undefined,
      roughness: 0.6,
      metalness: 0.0,
    });
    const patched = (m: THREE.Material) => this.patch(material ? m.clone() : m, m);
    this.material = Array.isArray(base) ? base.map(patched) : patched(base);
    this.mesh = new THREE.Mesh(g, this.material);
    this.mesh.name = `elastic-ffd-gpu:${character.model.name}`;
    this.mesh.matrixAutoUpdate = false; // the shader's output is world space
    this.mesh.matrix.identity();
    this.mesh.matrixWorld.identity();
    this.mesh.frustumCulled = false; // bind-pose bounds do not hold the posed character (see the design note)
    this.mesh.raycast = () => {}; // it would hit the bind pose
    this.mesh.castShadow = this.options.castShadow;
    if (this.options.castShadow) {
      this.mesh.customDepthMaterial = this.patch(new THREE.MeshDepthMaterial(), null, false);
      this.mesh.customDistanceMaterial = this.patch(new THREE.MeshDistanceMaterial(), null, false);
      this.depthMaterials.push(this.mesh.customDepthMaterial, this.mesh.customDistanceMaterial);
    }
  }

  /** The character this mesh draws. */
  get source(): GPUCharacterView {
    return this.character;
  }

  /** (Re)sets the membership attributes and the lattice textures after a (re)build of the pack. */
  private bindLayout(): void {
    const pack = this.pack, g = this.geometry, K = GPU_MAX_LATTICES_PER_VERTEX;
    g.setAttribute('effdLattices', new THREE.BufferAttribute(pack.latticeIds, K));
    g.setAttribute('effdLatticeBlend', new THREE.BufferAttribute(pack.latticeBlend, K));
    g.setAttribute('effdLatticeShift', new THREE.BufferAttribute(pack.latticeShift, K));
    g.setAttribute('effdCollide', new THREE.BufferAttribute(pack.collide, 2));
    this.uniforms.effdFrames.value = pack.frameTexture;
    this.uniforms.effdPoints.value = pack.pointTexture;
    this.layoutVersion = pack.layoutVersion;
  }

  /** Patches `m` (in place) to run the deformation; chains the original's onBeforeCompile and cache key. */
  private patch<M extends THREE.Material>(m: M, original: THREE.Material | null, normals?: boolean): M {
    const influences = this.pack.influences, uniforms = this.uniforms;
    const before = original?.onBeforeCompile;
    const key = original?.customProgramCacheKey;
    const where = `GPUCharacterMesh material '${m.name || m.type}'`;
    m.onBeforeCompile = (shader, renderer) => {
      if (before) before.call(m, shader, renderer);
      Object.assign(shader.uniforms, uniforms);
      shader.vertexShader = patchVertexShader(shader.vertexShader, influences, where, normals);
    };
    m.customProgramCacheKey = () => `${CACHE_KEY}:${influences}:${normals ?? 'auto'}:${key ? key.call(m) : ''}`;
    m.needsUpdate = true;
    return m;
  }

  /**
   * Copies the character's current skin matrices, lattice frames and control
   * points into the textures and flags for upload those that changed. Call
   * after `Character.update()`, before rendering. Returns the UPLOAD_* bits
   * (pack.ts). Allocates nothing unless the core rebuilt its lattices.
   */
  update(): number {
    const pack = this.pack, flags = pack.update();
    if (flags & UPLOAD_LAYOUT || this.layoutVersion !== pack.layoutVersion) this.bindLayout();
    const u = this.uniforms; // numbers (the collider arrays are updated in place)
    u.effdColliderCount.value = pack.colliderCount;
    u.effdCollideMargin.value = pack.collideMargin;
    u.effdLimbsOn.value = pack.limbsOn;
    return flags;
  }

  /**
   * Compiles the deformation chunk on its own (clear errors for this
   * module's GLSL), then the patched materials for `scene` and `camera`
   * (three.js's own program), and throws an ElasticFFDError with the
   * driver's log when either fails. Optional: rendering compiles too, but
   * three.js then only logs a failure to the console.
   */
  compile(renderer: THREE.WebGLRenderer, scene: THREE.Object3D, camera: THREE.Camera): void {
    const gl = renderer.getContext();
    if (!(typeof WebGL2RenderingContext !== 'undefined' && gl instanceof WebGL2RenderingContext)) {
      throw new ElasticFFDError('GPUCharacterMesh.compile', 'expected a WebGL2 renderer (the GPU path needs GLSL ES 3.00: texelFetch, float textures)');
    }
    checkDeformShader(gl, standaloneVertexShader({ influences: this.pack.influences, normals: true }));
    renderer.compile(scene, camera);
    const list = Array.isArray(this.material) ? this.material : [this.material];
    for (const m of list) {
      // three.js checks a program when it is first used; getUniforms() is that first use.
      const program = (renderer.properties.get(m) as { currentProgram?: { getUniforms(): unknown; diagnostics?: { runnable: boolean; programLog: string; vertexShader: { log: string }; fragmentShader: { log: string } } } }).currentProgram;
      if (!program) continue;
      program.getUniforms();
      const d = program.diagnostics;
      if (d && !d.runnable) {
        throw new ElasticFFDError(`GPUCharacterMesh material '${m.name || m.type}'`, `the patched shader does not compile or link:\n${d.programLog}\nvertex: ${d.vertexShader.log}\nfragment: ${d.fragmentShader.log}`);
      }
    }
  }

  /**
   * Reads back what the shader computes for every vertex: world-space
   * positions (model units) and unit normals, 3 per vertex, by drawing one
   * point per vertex into a float render target with the same chunk. For
   * tests, picking and debugging; not per frame (a GPU stall). Call update()
   * first. Allocates its render target on first use.
   */
  readBack(renderer: THREE.WebGLRenderer, outPositions: Float32Array, outNormals: Float32Array | null = null): void {
    const n = this.pack.vertexCount;
    if (outPositions.length < 3 * n) throw new ElasticFFDError('GPUCharacterMesh.readBack: outPositions', `expected at least ${3 * n} floats, got ${outPositions.length}`);
    if (outNormals && outNormals.length < 3 * n) throw new ElasticFFDError('GPUCharacterMesh.readBack: outNormals', `expected at least ${3 * n} floats, got ${outNormals.length}`);
    const rb = this.readback ?? (this.readback = this.createReadBack(renderer));
    const g = (rb.scene.children[0] as THREE.Points).geometry;
    for (const name of Object.keys(this.geometry.attributes)) {
      // the mesh's own attribute objects (three.js shares their GPU buffers); new ones after a rebuild
      if (name !== 'color' && name !== 'uv' && g.getAttribute(name) !== this.geometry.getAttribute(name)) g.setAttribute(name, this.geometry.getAttribute(name));
    }
    const previous = renderer.getRenderTarget();
    try {
      for (let pass = 0; pass < (outNormals ? 2 : 1); pass++) {
        rb.material.uniforms.effdOutput.value = pass;
        renderer.setRenderTarget(rb.target);
        renderer.render(rb.scene, rb.camera);
        renderer.readRenderTargetPixels(rb.target, 0, 0, rb.width, rb.height, rb.buffer);
        const out = pass === 0 ? outPositions : (outNormals as Float32Array);
        for (let v = 0; v < n; v++) {
          out[3 * v] = rb.buffer[4 * v];
          out[3 * v + 1] = rb.buffer[4 * v + 1];
          out[3 * v + 2] = rb.buffer[4 * v + 2];
        }
      }
    } finally {
      renderer.setRenderTarget(previous);
    }
  }

  private createReadBack(renderer: THREE.WebGLRenderer): ReadBack {
    const n = this.pack.vertexCount;
    const max = renderer.capabilities.maxTextureSize;
    const width = Math.min(n, 1024, max), height = Math.ceil(n / width);
    if (height > max) throw new ElasticFFDError('GPUCharacterMesh.readBack', `${n} vertices need a ${width}x${height} render target, more than this GPU's ${max}`);
    const target = new THREE.WebGLRenderTarget(width, height, { type: THREE.FloatType, format: THREE.RGBAFormat, depthBuffer: false, minFilter: THREE.NearestFilter, magFilter: THREE.NearestFilter, generateMipmaps: false });
    // Attributes: set by readBack (the mesh's own); no index: one point per vertex.
    const g = new THREE.BufferGeometry();
    const material = new THREE.ShaderMaterial({
      uniforms: { ...this.uniforms, effdOutput: { value: 0 }, effdTarget: { value: new THREE.Vector2(width, height) } },
      vertexShader: `${deformChunk({ influences: this.pack.influences, normals: true })}
uniform int effdOutput;   // 0: positions, 1: normals
uniform vec2 effdTarget;  // render target size, texels
flat varying vec4 effdValue;
void main() {
  effdDeform();
  float i = float(gl_VertexID);
  float y = floor(i / effdTarget.x);
  float x = i - y * effdTarget.x;
  gl_Position = vec4((x + 0.5) / effdTarget.x * 2.0 - 1.0, (y + 0.5) / effdTarget.y * 2.0 - 1.0, 0.0, 1.0);
  gl_PointSize = 1.0;
  effdValue = effdOutput == 0 ? vec4(effdPosition, 1.0) : vec4(effdNormal, 0.0);
}`,
      fragmentShader: `flat varying vec4 effdValue;
void main() { gl_FragColor = effdValue; }`,
      depthTest: false,
      depthWrite: false,
      blending: THREE.NoBlending,
    });
    const points = new THREE.Points(g, material);
    points.frustumCulled = false;
    const scene = new THREE.Scene();
    scene.add(points);
    return { target, width, height, scene, material, camera: new THREE.Camera(), buffer: new Float32Array(4 * width * height) };
  }

  dispose(): void {
    this.mesh.removeFromParent();
    this.geometry.dispose();
    const list = Array.isArray(this.material) ? this.material : [this.material];
    for (const m of list) m.dispose();
    for (const m of this.depthMaterials) m.dispose();
    this.pack.dispose();
    if (this.readback) {
      this.readback.target.dispose();
      this.readback.material.dispose();
      (this.readback.scene.children[0] as THREE.Points).geometry.dispose();
      this.readback = null;
    }
  }
}
