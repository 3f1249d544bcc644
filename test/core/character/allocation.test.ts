// Nothing is allocated per frame in steady state (issue 14): Character.update
// with the WASM and the JS kernels, plain reaching, an animated character
// reaching, releasing and cross-fading, and reaching with gravity, gusty wind
// and colliders; the plain and the animated WASM cases also with the core as
// an esbuild bundle, the code shape the CLI ships (bundle() below), and a
// reach on a mesh in scattered vertex order (the bench's million model's,
// small), whose full runs skin class by class (SkinningJob.mask): planted, an
// array a frame in that path reads 56.48 B a frame.
//
// Method. Each case runs in a child Node process whose young generation is
// fixed at 128 MB (--min- and --max-semi-space-size), so a window of frames
// that allocates less than that runs without a garbage collection and every
// byte allocated in it shows in heapUsed; v8.GCProfiler counts the
// collections in the window and a window with one does not count (an
// allocation large enough to cause one fails the test). After a warm-up of
// 5,000 frames for V8 to optimise the per-frame code (interpreted code boxes
// every float it computes), one full collection and 3,000 more frames, three
// consecutive windows of 500 frames are measured and the smallest growth
// counts: a late tier-up or a deoptimisation that lands in one window is a
// one-time event (seen: the JS skinning kernel deoptimised once, 5 kB a frame
// for that window; and the first window of every case reads 2-200 B a frame,
// most likely the measuring loop's own on-stack replacement, whose compiled
// code is allocated on the heap), an allocation per frame shows in all three.
// The bound, 2 B a frame averaged over a window, is under what a single
// 16-byte object per frame (a boxed float) gives: the planted-allocation case
// below shows that the method sees one (on the smaller character below: 80.9,
// 21.1, 49.1 B a frame in its three windows, the best 21.1; in a run of the
// plant alone 87.8, 16.2, 56.7). A clean window reads 0.24 B a frame (0.38 in
// the animated cases): the ~240 B the measurement itself allocates per
// window, 8x under the bound (windows of 1,000 frames). The windows were 2,000
// frames until 2026-12-18 (clean windows 0.12 B a frame, the plant 16.1-16.9):
// 1,000 kept both margins and cost 21% fewer frames (CPU of `/usr/bin/time npx
// vitest run` of this file, 2-core AMD EPYC, load 6-7: 50.5 s user with 2,000,
// 39.6 s with 1,000). Then 500 (s7-suite, 2026-12-18): a clean window reads
// 0.48 B a frame (0.58-0.67 animated), 3-4x under the bound, and a planted
// 16-byte number still reads >= 16 (the last test); 9,500 frames a child
// instead of 11,000. The tier-ups that land in the windows are one-time events
// at fixed frames (synchronous compilation, below), and a shorter window holds
// fewer of them: with 500 the second and the third window were both clean in
// every case (5000 + 3000 frames before them), with 1,000 often one only
// (e.g. plain js 4.31, 0.24, 41.02 B a frame). SETTLE stays: with 1,500 the
// animated cases had one clean window of three.
// The planted windows are measured in the plain WASM case's own child process,
// after its three windows, a branch turning the plant on and 1,000 frames more
// (one process and 5,000 frames fewer than a child of its own).
//
// The character. The plain and the animated cases run on a smaller built-in
// character than the default (SMALL: 746 vertices instead of 2,682: 8 vertices a ring instead of
// 24, 2 forearm rings instead of 20), because what allocates is code, not
// vertex count: every per-frame function runs on any number of vertices, and
// an allocation per vertex would only show more. It has the same structure
// (the first test checks it against the default character): the same deform
// path, kernels, three lattices on the same bones at the same degrees, each
// with vertices and with vertices shifted by the child offset, the same
// colliders, limbs with vertices to project, and the same influence counts
// per vertex. The gain is smaller than the vertex ratio: most of a frame is
// the CCD solve (the target is out of reach, so every frame runs all its
// iterations; a --cpu-prof of the plain case: stepJoint, boneWorld and
// projectCone ~40%), which does not depend on the vertex count. Measured
// (`/usr/bin/time npx vitest run` of this file, CPU of the run and its child
// processes, 2-core AMD EPYC): 87.0 s before (load 5-9), 65.6 s with all six
// cases on SMALL (load ~14), 78.7 s as it is now (load 9-13). The warm-up stays as it was:
// with --trace-opt, TurboFan still finishes optimising per-frame functions
// until frame ~4,300 of the plain case (the same frame on both characters:
// V8 counts calls and loop iterations, and the per-vertex loops are not the
// late ones), and the animated JS case, after the full collection at frame
// 5,000, deoptimised trackInertia at ~7,300 and optimised it again by ~7,700.
// The children compile synchronously (--no-concurrent-recompilation,
// --no-concurrent-osr): the same optimised code, but a tier-up lands at the
// same frame however loaded the machine is, not when a starved background
// compiler thread gets to it.
//
// The motion case (gravity, wind, colliders) stays on the default character.
// It allocates now and then, on both characters, with both kernels, with
// synchronous compilation (so not a late tier-up): on SMALL wasm 4.30, 0.12,
// 10.19 B a frame in its windows and js 2.15, 5608.86, 8.56 (that one
// failed), on the default character wasm 7.82, 0.12, 11.31 and js 4.14, 0.12,
// 6.64 (2026-12-18 11:40-11:45 UTC): kilobytes per window, once ~11 MB; it
// passes where one window of three is clean (the default character's runs
// did, SMALL's 2 of 4 did not). Not found yet (the collider path's occasional work, most
// likely); reported to the lead. Once fixed, the case can move to SMALL.
//
// The allocations found with this method (and V8's sampling heap profiler,
// HeapProfiler.startSampling, and --trace-turbo graphs of the per-frame
// functions) were all boxed floats and small objects in code V8 had not
// inlined: Math.hypot (never inlined: its arguments and result are boxed), float
// arguments and results of helpers past the inliner's budget (len3, twistAngle,
// vec3.distance, energy(), ...), stores into object fields V8 keeps tagged, a
// closure or a literal per call, a Float64Array per reach. Before the fixes
// this case measured ~98 kB a frame (plain reaching) and ~400 kB with colliders;
// the old heapUsed test read 220-900 B because the young generation was not
// fixed and collections ran during its window.
import { describe, expect, it } from 'vitest';
import { execFileSync } from 'node:child_process';
import { mkdirSync } from 'node:fs';
import { join } from 'node:path';
import { pathToFileURL } from 'node:url';
import { buildSync } from 'esbuild';
import { BUILTIN_RIG, createBuiltinCharacter } from '../../../src/core/builtin/index.ts';
import { Character } from '../../../src/core/character/index.ts';

