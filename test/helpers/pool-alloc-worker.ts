// A deform-pool worker for the worker-path allocation test
// (test/parallel/worker-allocation.test.ts): the pool's own worker loop
// (runDeformWorker) with a `frame` hook that runs V8's sampling heap profiler
// on this worker's isolate (node:inspector, a session on this thread: its
// calls complete synchronously, so they work while the loop blocks the
// thread) over `windows` windows of `frames` frames from frame `warm`,
// counting objects collected by either garbage collector too, and then posts
// { part, bytes } (per window, every byte this isolate allocated over it, as
// sampled). `plant` > 0
// allocates a Float64Array of that many elements per frame (the self-test of
// the measurement).
import { Session } from 'node:inspector';
import { parentPort, workerData } from 'node:worker_threads';
import { runDeformWorker, type DeformShared } from '../../src/core/parallel/deform-pool.ts';

interface ProfileNode { selfSize: number; children: ProfileNode[] }

const { shared, part, warm, frames, windows, plant, interval } = workerData as { shared: DeformShared; part: number; warm: number; frames: number; windows: number; plant: number; interval: number };
const session = new Session();
session.connect();
const start = () => session.post('HeapProfiler.startSampling', { samplingInterval: interval, includeObjectsCollectedByMajorGC: true, includeObjectsCollectedByMinorGC: true });
let frame = 0;
let junk: Float64Array | null = null;
const bytes: number[] = [];
runDeformWorker(shared, part, {
  frame: () => {
    frame++;
    if (plant > 0) junk = new Float64Array(plant);
    if (frame < warm || (frame - warm) % frames !== 0 || bytes.length === windows) return;
    if (frame > warm) {
      session.post('HeapProfiler.stopSampling', (err, r) => {
        if (err) throw err;
        let b = 0;
        const walk = (n: ProfileNode) => { b += n.selfSize; n.children.forEach(walk); };
        walk((r as { profile: { head: ProfileNode } }).profile.head);
        bytes.push(b);
      });
      if (bytes.length === windows) { parentPort!.postMessage({ part, bytes, planted: junk?.length ?? 0 }); return; }
    }
    start();
  },
});
