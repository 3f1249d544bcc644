// A worker_threads worker of the deform pool (node.ts): runs its thread's parts until told to stop.
import { workerData } from 'node:worker_threads';
import { runDeformWorker, type DeformShared } from '../core/parallel/deform-pool.ts';

const { shared, thread } = workerData as { shared: DeformShared; thread: number };
runDeformWorker(shared, thread);
