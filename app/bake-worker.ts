/**
 * The bake worker: runs `runBakeRequest` off the page's thread, so the live
 * character keeps animating while a bake (about a second for the built-in
 * character at 60 fps, several for a big glTF) runs. Started by bake.ts with
 * `new Worker(new URL('./bake-worker.ts', import.meta.url), { type: 'module' })`.
 *
 * Messages in: `{ id, request: BakeRequest }`. Out: `{ id, type: 'progress',
 * stage, done, total }` (at most about 20 per bake), then `{ id, type: 'done',
 * outcome }` (the .glb bytes transferred, not copied) or `{ id, type: 'error',
 * message }`.
 */
import { runBakeRequest, type BakeRequest } from './bake-run.ts';
import type { BakeWorkerMessage } from './bake.ts';

interface WorkerScope {
  onmessage: ((e: MessageEvent<{ id: number; request: BakeRequest }>) => void) | null;
  postMessage(message: BakeWorkerMessage, transfer?: Transferable[]): void;
}
const scope = self as unknown as WorkerScope;

scope.onmessage = (e) => {
  const { id, request } = e.data;
  let last = '';
  runBakeRequest(request, (stage, done, total) => {
    // Progress of the simulation in steps of 5%, and each stage change.
    const key = `${stage} ${stage === 'simulate' ? Math.floor((20 * done) / Math.max(1, total)) : done}`;
    if (key === last) return;
    last = key;
    scope.postMessage({ id, type: 'progress', stage, done, total });
  })
    .then((outcome) => {
      const b = outcome.bytes;
      const own = b.byteOffset === 0 && b.byteLength === b.buffer.byteLength ? b : b.slice();
      scope.postMessage({ id, type: 'done', outcome: { ...outcome, bytes: own } }, [own.buffer as ArrayBuffer]);
    })
    .catch((err: unknown) => {
      scope.postMessage({ id, type: 'error', message: err instanceof Error ? err.message : String(err) });
    });
};
