/**
 * Point sets and meshes as the `deform` command reads and writes them: a JSON
 * array of [x, y, z], Wavefront OBJ and ASCII PLY. Each reader returns the
 * positions (float64, 3 per point) and, where the format has them per point,
 * normals, plus a writer that gives back the same document with new
 * positions/normals and everything else as it was. Reusable by other
 * commands. Errors are ElasticFFDError naming `file:line` or `file: [index]`.
 */
import { extname } from 'node:path';
import { ElasticFFDError } from 'elastic-ffd/core';
import { parseJsonPoints } from './json-points.ts';
import { parseObj } from './obj.ts';
import { parsePly } from './ply.ts';
import type { PointFormat, PointSet } from './text.ts';

export type { PointFormat, PointSet } from './text.ts';
export { formatNumber, joinLines, parseNumberToken, splitLines, type Lines } from './text.ts';

/** The format of a file from its extension (.json, .obj, .ply; any case). */
export function formatOf(path: string): PointFormat {
  const ext = extname(path).toLowerCase();
  if (ext === '.json') return 'json';
  if (ext === '.obj') return 'obj';
  if (ext === '.ply') return 'ply';
  throw new ElasticFFDError(path, `unknown point set format '${ext || '(no extension)'}': expected .json (array of [x, y, z]), .obj or .ply (ASCII)`);
}

export function parsePointSet(text: string, format: PointFormat, file: string): PointSet {
  switch (format) {
    case 'json': return parseJsonPoints(text, file);
    case 'obj': return parseObj(text, file);
    case 'ply': return parsePly(text, file);
  }
}
