/**
 * `elastic-ffd deform --lattice L.json --in points --out result [--precision f64|f32]`:
 * deforms a point set or mesh (JSON array of [x, y, z], Wavefront OBJ, ASCII
 * PLY) with one Bézier lattice file (docs/lattice-format.md) and writes the
 * same format back. Points outside the lattice box are left unchanged. PLY
 * normals (nx, ny, nz) are transformed with the Jacobian; OBJ `vn` lines are
 * left as they are (see cli/formats/obj.ts). The output is written atomically:
 * on any error there is no output file.
 */
import { readFile } from 'node:fs/promises';
import { parseCommandArgs } from '../args.ts';
import { FFDJob, parseLattice, ElasticFFDError } from 'elastic-ffd/core';
import { writeFileAtomic } from '../formats/atomic.ts';
import { formatOf, parsePointSet } from '../formats/pointset.ts';

export const usage = `usage: elastic-ffd deform --lattice L.json --in points --out result [--precision f64|f32]

Deforms a point set or mesh with a Bézier lattice file (docs/lattice-format.md)
and writes the same format back: .json (array of [x, y, z]), .obj, .ply (ASCII).
Points outside the lattice box are left unchanged; OBJ lines other than the
'v' positions are kept as they are; PLY normals are transformed, other PLY
properties kept. Prints one summary line.

options:
  --lattice L.json    the lattice file
  --in FILE           input point set or mesh
  --out FILE          output, same format as --in (written atomically)
  --precision P       f64 (default): reference-grade Bernstein kernel;
                      f32: the fast generated kernel (the runtime's path)`;

/** Reads a text file, turning file system errors into ElasticFFDError naming the file. */
export async function readTextFile(path: string, what: string): Promise<string> {
  try {
    return await readFile(path, 'utf8');
  } catch (err) {
    throw new ElasticFFDError(path, `cannot read the ${what}: ${(err as Error).message}`);
  }
}

export async function run(args: string[]): Promise<number> {
  let values: { lattice?: string; in?: string; out?: string; precision?: string };
  try {
    const parsed = parseCommandArgs(args, { lattice: { type: 'string' }, in: { type: 'string' }, out: { type: 'string' }, precision: { type: 'string' } } as const);
    if (parsed.positionals.length) throw new ElasticFFDError('arguments', `unexpected argument '${parsed.positionals[0]}' (the input is given with --in)`);
    values = parsed.values;
  } catch (err) {
    console.error(`elastic-ffd deform: ${(err as Error).message}\n\n${usage}`);
    return 2;
  }
  const missing = (['lattice', 'in', 'out'] as const).filter((k) => !values[k]);
  if (missing.length) {
    console.error(`elastic-ffd deform: missing ${missing.map((k) => `--${k}`).join(', ')}\n\n${usage}`);
    return 2;
  }
  const precision = values.precision ?? 'f64';
  if (precision !== 'f64' && precision !== 'f32') {
    console.error(`elastic-ffd deform: --precision must be f64 or f32, got '${precision}'`);
    return 2;
  }
  const latticePath = values.lattice!, inPath = values.in!, outPath = values.out!;
  const format = formatOf(inPath);
  const outFormat = formatOf(outPath);
  if (outFormat !== format) throw new ElasticFFDError(outPath, `the output is written in the input's format (.${format}); got a .${outFormat} name`);

  const latticeText = await readTextFile(latticePath, 'lattice file');
  let latticeJson: unknown;
  try {
    latticeJson = JSON.parse(latticeText);
  } catch (err) {
    throw new ElasticFFDError(latticePath, `not valid JSON (${(err as Error).message})`);
  }
  const volume = parseLattice(latticeJson, latticePath, precision);
  const set = parsePointSet(await readTextFile(inPath, 'input'), format, inPath);

  const count = set.positions.length / 3;
  const job = new FFDJob({ precision });
  job.volume = volume;
  job.positionsIn = set.positions;
  const positionsOut = new Float64Array(set.positions.length);
  const normalsOut = set.normals ? new Float64Array(set.normals.length) : null;
  job.positionsOut = positionsOut;
  job.count = count;
  if (set.normals) {
    job.normalsIn = set.normals;
    job.normalsOut = normalsOut;
  }
  job.validate();
  const t0 = performance.now();
  const inside = job.run();
  const ms = performance.now() - t0;

  await writeFileAtomic(outPath, set.write(positionsOut, normalsOut));
  const normals = set.normals ? ', normals transformed' : '';
  console.log(`deformed ${count} points (${inside} inside the lattice${normals}) in ${ms.toFixed(2)} ms [${precision}, ${job.lastPath} kernel] -> ${outPath}`);
  return 0;
}
