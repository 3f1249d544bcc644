export { Character, resolveOptions, type CharacterEvent, type Limb, type PlayOptions } from './character.ts';
export { CHARACTER_DEFAULTS, type CharacterOptions } from './options.ts';
export { ClipPlayer, findClipIndex } from './player.ts';
export { LimbPlanner } from './planner.ts';
export { MOTION_DEFAULTS, REFERENCE_HEIGHT, gustNoise, MotionForces, type MotionOptions, type ColliderMode, type CollisionState } from './motion.ts';
export { runScenario, validateScenario, validateCarryPath, carryPointAt, SCENARIO_DEFAULTS, SCENARIO_MAX_FRAMES, SCENARIO_MAX_COORDINATE, MAX_CARRY_POINTS, type ScenarioOptions, type ScenarioFrame, type ScenarioSummary, type CarryPoint } from './scenario.ts';
export { chooseLimb, limbRole, limbsByRole, twoHandGrip, LIMB_ROLES, LIMB_CHOICE_DEFAULTS, type LimbRole, type LimbChoiceOptions, type TwoHandGrip } from './reaching.ts';
