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

/** Throws unless every value of `a` is finite; names the first bad index. */
export function assertFiniteArray(where: string, a: ArrayLike<number>, stride = 1): void {
  for (let i = 0; i < a.length; i++) {
    if (!Number.isFinite(a[i])) {
      const at = stride > 1 ? `[${Math.floor(i / stride)}][${i % stride}]` : `[${i}]`;
      throw new ElasticFFDError(`${where}${at}`, `expected a finite number, got ${a[i]}`);
    }
  }
}
