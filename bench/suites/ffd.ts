/**
 * Bézier FFD throughput (src/core/bezier FFDJob), vertices per second, one
 * core: lattices of 2x2x2, 4x4x4 and 6x6x6 control points (degrees 1, 3, 5)
 * over 100k and 1M random points, 'f32' (Float32Array data, fast path) and
 * 'f64' (Float64Array data, reference path). Every point lies inside the box
 * (the worst case: outside points cost only the inside test). Control points
 * are the rest grid moved by up to 15% of the box (seeded).
 * `path`: 'wasm' (the WebAssembly SIMD kernel, FFDJob kernel 'wasm') or 'js'
 * (the JS kernels; `jsKernel` says which: 'generated' or 'generic'), for
 * f32; f64 is always JS. 'wasm-kernel': the kernel call alone,
 * without copying the vertices into and out of linear memory (their cost
 * is the difference to 'wasm').
 * Extra 4x4x4 cases: with normals, and in the deformers' configuration
 * (a third of 300k vertices by index, blend weights, bone matrices, in place,
 * normals). In place, each run first restores the selected vertices' input
 * positions and normals (as skinning rewrites them every frame); that copy
 * is timed too (about 1% of the case; not in 'wasm-kernel').
 * 5x3x3 (degree [4, 2, 2], the lattices' default since issue 11): plain,
 * normals and deformer, JS and WASM, and the kernel alone (plain; not the
 * deformer configuration: in place, a replay would deform its own output
 * again; scripts/wasm-ab.mjs times that kernel alone).
 */
import { FFDJob, createVolume, mat4 } from 'elastic-ffd/core';
import { seededRandom, type BenchCase, type BenchSuite } from '../suite.ts';

interface Prepared { job: FFDJob; reset: (() => void) | null }

type Degrees = [number, number, number];

function makeJob(points: number, degree: Degrees, precision: 'f32' | 'f64', extra: 'plain' | 'normals' | 'deformer', kernel: 'wasm' | 'js'): Prepared {
  const r = seededRandom(1000 + degree[0] + (degree[1] !== degree[0] ? 100 * degree[1] + 10 * degree[2] : 0));
  const volume = createVolume({ degree, origin: [-0.5, 0, -0.5], size: [1, 2, 1], precision });
  for (let i = 0; i < volume.controlPoints.length; i++) volume.controlPoints[i] += (r() - 0.5) * 0.3;
  const total = extra === 'deformer' ? points * 3 : points;
  const Arr = precision === 'f32' ? Float32Array : Float64Array;
  const pos = new Arr(total * 3);
  for (let q = 0; q < total; q++) {
    pos[q * 3] = -0.5 + r(); pos[q * 3 + 1] = 2 * r(); pos[q * 3 + 2] = -0.5 + r();
  }
  const job = new FFDJob({ precision, kernel });
  job.volume = volume;
  job.count = total;
  if (extra === 'deformer') {
    // bone at (0.3, 1, -0.2), rotated 30 degrees about z: world points are the box points moved by it
    const bone = mat4.fromRotationTranslationScale(mat4.create(), [0, 0, Math.sin(Math.PI / 12), Math.cos(Math.PI / 12)], [0.3, 1, -0.2], [1, 1, 1]) as Float64Array;
    const tmp = new Float64Array(3);
    for (let q = 0; q < total; q++) {
      tmp[0] = pos[q * 3]; tmp[1] = pos[q * 3 + 1]; tmp[2] = pos[q * 3 + 2];
      mat4.transformPoint(tmp, bone, tmp);
      pos[q * 3] = tmp[0]; pos[q * 3 + 1] = tmp[1]; pos[q * 3 + 2] = tmp[2];
    }
    job.toVolume = mat4.invert(mat4.create(), bone) as Float64Array;
    job.fromVolume = bone;
    const idx = new Uint32Array(points);
    for (let q = 0; q < points; q++) idx[q] = q * 3 + Math.floor(r() * 3);
    job.indices = idx;
    job.blend = new Float32Array(points).map(() => 0.5 + 0.5 * r());
  }
  job.positionsIn = pos;
  job.positionsOut = extra === 'deformer' ? pos : new Arr(total * 3);
  if (extra !== 'plain') {
    const n = new Arr(total * 3);
    for (let q = 0; q < total; q++) n[q * 3 + 1] = 1;
    job.normalsIn = n;
    job.normalsOut = extra === 'deformer' ? n : new Arr(total * 3);
  }
  job.validate();
  if (extra !== 'deformer') return { job, reset: null };
  const idx = job.indices!, n = job.normalsIn!;
  const p0 = pos.slice(), n0 = n.slice();
  return {
    job,
    reset() {
      for (let q = 0; q < idx.length; q++) {
        const o = idx[q] * 3;
        pos[o] = p0[o]; pos[o + 1] = p0[o + 1]; pos[o + 2] = p0[o + 2];
        n[o] = n0[o]; n[o + 1] = n0[o + 1]; n[o + 2] = n0[o + 2];
      }
    },
  };
}

