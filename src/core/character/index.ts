export { Character, resolveOptions, type CharacterEvent, type Limb } from './character.ts';
export { CHARACTER_DEFAULTS, type CharacterOptions } from './options.ts';
