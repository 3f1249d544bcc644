/**
 * One options schema: each option group is a table (name -> type, default,
 * range, unit, one line of doc). From a table come the defaults
 * (`defaultsOf`, behind every `X_DEFAULTS`), the validation (`checkOptions`,
 * one function and one message style: `ElasticFFDError('options.<name>',
 * 'expected <what the table allows>, got <value>')`), the CLI flags, defaults
 * and help text (cli/options.ts), the web app's panel controls (app/panel.ts)
 * and the documentation tables (`markdownTable`; test/core/options.test.ts
 * fails when a doc table and its schema disagree).
 *
 * Pure data and pure functions: no DOM, no Node.
 */
import { ElasticFFDError, describeValue } from '../errors.ts';
import { MAX_DEGREE } from '../bezier/bernstein.ts';

interface SpecBase<V> {
  default: V;
  /** One line for help, docs and the panel. */
  doc: string;
  /** Unit of a number ('Hz', 's', '1/s', 'ratio of the bone length'...); '' when none. */
  unit?: string;
  /**
   * CLI flag without the dashes (default: the name in kebab case); false: no
   * flag. Only the options a command lists become its flags.
   */
  flag?: string | false;
  /** Panel label (default: the doc line's first words). */
  label?: string;
}

export interface NumberSpec extends SpecBase<number> {
  type: 'number' | 'integer';
  /** Inclusive bounds unless minOpen / maxOpen. */
  min?: number;
  max?: number;
  minOpen?: boolean;
  maxOpen?: boolean;
  /** Slider range of the panel where it differs from [min, max]. */
  ui?: { min: number; max: number; step: number };
}
export interface BooleanSpec extends SpecBase<boolean> { type: 'boolean' }
export interface EnumSpec<V extends string = string> extends SpecBase<V> {
  type: 'enum';
  values: readonly V[];
  /** Panel labels of the values, same order. */
  labels?: readonly string[];
}
/** Three lattice degrees per axis (1..MAX_DEGREE), or null ("keep the rig's"). */
export interface DegreeSpec extends SpecBase<readonly [number, number, number] | null> { type: 'degree3' }
/** A world-space point [x, y, z]; `default` undefined: required. */
export interface Vec3Spec extends SpecBase<[number, number, number] | undefined> { type: 'vec3' }
/** A name or an index into a list, or null (let the library choose). */
export interface NameSpec extends SpecBase<string | number | null> { type: 'name' }

export type OptionSpec = NumberSpec | BooleanSpec | EnumSpec | DegreeSpec | Vec3Spec | NameSpec;

/** The table of an options interface O: one spec per key, none missing, none extra. */
export type OptionTable<O> = { readonly [K in keyof O]-?: OptionSpec };

/** The defaults of a table, frozen: what `X_DEFAULTS` is. */
export function defaultsOf<O>(table: OptionTable<O>): Readonly<O> {
  const out: Record<string, unknown> = {};
  for (const [k, s] of Object.entries(table) as [string, OptionSpec][]) out[k] = s.default;
  return Object.freeze(out) as Readonly<O>;
}

/** A number as the docs and the help write it: 1/240, 1e-6, 2.5. */
const fmt = (x: number): string => (x === 1 / 240 ? '1/240' : x !== 0 && Math.abs(x) < 1e-3 ? x.toExponential() : String(x));

/** What a spec allows, as an error message and the docs say it ("a number > 0", "one of 'verlet', 'exact'"). */
export function describeSpec(s: OptionSpec): string {
  switch (s.type) {
    case 'boolean': return 'true or false';
    case 'enum': return `one of ${s.values.map((v) => `'${v}'`).join(', ')}`;
    case 'degree3': return `three integers 1..${MAX_DEGREE} (along the bone, across, across) or null`;
    case 'vec3': return 'three finite numbers [x, y, z]';
    case 'name': return 'a name, an index or null';
    default: return `${s.type === 'integer' ? 'an integer' : 'a finite number'}${rangeText(s) ? ` ${rangeText(s)}` : ''}`;
  }
}

/** The range of a number spec: '> 0', '>= 1', 'in [-1, 0]', 'in (0, 90]'; '' when unbounded. */
export function rangeText(s: NumberSpec): string {
  const lo = s.min, hi = s.max;
  if (lo !== undefined && hi !== undefined) return `in ${s.minOpen ? '(' : '['}${fmt(lo)}, ${fmt(hi)}${s.maxOpen ? ')' : ']'}`;
  if (lo !== undefined) return `${s.minOpen ? '>' : '>='} ${fmt(lo)}`;
  if (hi !== undefined) return `${s.maxOpen ? '<' : '<='} ${fmt(hi)}`;
  return '';
}