function ffdCase(points: number, deg: number | Degrees, precision: 'f32' | 'f64', extra: 'plain' | 'normals' | 'deformer' = 'plain', kernel: 'wasm' | 'js' | 'wasm-kernel' = 'js'): BenchCase {
  let job: FFDJob | null = null;
  let reset: (() => void) | null = null;
  const degree: Degrees = typeof deg === 'number' ? [deg, deg, deg] : deg;
  const c: BenchCase = {
    name: 'ffd',
    params: { lattice: degree.map((x) => x + 1).join('x'), precision, vertices: points, ...(extra !== 'plain' ? { config: extra } : {}), path: kernel },
    unit: 'verts/s',
    work: points,
    setup() {
      ({ job, reset } = makeJob(points, degree, precision, extra, kernel === 'js' ? 'js' : 'wasm'));
      job.run();
      if (kernel === 'wasm-kernel') {
        if (job.lastPath !== 'wasm') throw new Error('wasm-kernel case: WebAssembly SIMD unavailable');
        // one chunk holding every vertex: the replayed kernel call is the whole run's work
        const w = (job as unknown as { wasm: { chunk: number } }).wasm;
        w.chunk = points;
        job.run();
        c.params.path = 'wasm-kernel';
        return;
      }
      if (job.lastPath === 'wasm') c.params.path = 'wasm';
      else { c.params.path = 'js'; c.params.jsKernel = job.lastPath!; }
    },
    run() {
      if (kernel === 'wasm-kernel') { (job as unknown as { wasm: { replayKernel(): number } }).wasm.replayKernel(); return; }
      if (reset !== null) reset();
      job!.run();
    },
    teardown() { job = null; reset = null; },
  };
  return c;
}

export const suite: BenchSuite = {
  name: 'ffd',
  description: 'Bézier FFD (FFDJob), vertices per second, one core',
  cases(ctx) {
    const cases: BenchCase[] = [];
    for (const degree of [1, 3, 5]) {
      for (const points of ctx.quick ? [100_000] : [100_000, 1_000_000]) {
        cases.push(ffdCase(points, degree, 'f32', 'plain', 'js'));
        cases.push(ffdCase(points, degree, 'f32', 'plain', 'wasm'));
        cases.push(ffdCase(points, degree, 'f64'));
      }
    }
    cases.push(ffdCase(ctx.quick ? 100_000 : 1_000_000, 3, 'f32', 'plain', 'wasm-kernel'));
    for (const kernel of ['js', 'wasm'] as const) {
      cases.push(ffdCase(100_000, 3, 'f32', 'normals', kernel));
      cases.push(ffdCase(100_000, 3, 'f32', 'deformer', kernel));
    }
    cases.push(ffdCase(100_000, 3, 'f32', 'normals', 'wasm-kernel'));
    // the default lattice degree [4, 2, 2] (5x3x3 control points): the Character's configuration is 'deformer'
    for (const kernel of ['js', 'wasm'] as const) {
      for (const extra of ['plain', 'normals', 'deformer'] as const) cases.push(ffdCase(100_000, [4, 2, 2], 'f32', extra, kernel));
    }
    cases.push(ffdCase(100_000, [4, 2, 2], 'f32', 'plain', 'wasm-kernel'));
    return cases;
  },
};
