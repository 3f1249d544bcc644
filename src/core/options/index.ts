// The options schema: one table per option group, and what is derived from a table.
export * from './schema.ts';
export { INTEGRATORS, SPRING_OPTIONS, type Integrator } from './springs.ts';
export { CCD_OPTIONS } from './ccd.ts';
export { CHARACTER_OPTIONS, SELECTIONS } from './character.ts';
export { SCENARIO_OPTIONS } from './scenario.ts';
export { BAKE_OPTIONS } from './bake.ts';
