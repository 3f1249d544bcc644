// What every point-set reader returns, and the text helpers the readers share
// (cli/formats/pointset.ts picks a reader; the readers import only this file).

export type PointFormat = 'json' | 'obj' | 'ply';

export interface PointSet {
  format: PointFormat;
  /** 3 per point, the file's own coordinates. */
  positions: Float64Array;
  /**
   * 3 per point where the format stores normals per point (PLY nx, ny, nz),
   * else null. OBJ `vn` records are not per vertex (faces pair them with
   * vertices) and are left as they are.
   */
  normals: Float64Array | null;
  /**
   * The document with these positions (and normals, if the set has them);
   * values equal to the ones read keep their original text, so untouched
   * points come back byte for byte.
   */
  write(positions: Float64Array, normals?: Float64Array | null): string;
}

/** Shortest text that reads back as exactly x (finite x). */
export function formatNumber(x: number): string {
  return Object.is(x, -0) ? '-0' : String(x);
}

/** Lines of a text file with its line-ending style, so that it can be written back as it was. */
export interface Lines {
  lines: string[];
  eol: string;
  finalEol: boolean;
}

/** Splits on LF or CRLF; joinLines writes CRLF back if the file used it anywhere. */
export function splitLines(text: string): Lines {
  const eol = text.includes('\r\n') ? '\r\n' : '\n';
  if (text.length === 0) return { lines: [], eol, finalEol: false };
  const finalEol = text.endsWith('\n');
  const body = finalEol ? text.slice(0, text.endsWith('\r\n') ? -2 : -1) : text;
  return { lines: body.split(/\r?\n/), eol, finalEol };
}

export function joinLines(l: Lines): string {
  return l.lines.join(l.eol) + (l.finalEol ? l.eol : '');
}

/** Strict number token: what JSON/OBJ/PLY writers produce (no hex, no 'Infinity', no empty). */
export function parseNumberToken(tok: string): number {
  if (!/^[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$/.test(tok)) return NaN;
  return Number(tok);
}
