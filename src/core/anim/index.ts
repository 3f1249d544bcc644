export * from './clip.ts';
export * from './pose.ts';
export * from './sample.ts';
