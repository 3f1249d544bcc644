// The two type checks of test/typecheck.test.ts in one process, with the
// TypeScript compiler API (what `tsc --noEmit -p` does for each project):
//   1. tsconfig.json (src, app, cli, bench, test, scripts; lib ES2022 + DOM,
//      @types/node): every file outside src/core/;
//   2. src/core/tsconfig.json (lib ES2022 only, no @types): every file of
//      src/core/, where a use of the DOM or of Node is a compile error.
// Each file is checked once, in the program that is stricter for it: a file of
// src/core/ that compiles against ES2022 alone compiles against ES2022 + DOM +
// Node too (those add declarations, none of them in a module's own scope), so
// checking it again in the first program (what two `tsc` runs did) repeated
// ~4.5 s of the first check's 11.8 s. The second program reuses the first's
// parsed and bound source files (what a language service's document registry
// shares between projects: parsing and binding depend on the file and the
// target, not on lib or types).
// Prints the diagnostics as tsc does (nothing when there are none) and exits 1
// when there are any. Usage: node test/helpers/typecheck.mjs (from the root).
import ts from 'typescript';
import { dirname, join, relative, resolve, sep } from 'node:path';

const root = resolve(join(import.meta.dirname, '..', '..'));
const coreDir = join(root, 'src', 'core') + sep;

function parseProject(file) {
  const configPath = join(root, file);
  const read = ts.readConfigFile(configPath, ts.sys.readFile);
  if (read.error) return { errors: [read.error] };
  const parsed = ts.parseJsonConfigFileContent(read.config, ts.sys, dirname(configPath), undefined, configPath);
  return { parsed, errors: parsed.errors };
}

/** Source files parsed once for both programs, by path and target. */
const cache = new Map();
function createHost(options) {
  const host = ts.createCompilerHost(options, true);
  const getSourceFile = host.getSourceFile.bind(host);
  host.getSourceFile = (fileName, languageVersionOrOptions, onError, shouldCreate) => {
    const v = typeof languageVersionOrOptions === 'object' ? `${languageVersionOrOptions.languageVersion}/${languageVersionOrOptions.impliedNodeFormat}` : String(languageVersionOrOptions);
    const key = `${fileName}\0${v}`;
    let sf = cache.get(key);
    if (!sf) {
      sf = getSourceFile(fileName, languageVersionOrOptions, onError, shouldCreate);
      if (sf) cache.set(key, sf);
    }
    return sf;
  };
  return host;
}

function check(project, filter) {
  const { parsed, errors } = parseProject(project);
  if (!parsed) return errors;
  const program = ts.createProgram({ rootNames: parsed.fileNames, options: parsed.options, host: createHost(parsed.options), projectReferences: parsed.projectReferences });
  const out = [...errors, ...program.getConfigFileParsingDiagnostics(), ...program.getOptionsDiagnostics()];
  for (const sf of program.getSourceFiles()) {
    out.push(...program.getSyntacticDiagnostics(sf));
    if (filter(sf)) out.push(...program.getSemanticDiagnostics(sf));
  }
  // (after the files: the checker adds to these while it checks)
  out.push(...program.getGlobalDiagnostics());
  return out;
}

const underCore = (sf) => resolve(sf.fileName).startsWith(coreDir);

const diagnostics = [
  // (declaration files are checked as tsc checks them: skipLibCheck is on in both projects)
  ...check('tsconfig.json', (sf) => !underCore(sf)),
  ...check('src/core/tsconfig.json', () => true),
];
if (diagnostics.length > 0) {
  const unique = ts.sortAndDeduplicateDiagnostics(diagnostics);
  process.stdout.write(ts.formatDiagnostics(unique, { getCanonicalFileName: (f) => f, getCurrentDirectory: () => root, getNewLine: () => '\n' }));
  process.stdout.write(`\n${unique.length} error(s) in ${new Set(unique.map((d) => (d.file ? relative(root, d.file.fileName) : '(options)'))).size} file(s)\n`);
  process.exit(1);
}
