/**
 * ASCII PLY (see pointset.ts). The header is kept as it is; the `vertex`
 * element's x, y, z (and nx, ny, nz when all three exist) are read and
 * rewritten token by token, every other property and element line is kept.
 * One element instance per line, as every ASCII PLY writer does. Binary PLY
 * is refused with a clear message. x, y, z (and normals) must be float or
 * double properties: integer coordinates could not hold deformed values.
 */
import { ElasticFFDError } from 'elastic-ffd/core';
import { formatNumber, joinLines, parseNumberToken, splitLines, type PointSet } from './text.ts';

interface Property { name: string; type: string; list: boolean }
interface Element { name: string; count: number; properties: Property[]; headerLine: number }

const FLOAT_TYPES = new Set(['float', 'double', 'float32', 'float64']);
const SCALAR_TYPES = new Set(['char', 'uchar', 'short', 'ushort', 'int', 'uint', 'float', 'double', 'int8', 'uint8', 'int16', 'uint16', 'int32', 'uint32', 'float32', 'float64']);

export function parsePly(text: string, file: string): PointSet {
  const L = splitLines(text);
  const at = (i: number) => `${file}:${i + 1}`;
  if (L.lines[0]?.trim() !== 'ply') throw new ElasticFFDError(`${file}:1`, "expected a PLY file starting with 'ply'");
  const elements: Element[] = [];
  let i = 1;
  let sawFormat = false;
  for (; ; i++) {
    if (i >= L.lines.length) throw new ElasticFFDError(file, "PLY header has no 'end_header' line");
    const t = L.lines[i].trim().split(/\s+/);
    if (t[0] === 'end_header') break;
    if (t[0] === 'format') {
      if (t[1] !== 'ascii') throw new ElasticFFDError(at(i), `only ASCII PLY is supported, this file is '${t[1]}' (convert it to ASCII, e.g. with MeshLab or Blender)`);
      sawFormat = true;
    } else if (t[0] === 'element') {
      const count = Number(t[2]);
      if (t.length !== 3 || !Number.isInteger(count) || count < 0) throw new ElasticFFDError(at(i), `expected 'element <name> <count>', got '${L.lines[i].trim()}'`);
      elements.push({ name: t[1], count, properties: [], headerLine: i });
    } else if (t[0] === 'property') {
      const el = elements[elements.length - 1];
      if (!el) throw new ElasticFFDError(at(i), "'property' before any 'element'");
      if (t[1] === 'list') {
        if (t.length !== 5 || !SCALAR_TYPES.has(t[2]) || !SCALAR_TYPES.has(t[3])) throw new ElasticFFDError(at(i), `expected 'property list <count type> <item type> <name>', got '${L.lines[i].trim()}'`);
        el.properties.push({ name: t[4], type: t[3], list: true });
      } else {
        if (t.length !== 3 || !SCALAR_TYPES.has(t[1])) throw new ElasticFFDError(at(i), `expected 'property <type> <name>', got '${L.lines[i].trim()}'`);
        el.properties.push({ name: t[2], type: t[1], list: false });
      }
    } else if (t[0] !== 'comment' && t[0] !== 'obj_info' && t[0] !== '') {
      throw new ElasticFFDError(at(i), `unexpected PLY header line '${L.lines[i].trim().slice(0, 60)}'`);
    }
  }
  if (!sawFormat) throw new ElasticFFDError(file, "PLY header has no 'format' line");
  const vertexEl = elements.find((e) => e.name === 'vertex');
  if (!vertexEl) throw new ElasticFFDError(file, "PLY file has no 'vertex' element");
  const propIndex = (name: string) => vertexEl.properties.findIndex((p) => p.name === name);
  const xyz = ['x', 'y', 'z'].map(propIndex);
  if (xyz.some((k) => k < 0)) throw new ElasticFFDError(`${at(vertexEl.headerLine)}`, "element 'vertex' needs properties x, y and z");
  const nxyz = ['nx', 'ny', 'nz'].map(propIndex);
  const hasNormals = nxyz.every((k) => k >= 0);
  for (const k of hasNormals ? [...xyz, ...nxyz] : xyz) {
    const p = vertexEl.properties[k];
    if (p.list || !FLOAT_TYPES.has(p.type)) throw new ElasticFFDError(`${at(vertexEl.headerLine)}`, `vertex property '${p.name}' is '${p.list ? 'list' : p.type}'; deforming needs float or double`);
  }

  // body: element instances in header order, one per line
  const positions = new Float64Array(vertexEl.count * 3);
  const normals = hasNormals ? new Float64Array(vertexEl.count * 3) : null;
  /** per vertex: line index and [start, end) spans of x, y, z, nx, ny, nz tokens */
  const vLine = new Int32Array(vertexEl.count);
  const spans = new Int32Array(vertexEl.count * 12);
  let line = i + 1;
  const tokenRe = /\S+/g;
  for (const el of elements) {
    for (let q = 0; q < el.count; q++, line++) {
      if (line >= L.lines.length) throw new ElasticFFDError(file, `PLY body ends early: element '${el.name}' ${q} of ${el.count} is missing`);
      const text = L.lines[line];
      const toks: [number, number][] = [];
      tokenRe.lastIndex = 0;
      let m: RegExpExecArray | null;
      while ((m = tokenRe.exec(text)) !== null) toks.push([m.index, m.index + m[0].length]);
      // walk the properties to find each one's first token
      const start: number[] = [];
      let k = 0;
      for (const p of el.properties) {
        start.push(k);
        if (p.list) {
          const n = k < toks.length ? Number(text.slice(toks[k][0], toks[k][1])) : NaN;
          if (!Number.isInteger(n) || n < 0) throw new ElasticFFDError(at(line), `expected a list length for '${p.name}' of element '${el.name}'`);
          k += 1 + n;
        } else {
          k += 1;
        }
      }
      if (k !== toks.length) throw new ElasticFFDError(at(line), `expected ${k} values for element '${el.name}' (${el.properties.map((p) => p.name).join(' ')}), got ${toks.length}`);
      if (el !== vertexEl) continue;
      vLine[q] = line;
      const names = hasNormals ? [...xyz, ...nxyz] : xyz;
      names.forEach((pi, slot) => {
        const [b, e] = toks[start[pi]];
        const x = parseNumberToken(text.slice(b, e));
        if (!Number.isFinite(x)) throw new ElasticFFDError(at(line), `expected a finite number for vertex ${q} property '${vertexEl.properties[pi].name}', got '${text.slice(b, e)}'`);
        if (slot < 3) positions[q * 3 + slot] = x;
        else normals![q * 3 + slot - 3] = x;
        spans[q * 12 + slot * 2] = b;
        spans[q * 12 + slot * 2 + 1] = e;
      });
    }
  }
  for (; line < L.lines.length; line++) {
    if (L.lines[line].trim() !== '') throw new ElasticFFDError(at(line), 'unexpected data after the last PLY element');
  }

  return {
    format: 'ply',
    positions,
    normals,
    write(out: Float64Array, outNormals?: Float64Array | null): string {
      const lines = L.lines.slice();
      const slots = hasNormals && outNormals ? 6 : 3;
      for (let q = 0; q < vertexEl.count; q++) {
        const text = lines[vLine[q]];
        // slots sorted by position in the line
        const order = Array.from({ length: slots }, (_, s) => s).sort((a, b) => spans[q * 12 + a * 2] - spans[q * 12 + b * 2]);
        let s = '';
        let pos = 0;
        for (const slot of order) {
          const b = spans[q * 12 + slot * 2], e = spans[q * 12 + slot * 2 + 1];
          const x = slot < 3 ? out[q * 3 + slot] : outNormals![q * 3 + slot - 3];
          const old = slot < 3 ? positions[q * 3 + slot] : normals![q * 3 + slot - 3];
          s += text.slice(pos, b) + (Object.is(x, old) ? text.slice(b, e) : formatNumber(x));
          pos = e;
        }
        lines[vLine[q]] = s + text.slice(pos);
      }
      return joinLines({ ...L, lines });
    },
  };
}
