export { Character, resolveOptions, type CharacterEvent, type Limb } from './character.ts';
export { CHARACTER_DEFAULTS, type CharacterOptions } from './options.ts';
export { runScenario, validateScenario, SCENARIO_DEFAULTS, type ScenarioOptions, type ScenarioFrame, type ScenarioSummary } from './scenario.ts';
