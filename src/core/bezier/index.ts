// Public entry of the Bézier FFD module (see docs/bezier.md).
export {
  type BezierVolume, type Degree3, type VolumeOptions, VOLUME_DEFAULTS, FFD_INSIDE_TOLERANCE, AXES_TOLERANCE,
  createVolume, validateVolume, controlPointCount, controlPointIndex, restControlPoints, toLocal, isInside, isInsideLocal,
  evaluateLocal, evaluatePoint, jacobian, deformNormal, elevateDegree,
} from './volume.ts';
export { FFDJob, FFD_DEFAULTS, type FFDOptions } from './job.ts';
export { MAX_DEGREE, binomial, bernsteinBasis, bernsteinBasisAndDerivative, powerBasisEntry } from './bernstein.ts';
export { kernelGenerationAvailable, generateKernelSource, type PositionArray, type IndexArray } from './kernels.ts';
export { parseLattice, latticeToJSON, type LatticeFileJSON } from './lattice-file.ts';
