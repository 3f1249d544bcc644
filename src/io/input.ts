/**
 * Reading the project's text and JSON inputs (Node), one way for every
 * command: file system errors in plain words naming the path the user gave
 * (no `ENOENT: ...` text), UTF-8 with or without a byte-order mark, JSON
 * parsed and then walked without recursion (`checkJsonTree`: nesting depth,
 * numbers finite, optionally within float32 range) before any caller walks
 * it recursively (JSON.stringify in a message, a schema check).
 */
import { readFile } from 'node:fs/promises';
import { dirname } from 'node:path';
import { ElasticFFDError } from '../core/errors.ts';
import { checkJsonTree, parseJson } from './gltf-check.ts';

/** What went wrong with a file operation on `path`, in words (the system error code, not its English text). */
export function fsReason(err: unknown, path: string): string {
  const code = (err as NodeJS.ErrnoException | null)?.code;
  switch (code) {
    case 'ENOENT': return `no such file or folder (is '${dirname(path)}' the right folder?)`;
    case 'EACCES': case 'EPERM': return 'permission denied';
    case 'EISDIR': return 'it is a folder, not a file';
    case 'ENOTDIR': return `a part of the path '${dirname(path)}' is not a folder`;
    case 'ENOSPC': return 'no space left on the device';
    case 'EROFS': return 'the file system is read-only';
    case 'EMFILE': case 'ENFILE': return 'too many open files';
    case 'ENAMETOOLONG': return 'the file name is too long';
    case 'EEXIST': return 'the file exists';
    case 'ELOOP': return 'too many symbolic links';
    case 'EFBIG': return 'the file is too large';
    default: return code ? `the system refused (${code})` : 'the system refused';
  }
}

/** Reads a UTF-8 text file (a leading byte-order mark removed). */
export async function readTextInput(path: string, what: string, opts: { keepBom?: boolean } = {}): Promise<string> {
  let text: string;
  try {
    text = await readFile(path, 'utf8');
  } catch (err) {
    throw new ElasticFFDError(path, `cannot read the ${what}: ${fsReason(err, path)}`);
  }
  return !opts.keepBom && text.charCodeAt(0) === 0xfeff ? text.slice(1) : text;
}

/** Parses JSON text and checks it as a tree (depth, finite numbers; `float32` limits |x| to float32's range). */
export function parseJsonInput(text: string, path: string, opts: { maxDepth?: number; float32?: boolean } = {}): unknown {
  const value = parseJson(text, path);
  checkJsonTree(value, path, { maxDepth: opts.maxDepth ?? 32, float32: opts.float32 });
  return value;
}

/** readTextInput + parseJsonInput. */
export async function readJsonInput(path: string, what: string, opts: { maxDepth?: number; float32?: boolean } = {}): Promise<unknown> {
  return parseJsonInput(await readTextInput(path, what), path, opts);
}
