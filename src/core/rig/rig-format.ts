/**
 * Writing a rig description file (the inverse of `parseRig`): what the web
 * app's rig editor saves. The text is canonical, so a rig written, read back
 * with `parseRig` and written again is the same bytes: keys in the order
 * `parseRig` builds them (limbs, lattices, limits, dynamics, each field in
 * the order of docs/rig-format.md), two-space indent, arrays of numbers or
 * strings on one line (a vertex list of 500 indices is one line, not 500),
 * numbers as JavaScript's shortest round-trip form, and a final newline.
 */
import type { RigDesc } from './types.ts';

/** The canonical JSON text of a rig description. */
export function formatRig(rig: RigDesc): string {
  return `${format(rig, '')}\n`;
}

function format(v: unknown, indent: string): string {
  if (Array.isArray(v)) {
    if (v.every((x) => x === null || typeof x !== 'object')) return `[${v.map((x) => JSON.stringify(x)).join(', ')}]`;
    const inner = indent + '  ';
    return `[\n${v.map((x) => inner + format(x, inner)).join(',\n')}\n${indent}]`;
  }
  if (v !== null && typeof v === 'object') {
    const entries = Object.entries(v as Record<string, unknown>).filter(([, x]) => x !== undefined);
    if (entries.length === 0) return '{}';
    const inner = indent + '  ';
    return `{\n${entries.map(([k, x]) => `${inner}${JSON.stringify(k)}: ${format(x, inner)}`).join(',\n')}\n${indent}}`;
  }
  return JSON.stringify(v);
}
