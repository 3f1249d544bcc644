// A deform-pool worker whose `ready` hook takes 200 ms (test/parallel/spin-wait.test.ts):
// the calling thread starts the first frame meanwhile, which the worker loop must not miss.
import { workerData } from 'node:worker_threads';
import { runDeformWorker, type DeformShared } from '../../src/core/parallel/deform-pool.ts';

const { shared, part } = workerData as { shared: DeformShared; part: number };
const nap = new Int32Array(new SharedArrayBuffer(4));
runDeformWorker(shared, part, { ready: () => { Atomics.wait(nap, 0, 0, 200); } });
