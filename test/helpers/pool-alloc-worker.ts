// A deform-pool worker for the worker-path allocation test
// (test/parallel/worker-allocation.test.ts): the pool's own worker loop
// (runDeformWorker) with a `frame` hook that runs V8's sampling heap profiler
// on this worker's isolate (node:inspector, a session on this thread: its
// calls complete synchronously, so they work while the loop blocks the
// thread) over `windows` windows of `frames` frames from frame `warm`,
// counting objects collected by either garbage collector too, and then posts
// { part, bytes } (per window, every byte this isolate allocated over it, as
// sampled). `plant` > 0: after those windows, the worker allocates a
// Float64Array of that many elements per frame (the self-test of the
// measurement), lets `plantSettle` frames pass (V8 optimises the frame hook
// again with the new branch) and samples `windows` more windows of `frames`
// frames, posted as `planted` (bytes per window, as `bytes`).
import { Session } from 'node:inspector';
import { parentPort, workerData } from 'node:worker_threads';
import { runDeformWorker, type DeformShared } from '../../src/core/parallel/deform-pool.ts';

interface ProfileNode { selfSize: number; children: ProfileNode[] }

const { shared, part, warm, frames, windows, plant, plantSettle, interval } = workerData as { shared: DeformShared; part: number; warm: number; frames: number; windows: number; plant: number; plantSettle: number; interval: number };
const session = new Session();
session.connect();
const start = () => session.post('HeapProfiler.startSampling', { samplingInterval: interval, includeObjectsCollectedByMajorGC: true, includeObjectsCollectedByMinorGC: true });
const stop = (into: number[]) => session.post('HeapProfiler.stopSampling', (err, r) => {
  if (err) throw err;
  let b = 0;
  const walk = (n: ProfileNode) => { b += n.selfSize; n.children.forEach(walk); };
  walk((r as { profile: { head: ProfileNode } }).profile.head);
  into.push(b);
});
let frame = 0;
let junk: Float64Array | null = null;
const bytes: number[] = [], planted: number[] = [];
// frame numbers where sampling windows start: `windows` from `warm`, then (with a plant) `windows` more from `plantFrom`
const plantFrom = warm + windows * frames + plantSettle;
const plantOn = new Uint8Array(1);
const post = () => parentPort!.postMessage({ part, bytes, planted, plantedElements: junk?.length ?? 0 });
runDeformWorker(shared, part, {
  frame: () => {
    frame++;
    if (plantOn[0] === 1) junk = new Float64Array(plant);
    if (frame < warm) return;
    const k = frame - warm;
    if (k <= windows * frames) {
      if (k % frames !== 0) return;
      if (k > 0) stop(bytes);
      if (k < windows * frames) start();
      else if (plant > 0) plantOn[0] = 1;
      else post();
      return;
    }
    if (plant === 0 || frame < plantFrom) return;
    const j = frame - plantFrom;
    if (j % frames !== 0 || j > windows * frames) return;
    if (j > 0) stop(planted);
    if (j < windows * frames) start();
    else post();
  },
});
