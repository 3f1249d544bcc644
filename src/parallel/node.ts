/**
 * The worker pool of src/core/parallel on Node: each worker is a
 * `worker_threads` Worker running node-worker.ts, handed the shared buffers as
 * `workerData`. From the TypeScript sources (tests, bench) the worker first
 * registers tsx's loader (a devDependency); built JavaScript needs nothing.
 *
 *   const pool = await createNodeDeformPool(character, { workers: 2 });
 *   character.setOptions({ cpuDeform: false });
 *   // each frame: character.update(dt); pool.update();  -> pool.positions, pool.normals
 *   pool.close();
 */
import { createRequire } from 'node:module';
import { availableParallelism } from 'node:os';
import { fileURLToPath, pathToFileURL } from 'node:url';
import { Worker } from 'node:worker_threads';
import { DeformPool, workersFor, type DeformPoolOptions, type DeformShared } from '../core/parallel/deform-pool.ts';
import { ElasticFFDError } from '../core/errors.ts';
import type { Character } from '../core/character/index.ts';

const fromSource = import.meta.url.endsWith('.ts');
const script = new URL(fromSource ? './node-worker.ts' : './node-worker.js', import.meta.url);

function startNodeWorker(shared: DeformShared, thread: number): Worker {
  const options = { workerData: { shared, thread }, name: `elastic-ffd deform ${thread}` };
  let w: Worker;
  if (fromSource) {
    // TypeScript sources: the worker registers tsx's loader, then imports its script.
    const tsx = pathToFileURL(createRequire(import.meta.url).resolve('tsx/esm/api').replace(/\.cjs$/, '.mjs')).href;
    w = new Worker(`import(${JSON.stringify(tsx)}).then((t) => { t.register(); return import(${JSON.stringify(script.href)}); });`, { ...options, eval: true });
  } else {
    w = new Worker(script, options);
  }
  w.unref(); // a pool left open does not keep the process alive
  return w;
}

/** Worker threads besides the calling one on this machine: os.availableParallelism() - 1, at least 1, at most the pool's default (2): workersFor. */
export function defaultNodeWorkers(): number {
  return workersFor(availableParallelism());
}

/**
 * A DeformPool whose workers are worker_threads; resolves once every worker is
 * set up. `options.workers` left out: defaultNodeWorkers().
 */
export async function createNodeDeformPool(character: Character, options: DeformPoolOptions = {}): Promise<DeformPool> {
  if (options.workers === undefined) options = { ...options, workers: defaultNodeWorkers() };
  const errors: Error[] = [];
  const pool = new DeformPool(character, (shared, thread) => {
    const w = startNodeWorker(shared, thread);
    w.on('error', (e) => errors.push(e));
    return w;
  }, options);
  while (!pool.ready) {
    if (errors.length) {
      pool.close();
      // a build without the worker's script (dist/cli/node-worker.js next to the CLI's chunks): say so, not Node's text
      const code = (errors[0] as NodeJS.ErrnoException).code;
      if ((code === 'MODULE_NOT_FOUND' || code === 'ERR_MODULE_NOT_FOUND') && String(errors[0].message).includes(fileURLToPath(script))) {
        throw new ElasticFFDError('createNodeDeformPool', `a worker thread could not start: its script ${fileURLToPath(script)} is missing (an incomplete build: run 'npm run build')`);
      }
      throw errors[0];
    }
    await new Promise((r) => setImmediate(r));
  }
  return pool;
}
