/**
 * A module worker of the deform pool (deform-pool.ts): receives the pool's
 * shared buffers and its part, compiles the WebAssembly kernels (asynchronous,
 * the portable way; a worker may also compile synchronously, the page's main
 * thread may not), then runs the pool's own worker loop (`runDeformWorker`,
 * elastic-ffd/core), which blocks this thread in `Atomics.wait` between
 * frames (allowed in a worker) until the pool is closed.
 *
 * Messages in: `{ shared, part }` (once). Out: `{ type: 'ready', part, kernels }`
 * once the part is set up (the page cannot block on the pool's READY
 * counter, so it waits for this message), or `{ type: 'error', part, message }`.
 */
import { initWasmKernels, runDeformWorker, wasmKernels, type DeformShared } from 'elastic-ffd/core';

export type DeformWorkerMessage = { type: 'ready'; part: number; kernels: 'wasm' | 'js' } | { type: 'error'; part: number; message: string };

interface WorkerScope {
  onmessage: ((e: MessageEvent<{ shared: DeformShared; part: number }>) => void) | null;
  postMessage(message: DeformWorkerMessage): void;
}
const scope = self as unknown as WorkerScope;

scope.onmessage = (e) => {
  scope.onmessage = null;
  const { shared, part } = e.data;
  initWasmKernels()
    .catch(() => null) // no WebAssembly SIMD: the jobs run the JS kernels
    .then(() => {
      runDeformWorker(shared, part, { ready: () => scope.postMessage({ type: 'ready', part, kernels: wasmKernels() ? 'wasm' : 'js' }) });
    })
    .catch((err: unknown) => scope.postMessage({ type: 'error', part, message: err instanceof Error ? err.message : String(err) }));
};
