/**
 * The `elastic-ffd` command line: a thin dispatcher over the library. Each
 * sub-command lives in cli/commands/<name>.ts and exports
 * `run(args: string[]): Promise<number>` (the exit code) and `usage: string`.
 * This file imports nothing at its top: `--help` loads this module alone (a
 * static import of the library's error class or the flag names pulled the
 * whole core into its start, 1.2 MB of bundle with the kernels' base64:
 * measured 1.48-1.51x a bare `node -e 0` against 1.5x allowed); the error
 * path imports what it needs once a command has loaded it anyway.
 */

const COMMANDS: Record<string, { summary: string; load: () => Promise<{ run(args: string[]): Promise<number>; usage: string }> }> = {
  deform: { summary: 'deform a point set or mesh (JSON, OBJ, PLY) with a lattice file', load: () => import('./commands/deform.ts') },
  inspect: { summary: 'print the bones, meshes and lattices of a character (--builtin or a .glb/.gltf)', load: () => import('./commands/inspect.ts') },
  simulate: { summary: 'run a reach / hold / release scenario headless, with trace and plot', load: () => import('./commands/simulate.ts') },
  bake: { summary: 'bake a reach scenario to a glTF with bone animation and morph targets', load: () => import('./commands/bake.ts') },
  bench: { summary: 'run the benchmarks (same as npm run bench)', load: () => import('./commands/bench.ts') },
};

/** The sub-command names (bin/elastic-ffd.mjs runs these from the one-script build, see scripts/build-cli.mjs). */
export const COMMAND_NAMES: readonly string[] = Object.keys(COMMANDS);

function help(): string {
  const lines = ['usage: elastic-ffd <command> [options]', '', 'commands:'];
  for (const [name, c] of Object.entries(COMMANDS)) lines.push(`  ${name.padEnd(9)} ${c.summary}`);
  lines.push('', "run 'elastic-ffd <command> --help' for a command's options");
  return lines.join('\n');
}

/**
 * `--reach -0.9,1,0` and `--duration -2`: a flag followed by a value that
 * starts with a minus and a digit is joined as `--flag=value`, so negative
 * numbers need no '=' (node's parseArgs would take them for options).
 */
export function joinNegativeValues(args: string[]): string[] {
  const out: string[] = [];
  for (let i = 0; i < args.length; i++) {
    const a = args[i], next = args[i + 1];
    if (a.startsWith('--') && !a.includes('=') && next !== undefined && /^-[\d.]/.test(next)) { out.push(`${a}=${next}`); i++; }
    else out.push(a);
  }
  return out;
}

export async function main(argv: string[]): Promise<number> {
  const [name, ...given] = argv;
  const rest = joinNegativeValues(given);
  if (!name || name === '--help' || name === '-h' || name === 'help') {
    console.log(help());
    return name ? 0 : 2;
  }
  const cmd = COMMANDS[name];
  if (!cmd) {
    console.error(`elastic-ffd: unknown command '${name}'\n\n${help()}`);
    return 2;
  }
  const mod = await cmd.load();
  if (rest.includes('--help') || rest.includes('-h')) {
    console.log(mod.usage);
    return 0;
  }
  try {
    return await mod.run(rest);
  } catch (thrown) {
    const [{ ElasticFFDError }, { asFlagError }, { messageNamingFile }] = await Promise.all([import('elastic-ffd/core'), import('./options.ts'), import('./character-source.ts')]);
    // the library names its fields (scenario.target); the user typed flags (--reach)
    const err = asFlagError(thrown);
    if (err instanceof ElasticFFDError || (err instanceof Error && (err as NodeJS.ErrnoException).code)) {
      console.error(`elastic-ffd ${name}: ${messageNamingFile(err.message, rest)}`);
      return 1;
    }
    // Anything else is a bug of elastic-ffd, not a fault of the input: say so, name the input, ask for
    // a report; no exception text (it means nothing to a user). ELASTIC_FFD_DEBUG=1 shows it.
    const inputs = rest.filter((a) => !a.startsWith('-')).join(' ');
    console.error(`elastic-ffd ${name}: internal error${inputs ? ` while working on ${inputs}` : ''}: this is a bug in elastic-ffd, not a problem elastic-ffd found in the input; please report it with the command line and the input files`);
    if (process.env.ELASTIC_FFD_DEBUG) console.error(err);
    return 70;
  }
}
