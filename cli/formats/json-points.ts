/** A point set as a JSON array of [x, y, z] (see pointset.ts). */
import { ElasticFFDError } from 'elastic-ffd/core';
import { formatNumber, type PointSet } from './text.ts';

export function parseJsonPoints(text: string, file: string): PointSet {
  let value: unknown;
  try {
    value = JSON.parse(text);
  } catch (err) {
    throw new ElasticFFDError(file, `not valid JSON (${(err as Error).message})`);
  }
  if (!Array.isArray(value)) throw new ElasticFFDError(file, 'expected a JSON array of [x, y, z] points');
  const positions = new Float64Array(value.length * 3);
  value.forEach((p, q) => {
    if (!Array.isArray(p) || p.length !== 3) throw new ElasticFFDError(`${file}: [${q}]`, `expected a point [x, y, z], got ${JSON.stringify(p)?.slice(0, 40)}`);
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
      return lines.length ? `[\n${lines.join(',\n')}\n]\n` : '[]\n';
    },
  };
}
