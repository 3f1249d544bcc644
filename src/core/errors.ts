/**
 * The one error type of the library. `where` names the file, field or index at
 * fault (for example `lattice.json: controlPoints[12][1]`), so that a user can
 * find the bad value; the message says what was expected.
 */
export class ElasticFFDError extends Error {
  readonly where: string;
  constructor(where: string, message: string) {
    super(where ? `${where}: ${message}` : message);
    this.name = 'ElasticFFDError';
    this.where = where;
  }
}

/** A value as an error message shows it: `null`, `an array`, `the string "x"`, `number NaN`. */
export function describeValue(v: unknown): string {
  if (v === null) return 'null';
  if (Array.isArray(v)) return 'an array';
  if (typeof v === 'string') return `the string ${JSON.stringify(v.length > 40 ? `${v.slice(0, 40)}...` : v)}`;
  if (typeof v === 'object') return 'an object';
  return `${typeof v} ${String(v)}`;
}

/** `v` if it is a finite number, else ElasticFFDError(where, 'expected <what> (a finite number), got ...'). */
export function finite(where: string, v: unknown, what: string): number {
  if (typeof v !== 'number' || !Number.isFinite(v)) throw new ElasticFFDError(where, `expected ${what} (a finite number), got ${describeValue(v)}`);
  return v;
}

/** Throws unless every value of `a` is finite; names the first bad index. */
export function assertFiniteArray(where: string, a: ArrayLike<number>, stride = 1): void {
  for (let i = 0; i < a.length; i++) {
    if (!Number.isFinite(a[i])) {
      const at = stride > 1 ? `[${Math.floor(i / stride)}][${i % stride}]` : `[${i}]`;
      throw new ElasticFFDError(`${where}${at}`, `expected a finite number, got ${a[i]}`);
    }
  }
}
