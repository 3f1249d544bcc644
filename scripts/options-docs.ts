/**
 * The options tables of the docs are generated from the options schema
 * (src/core/options/): each sits between `<!-- options:<group> -->` and
 * `<!-- /options -->` in its page. `npx tsx scripts/options-docs.ts` rewrites
 * them; test/core/options.test.ts fails when a page and the schema disagree.
 */
import { readFileSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';
import {
  BAKE_OPTIONS, CCD_OPTIONS, CHARACTER_OPTIONS, SCENARIO_OPTIONS, SPRING_OPTIONS, markdownTable, type OptionSpec,
} from '../src/core/options/index.ts';

export const DOC_TABLES: { file: string; group: string; table: Readonly<Record<string, OptionSpec>> }[] = [
  { file: 'docs/springs.md', group: 'springs', table: SPRING_OPTIONS },
  { file: 'docs/character.md', group: 'character', table: CHARACTER_OPTIONS },
  { file: 'docs/character.md', group: 'scenario', table: SCENARIO_OPTIONS },
  { file: 'docs/skeleton.md', group: 'ccd', table: CCD_OPTIONS },
  { file: 'docs/bake.md', group: 'bake', table: BAKE_OPTIONS },
];

/** The text of the table of `group` in a page, or null when the page has no such section. */
export function docTable(text: string, group: string): string | null {
  const m = new RegExp(`<!-- options:${group} -->\\n([\\s\\S]*?)<!-- /options -->`).exec(text);
  return m ? m[1].trimEnd() : null;
}

/** The page with the table of `group` replaced by the schema's. */
export function withTable(text: string, group: string, table: Readonly<Record<string, OptionSpec>>): string {
  if (docTable(text, group) === null) throw new Error(`no '<!-- options:${group} -->' section`);
  return text.replace(new RegExp(`(<!-- options:${group} -->\\n)[\\s\\S]*?(<!-- /options -->)`), (_m, a: string, b: string) => `${a}${markdownTable(table)}\n${b}`);
}

if (import.meta.url === `file://${process.argv[1]}`) {
  const root = join(import.meta.dirname, '..');
  for (const { file, group, table } of DOC_TABLES) {
    const p = join(root, file);
    writeFileSync(p, withTable(readFileSync(p, 'utf8'), group, table));
    console.log(`${file}: options:${group}`);
  }
}
