// The options schema (src/core/options/) is the one source of truth: the
// defaults, the checks, the CLI, the panel and the docs tables come from it.
// These tests hold the pieces to it, and show the doc check failing on a
// planted disagreement.
import { describe, expect, it } from 'vitest';
import { readdirSync, readFileSync, statSync } from 'node:fs';
import { join } from 'node:path';
import { CHARACTER_DEFAULTS } from '../../src/core/character/options.ts';
import { SCENARIO_DEFAULTS } from '../../src/core/character/scenario.ts';
import { ElasticFFDError } from '../../src/core/errors.ts';
import { CCD_DEFAULTS } from '../../src/core/ik/ccd.ts';
import {
  BAKE_OPTIONS, CCD_OPTIONS, CHARACTER_OPTIONS, INTEGRATORS, SCENARIO_OPTIONS, SPRING_OPTIONS,
  allows, checkOptions, markdownTable, type OptionSpec,
} from '../../src/core/options/index.ts';
import { SPRING_DEFAULTS } from '../../src/core/springs/springs.ts';
import { BAKE_DEFAULTS } from '../../src/bake/bake.ts';
import { DOC_TABLES, docTable, withTable } from '../../scripts/options-docs.ts';
import { sourcesUnder } from '../helpers/layers.ts';

const root = join(import.meta.dirname, '../..');
const TABLES: [string, Readonly<Record<string, OptionSpec>>][] = [
  ['springs', SPRING_OPTIONS], ['ccd', CCD_OPTIONS], ['character', CHARACTER_OPTIONS], ['scenario', SCENARIO_OPTIONS], ['bake', BAKE_OPTIONS],
];

describe('options schema', () => {
  it.each(TABLES)('%s: every default is allowed by its own spec (a required option has none)', (_g, table) => {
    for (const [k, s] of Object.entries(table)) {
      if (s.default === undefined) continue;
      expect(allows(s, s.default), k).toBe(true);
    }
  });

  it('X_DEFAULTS are the tables\' defaults: one truth for the springs, the Character and the CCD', () => {
    for (const k of Object.keys(SPRING_OPTIONS) as (keyof typeof SPRING_OPTIONS)[]) {
      expect(SPRING_DEFAULTS[k], k).toBe(SPRING_OPTIONS[k].default);
      expect(CHARACTER_DEFAULTS[k], k).toBe(SPRING_DEFAULTS[k]);
    }
    for (const [k, s] of Object.entries(CHARACTER_OPTIONS)) expect(CHARACTER_DEFAULTS[k as keyof typeof CHARACTER_DEFAULTS], k).toEqual(s.default);
    expect(CHARACTER_DEFAULTS.ikIterations).toBe(CCD_DEFAULTS.iterations);
    expect(CCD_DEFAULTS).toEqual({ iterations: CCD_OPTIONS.iterations.default, tolerance: CCD_OPTIONS.tolerance.default });
    expect(SCENARIO_DEFAULTS).toEqual({ limb: null, hold: SCENARIO_OPTIONS.hold.default, duration: SCENARIO_OPTIONS.duration.default, fps: SCENARIO_OPTIONS.fps.default, maxFrames: SCENARIO_OPTIONS.maxFrames.default, clip: null, clipTime: SCENARIO_OPTIONS.clipTime.default });
    for (const [k, s] of Object.entries(BAKE_OPTIONS)) expect(BAKE_DEFAULTS[k as keyof typeof BAKE_DEFAULTS], k).toBe(s.default);
  });

  it('one validation, one message style, naming the field', () => {
    const o = { ...CHARACTER_DEFAULTS };
    const fails = (patch: object) => {
      try {
        checkOptions('options', CHARACTER_OPTIONS as never, { ...o, ...patch }, patch); // (the motion options are checked apart: motion.ts)
      } catch (e) {
        expect(e).toBeInstanceOf(ElasticFFDError);
        return (e as Error).message;
      }
      return 'passed';
    };
    expect(fails({ frequency: 0 })).toBe('options.frequency: expected a finite number > 0 (Hz), got number 0');
    expect(fails({ dampingRatio: Number.NaN })).toBe('options.dampingRatio: expected a finite number >= 0, got number NaN');
    expect(fails({ ikIterations: 2.5 })).toBe('options.ikIterations: expected an integer >= 1, got number 2.5');
    expect(fails({ integrator: 'euler' })).toBe(`options.integrator: expected one of ${INTEGRATORS.map((i) => `'${i}'`).join(', ')}, got the string "euler"`);
    expect(fails({ degree: [3, 9, 2] })).toBe('options.degree: expected three integers 1..8 (along the bone, across, across) or null, got an array');
    expect(fails({ volumeExponent: 0.5 })).toBe('options.volumeExponent: expected a finite number in [-1, 0], got number 0.5');
    expect(fails({ cpuDeform: 1 })).toBe('options.cpuDeform: expected true or false, got number 1');
    expect(fails({ dampingRatoi: 1 })).toMatch(/^options\.dampingRatoi: unknown option; expected one of frequency, dampingRatio, /);
    expect(fails({ degree: [4, 4, 4] })).toBe('passed');
  });

  it('adding an integrator is one line: the enum spec, the type and the message follow INTEGRATORS', () => {
    expect(SPRING_OPTIONS.integrator.values).toBe(INTEGRATORS);
    expect(CHARACTER_OPTIONS.integrator).toBe(SPRING_OPTIONS.integrator);
    // no other spelling of the union or of the degree limit in the sources
    const offenders: string[] = [];
    for (const f of ['src', 'app', 'cli', 'bench'].flatMap((d) => sourcesUnder(join(root, d)))) {
      const text = readFileSync(f, 'utf8');
      if (/'verlet'\s*\|\s*'exact'/.test(text)) offenders.push(`${f}: the integrator union`);
      if (/\b(MAX_LATTICE_DEGREE|GPU_MAX_DEGREE)\b/.test(text)) offenders.push(`${f}: a second name of MAX_DEGREE`);
      if (/MAX_DEGREE\s*=/.test(text) && !f.endsWith('src/core/bezier/bernstein.ts')) offenders.push(`${f}: a second MAX_DEGREE`);
    }
    expect(offenders).toEqual([]);
  });
});

