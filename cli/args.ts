/**
 * Command-line parsing shared by the sub-commands: node's `parseArgs`, with
 * its errors said in the project's words (no raw Node message reaches a
 * user), a "did you mean" for a misspelt flag, and the checks every command
 * that reads a character makes (a model file or --builtin, not both; numbers
 * of a vector that were given with spaces instead of commas).
 */
import { parseArgs, type ParseArgsConfig } from 'node:util';
import { ElasticFFDError, editDistance } from 'elastic-ffd/core';

type Options = NonNullable<ParseArgsConfig['options']>;

/** The known flag nearest to `given` (`--reech` -> `--reach`), or null when none is close. */
export function suggestFlag(given: string, options: Options): string | null {
  const name = given.replace(/^-+/, '').split('=')[0].toLowerCase();
  let best: string | null = null, bestD = Infinity;
  for (const k of Object.keys(options)) {
    const d = k.startsWith(name) || name.startsWith(k) ? Math.min(1, editDistance(name, k)) : editDistance(name, k);
    if (d < bestD) { bestD = d; best = k; }
  }
  return best !== null && bestD <= Math.max(1, Math.floor(name.length / 3)) ? `--${best}` : null;
}

/** The flags a command takes, for an error message: `--a, --b, ... (see --help)`. */
function flagList(options: Options): string {
  return Object.entries(options).map(([k, o]) => `--${k}${o.short ? ` (-${o.short})` : ''}`).join(', ');
}

/**
 * parseArgs with errors as ElasticFFDError('arguments' or the flag, ...):
 * an unknown flag names the nearest known one, a flag missing its value says
 * so, a value given to a switch says that it takes none.
 */
export function parseCommandArgs<O extends Options>(args: string[], options: O) {
  try {
    return parseArgs({ args, options, allowPositionals: true, strict: true });
  } catch (err) {
    const code = (err as NodeJS.ErrnoException).code;
    const msg = (err as Error).message;
    const flag = /'(-{1,2}[^'\s]+)/.exec(msg)?.[1] ?? '';
    if (code === 'ERR_PARSE_ARGS_UNKNOWN_OPTION') {
      const hint = suggestFlag(flag, options);
      throw new ElasticFFDError('arguments', `unknown option '${flag}'${hint ? ` (did you mean '${hint}'?)` : ''}; the options are ${flagList(options)}`);
    }
    if (code === 'ERR_PARSE_ARGS_INVALID_OPTION_VALUE') {
      const name = flag.replace(/^-+/, '');
      const o = options[name] ?? Object.values(options).find((x) => x.short === name);
      if (o && o.type === 'boolean') throw new ElasticFFDError(flag, 'takes no value');
      throw new ElasticFFDError(flag, 'needs a value');
    }
    throw new ElasticFFDError('arguments', msg.replace(/\. To specify a positional argument.*$/, ''));
  }
}

/**
 * The model file of a command that reads a character, or null for the
 * built-in one. Errors: a file together with --builtin; more than one
 * positional (and, when they are numbers after --reach, that the vector
 * needs commas: `--reach 0.9,1.2,0.4`).
 */
export function modelFileArg(positionals: string[], builtin: boolean | undefined, args: string[], vectorFlags: string[] = ['--reach']): string | null {
  const numeric = positionals.filter((p) => /^[-+]?(\d|\.\d)/.test(p) && Number.isFinite(Number(p)));
  if (numeric.length) {
    const flag = vectorFlags.find((f) => args.some((a) => a === f || a.startsWith(`${f}=`))) ?? vectorFlags[0];
    const at = args.findIndex((a) => a === flag || a.startsWith(`${flag}=`));
    const given = at < 0 ? undefined : args[at].startsWith(`${flag}=`) ? args[at].slice(flag.length + 1) : args[at + 1];
    const example = [given, ...numeric].filter((x) => x !== undefined).slice(0, 3).join(',');
    throw new ElasticFFDError(flag, `expected x,y,z: three numbers separated by commas, no spaces (e.g. ${flag} ${example || '0.9,1.2,0.4'}), got the extra argument(s) ${numeric.join(' ')}`);
  }
  if (positionals.length > 1) throw new ElasticFFDError('arguments', `expected at most one model file, got ${positionals.length}: ${positionals.join(' ')}`);
  if (builtin && positionals.length) throw new ElasticFFDError('arguments', `give a model file or --builtin, not both (got '${positionals[0]}' and --builtin)`);
  return positionals[0] ?? null;
}
