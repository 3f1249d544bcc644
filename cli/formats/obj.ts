/**
 * Wavefront OBJ (see pointset.ts): `v x y z [w | r g b]` lines are the
 * points; only their x, y, z tokens are rewritten, every other line and
 * every other character of a `v` line is kept as it was. `vn` normals are
 * left unchanged: in OBJ they are paired with positions per face corner, not
 * per vertex, so one `vn` can belong to vertices the lattice moves
 * differently (recompute normals downstream if needed).
 */
import { ElasticFFDError } from 'elastic-ffd/core';
import { formatNumber, joinLines, parseNumberToken, splitLines, type PointSet } from './text.ts';

interface VertexLine {
  line: number;
  /** [start, end) of the x, y, z tokens in the line */
  spans: [number, number][];
}

export function parseObj(text: string, file: string): PointSet {
  const L = splitLines(text);
  const verts: VertexLine[] = [];
  const values: number[] = [];
  const tokenRe = /\S+/g;
  L.lines.forEach((line, i) => {
    if (!/^\s*v\s/.test(line) && !/^\s*v$/.test(line)) return;
    const spans: [number, number][] = [];
    tokenRe.lastIndex = 0;
    let m: RegExpExecArray | null;
    let first = true;
    while ((m = tokenRe.exec(line)) !== null && spans.length < 3) {
      if (first) { first = false; continue; } // the 'v'
      spans.push([m.index, m.index + m[0].length]);
    }
    if (spans.length < 3) throw new ElasticFFDError(`${file}:${i + 1}`, `expected 'v x y z', got '${line.trim().slice(0, 60)}'`);
    for (let a = 0; a < 3; a++) {
      const tok = line.slice(spans[a][0], spans[a][1]);
      const x = parseNumberToken(tok);
      if (!Number.isFinite(x)) throw new ElasticFFDError(`${file}:${i + 1}`, `expected a finite number for ${'xyz'[a]} in 'v x y z', got '${tok}'`);
      values.push(x);
    }
    verts.push({ line: i, spans });
  });
  const positions = Float64Array.from(values);
  return {
    format: 'obj',
    positions,
    normals: null,
    write(out: Float64Array): string {
      if (out.length !== positions.length) throw new ElasticFFDError(file, `internal: ${out.length / 3} positions for ${verts.length} vertices`);
      const lines = L.lines.slice();
      verts.forEach((v, q) => {
        const line = lines[v.line];
        let s = '';
        let at = 0;
        for (let a = 0; a < 3; a++) {
          const [b, e] = v.spans[a];
          const x = out[q * 3 + a];
          s += line.slice(at, b) + (Object.is(x, positions[q * 3 + a]) ? line.slice(b, e) : formatNumber(x));
          at = e;
        }
        lines[v.line] = s + line.slice(at);
      });
      return joinLines({ ...L, lines });
    },
  };
}
