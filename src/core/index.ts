// Public entry of the engine-agnostic core. Modules add their exports here.
export * from './math/index.ts';
export * from './errors.ts';
export * from './model.ts';