const root = join(import.meta.dirname, '../../..');
const WARM = 5_000, SETTLE = 3_000, WINDOW = 500, BOUND = 2, PLANT_SETTLE = 1_000;
/** The smaller built-in character the cases run on (see above). */
const SMALL = { segments: 8, forearmRings: 2 };

type Case = 'plain' | 'animated' | 'motion' | 'scattered';

interface Windows { perFrame: number; windows: number[]; gcs: number[] }

/**
 * Runs one case in a child process. With `plant`, after its three windows the
 * same process turns the planted allocation on (a branch in the frame code
 * that was never taken before), runs PLANT_SETTLE frames for V8 to optimise
 * the frame again, and measures three more windows: `planted`.
 */
function measure(kind: Case, kernel: 'wasm' | 'js', plant = false, bundled = false): Windows & { paths: string; masked: boolean; planted: Windows | null } {
  const setup = {
    plain: `const ch = new Character(createBuiltinCharacter(${JSON.stringify(SMALL)}), BUILTIN_RIG, { kernel: '${kernel}' });`,
    // (the default character: on SMALL this case allocates now and then, see the header)
    motion: `const ch = new Character(createBuiltinCharacter(), BUILTIN_RIG, { kernel: '${kernel}', gravity: [0, -9.81, 0], wind: [3, 0, 1], windGust: 0.8, colliders: 'auto' });`,
    // the million model's vertex order at 4,500 vertices (test/helpers/scattered-model.ts): full runs skin the
    // moving bone-set classes through SkinningJob.mask (skin_f32_masked), a path the other cases never take
    scattered: `const ch = new Character(scatteredModel(500, 3000), BUILTIN_RIG, { kernel: '${kernel}' });`,
    animated: `
      const base = createBuiltinCharacter(${JSON.stringify(SMALL)});
      const model = { ...base, clips: [swingClip(base, ['upperarm.L', 'upperarm.R'], 'hips', 'a'), swingClip(base, ['forearm.L', 'forearm.R'], 'spine', 'b')] };
      const ch = new Character(model, BUILTIN_RIG, { kernel: '${kernel}' });
      ch.play('a');`,
  }[kind];
  // animated: every 2 s a release (the fade-out and spring-back run), every 5 s a cross-fade to the other clip
  const frameCode = kind === 'animated'
    ? `if (frame % 120 < 90) ch.reach(0, target); else ch.reach(0, null);
       if (frame % 300 === 0) ch.play(frame % 600 === 0 ? 'a' : 'b');`
    : 'ch.reach(0, target);';
  const script = `
    import v8 from 'node:v8';
    ${bundled
      ? `import { BUILTIN_RIG, createBuiltinCharacter, Character, swingClip, scatteredModel } from ${JSON.stringify(pathToFileURL(bundle()).href)};`
      : `import { BUILTIN_RIG, createBuiltinCharacter } from './src/core/builtin/index.ts';
    import { Character } from './src/core/character/index.ts';
    import { swingClip } from './test/helpers/swing-clip.ts';
    import { scatteredModel } from './test/helpers/scattered-model.ts';`}
    ${setup}
    const root = ch.chainRoot([0, 0, 0], 0);
    const r = ch.restReach(0) * 1.6;
    const clock = new Float64Array(1); // (a float in a closure variable would be boxed each frame)
    const target = new Float64Array(3);
    const sink = ['']; // the planted allocation: a float stored in an array of tagged elements is a 16 B number
    const planting = new Uint8Array(1);
    let frame = 0;
    const step = () => {
      frame++;
      const t = (clock[0] += 1 / 60);
      // a moving target keeps IK, stretch and springs busy every frame (it circles behind the body: with colliders the planning runs around it)
      target[0] = root[0] + r * Math.cos(t); target[1] = root[1] + 0.2 * Math.sin(3 * t); target[2] = root[2] + r * Math.sin(t);
      ${frameCode}
      ${plant ? 'if (planting[0] === 1) sink[0] = t;' : ''}
      ch.update(1 / 60);
    };
    for (let i = 0; i < ${WARM}; i++) step();
    // one full collection, then frames again: a full collection can deoptimise code (weak
    // references), and the code must be optimised again before the windows
    globalThis.gc();
    for (let i = 0; i < ${SETTLE}; i++) step();
    const measureWindows = () => {
      const windows = [], gcs = [];
      for (let w = 0; w < 3; w++) {
        const gc = new v8.GCProfiler();
        gc.start();
        const before = process.memoryUsage().heapUsed;
        for (let i = 0; i < ${WINDOW}; i++) step();
        const after = process.memoryUsage().heapUsed;
        gcs.push(gc.stop().statistics.length);
        windows.push((after - before) / ${WINDOW});
      }
      return { windows, gcs };
    };
    const { windows, gcs } = measureWindows();
    // which kernels ran: the deform step's skinning, then its lattices' FFD
    const paths = [ch.deformJob.skinningPath, ch.deformJob.ffdPath].join(',');
    const masked = ch.deformJob.job.lastMasked; // (the last frame's full run skinned by classes)
    let planted = null;
    if (${plant}) {
      planting[0] = 1;
      for (let i = 0; i < ${PLANT_SETTLE}; i++) step();
      planted = measureWindows();
    }
    console.log(JSON.stringify({ windows, gcs, paths, planted, masked }));
  `;
  const out = execFileSync(process.execPath, ['--expose-gc', '--min-semi-space-size=128', '--max-semi-space-size=128', '--no-concurrent-recompilation', '--no-concurrent-osr', ...(bundled ? [] : ['--import', 'tsx']), '--input-type=module', '-e', script], { cwd: root, encoding: 'utf8' });
  const r = JSON.parse(out.trim().split('\n').pop()!) as { windows: number[]; gcs: number[]; paths: string; masked: boolean; planted: { windows: number[]; gcs: number[] } | null };
  const best = ({ windows, gcs }: { windows: number[]; gcs: number[] }, what: string): Windows => {
    const clean = windows.filter((_, i) => gcs[i] === 0);
    console.log(`[allocation] ${kind} ${kernel}${bundled ? ' (bundled)' : ''}${what}: ${windows.map((w) => w.toFixed(2)).join(', ')} B/frame in 3 windows of ${WINDOW} frames (GCs: ${gcs.join(', ')})`);
    return { perFrame: clean.length > 0 ? Math.min(...clean) : Infinity, windows, gcs };
  };
  return { ...best(r, ''), paths: r.paths, masked: r.masked, planted: r.planted ? best(r.planted, ' (planted)') : null };
}

