// Public entry of the bake (`elastic-ffd/bake`): a reach scenario to a glTF
// with bone animation and morph targets. Pure numerics on @gltf-transform/core,
// no Node module: the web app runs it in a worker, the CLI in Node.
export * from './bake.ts';
