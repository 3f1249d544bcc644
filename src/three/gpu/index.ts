// The GPU path of the three.js adapter: skinning + bone-lattice FFD in the vertex shader (docs/gpu.md).
export * from './layout.ts';
export * from './pack.ts';
export * from './shader.ts';
export * from './reference.ts';
export * from './gpu-character-mesh.ts';
