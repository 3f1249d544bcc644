/**
 * Atomic file writing for the CLI: the data goes to a temporary file in the
 * same folder (same file system, so the rename is atomic), is flushed, and
 * is renamed over the target. A reader never sees a half-written file, and
 * on any error the temporary file is removed and the target is untouched.
 * Errors name the path the user gave, never the hidden temporary file.
 */
import { open, rename, unlink } from 'node:fs/promises';
import { basename, dirname, join } from 'node:path';
import { ElasticFFDError } from 'elastic-ffd/core';

/** Why a file system write failed, in words (the user's path, not the temporary one). */
export function writeErrorMessage(path: string, err: unknown): string {
  const code = (err as NodeJS.ErrnoException)?.code;
  switch (code) {
    case 'ENOENT': return `cannot write: the folder '${dirname(path)}' does not exist`;
    case 'ENOTDIR': return `cannot write: '${dirname(path)}' is not a folder`;
    case 'EACCES': case 'EPERM': return 'cannot write: permission denied';
    case 'EISDIR': return 'cannot write: it is a folder';
    case 'ENOSPC': return 'cannot write: no space left on the device';
    case 'EROFS': return 'cannot write: the file system is read-only';
    default: return `cannot write${code ? ` (${code})` : ''}`;
  }
}

let counter = 0;

/** The temporary name used for `path`: `.<name>.<pid>.<n>.tmp` beside it. */
export function temporaryPathFor(path: string): string {
  return join(dirname(path), `.${basename(path)}.${process.pid}.${++counter}.tmp`);
}

/** Writes `data` to `path` atomically (see above). Rejects with ElasticFFDError(path, why). */
export async function writeFileAtomic(path: string, data: string | Uint8Array): Promise<void> {
  const tmp = temporaryPathFor(path);
  let handle: Awaited<ReturnType<typeof open>> | null = null;
  try {
    handle = await open(tmp, 'wx');
    await handle.writeFile(data);
    await handle.sync();
    await handle.close();
    handle = null;
    await rename(tmp, path);
  } catch (err) {
    if (handle) await handle.close().catch(() => undefined);
    await unlink(tmp).catch(() => undefined);
    throw new ElasticFFDError(path, writeErrorMessage(path, err));
  }
}
