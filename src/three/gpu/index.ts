// The GPU path of the three.js adapter: skinning + bone-lattice FFD in the vertex shader (docs/gpu.md).
export { GPUCharacterMesh, GPU_CHARACTER_MESH_DEFAULTS, type GPUCharacterMeshOptions } from './gpu-character-mesh.ts';
export { GPUDeformPack, GPU_DEFORM_PACK_DEFAULTS, UPLOAD_SKIN, UPLOAD_FRAMES, UPLOAD_POINTS, UPLOAD_LAYOUT, UPLOAD_COLLIDERS, type GPUDeformPackOptions } from './pack.ts';
export { deformChunk, patchVertexShader, checkDeformShader, standaloneVertexShader, type DeformChunkOptions } from './shader.ts';
export { gpuReferenceVertex, gpuReferenceDeform } from './reference.ts';
// Texel offsets (F_*) stay in layout.ts; the limits and the data shapes are public.
export { GPU_MAX_LATTICES_PER_VERTEX, GPU_MAX_COLLIDERS, FRAME_TEXELS, SKIN_TEXELS, type GPUCharacterView, type GPUCollisionView, type GPULatticeView, type GPUDeformInputs } from './layout.ts';
