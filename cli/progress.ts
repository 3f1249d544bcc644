/**
 * A one-line progress bar for long CLI commands: drawn on a terminal
 * (`stream.isTTY`), silent when the stream is piped or redirected, so logs and
 * scripts see only the final summary. The bar is redrawn in place with a
 * carriage return, at most every `intervalMs` (and always on the last step),
 * and `done()` erases it. Writes go to stderr by default, so stdout stays clean
 * for `--json`.
 */

/** The part of a Node stream a progress bar needs. */
export interface ProgressStream {
  isTTY?: boolean;
  columns?: number;
  write(text: string): unknown;
}

export interface ProgressOptions {
  /** Minimum time between redraws, milliseconds. */
  intervalMs: number;
  /** Bar width in characters (shrunk to fit `stream.columns`). */
  width: number;
  /** Clock, milliseconds (injectable for tests). */
  now: () => number;
}

export const PROGRESS_DEFAULTS: Readonly<ProgressOptions> = Object.freeze({ intervalMs: 80, width: 30, now: () => performance.now() });

export interface Progress {
  /** True when the bar draws anything (a terminal). */
  readonly active: boolean;
  /** Shows `done` of `total` for a stage called `label`. */
  update(label: string, done: number, total: number): void;
  /** Erases the bar (call before printing the summary). */
  done(): void;
}

export function createProgress(stream: ProgressStream = process.stderr, options: Partial<ProgressOptions> = {}): Progress {
  const o = { ...PROGRESS_DEFAULTS, ...options };
  const active = stream.isTTY === true;
  let last = -Infinity, drawn = false, lastLabel = '';
  return {
    active,
    update(label: string, done: number, total: number): void {
      if (!active) return;
      const t = o.now();
      const final = done >= total;
      if (!final && label === lastLabel && t - last < o.intervalMs) return;
      last = t; lastLabel = label;
      const f = total > 0 ? Math.min(1, Math.max(0, done / total)) : 1;
      const cols = stream.columns && stream.columns > 20 ? stream.columns : 80;
      const text = `${label} ${done}/${total}`;
      const width = Math.max(5, Math.min(o.width, cols - text.length - 10));
      const filled = Math.round(f * width);
      stream.write(`\r[${'#'.repeat(filled)}${'-'.repeat(width - filled)}] ${String(Math.round(f * 100)).padStart(3)}% ${text}\x1b[K`);
      drawn = true;
    },
    done(): void {
      if (active && drawn) stream.write('\r\x1b[K');
      drawn = false;
    },
  };
}
