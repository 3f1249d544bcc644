/** A point set as a JSON array of [x, y, z] (see pointset.ts). */
import { ElasticFFDError } from 'elastic-ffd/core';
import { parseJsonInput } from 'elastic-ffd/io';
import { formatNumber, type PointSet } from './text.ts';

export function parseJsonPoints(text: string, file: string): PointSet {
  const bom = text.charCodeAt(0) === 0xfeff;
  // parsed, then walked without recursion (nesting depth, finite numbers) before anything below walks it
  const value = parseJsonInput(bom ? text.slice(1) : text, file, { maxDepth: 8 });
  if (!Array.isArray(value)) throw new ElasticFFDError(file, 'expected a JSON array of [x, y, z] points');
  const positions = new Float64Array(value.length * 3);
  value.forEach((p, q) => {
    if (!Array.isArray(p) || p.length !== 3) throw new ElasticFFDError(`${file}: [${q}]`, `expected a point [x, y, z], got ${Array.isArray(p) ? `an array of ${p.length}` : JSON.stringify(p)?.slice(0, 40)}`);
    for (let a = 0; a < 3; a++) {
      const x = p[a];
      if (typeof x !== 'number' || !Number.isFinite(x)) throw new ElasticFFDError(`${file}: [${q}][${a}]`, `expected a finite number, got ${typeof x === 'number' ? x : JSON.stringify(x)}`);
      positions[q * 3 + a] = x;
    }
  });
  return {
    format: 'json',
    positions,
    normals: null,
    write(out: Float64Array): string {
      const lines: string[] = [];
      for (let q = 0; q < out.length; q += 3) lines.push(`  [${formatNumber(out[q])}, ${formatNumber(out[q + 1])}, ${formatNumber(out[q + 2])}]`);
      return (bom ? '\ufeff' : '') + (lines.length ? `[\n${lines.join(',\n')}\n]\n` : '[]\n');
    },
  };
}
