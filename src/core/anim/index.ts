export * from './clip.ts';
export * from './pose.ts';
