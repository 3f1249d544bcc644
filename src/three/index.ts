// Public entry of the three.js adapter (`elastic-ffd/three`). three is a peer dependency.
export * from './types.ts';
export * from './character-mesh.ts';
export * from './lattice-layout.ts';
export * from './colors.ts';
export * from './lattice-helper.ts';
export * from './lattice-pack.ts';
export * from './skeleton-helper.ts';
export * from './target-helper.ts';
export * from './model-from-three.ts';
export * from './pose-from-three.ts';
export * from './gpu/index.ts';