let bundlePath: string | null = null;
/**
 * The core as one esbuild bundle (ES2022, as the CLI's build and the app's Vite build target),
 * built once per run into test-output/. V8 inlines by the code's shape, and a bundle's shape is
 * not the sources': through tsx BoneLattice.measureTail's float result was inlined away, in the
 * bundle it was a new 16 B number per lattice per frame (48 B a frame; found by s7-suite,
 * 2026-12-18, and fixed in src/core/deformer/bone-lattice.ts).
 */
function bundle(): string {
  if (bundlePath) return bundlePath;
  const dir = join(root, 'test-output');
  mkdirSync(dir, { recursive: true });
  const out = join(dir, 'allocation-core.mjs');
  buildSync({
    stdin: {
      contents: `export { BUILTIN_RIG, createBuiltinCharacter } from './src/core/builtin/index.ts';
        export { Character } from './src/core/character/index.ts';
        export { swingClip } from './test/helpers/swing-clip.ts';
        export { scatteredModel } from './test/helpers/scattered-model.ts';`,
      resolveDir: root, sourcefile: 'allocation-entry.ts', loader: 'ts',
    },
    bundle: true, format: 'esm', platform: 'node', target: 'es2022', outfile: out, logLevel: 'warning',
  });
  return (bundlePath = out);
}

