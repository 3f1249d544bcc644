/**
 * Atomic file writing for the CLI: the data goes to a temporary file in the
 * same folder (same file system, so the rename is atomic), is flushed, and
 * is renamed over the target. A reader never sees a half-written file, and
 * on any error the temporary file is removed and the target is untouched.
 */
import { open, rename, unlink } from 'node:fs/promises';
import { basename, dirname, join } from 'node:path';
import { ElasticFFDError } from 'elastic-ffd/core';
import { fsReason } from 'elastic-ffd/io';

let counter = 0;

/** The temporary name used for `path`: `.<name>.<pid>.<n>.tmp` beside it. */
export function temporaryPathFor(path: string): string {
  return join(dirname(path), `.${basename(path)}.${process.pid}.${++counter}.tmp`);
}

/**
 * Writes `data` to `path` atomically (see above). Rejects with an
 * ElasticFFDError naming `path` (never the temporary file) and the reason.
 */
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
    const code = (err as NodeJS.ErrnoException).code;
    const reason = code === 'ENOENT' ? `the folder '${dirname(path)}' does not exist` : fsReason(err, path);
    throw new ElasticFFDError(path, `cannot write the file: ${reason}`);
  }
}

/**
 * Writes several files as one: every temporary file is written and flushed
 * first; only when all succeeded are they renamed over their targets. On a
 * failure no temporary file is left and no target has been touched.
 */
export async function writeFilesAtomic(files: readonly { path: string; data: string | Uint8Array }[]): Promise<void> {
  const temps: string[] = [];
  try {
    for (const f of files) {
      const tmp = temporaryPathFor(f.path);
      let handle: Awaited<ReturnType<typeof open>> | null = null;
      try {
        handle = await open(tmp, 'wx');
        temps.push(tmp);
        await handle.writeFile(f.data);
        await handle.sync();
      } catch (err) {
        const code = (err as NodeJS.ErrnoException).code;
        const reason = code === 'ENOENT' ? `the folder '${dirname(f.path)}' does not exist` : fsReason(err, f.path);
        throw new ElasticFFDError(f.path, `cannot write the file: ${reason}`);
      } finally {
        if (handle) await handle.close().catch(() => undefined);
      }
    }
    for (let i = 0; i < files.length; i++) {
      try {
        await rename(temps[i], files[i].path);
      } catch (err) {
        throw new ElasticFFDError(files[i].path, `cannot write the file: ${fsReason(err, files[i].path)}`);
      }
    }
  } catch (err) {
    for (const t of temps) await unlink(t).catch(() => undefined);
    throw err;
  }
}
