// A worker_threads worker of the deform pool (node.ts): runs its part until told to stop.
import { workerData } from 'node:worker_threads';
import { runDeformWorker, type DeformShared } from '../core/parallel/deform-pool.ts';

const { shared, part } = workerData as { shared: DeformShared; part: number };
runDeformWorker(shared, part);
