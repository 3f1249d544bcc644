// Runs the CLI in-process (cli/main.ts) and captures what it prints: the one
// copy of the helper the CLI tests share.
import { vi } from 'vitest';
import { main } from '../../cli/main.ts';

export interface Captured {
  code: number;
  out: string;
  err: string;
  /** process.stderr.write calls (the progress bar writes there). */
  stderrWrites: number;
}

/**
 * `main(argv)` with console.log / console.error captured. `catchThrown`: an
 * exception that escapes main counts as exit code 1 with its message on err
 * (default: it propagates and fails the test).
 */
export async function captureCli(argv: string[], opts: { catchThrown?: boolean } = {}): Promise<Captured> {
  const out: string[] = [], err: string[] = [];
  const log = vi.spyOn(console, 'log').mockImplementation((...a) => { out.push(a.join(' ')); });
  const error = vi.spyOn(console, 'error').mockImplementation((...a) => { err.push(a.join(' ')); });
  const write = vi.spyOn(process.stderr, 'write');
  try {
    let code: number;
    if (opts.catchThrown) {
      try { code = await main(argv); } catch (e) { err.push(String((e as Error).message)); code = 1; }
    } else code = await main(argv);
    return { code, out: out.join('\n'), err: err.join('\n'), stderrWrites: write.mock.calls.length };
  } finally {
    log.mockRestore(); error.mockRestore(); write.mockRestore();
  }
}