/** Whether `v` is allowed by `s` (the value as it is: no conversion). */
export function allows(s: OptionSpec, v: unknown): boolean {
  switch (s.type) {
    case 'boolean': return typeof v === 'boolean';
    case 'enum': return typeof v === 'string' && (s.values as readonly string[]).includes(v);
    case 'degree3':
      return v === null || (Array.isArray(v) && v.length === 3 && v.every((d) => Number.isInteger(d) && d >= 1 && d <= MAX_DEGREE));
    case 'vec3': return Array.isArray(v) && v.length === 3 && v.every((x) => typeof x === 'number' && Number.isFinite(x));
    case 'name': return v === null || (typeof v === 'string' && v !== '') || (Number.isInteger(v) && (v as number) >= 0);
    default: {
      if (typeof v !== 'number' || !Number.isFinite(v)) return false;
      if (s.type === 'integer' && !Number.isInteger(v)) return false;
      if (s.min !== undefined && (s.minOpen ? !(v > s.min) : !(v >= s.min))) return false;
      if (s.max !== undefined && (s.maxOpen ? !(v < s.max) : !(v <= s.max))) return false;
      return true;
    }
  }
}

/** Throws `ElasticFFDError(where, 'expected …, got …')` unless `s` allows `v`. */
export function checkOption(where: string, s: OptionSpec, v: unknown): void {
  if (!allows(s, v)) {
    const unit = s.type === 'number' || s.type === 'integer' ? (s.unit ? ` (${s.unit})` : '') : '';
    throw new ElasticFFDError(where, `expected ${describeSpec(s)}${unit}, got ${describeValue(v)}`);
  }
}

/**
 * The one validation of an options object against its table: every key of
 * `changed` (default: all of `o`) must be a known option, and every option of
 * the table in `o` must be allowed. Errors name `<prefix>.<name>`
 * (`options.frequency`, `scenario.target`). Keys of `o` the table does not know
 * are refused only where they are in `changed`.
 */
export function checkOptions<O>(prefix: string, table: OptionTable<O>, o: O, changed: object = o as object): void {
  const names = Object.keys(table);
  for (const k of Object.keys(changed)) {
    if (!names.includes(k)) throw new ElasticFFDError(`${prefix}.${k}`, `unknown option; expected one of ${names.join(', ')}`);
  }
  for (const k of names) checkOption(`${prefix}.${k}`, (table as Record<string, OptionSpec>)[k], (o as Record<string, unknown>)[k]);
}

/** The default as the docs and the help show it. */
export function defaultText(s: OptionSpec): string {
  const d = s.default;
  if (d === undefined) return '(required)';
  if (typeof d === 'string') return `'${d}'`;
  if (typeof d === 'number') return fmt(d);
  return JSON.stringify(d);
}

/** The kebab-case CLI flag of an option (without dashes), or null when it has none. */
export function flagName(name: string, s: OptionSpec): string | null {
  if (s.flag === false) return null;
  return s.flag ?? name.replace(/[A-Z]/g, (c) => `-${c.toLowerCase()}`);
}

/**
 * The Markdown table of `keys` (default: all) of a table, as the docs hold it
 * between `<!-- options:<group> -->` and `<!-- /options -->`:
 * | option | type | default | range | unit | meaning |.
 */
export function markdownTable<O>(table: OptionTable<O>, keys: readonly (keyof O & string)[] = Object.keys(table) as (keyof O & string)[]): string {
  const rows = ['| option | type | default | range | unit | meaning |', '|---|---|---|---|---|---|'];
  for (const k of keys) {
    const s = (table as Record<string, OptionSpec>)[k];
    const type = s.type === 'enum' ? s.values.map((v) => `'${v}'`).join(' \\| ') : s.type === 'degree3' ? '[l, m, n] \\| null' : s.type === 'vec3' ? '[x, y, z]' : s.type === 'name' ? 'string \\| number \\| null' : s.type;
    const range = s.type === 'number' || s.type === 'integer' ? rangeText(s) : s.type === 'degree3' ? `1..${MAX_DEGREE} each` : '';
    const unit = s.type === 'number' || s.type === 'integer' ? s.unit ?? '' : '';
    rows.push(`| \`${k}\` | ${type} | ${defaultText(s).replace(/\|/g, '\\|')} | ${range} | ${unit} | ${s.doc.replace(/\|/g, '\\|')} |`);
  }
  return rows.join('\n');
}

/**
 * `true` when T (a table) and O (its options interface) have exactly the same
 * keys, else `never`: `true satisfies SameKeys<typeof TABLE, Options>` makes a
 * missing or an extra option a compile error.
 */
export type SameKeys<T, O> = [Exclude<keyof T, keyof O>, Exclude<keyof O, keyof T>] extends [never, never] ? true : never;
