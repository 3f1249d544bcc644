/**
 * The CLI's flags, defaults, help text and checks, derived from the library's
 * options schema (src/core/options/): a group is a table, the prefix its
 * errors use (`options`, `scenario`, `bake`) and the options the command
 * offers. The core's errors name fields (`scenario.target`); `asFlagError`
 * maps them to the flags (`--reach`) before they reach the user.
 */
import { ElasticFFDError, BAKE_OPTIONS, CHARACTER_OPTIONS, SCENARIO_OPTIONS, checkOption, defaultText, describeSpec, flagName, type OptionSpec } from 'elastic-ffd/core';

export interface FlagGroup {
  /** The `where` prefix of the group's errors in the library. */
  prefix: string;
  table: Readonly<Record<string, OptionSpec>>;
  /** The options the command offers as flags, in help order. */
  keys: readonly string[];
}

const withFlags = (table: Readonly<Record<string, OptionSpec>>): string[] => Object.keys(table).filter((k) => flagName(k, table[k]) !== null);

/** The Character's options a command line may set (those with a flag in the schema). */
export const CHARACTER_FLAGS: FlagGroup = { prefix: 'options', table: CHARACTER_OPTIONS, keys: withFlags(CHARACTER_OPTIONS) };
export const SCENARIO_FLAG_GROUP: FlagGroup = { prefix: 'scenario', table: SCENARIO_OPTIONS, keys: ['target', 'limb', 'hold', 'duration', 'fps', 'maxFrames', 'clip', 'clipTime'] };
export const BAKE_FLAG_GROUP: FlagGroup = { prefix: 'bake', table: BAKE_OPTIONS, keys: withFlags(BAKE_OPTIONS) };

const flagOf = (g: FlagGroup, k: string): string => flagName(k, g.table[k]) as string;

/** node:util parseArgs options for the groups' flags (values as strings; booleans as switches). */
export function parseArgsOptions(...groups: FlagGroup[]): Record<string, { type: 'string' | 'boolean' }> {
  const out: Record<string, { type: 'string' | 'boolean' }> = {};
  for (const g of groups) for (const k of g.keys) out[flagOf(g, k)] = { type: g.table[k].type === 'boolean' ? 'boolean' : 'string' };
  return out;
}

/** Strict number token: no hex, no 'Infinity', no empty text. */
const NUMBER = /^[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$/;

/** The value of one flag's text, by the option's type; a malformed text is refused naming the flag. */
function parseFlag(flag: string, s: OptionSpec, text: string | boolean): unknown {
  if (s.type === 'boolean') return text === true || text === 'true';
  const t = String(text).trim();
  const bad = (): never => { throw new ElasticFFDError(`--${flag}`, `expected ${describeSpec(s).replace('[x, y, z]', 'x,y,z')}, got '${text}'`); };
  switch (s.type) {
    case 'vec3': {
      const parts = t.split(',').map((p) => p.trim());
      if (parts.length !== 3 || parts.some((p) => !NUMBER.test(p))) bad();
      return parts.map(Number);
    }
    case 'enum': case 'name': return t === '' ? bad() : t;
    case 'degree3': {
      const parts = t.split(',').map((p) => p.trim());
      if (parts.length !== 3 || parts.some((p) => !/^\d+$/.test(p))) bad();
      return parts.map(Number);
    }
    default: return NUMBER.test(t) ? Number(t) : bad();
  }
}

/**
 * The options of a group that the command line gives (absent flags are left
 * out, so the library's defaults and the rig's values apply), each checked
 * against the schema; errors name the flag.
 */
export function readFlags(g: FlagGroup, values: Record<string, string | boolean | undefined>): Record<string, unknown> {
  const out: Record<string, unknown> = {};
  for (const k of g.keys) {
    const flag = flagOf(g, k);
    const text = values[flag];
    if (text === undefined) {
      if (g.table[k].default === undefined) throw new ElasticFFDError(`--${flag}`, `is required (${describeSpec(g.table[k]).replace('[x, y, z]', 'x,y,z')})`);
      continue;
    }
    const v = parseFlag(flag, g.table[k], text);
    checkOption(`--${flag}`, g.table[k], v);
    out[k] = v;
  }
  return out;
}

const ARG: Partial<Record<OptionSpec['type'], string>> = { vec3: 'x,y,z', name: 'name', integer: 'n', degree3: 'l,m,n' };

/** Help lines for a group's flags: `  --hold s             seconds the target is held before release (default 1.5)`. */
export function helpLines(g: FlagGroup): string {
  return g.keys.map((k) => {
    const s = g.table[k];
    const arg = s.type === 'enum' ? s.values.join('|') : s.type === 'boolean' ? '' : ARG[s.type] ?? (s.type === 'number' && s.unit === 's' ? 's' : 'f');
    const unit = (s.type === 'number' || s.type === 'integer') && s.unit ? s.unit : '';
    const dflt = s.default === undefined || s.default === null ? '' : `default ${defaultText(s)}`;
    const paren = [unit, dflt].filter(Boolean).join('; ');
    const head = `  --${flagOf(g, k)}${arg ? ` ${arg}` : ''}`;
    return `${head.length < 23 ? head.padEnd(23) : `${head} `}${s.doc}${paren ? ` (${paren})` : ''}`;
  }).join('\n');
}

/** Library field -> CLI flag, for every group the commands offer. */
export const FIELD_FLAGS: ReadonlyMap<string, string> = new Map(
  [CHARACTER_FLAGS, SCENARIO_FLAG_GROUP, BAKE_FLAG_GROUP].flatMap((g) => g.keys.map((k) => [`${g.prefix}.${k}`, `--${flagOf(g, k)}`] as [string, string])),
);

/** An ElasticFFDError naming a library field that a flag sets, renamed to the flag; anything else as it was. */
export function asFlagError(err: unknown): unknown {
  if (!(err instanceof ElasticFFDError)) return err;
  const flag = FIELD_FLAGS.get(err.where);
  if (!flag) return err;
  return new ElasticFFDError(flag, err.message.slice(err.where.length + 2));
}
