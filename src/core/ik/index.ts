export { solveCCD, solveCCDPath, createChain, validateChain, effectorPosition, CCD_DEFAULTS } from './ccd.ts';
export type { JointLimit, CCDChain, CCDOptions, CCDResult, CreateChainOptions } from './ccd.ts';