/** What decides which per-frame code runs, for a character with colliders, gravity and wind after 5 frames of reaching. */
function structure(options: Partial<typeof SMALL>, kernel: 'wasm' | 'js') {
  const ch = new Character(createBuiltinCharacter(options), BUILTIN_RIG, { kernel, gravity: [0, -9.81, 0], wind: [3, 0, 1], windGust: 0.8, colliders: 'auto' });
  const target = new Float64Array([0.5, 1.2, 0.3]);
  for (let i = 0; i < 5; i++) { ch.reach(0, target); ch.update(1 / 60); }
  const k = ch.skinWeights.length / ch.vertexCount, counts = new Set<number>();
  for (let v = 0; v < ch.vertexCount; v++) {
    let c = 0;
    for (let j = 0; j < k; j++) if (ch.skinWeights[v * k + j] > 0) c++;
    counts.add(c);
  }
  const dj = ch.deformJob;
  return {
    deform: [dj.path, dj.skinningPath, dj.ffdPath, dj.deformedLattices, dj.writtenLattices],
    lattices: ch.lattices.map((l) => ({
      bone: l.boneName, elastic: l.elastic, degree: [...l.volume.degree], extendedToTail: l.boxExtendedToTail,
      hasVertices: l.selection.indices.length > 0, hasShifted: l.shiftWeight.some((w) => w > 0),
    })),
    colliders: ch.collision?.colliders.count,
    limbsWithVertices: ch.collision?.limbs.map((lc) => (lc ? lc.vertices.length > 0 : null)),
    influencesPerVertex: [...counts].sort(),
    vertices: ch.vertexCount,
  };
}

