// Spring dynamics of lattice control points: see springs.ts (design note) and docs/springs.md.
export {
  SpringSystem,
  SPRING_DEFAULTS,
  stiffnessFromFrequency,
  dampingFromRatio,
  frequencyFromStiffness,
  ratioFromDamping,
  dampedOscillatorTransition,
  validateSpringOptions,
} from './springs.ts';
export type { Integrator, SpringOptions } from './springs.ts';