describe('docs tables agree with the schema', () => {
  it.each(DOC_TABLES.map((d) => [`${d.file} options:${d.group}`, d] as const))('%s', (_n, d) => {
    const text = readFileSync(join(root, d.file), 'utf8');
    expect(docTable(text, d.group), 'regenerate with: npx tsx scripts/options-docs.ts').toBe(markdownTable(d.table));
  });

  it('a planted disagreement fails: a changed default, a missing row', () => {
    const d = DOC_TABLES.find((x) => x.group === 'character')!;
    const text = readFileSync(join(root, d.file), 'utf8');
    const wrongDefault = text.replace('| `dampingRatio` | number | 0.4 |', '| `dampingRatio` | number | 0.25 |');
    expect(wrongDefault).not.toBe(text);
    expect(docTable(wrongDefault, d.group)).not.toBe(markdownTable(d.table));
    const { cpuDeform: _dropped, ...rest } = CHARACTER_OPTIONS;
    const missingRow = withTable(text, d.group, rest);
    expect(docTable(missingRow, d.group)).not.toBe(markdownTable(d.table));
  });

  it('docs/design.md lists every folder of src/core, and no folder that is not there', () => {
    const folders = readdirSync(join(root, 'src/core')).filter((n) => statSync(join(root, 'src/core', n)).isDirectory()).sort();
    const design = readFileSync(join(root, 'docs/design.md'), 'utf8');
    const section = design.slice(design.indexOf('## Modules (src/core)'), design.indexOf('\n## ', design.indexOf('## Modules (src/core)') + 5));
    const listed = [...section.matchAll(/^\|[^|]*\| `([a-z-]+)\/` \|/gm)].map((m) => m[1]).sort();
    expect(listed).toEqual(folders);
  });
});