describe('Character.update allocates nothing per frame in steady state (issue 14)', () => {
  it('the smaller character the cases run on has the default one\'s structure (lattices, kernels, paths, colliders, influences)', () => {
    for (const kernel of ['wasm', 'js'] as const) {
      const small = structure(SMALL, kernel), full = structure({}, kernel);
      expect(small.vertices).toBeLessThan(full.vertices / 3);
      expect({ ...small, vertices: 0 }).toEqual({ ...full, vertices: 0 });
    }
  });

  const cases: [Case, string][] = [
    ['plain', 'reaching'],
    ['animated', 'animated, reaching, releasing and cross-fading'],
    ['motion', 'reaching with gravity, gusty wind and colliders'],
  ];
  // The plain WASM case's child also measures the planted allocation (after its own windows), for the last test.
  let plainWasm: ReturnType<typeof measure> | null = null;
  const measurePlainWasm = () => (plainWasm ??= measure('plain', 'wasm', true));
  for (const kernel of ['wasm', 'js'] as const) {
    for (const [kind, label] of cases) {
      it(`${label}, ${kernel} kernels: < ${BOUND} B a frame (a 16 B object a frame is 16)`, () => {
        const m = kind === 'plain' && kernel === 'wasm' ? measurePlainWasm() : measure(kind, kernel);
        const [skin, ...ffd] = m.paths.split(',');
        expect(skin).toBe(kernel);
        expect(ffd).toContain(kernel === 'wasm' ? 'wasm' : 'generated');
        expect(m.perFrame, `B/frame in windows of ${WINDOW} frames: ${m.windows.join(', ')}; GCs: ${m.gcs.join(', ')}`).toBeLessThan(BOUND);
      }, 240_000); // 9,500 frames in a child process: ~3 s alone, up to a minute on a loaded 2-core machine
    }
  }

  // The same code as an esbuild bundle, the shape the CLI ships and a user's bundler makes (see bundle()).
  for (const kind of ['plain', 'animated'] as const) {
    it(`${kind === 'plain' ? 'reaching' : 'animated, reaching, releasing and cross-fading'}, wasm kernels, the core bundled by esbuild: < ${BOUND} B a frame`, () => {
      const m = measure(kind, 'wasm', false, true);
      expect(m.paths.split(',')[0]).toBe('wasm');
      expect(m.perFrame, `B/frame in windows of ${WINDOW} frames: ${m.windows.join(', ')}; GCs: ${m.gcs.join(', ')}`).toBeLessThan(BOUND);
    }, 240_000);
  }

  it(`reaching on a mesh in scattered order (full runs skinned class by class), wasm kernels, bundled: < ${BOUND} B a frame`, () => {
    const m = measure('scattered', 'wasm', false, true);
    expect(m.masked).toBe(true);
    expect(m.perFrame, `B/frame in windows of ${WINDOW} frames: ${m.windows.join(', ')}; GCs: ${m.gcs.join(', ')}`).toBeLessThan(BOUND);
  }, 240_000);

  it('the measurement sees one 16-byte number allocated per frame (planted)', () => {
    const m = measurePlainWasm().planted!;
    expect(m.perFrame).toBeGreaterThanOrEqual(16);
    expect(m.perFrame).toBeLessThan(64); // the plant, not some other allocation
  }, 240_000);
});
