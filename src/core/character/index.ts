export { Character, resolveOptions, type CharacterEvent, type Limb, type PlayOptions } from './character.ts';
export { CHARACTER_DEFAULTS, type CharacterOptions } from './options.ts';
export { ClipPlayer, findClipIndex } from './player.ts';
export { LimbPlanner } from './planner.ts';
export { runScenario, validateScenario, SCENARIO_DEFAULTS, type ScenarioOptions, type ScenarioFrame, type ScenarioSummary } from './scenario.ts';
