/**
 * The options of a Character (src/core/character/options.ts holds the
 * CharacterOptions interface and checks at compile time that this table has
 * exactly its keys). Lengths are relative (ratios of a bone or limb length),
 * so the same options suit a 1.6 m human and a 79-unit fox.
 */
import { CCD_OPTIONS } from './ccd.ts';
import type { BooleanSpec, DegreeSpec, EnumSpec, NumberSpec } from './schema.ts';
import { SPRING_OPTIONS } from './springs.ts';
import { KERNEL_CHOICES, type KernelChoice } from '../wasm/runtime.ts';

export const SELECTIONS = ['rig', 'weights', 'list'] as const;
export const REACH_EASINGS = ['smoothstep', 'linear'] as const;

export const CHARACTER_OPTIONS = {
  ...SPRING_OPTIONS,
  maxStretch: {
    type: 'number', default: 2.5, min: 1, cap: 100, unit: 'ratio of the rest length', label: 'max stretch', ui: { min: 1, max: 4, step: 0.05 },
    doc: 'largest stretch of an elastic segment',
  } as NumberSpec,
  volumePreservation: { type: 'boolean', default: true, flag: false, label: 'volume preservation', doc: 'squash and stretch: thin a stretched segment so its volume is kept' } as BooleanSpec,
  volumeExponent: {
    type: 'number', default: -0.5, min: -1, max: 0, unit: '',
    doc: 'the cross-section scales by stretch^volumeExponent; -0.5 keeps the volume, 0 turns it off',
  } as NumberSpec,
  degree: { type: 'degree3', default: null, flag: false, doc: "lattice degree per axis (axis 0 along the bone); null keeps the rig's" } as DegreeSpec,
  selection: {
    type: 'enum', default: 'rig', values: SELECTIONS, labels: ['rig default', 'skin weights', 'vertex list'], label: 'vertex selection', flag: false,
    doc: "the rig's, by skin weights, or by vertex lists (the rig's lists, else a hard 0/1 list from weights >= 0.5)",
  } as EnumSpec<(typeof SELECTIONS)[number]>,
  reachSpeed: { type: 'number', default: 10, min: 0, minOpen: true, unit: '1/s', flag: false, doc: 'how fast the IK target travels from the hand to the goal (exponential approach)' } as NumberSpec,
  reachFadeIn: {
    type: 'number', default: 0.25, min: 0, unit: 's', flag: false, label: 'reach fade in', ui: { min: 0, max: 1, step: 0.05 },
    doc: "seconds over which a limb's IK weight fades from 0 to 1 after a reach starts (the reach is layered on the clip); 0: a cut",
  } as NumberSpec,
  reachFadeOut: {
    type: 'number', default: 0.25, min: 0, unit: 's', flag: false, label: 'reach fade out', ui: { min: 0, max: 1, step: 0.05 },
    doc: 'seconds over which the IK weight fades back to 0 after a release (the arm goes back to the clip, or to the rest pose when nothing plays); 0: a cut',
  } as NumberSpec,
  reachEasing: {
    type: 'enum', default: 'smoothstep', values: REACH_EASINGS, flag: false, label: 'reach easing',
    doc: "shape of the fade: 'smoothstep' (3u² - 2u³: no kink at either end) or 'linear'",
  } as EnumSpec<(typeof REACH_EASINGS)[number]>,
  crossFade: { type: 'number', default: 0.25, min: 0, unit: 's', flag: false, label: 'cross-fade', doc: 'cross-fade between the previous and the next clip when play() gives none' } as NumberSpec,
  clipSpeed: {
    type: 'number', default: 1, unit: '', flag: false, label: 'clip speed', ui: { min: -2, max: 2, step: 0.05 },
    doc: 'playback speed of clips when play() gives none (1 = authored speed; negative plays backwards)',
  } as NumberSpec,
  ikIterations: { ...CCD_OPTIONS.iterations, min: 1, flag: false, doc: 'CCD iterations per solve' } as NumberSpec,
  ikTolerance: { type: 'number', default: 1e-4, min: 0, unit: "ratio of the limb's rest reach", flag: false, doc: 'CCD tolerance' } as NumberSpec,
  ikFromRest: {
    type: 'boolean', default: true, flag: false,
    doc: "start each frame's CCD from the rest pose (the pose is a function of the target: frame-rate independent); false: from the last frame's pose",
  } as BooleanSpec,
  reachedTolerance: { type: 'number', default: 0.02, min: 0, unit: "ratio of the limb's rest reach", flag: false, doc: "the 'reached' event fires when the hand is this close to the goal" } as NumberSpec,
  inertia: { type: 'number', default: 0.6, min: 0, max: 1, unit: '', flag: false, doc: "fraction of the bone's acceleration that jiggle lattices feel" } as NumberSpec,
  deformTolerance: {
    type: 'number', default: 1e-5, min: 0, max: 1e-3, unit: 'ratio of the model height', flag: false, label: 'deform tolerance',
    doc: "a lattice's FFD is redone only when what moved since its last one passes this: its control points (world space), plus a bound of what a translation of its bones' relative matrices (the hierarchy offsets) moves; every CPU-deformed vertex stays within it of the exact result; 0: exact",
  } as NumberSpec,
  cpuDeform: {
    type: 'boolean', default: true, flag: false,
    doc: 'skin and deform on the CPU into positions/normals; false when a GPU view (src/three/gpu) deforms in its vertex shader',
  } as BooleanSpec,
  kernel: {
    type: 'enum', default: 'wasm', values: KERNEL_CHOICES, flag: false,
    doc: "CPU kernels of skinning and the lattices: 'wasm' (WebAssembly SIMD, float32, where available; else JS) or 'js' (float64); docs/wasm.md",
  } as EnumSpec<KernelChoice>,
  timeScale: { type: 'number', default: 1, min: 0, minOpen: true, unit: '', flag: false, label: 'slow motion', ui: { min: 0.05, max: 1, step: 0.05 }, doc: 'slow motion below 1' } as NumberSpec,
} as const;
