// Public entry of the engine-agnostic core (`elastic-ffd/core`).
export * from './math/index.ts';
export * from './errors.ts';
export * from './model.ts';
export * from './rig/types.ts';
export * from './bezier/index.ts';
export * from './skeleton/index.ts';
export * from './skinning/index.ts';
export * from './ik/index.ts';
export * from './springs/index.ts';
export * from './character/index.ts';
export * from './builtin/index.ts';
export { BoneLattice, type BoneLatticeSetup } from './deformer/bone-lattice.ts';
export { selectVertices, type VertexSelection } from './deformer/selection.ts';
export { LatticeInterpolator, bernsteinCollocationInverse } from './deformer/interpolate.ts';
export { squashCoefficient, squashProfile, stretchPoint, MAX_SQUASH } from './deformer/stretch.ts';
export { autoRig } from './rig/autorig.ts';
export { parseRig } from './rig/rigfile.ts';
export { parseVertexList } from './rig/vertex-list.ts';
