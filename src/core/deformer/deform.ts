/**
 * The CPU deform step as a job: linear blend skinning, then each bone lattice
 * on its selected vertices (in its bone's space), into one world-space
 * output. The Character runs it each frame; the three.js CPU view
 * (src/three/character-mesh.ts) uploads its output, and the bake
 * (src/bake/bake.ts) reads both its output and `skinnedPositions`/
 * `skinnedNormals` (plain skinning of the lattice vertices) instead of
 * skinning a second time.
 *
 * Inputs: `skinning` (a validated SkinningJob whose outputs are `positions`/
 * `normals`: skin matrices, bind-space positions/normals, joints, weights),
 * `skeleton` (whose skinMatrices the skinning reads: its local pose gives the
 * lattices' relative matrices), `lattices` (their control points, childOffset
 * and their bones' world matrices, as of this frame). Outputs: `positions`,
 * `normals` (world space, 3 per vertex), and with `keepSkinned` the
 * plain-skinning values of the vertices some lattice deforms
 * (`latticeVertices`) in `skinnedPositions`/`skinnedNormals`; every other
 * vertex's plain skinning is its output itself.
 *
 * Design note: work only where something moved (issue 14).
 * - The output is a pure function of this frame's inputs, computed so that a
 *   part whose inputs are the same numbers as last frame's needs no work:
 *   keeping last frame's value *is* recomputing it, bit for bit (`reuse:
 *   false` recomputes everything each run; the tests compare the two every
 *   frame, exactly).
 * - A vertex no lattice deforms is plain skinning of its bones' skin
 *   matrices: it is skinned again only when one of them changed.
 *   SkinDirtyTracker (bone -> vertices, made once in validate()) lists them:
 *   O(bones) to compare the matrices, O(influences of the moved bones) to
 *   list; no scan of the mesh (SkinningJob subset mode; a list longer than
 *   FULL_FRACTION of the mesh is skinned as the whole mesh instead, the same
 *   numbers, cheaper than the subset's copies).
 * - A lattice's vertices are skinned in the lattice bone's space with the
 *   relative matrices R_b = W_l^-1 W_b IBM_b, computed from the local pose of
 *   the bones on the tree path between the lattice's bone and b only
 *   (lattice-space.ts): a lean of the spine, a moveBy or a teleport of the
 *   whole character leave them the same numbers (a teleport still moves the
 *   control points). The lattice's result in
 *   bone space (skinning, the hierarchy-offset shift, the FFD with normals)
 *   is kept per lattice and recomputed only when its control points, its
 *   childOffset or a path bone's local pose (translation, offset, rotation,
 *   scale) changed; the output is W_l times the kept result (one matrix per
 *   vertex: the position, and the normal through cof(W_l)), written when
 *   W_l or the result changed. A lattice exactly at rest is the identity: its
 *   vertices are plain skinning (its palette block holds the skin matrices),
 *   re-skinned when one of their bones moves (a second tracker over the
 *   lattice vertices), exactly what the GPU path and the bake assume.
 * - One SkinningJob skins both kinds in one run: its palette holds
 *   the skin matrices (block 0) and each lattice's relative matrices (block
 *   l + 1); the joints of a lattice's vertices point into their block.
 * - A full run on 'wasm' leaves out the vertices of the lattices kept this
 *   frame (SkinningJob.skip, their runs of consecutive vertices): their
 *   bone-space skinning would be thrown away, since a full run writes every
 *   lattice not at rest from its kept result over whatever is there. The
 *   full-or-list choice weighs the list against the rest of the mesh. On the
 *   paper workload (a spine lean: a full run every frame) 2,760 vertices a
 *   frame are skinned instead of 5,802; measured new/old 0.90 and 0.90
 *   (`A=<old>/src/core/index.ts B=src/core/index.ts npx tsx
 *   scripts/world-ab.ts paper`, both orders, block medians, 0 output floats
 *   differing; AMD EPYC, 2 cores, 14:33 UTC, session 5). The million case:
 *   no change measured (its neck re-deforms most frames).
 * - Session 7: the full run's skip list comes from the mesh's segments
 *   (`meshSegments`, made in validate(): runs of consecutive vertices of one
 *   owner and one set of bones; 50 on the paper-workload mesh) and leaves out
 *   two more kinds of vertex whose skinning would give the same numbers
 *   (`segmentSkips`): a segment of no lattice (or of a lattice at rest) whose
 *   bones' skin matrices did not change (the paper reach's legs and hips:
 *   529 vertices), and a segment of a resident lattice re-deformed this frame
 *   whose inputs are already in its input block: the block was last written
 *   by a full 'wasm' run (`inValid`), the segment is not shifted (shift_out
 *   rewrites those inputs) and none of its bones' relative matrices changed
 *   since (`inSnap`: compared per bone, 16 numbers; the reaching forearm's
 *   1,008 vertices on the forearm bone alone, whose R_b = IBM_b never
 *   changes). The full-or-list choice weighs what that run skins. Paper
 *   reach: 1,196 vertices skinned a frame instead of 2,761, in 7 skip ranges;
 *   0 output floats differing from the tree before over 2,000 frames
 *   (world-ab DIFF=all); the deform test's bit-for-bit comparison with the
 *   full recompute fails when the relative-matrix test or the skin-matrix
 *   test is dropped (planted once each). The million model's vertex order
 *   (random copies) makes more segments than n/16: there the segments are
 *   the owners' runs (4), the run as before. Measured together with session
 *   7's other JS changes (OffsetBound.fitted, the bone lattice's stretch
 *   targets): the paper reach 0.88-0.92x of the tree before, 0 output floats
 *   differing (`scripts/world-ab.ts paper`, both orders; docs/design.md,
 *   "The paper reach's cost by area (session 7)").
 * - Scattered static vertices (session 7, later). Where the segments are
 *   the owners' runs (the million model: 27 bone sets among its 700k
 *   vertices of no lattice, in random order), those vertices are classed by
 *   their set of bones (`meshSegments`' classes, made in validate()), and a
 *   full 'wasm' run leaves their
 *   ranges out of the run over all vertices and skins them class by class
 *   (SkinningJob.mask, kernels.c skin_f32_masked): a vertex of a class none of
 *   whose bones' skin matrices changed (`tr` marks, or `all`) keeps its
 *   output, last frame's, as the subset mode does. Per chunk of 8,192
 *   vertices the outputs are copied into the chunk scratch, skin_f32_masked
 *   lists the class's vertices itself (branch-free, 256 at a time: the same
 *   arithmetic per vertex as a full run, so the same bits) and skins them
 *   there, and the chunk is copied back. Tried first and measured worse: a
 *   kept block of the outputs in linear memory (no copy in, but a copy out
 *   of 16.8 MB a frame from outside the cache: 1.24 and 1.28x the update,
 *   world-ab as below, one order each), lists sorted by class within each
 *   chunk with that block (each class's pass over the chunk misses the
 *   cache: 14-32 ms a frame for the region, wall clock, not interleaved),
 *   the list made in JS (a standalone loop over 700k: 1.7 ms branch-free,
 *   4.3 with a branch, against ~3 ms of skinning saved). Million steady reach: 595k vertices
 *   skinned a frame instead of 893k (14 of its 27 classes); measured
 *   new/old 0.974 and 0.967 (`WARM=130
 *   A=<main>/src/core/index.ts B=src/core/index.ts npx tsx
 *   scripts/world-ab.ts million`, both orders, block medians 0.975 / 0.967,
 *   0 output floats differing; AMD EPYC, 2 shared cores, load ~10, CPU time;
 *   again against main eb80547: block medians 0.962 and 0.979):
 *   the skinning saved (~2 ms) less the copy of the chunks in (the outputs
 *   read once more, ~0.5 ms) and the listing. The paper mesh's segments are
 *   not affected (no classes). test/core/deformer/scattered.test.ts: a small
 *   model made as the million is, bit for bit the full recompute every frame;
 *   fails when one bone's moves are hidden from the class test (planted).
 * - Two lattices that share a vertex would chain (the second deforms the
 *   first's output): then validate() picks `path = 'world'`, the earlier
 *   design (everything skinned and every lattice not at rest deformed in
 *   world space whenever a skin matrix or control point changed).
 * - Arithmetic. Against the world-space path (skin in world space, FFD
 *   through W_l^-1 and W_l) the result differs by float32 rounding only
 *   (the bone-space skinning is exact algebra: W_l R_b = W_b IBM_b): the
 *   test bounds positions by 16 float32 ulps of the larger of the vertex's
 *   distance from the origin and the lattice's size (worst measured: 0.55 of
 *   that), normals by 64 ulps times the larger of 1 and that distance over
 *   the lattice's size (the world path rounds the bone-space point at world
 *   magnitude: it is the less exact one far from the origin)
 *   (test/core/deformer/deform.test.ts).
 * - What it cost: per lattice vertex one matrix (position) and one cofactor
 *   (normal) a frame while its bone moves (`toWorld`, JS, ~20 ns a vertex on
 *   the loaded machine, about a third of a WASM FFD of the same vertex; run
 *   by run of consecutive vertices since, `toWorldRange`: the same bits, no
 *   index loads, measured 0.97-0.98x the paper-workload reach update with the
 *   indexed loop, interleaved in one process on the loaded machine), the
 *   kept results (24 bytes a mesh vertex: full-size arrays), a palette of (lattices + 1) x bones
 *   matrices, and a second packed copy of the joints and weights in
 *   WebAssembly memory (the palette's joints).
 * - Kept results in WebAssembly memory (session 5). On the 'wasm' kernel a
 *   lattice whose selection is runs of consecutive vertices (the toWorldRange
 *   case) keeps its result in a block of linear memory owned by the job
 *   (vertex v of the selection's range [first, last] at 12 (v - first) bytes,
 *   positions and normals, bone space; 24 bytes a vertex of the range, made in
 *   validate()): the FFD writes it there (FFDJob.wasmOutput: no copy out of
 *   the FFD, no copy of the old output in), the hierarchy-offset shift back
 *   runs on it (kernels.c shift_back since session 6; a view of it before),
 *   and kernels.c world_f32 (src/core/wasm/world.ts)
 *   writes W_l times it to P, N: in the JS's order (float64 in session 5,
 *   float32 since session 6: docs/wasm.md), the same bits as
 *   toWorldRange (test/core/wasm/world.test.ts). Only pointers are kept; the
 *   views are re-made when the memory grew. The JS arrays (boneP, boneN) and
 *   loops stay for the 'js' kernel, scattered selections, engines without
 *   WebAssembly SIMD and `residentResults = false`; a change of where the
 *   results live recomputes everything once. Measured (AMD EPYC, 2 shared
 *   cores, load 9-11, CPU time, interleaved frame by frame in one process
 *   against main dbe9c7d: `npx tsx scripts/world-ab.ts paper,million`, two
 *   runs in each import order): paper-workload reach 0.90-0.94 of the old
 *   update, million 0.90-0.94; the write alone 4.7-5.5 against 10 ns a
 *   vertex (rotation W; `npx tsx scripts/world-bench.ts`).
 * - FFD inputs in WebAssembly memory too (session 6). A resident lattice also
 *   has an input block (the same layout: FFDJob.wasmInput; 24 bytes a vertex
 *   of the range, and 32 a shifted vertex for its index, weight and kept
 *   values, 4 a sensitive one for the margin's list), where a full
 *   skinning run on 'wasm' skins its vertices directly when its FFD runs this
 *   frame (SkinningJob.skipTo: they no longer go to P and are copied back;
 *   a list run or the JS fallback skins them into P, copied in once), the
 *   hierarchy-offset shift and the OffsetBound's face margin run there
 *   (kernels.c shift_out, face_margin; the kept values for shift_back in the
 *   same block), and the FFD reads them there (no copy in). The same bits as
 *   the JS loops (test/core/wasm/shift.test.ts; the pool's parts likewise).
 *   Why: the million reach's onset (its first ~100 frames, three lattices
 *   re-deformed a frame: their springs really move, 2-1600 eps a frame, so
 *   no tolerance keeps them) spent 3.5 ms a frame in the JS shiftOut,
 *   faceMargin and shiftBack over 107k shifted vertices (12, 12, 9 ns a
 *   vertex) and ~1.5 ms copying the lattices' 300k skinned vertices out to P
 *   and back (docs/wasm.md "The million onset, session 6": the whole
 *   breakdown and the A/B).
 * - Measured (AMD EPYC, 2 shared cores, load 10-13, CPU time; the lead
 *   re-measures on a quiet machine), after main's WASM work (4,2,2 FFD
 *   kernel, block subset skinning) was merged. A/B in one process,
 *   interleaved frame by frame (`npx tsx scripts/deform-ab.ts paper|million`):
 *   paper-workload reach, 5,802 vertices, 0.74 ms per update on this path
 *   against 0.80 ms on the world path (0.93x; 0.87x before that merge; 2.09
 *   lattice FFDs a frame instead of 3: the other forearm and the neck are
 *   rigid with the lean but their springs are woken by the inertial shift in
 *   about half the frames); million reach 48.6 vs 54.9 ms (0.89x: there every
 *   lattice moves every frame and the whole mesh is skinned).
 *   `npm run -s bench -- --json --cpu --filter workload` (same session):
 *   paper-workload reach-update wasm 0.88 ms, skinning all 5,802 vertices
 *   0.098 ms (9x); js 1.40 / 0.24 ms; million reach-update wasm 43.9 ms,
 *   js 108 ms (before the merge, a quieter minute: 0.73 / 0.090 / 47.9 ms).
 *   With `inertia: 0` (the other lattices stay at rest) the paper reach took
 *   0.43 ms against 0.64: the woken springs and their FFDs are most of the rest.
 * - Deform tolerance (`tolerance`, world units; the Character's
 *   `deformTolerance` option times its rest height). Measured on the
 *   paper-workload reach: the other forearm's and the neck's springs are
 *   woken by the inertial shift of the lean and move their control points by
 *   micrometres (forearm.R median 1.1e-6 m a frame, max 1.2e-5, on a 1.6 m
 *   character), and each such frame cost a full FFD with normals of ~1,500
 *   vertices. With a tolerance eps > 0 the job keeps, per lattice, its
 *   control points as of its last FFD (`cpSnap`) and skips the FFD (and so
 *   the re-skinning of its vertices: they are listed only for a lattice
 *   recomputed) while |A (cp_i - snap_i)| <= eps for every control point i
 *   (A: the 3x3 block of this frame's W_l, so eps is a world distance
 *   whatever W_l's scale; `withinTolerance`, lattice-space.ts) and nothing
 *   else of the lattice changed (but a translation of its relative matrices,
 *   below): its path (LatticeSpace), childOffset,
 *   coming to rest or waking, `force`, `reuse: false` recompute as before.
 *   Tolerance 0 is the exact test above, bit for bit (the snapshot follows
 *   every change), and what every bit-identity test runs with.
 *   Why it is bounded: the volume's map is q + w (sum_i B_i(u) P_i - q) with
 *   Bernstein bases B_i >= 0 summing to 1 and w in [0, 1] (a point outside
 *   the box is left as it is), so the kept result differs from this frame's
 *   by w sum_i B_i (snap_i - cp_i): a convex combination, at most eps in world
 *   space after A. Positions: within eps of the exact deform (plus float32
 *   rounding). Normals: each column a of the map's Jacobian is a convex
 *   combination of n_a (P_i+1 - P_i) / size_a along axis a (n_a the degree),
 *   which moves by at most 2 n_a eps_b / size_a (eps_b = eps / sigma_min(A),
 *   bone space), so |dJ|_F <= d = 2 eps_b sqrt(sum_a (n_a / size_a)^2); with
 *   e = |J - I|_F (< 1) the unit normal normalize(cof(J) n) moves by at most
 *   2 (2 sqrt(3) (1 + e) d + d^2) / (1 - e)^2, times 1 through a similarity
 *   W_l (2 kappa(W_l) otherwise). For the built-in forearm (degree 4,2,2,
 *   0.30 x 0.13 x 0.13 m) and eps = 16 um, d = 8.1e-4 and the bound 5.6e-3
 *   near rest; measured at most 1e-4 (test/core/deformer/tolerance.test.ts checks both
 *   bounds every frame of a reach, clip, walk and release against an exact
 *   twin, on the built-in character and CesiumMan; a snapshot refreshed every
 *   frame, planted, breaks the position bound).
 *   The default, 1e-5 of the height: 16 um on the 1.6 m built-in, 18 um on a
 *   1.8 m human, 0.01 pixel when the whole character fills a 1080-pixel-high
 *   view (it takes a close-up 100x that to show one pixel), and a normal
 *   turned by < 1e-4 rad measured (a Lambert shade change < 1e-4, far below
 *   one 8-bit level). The GPU path (its shader reads the control points) and
 *   the 'world' path are exact; the bake and the CLI run the Character, so
 *   they get the default.
 *   A translation of the relative matrices (offset-bound.ts has the
 *   maths). A lattice whose own control points move the hierarchy offsets of
 *   the bones below it (HierarchyOffsetsJob measures them from those control
 *   points) has a path change in the same frames: the paper-workload neck
 *   (the head's offset, < 2e-7 m a frame, in 45% of the frames) and
 *   CesiumMan's arm lattices were recomputed for it. Such a change moves the
 *   relative matrices by a translation only (checked: the 3x3 blocks are the
 *   same numbers); OffsetBound bounds what it moves the kept outputs by (the
 *   skinning's translation; the FFD's input, which the hierarchy-offset
 *   shift takes it out of, through the displacement's Lipschitz constant; an
 *   input's margin to the box faces, so that none crosses one; the
 *   Jacobian's change for the normals) and charges that share against eps,
 *   the control points getting what is left: the same position and normal
 *   bounds as above. The snapshot is then the control points, childOffset
 *   and relative matrices of the last FFD; `fresh` holds this frame's
 *   relative matrices once the path changed (computed once a change,
 *   copied into the palette when the lattice is recomputed). Any other path
 *   change (a rotation, a scale, a translation of a bone that carries no
 *   hierarchy offset) recomputes, and so does a new tolerance
 *   (`lastTolerance`: a kept result is only within the old one).
 *   Measured (AMD EPYC, 2 shared cores, load ~10, CPU time, interleaved
 *   frame by frame in one process, both orders: `npx tsx
 *   scripts/deform-ab.ts paper --tolerance 0,1e-5` and `1e-5,0`): 0.327 /
 *   0.312 ms per update against 0.425 / 0.405 with tolerance 0 (0.77x both
 *   orders); 1.02 lattice FFDs a frame instead of 2.08 (the neck in 0% of
 *   the frames instead of 45%, forearm.R 2%). Against the tree before it
 *   (dbe9c7d), one process, rounds interleaved, both import orders
 *   (`A=<old>/src/core/index.ts B=src/core/index.ts ROUNDS=15
 *   CASES=reach-paper,reach-million npx tsx scripts/skin-job-ab.ts`):
 *   paper reach 0.658 / 0.647x, million 1.007 / 1.029x; after merging main
 *   (8fd9b6d: s5-world, s5-ik), against it: paper 0.748 / 0.758x, million
 *   1.026 / 1.036x (no gain there: in the first 90 frames the script
 *   measures its neck still moves beyond eps, and the margin scans, ~93k
 *   vertices a frame at ~7 ns, cost ~2%; `scripts/workload-probe.ts million`, frames
 *   30-130: 1.93 FFDs a frame instead of 2.38).
 *   Before the offset bound:
 *   Measured (AMD EPYC, 2 shared cores, load ~11, CPU time, interleaved
 *   frame by frame in one process: `npx tsx scripts/deform-ab.ts paper
 *   --tolerance 0,1e-5`, two runs): 0.674 / 0.553 ms per update against
 *   0.748 / 0.621 with tolerance 0 (0.90x, 0.89x); 1.49 lattice FFDs a frame
 *   instead of 2.09 (forearm.R in 3% of the frames instead of 62%; the neck
 *   still 46%); after main's IK work (s4-ccd) was merged: 0.588 / 0.747
 *   against 0.674 / 0.857 ms (0.87x); after s4-wat's FFD sums too: 0.746 /
 *   0.757 against 0.838 / 0.856 (0.89x, 0.88x). Million: no change (every lattice
 *   moves each frame).
 * Allocates nothing in run().
 */
import { ElasticFFDError } from '../errors.ts';
import { FFDJob } from '../bezier/index.ts';
import type { Skeleton } from '../skeleton/index.ts';
import { SkinDirtyTracker, SkinningJob } from '../skinning/index.ts';
import type { WasmOutput } from '../wasm/ffd.ts';
import { wasmKernels, type KernelChoice, type WasmKernels } from '../wasm/runtime.ts';
import { WasmWorldRunner } from '../wasm/world.ts';
import type { BoneLattice } from './bone-lattice.ts';
import { LatticeSpace, selectionRuns, shiftBack, shiftOut, toWorld, toWorldRangeParams, WORLD_PARAMS, withinTolerance, worldParams } from './lattice-space.ts';
import { OffsetBound, faceMargin, offsetBones } from './offset-bound.ts';

/**
 * Per kernel: a list longer than this fraction of the mesh is skinned as the
 * whole mesh. Measured (every 4th vertex of the 5,802-vertex paper-workload
 * mesh listed, so every 256-vertex block of the WASM subset copy touched;
 * the loaded 2-core machine; /tmp probe, not kept): the WASM kernel's listed
 * vertex costs 1.37x one of a whole-mesh run (3.0x before its block copies),
 * break-even at 0.73 of the mesh, less scattered lists cost less; the JS
 * kernel's 0.94-1.0x (so: never, but for `force`). In the paper-workload
 * reach 1/3 and 2/3 measured the same.
 */
export const FULL_FRACTION: Readonly<Record<KernelChoice, number>> = Object.freeze({ wasm: 2 / 3, js: 1 });

/** More segments than this fraction of the mesh (and than 64): segments of one owner only (meshSegments). */
const SEGMENT_FRACTION = 1 / 16;

/**
 * The mesh cut into segments for a full run's skip list (DeformJob.segmentSkips): maximal runs of
 * consecutive vertices with one owner (`owner[v]`: a lattice, or -1) and one set of influencing bones
 * (weight > 0), so that every vertex of a segment needs skinning again exactly when one does; where that
 * makes more than max(64, n SEGMENT_FRACTION) segments (a mesh whose vertex order follows no part), runs of
 * one owner with the union of their vertices' bones (a segment is then skinned when any of them moved).
 * Per segment: its start (start[s], and start[count] = n), owner, bones (CSR: bones[boneStart[s] ..
 * boneStart[s + 1]), ascending) and whether some vertex of it has a weight on a descendant of its lattice's
 * bone (`shifted`: the hierarchy-offset shift rewrites its FFD inputs).
 */
function meshSegments(n: number, owner: Int32Array, joints: Uint16Array, weights: Float32Array, latticeBones: readonly number[], subtreeEnd: Int32Array): {
  start: Uint32Array; owner: Int32Array; shifted: Uint8Array; boneStart: Int32Array; bones: Int32Array; classes: VertexClasses | null;
} {
  // vertex v's distinct bones (weight > 0), ascending, into cur[0..return)
  const cur = new Int32Array(8), prev = new Int32Array(8);
  const bonesOf = (v: number): number => {
    let k = 0;
    for (let s = 0; s < 8; s++) {
      if (!(weights[8 * v + s] > 0)) continue;
      const j = joints[8 * v + s];
      let q = 0;
      while (q < k && cur[q] < j) q++;
      if (q < k && cur[q] === j) continue;
      for (let r = k; r > q; r--) cur[r] = cur[r - 1];
      cur[q] = j; k++;
    }
    return k;
  };
  // the segments' starts: where the owner changes, or (byBones) the bone set
  const starts = (byBones: boolean): number[] => {
    const out: number[] = [];
    let pk = -1;
    for (let v = 0; v < n; v++) {
      const k = byBones ? bonesOf(v) : 0;
      let same = v > 0 && owner[v] === owner[v - 1] && (!byBones || k === pk);
      for (let q = 0; same && q < k; q++) if (cur[q] !== prev[q]) same = false;
      if (!same) out.push(v);
      if (byBones) { prev.set(cur); pk = k; }
    }
    return out;
  };
  let st = starts(true), classes: VertexClasses | null = null;
  if (st.length > Math.max(64, n * SEGMENT_FRACTION)) {
    st = starts(false);
    // the vertices of no lattice, classed by their set of bones (SkinningJob.mask: skinned where a bone of their class moved)
    const cls = new Uint16Array(n), byHash = new Map<number, number[]>(), cb: number[] = [], cStart: number[] = [0], cCount: number[] = [], mask: number[] = [];
    let ok = true;
    for (let v = 0; v < n && ok; v++) {
      if (owner[v] >= 0) continue;
      if (v === 0 || owner[v - 1] >= 0) mask.push(v, v + 1); else mask[mask.length - 1] = v + 1;
      const k = bonesOf(v);
      let h = k;
      for (let q = 0; q < k; q++) h = (Math.imul(h, 0x9e3779b1) + cur[q]) | 0;
      const list = byHash.get(h) ?? [];
      let c = -1;
      for (const x of list) {
        if (cStart[x + 1] - cStart[x] !== k) continue;
        let same = true;
        for (let q = 0; q < k; q++) if (cb[cStart[x] + q] !== cur[q]) { same = false; break; }
        if (same) { c = x; break; }
      }
      if (c < 0) {
        c = cCount.length;
        if (c >= 65535) { ok = false; break; }
        for (let q = 0; q < k; q++) cb.push(cur[q]);
        cStart.push(cb.length); cCount.push(0);
        list.push(c); byHash.set(h, list);
      }
      cls[v] = c; cCount[c]++;
    }
    if (ok && mask.length > 0) classes = { vertexClass: cls, boneStart: Int32Array.from(cStart), bones: Int32Array.from(cb), count: Uint32Array.from(cCount), mask: Uint32Array.from(mask) };
  }
  const S = st.length, start = new Uint32Array(S + 1), own = new Int32Array(S), shifted = new Uint8Array(S), boneStart = new Int32Array(S + 1), flat: number[] = [];
  const seen = new Uint8Array(subtreeEnd.length);
  for (let s = 0; s < S; s++) {
    const a = st[s], b = s + 1 < S ? st[s + 1] : n, set: number[] = [];
    start[s] = a; own[s] = owner[a];
    for (let v = a; v < b; v++) { const k = bonesOf(v); for (let q = 0; q < k; q++) if (seen[cur[q]] === 0) { seen[cur[q]] = 1; set.push(cur[q]); } }
    for (const x of set) seen[x] = 0;
    set.sort((x, y) => x - y);
    if (own[s] >= 0) { const lb = latticeBones[own[s]]; shifted[s] = set.some((x) => x > lb && x < subtreeEnd[lb]) ? 1 : 0; }
    for (const x of set) flat.push(x);
    boneStart[s + 1] = flat.length;
  }
  start[S] = n;
  return { start, owner: own, shifted, boneStart, bones: Int32Array.from(flat), classes };
}

/**
 * Where the segments are owners' runs (a scattered vertex order), the vertices of no lattice by class: a
 * class is one set of influencing bones (bones[boneStart[c] .. boneStart[c + 1]), ascending), vertexClass[v]
 * its vertices' class (0 elsewhere), count[c] how many; mask the ranges of no lattice ([2i, 2i + 1)).
 */
interface VertexClasses { vertexClass: Uint16Array; boneStart: Int32Array; bones: Int32Array; count: Uint32Array; mask: Uint32Array }

export class DeformJob {
  skinning: SkinningJob | null = null;
  /** The skeleton whose skinMatrices the skinning reads (the 'bone' path reads its local pose). */
  skeleton: Skeleton | null = null;
  lattices: readonly BoneLattice[] = [];
  positions: Float32Array | null = null;
  normals: Float32Array | null = null;
  /** Also keep plain skinning of the lattice vertices (the bake reads it). */
  keepSkinned = false;
  /** Plain skinning, world space, 3 per vertex; valid at `latticeVertices` when keepSkinned (else untouched). */
  skinnedPositions: Float32Array = new Float32Array(0);
  skinnedNormals: Float32Array = new Float32Array(0);
  /** Union of the lattices' selected vertices, ascending (set by `validate`). */
  latticeVertices: Uint32Array = new Uint32Array(0);
  /** Recompute everything on the next run only (after the outputs were written by someone else, or went stale). */
  force = true;
  /** true (default): only what moved (see the design note); false: every run recomputes everything, the same numbers. */
  reuse = true;
  /**
   * Deform tolerance, world units (>= 0; the Character sets it from its
   * `deformTolerance` option times its height). 0: a lattice is deformed
   * again whenever a control point changed at all. Above 0: while every
   * control point is within this distance (world space, through this frame's
   * W_l) of its value at the lattice's last FFD, less the share of a
   * translation of its relative matrices since (OffsetBound), and nothing else
   * of the lattice changed, its kept result stands: every output position
   * within this distance of the exact one (see the design note). Read each
   * run (a new value recomputes every kept result); the 'world' path ignores it.
   */
  tolerance = 0;
  /** true (default): the 'bone' path where it applies; false: always the 'world' path (the earlier arithmetic). Read by validate(). */
  boneSpace = true;
  /** 'bone' (the lattices in their bones' space, results kept) or 'world' (boneSpace false, or lattices that share vertices); set by validate(). */
  path: 'bone' | 'world' = 'bone';
  /**
   * When the moved bones' vertex rows hold more entries than this fraction of
   * the mesh, the whole mesh is skinned (the same numbers per vertex; the
   * subset's gather costs more than skinning the rest), and every lattice not
   * at rest is written again. null (default): FULL_FRACTION of the kernel;
   * 1 or more: always the list (but for `force`).
   */
  fullFraction: number | null = null;
  /**
   * true (default): on the 'wasm' kernel (where WebAssembly SIMD runs) the
   * kept results of the lattices whose selection is runs of consecutive
   * vertices stay in WebAssembly memory: the FFD writes them there and
   * kernels.c world_f32 writes them to world space from there. false: in JS
   * arrays, written by toWorldRange (the earlier data flow). The same bits
   * either way; read each run (a change recomputes everything once).
   */
  residentResults = true;
  /** Output of run(): the kernel of the last write of a lattice to world space ('wasm': world_f32; 'js': toWorldRange/toWorld); null before any. */
  worldPath: 'wasm' | 'js' | null = null;
  /** Output of run(): vertices skinned (either kind; on a full run all of them but, on 'wasm', those of its skip list (SkinningJob.skip, segmentSkips), so `dirtyVertices` counts exactly only with fullFraction >= 1), lattices whose FFD ran, lattices whose vertices were written. */
  dirtyVertices = 0;
  skinnedVertices = 0;
  deformedLattices = 0;
  writtenLattices = 0;
  /** Output of run(): lattices whose kept result stood though their relative matrices or shift moved by a translation (the offset bound; tolerance > 0). */
  keptByOffset = 0;

  private tracker: SkinDirtyTracker | null = null;
  /** Rows of the lattice vertices only (the others excluded): those of lattices at rest are plain skinning. */
  private latticeTracker: SkinDirtyTracker | null = null;
  private owner = new Int32Array(0);
  private wasRest = new Uint8Array(0);
  private readonly job = new SkinningJob();
  private palette = new Float64Array(0);
  private spaces: LatticeSpace[] = [];
  private ffd: FFDJob[] = [];
  private readonly tol = new Float64Array(1); // the tolerance for withinTolerance (a typed array: a float argument is boxed where not inlined)
  private readonly shiftVec = new Float64Array(3); // shiftOut's shift (a typed array: float arguments are boxed where not inlined)
  private cpSnap: Float32Array[] = [];
  /** Per lattice: its selection as runs of consecutive vertices (pairs [v0, v1)), and the most numbers (2 a run) for which toWorldRange is used. */
  private runs: Uint32Array[] = [];
  /** A full run's skipped ranges (SkinningJob.skip, segmentSkips): ascending, merged, room for one a segment. */
  private skipBuf = new Uint32Array(0);
  /** Per range of skipBuf: where it is skinned instead (SkinningJob.skipTo: a resident lattice's input block; 0: not skinned). */
  private skipTo = new Int32Array(0);
  /**
   * The mesh cut into segments (validate(), `meshSegments`): runs of consecutive vertices of one owner (a
   * lattice, or -1) and one set of influencing bones (or, where that makes too many, of one owner, with the
   * union of their bones): [segStart[s], segStart[s + 1]), its owner, its bones segBones[segBoneStart[s] ..
   * segBoneStart[s + 1]), and 1 in segShift where some vertex of it is shifted (a weight on a descendant of
   * its lattice's bone). A full run's skip list is made from them (segmentSkips).
   */
  private segStart: Uint32Array = new Uint32Array(1);
  private segOwner: Int32Array = new Int32Array(0);
  private segShift: Uint8Array = new Uint8Array(0);
  private segBoneStart: Int32Array = new Int32Array(1);
  private segBones: Int32Array = new Int32Array(0);
  /**
   * Scattered static vertices (the segments are owners' runs; `meshSegments`' classes): the ranges of no
   * lattice (SkinningJob.mask; maskN of them, 0: none), per vertex its class, per class its bones (CSR) and
   * vertex count; per run clsSkin (1: skinned: a bone of it moved, or `all`; 0: its outputs are last frame's).
   */
  private maskBuf: Uint32Array = new Uint32Array(0);
  private maskN = 0;
  private clsBoneStart: Int32Array = new Int32Array(1);
  private clsBones: Int32Array = new Int32Array(0);
  private clsCount: Uint32Array = new Uint32Array(0);
  private clsSkin = new Uint8Array(0);
  /**
   * Per resident lattice: 1 while its FFD input block holds, at every vertex that is not shifted, the
   * bone-space skinning with the relative matrices in `inSnap` (a full 'wasm' run skinned them there, or
   * kept them as they were where their matrices had not changed); 0 after anything else wrote the block
   * (a copy from P), while the lattice is at rest, and after validate().
   */
  private inValid = new Uint8Array(0);
  /** Per lattice: its palette block (16 per bone, the bones of its vertices) as of the last skinning into its input block. */
  private inSnap: Float64Array[] = [];
  /** Per lattice and bone (l B + b), this run: 1 where the relative matrix differs from inSnap (segmentSkips). */
  private rChanged = new Uint8Array(0);
  private runLimit = new Uint32Array(0);
  private childSnap = new Float64Array(0);
  private worldSnap = new Float64Array(0);
  private shiftAt: Uint32Array[] = [];
  private shiftW: Float32Array[] = [];
  private keep: Float64Array[] = [];
  private flags = new Uint8Array(0); // per lattice: 1 result recomputed, 2 written
  // tolerance > 0, per lattice (offset-bound.ts): the bound of a translation of its relative matrices, this frame's
  // relative matrices (16 per bone, computed when its path changed), 1 while those are current, 1 while its path
  // changed since its last FFD; and the tolerance of the last run (a change recomputes everything)
  private bounds: OffsetBound[] = [];
  private fresh: Float64Array[] = [];
  private freshOk = new Uint8Array(0);
  private drift = new Uint8Array(0);
  private readonly ds = new Float64Array(3);
  private lastTolerance = 0;
  private kernel: KernelChoice = 'wasm';
  // Kept results resident in WebAssembly memory (kernel 'wasm', lattices whose selection is runs: see the design note)
  /** Per lattice: 1 when its kept result lives in linear memory on the 'wasm' kernel (its selection goes by runs). */
  private residentOk = new Uint8Array(0);
  /** Per lattice: its block in linear memory (vertex v at positions/normals + 12 (v - base); valid while resCell.ptr != 0). */
  private wout: WasmOutput[] = [];
  /** Per lattice: shiftAt relative to its block (3 (v - base)). */
  private shiftAtRes: Uint32Array[] = [];
  /**
   * Per residentOk lattice: its FFD inputs' block in linear memory (the same layout as wout; FFDJob.wasmInput), where
   * this frame's bone-space skinning of its vertices is written (a full run: SkinningJob.skipTo) or copied (from P),
   * shifted (kernels.c shift_out) and measured (face_margin);
   * and the byte offsets there of shiftAtRes (u32), shiftW (f32), the kept values (6 f32 a shifted vertex: shift_out,
   * shift_back) and the OffsetBound's sensitive set relative to the block (u32). Offsets until ensureResident adds the
   * block's address.
   */
  private win: WasmOutput[] = [];
  private shAt = new Int32Array(0);
  private shW = new Int32Array(0);
  private shKeep = new Int32Array(0);
  private sensAt = new Int32Array(0);
  /** Per lattice: the views of the mesh's outputs over its range, which the input block is copied from (made in validate()). */
  private inSrcP: Float32Array[] = [];
  private inSrcN: Float32Array[] = [];
  private resBytes = 0;
  /** The one block of all lattices' kept results (0: none yet); freed with the job or at the next validate(). */
  private resCell = { ptr: 0 };
  private resKernels: WasmKernels | null = null;
  /** Where the kept results of the residentOk lattices are now: true in linear memory, false in boneP/boneN. */
  private residentNow = false;
  /** Per lattice (each caches the views of its own pieces: shared, the lengths would change from lattice to lattice and rebuild them). */
  private world: WasmWorldRunner[] = [];
  private readonly wp = new Float64Array(WORLD_PARAMS);

  /** Checks the wiring and sizes the buffers; call after changing inputs or lattices. */
  validate(): void {
    const sj = this.skinning;
    if (!sj) throw new ElasticFFDError('DeformJob.skinning', 'expected a SkinningJob');
    if (!this.positions || sj.positionsOut !== this.positions) throw new ElasticFFDError('DeformJob.positions', 'expected the skinning job to write this buffer (skinning.positionsOut)');
    if (!this.normals || sj.normalsOut !== this.normals) throw new ElasticFFDError('DeformJob.normals', 'expected the skinning job to write this buffer (skinning.normalsOut)');
    const sk = this.skeleton;
    if (!sk || sk.skinMatrices !== sj.skinMatrices) throw new ElasticFFDError('DeformJob.skeleton', 'expected the skeleton whose skinMatrices the skinning job reads');
    sj.validate();
    if (!(this.tolerance >= 0 && this.tolerance < Infinity)) throw new ElasticFFDError('DeformJob.tolerance', `expected a finite number >= 0 (world units), got ${this.tolerance}`);
    const n = sj.count, B = sk.count, lats = this.lattices;
    lats.forEach((l, i) => {
      const idx = l.selection.indices;
      if (idx.length > 0 && idx[idx.length - 1] >= n) throw new ElasticFFDError(`DeformJob.lattices[${i}]`, `selects vertex ${idx[idx.length - 1]} of a ${n}-vertex mesh`);
    });
    if (this.skinnedPositions.length !== 3 * n) { this.skinnedPositions = new Float32Array(3 * n); this.skinnedNormals = new Float32Array(3 * n); }
    const owner = new Int32Array(n).fill(-1);
    let shared = false;
    lats.forEach((l, i) => { for (const v of l.selection.indices) { if (owner[v] >= 0) shared = true; owner[v] = i; } });
    let k = 0;
    for (let v = 0; v < n; v++) if (owner[v] >= 0) k++;
    this.latticeVertices = new Uint32Array(k);
    k = 0;
    for (let v = 0; v < n; v++) if (owner[v] >= 0) this.latticeVertices[k++] = v;
    this.path = !this.boneSpace || shared || (lats.length + 1) * B > 65535 ? 'world' : 'bone';
    const joints = sj.joints!, weights = sj.weights!;
    const exclude = new Uint8Array(n);
    if (this.path === 'bone') for (let v = 0; v < n; v++) exclude[v] = owner[v] >= 0 ? 1 : 0;
    this.tracker = new SkinDirtyTracker(joints, weights, n, B, exclude);
    for (let v = 0; v < n; v++) exclude[v] = exclude[v] === 0 ? 1 : 0;
    this.latticeTracker = new SkinDirtyTracker(joints, weights, n, B, exclude);
    this.owner = owner;
    this.wasRest = new Uint8Array(lats.length);
    this.kernel = sj.kernel;
    this.flags = new Uint8Array(lats.length);
    this.force = true;
    this.freeResident(); this.resBytes = 0; this.residentNow = false;
    if (this.path === 'world') return;

    // one palette: the skin matrices, then each lattice's relative matrices; the lattice vertices' joints point into their block
    this.palette = new Float64Array(16 * B * (lats.length + 1));
    const remapped = Uint16Array.from(joints.subarray(0, 8 * n));
    for (let v = 0; v < n; v++) if (owner[v] >= 0) for (let s = 0; s < 8; s++) remapped[8 * v + s] += (owner[v] + 1) * B;
    const job = this.job;
    job.skinMatrices = this.palette;
    job.positionsIn = sj.positionsIn; job.normalsIn = sj.normalsIn;
    job.joints = remapped; job.weights = weights;
    job.positionsOut = this.positions; job.normalsOut = this.normals;
    job.count = n;
    job.indices = this.tracker.vertices; job.indexCount = 0;
    job.kernel = this.kernel;
    job.validate();
    this.boneP = new Float32Array(3 * n);
    this.boneN = new Float32Array(3 * n);
    this.spaces = lats.map((l) => new LatticeSpace(sk, l.bone, l.selection.indices, joints, weights));
    this.ffd = lats.map((l) => {
      const f = new FFDJob({ precision: 'f32', kernel: this.kernel });
      f.volume = l.volume;
      f.indices = l.selection.indices; f.blend = l.selection.blend;
      f.positionsIn = this.positions; f.positionsOut = this.boneP;
      f.normalsIn = this.normals; f.normalsOut = this.boneN;
      f.count = n;
      f.validate();
      return f;
    });
    this.runs = lats.map((l) => selectionRuns(l.selection.indices));
    const seg = meshSegments(n, owner, joints, weights, lats.map((l) => l.bone), sk.subtreeEnd);
    this.segStart = seg.start; this.segOwner = seg.owner; this.segShift = seg.shifted; this.segBoneStart = seg.boneStart; this.segBones = seg.bones;
    const cl = seg.classes;
    this.maskBuf = cl !== null ? cl.mask : new Uint32Array(0); this.maskN = this.maskBuf.length >> 1;
    this.clsBoneStart = cl !== null ? cl.boneStart : new Int32Array(1); this.clsBones = cl !== null ? cl.bones : new Int32Array(0);
    this.clsCount = cl !== null ? cl.count : new Uint32Array(0);
    this.clsSkin = new Uint8Array(this.clsCount.length);
    job.mask = this.maskBuf; job.maskCount = 0; job.vertexClass = cl !== null ? cl.vertexClass : null; job.classSkin = this.clsSkin;
    this.skipBuf = new Uint32Array(2 * seg.owner.length);
    this.skipTo = new Int32Array(this.skipBuf.length);
    this.inValid = new Uint8Array(lats.length);
    this.inSnap = lats.map(() => new Float64Array(16 * B));
    this.rChanged = new Uint8Array(lats.length * B);
    // runs of 16 vertices or more on average go by toWorldRange, else the indexed loop (a scattered selection)
    this.runLimit = Uint32Array.from(lats.map((l) => Math.floor(l.selection.indices.length / 8)));
    // those lattices keep their results in linear memory on the 'wasm' kernel (range layout [first, last] of the selection)
    this.residentOk = Uint8Array.from(lats.map((l, i) => (l.selection.indices.length > 0 && this.runs[i].length <= this.runLimit[i] ? 1 : 0)));
    let bytes = 0;
    this.wout = lats.map((l, i) => {
      const idx = l.selection.indices, o: WasmOutput = { positions: bytes, normals: 0, base: idx.length > 0 ? idx[0] : 0 };
      if (this.residentOk[i] === 0) return o;
      const span = 12 * (idx[idx.length - 1] - idx[0] + 1), a = (span + 15) & ~15;
      o.normals = bytes + a; bytes += 2 * a; // offsets until the block exists (ensureResident adds its address)
      return o;
    });
    this.resBytes = bytes;
    this.residentNow = false;
    this.world = lats.map(() => new WasmWorldRunner());
    this.cpSnap = lats.map((l) => new Float32Array(l.volume.controlPoints.length));
    this.childSnap = new Float64Array(lats.length);
    const movable = offsetBones(sk.parents, lats.map((l) => l.bone));
    this.bounds = lats.map((l, i) => new OffsetBound(sk, l.bone, this.spaces[i].bones, l.selection.indices, joints, weights, l.shiftWeight, movable, l.volume, l.restControlPoints, sj.positionsIn!));
    this.fresh = lats.map(() => new Float64Array(16 * B));
    this.freshOk = new Uint8Array(lats.length);
    this.drift = new Uint8Array(lats.length);
    this.worldSnap = new Float64Array(16 * lats.length);
    this.shiftAt = []; this.shiftW = []; this.keep = [];
    for (const l of lats) {
      const at: number[] = [], w: number[] = [];
      l.selection.indices.forEach((v, q) => { if (l.shiftWeight[q] > 0) { at.push(3 * v); w.push(l.shiftWeight[q]); } });
      this.shiftAt.push(Uint32Array.from(at)); this.shiftW.push(Float32Array.from(w)); this.keep.push(new Float64Array(6 * at.length));
    }
    this.shiftAtRes = this.shiftAt.map((at, i) => Uint32Array.from(at, (o) => o - 3 * this.wout[i].base));
    // the resident lattices' input blocks and shift data, after the kept results in the same block
    let bytes2 = this.resBytes;
    const L = lats.length, P = this.positions, N = this.normals;
    this.shAt = new Int32Array(L); this.shW = new Int32Array(L); this.shKeep = new Int32Array(L); this.sensAt = new Int32Array(L);
    this.inSrcP = []; this.inSrcN = [];
    this.win = lats.map((l, i) => {
      const o: WasmOutput = { positions: 0, normals: 0, base: this.wout[i].base };
      if (this.residentOk[i] === 0) { this.inSrcP.push(P.subarray(0, 0)); this.inSrcN.push(N.subarray(0, 0)); return o; }
      const idx = l.selection.indices, first = idx[0], last = idx[idx.length - 1];
      this.inSrcP.push(P.subarray(3 * first, 3 * (last + 1))); this.inSrcN.push(N.subarray(3 * first, 3 * (last + 1)));
      const a = (12 * (last - first + 1) + 15) & ~15, ns = this.shiftAt[i].length, nz = this.bounds[i].sensitive.length;
      o.positions = bytes2; o.normals = bytes2 + a; bytes2 += 2 * a;
      this.shAt[i] = bytes2; bytes2 += (4 * ns + 15) & ~15;
      this.shW[i] = bytes2; bytes2 += (4 * ns + 15) & ~15;
      this.shKeep[i] = bytes2; bytes2 += (24 * ns + 15) & ~15;
      this.sensAt[i] = bytes2; bytes2 += (4 * nz + 15) & ~15;
      return o;
    });
    this.resBytes = bytes2;
    if (this.kernel === 'wasm') { const wk = wasmKernels(); if (wk !== null) this.ensureResident(wk); }
  }

  /** The linear-memory block of the kept results (once per validate(); a later one only if WebAssembly became available later). */
  private ensureResident(wk: WasmKernels): void {
    if (this.resCell.ptr !== 0 || this.resBytes === 0) return;
    const ptr = wk.alloc(this.resBytes), cell = { ptr };
    wk.freeWith(this, cell);
    this.resCell = cell; this.resKernels = wk;
    for (let i = 0; i < this.wout.length; i++) {
      if (this.residentOk[i] === 0) continue;
      this.wout[i].positions += ptr; this.wout[i].normals += ptr;
      this.win[i].positions += ptr; this.win[i].normals += ptr;
      this.shAt[i] += ptr; this.shW[i] += ptr; this.shKeep[i] += ptr; this.sensAt[i] += ptr;
      // the constant lists (the kept values are written by each shift_out)
      const base3 = 3 * this.wout[i].base, sens = this.bounds[i].sensitive, U = wk.u32;
      U.set(this.shiftAtRes[i], this.shAt[i] >> 2);
      wk.f32.set(this.shiftW[i], this.shW[i] >> 2);
      for (let q = 0; q < sens.length; q++) U[(this.sensAt[i] >> 2) + q] = sens[q] - base3;
    }
  }

  private freeResident(): void {
    if (this.resCell.ptr !== 0 && this.resKernels !== null) this.resKernels.free(this.resCell.ptr);
    this.resCell.ptr = 0; // the finalizer then frees nothing
  }

  /** Follows the skinning job's kernel (validate() packs the weights for 'wasm': once per switch, not per frame). */
  private followKernel(kernel: KernelChoice): void {
    this.kernel = kernel;
    this.force = true;
    if (this.path === 'world') return;
    this.job.kernel = kernel;
    this.job.validate();
    for (const f of this.ffd) f.kernel = kernel;
  }

  /** Deforms what changed (everything when `force` or not `reuse`); returns true when some output was rewritten. */
  run(): boolean {
    const sj = this.skinning!;
    if (sj.kernel !== this.kernel) this.followKernel(sj.kernel);
    return this.path === 'bone' ? this.runBone() : this.runWorld();
  }

  /**
   * A full run's skip list (on 'wasm'), walking the mesh's segments in order: left out (skipTo 0) the
   * vertices whose output would come out the same numbers, a segment of no lattice or of a lattice at rest
   * whose bones' skin matrices did not change (`tr` has none of them marked; not `all`, not a lattice that
   * just came to rest: flags bit 4) and the vertices of the lattices kept this frame (not at rest, flags bit
   * 1 clear: their bone-space skinning would be thrown away); with `redirect`, the vertices of the resident
   * lattices whose FFD runs, skinned into their input block (skipTo: its addresses), but for the segments
   * whose inputs are already there (inValid, not shifted, no bone whose relative matrix changed since:
   * rChanged), left out too; where there are classes (maskN > 0), the segments of no lattice are left out
   * and clsSkin set: the classes with a bone marked in `tr`, or all of them with `all` (SkinningJob.mask
   * skins those). Adjacent ranges of the same kind are merged. Returns how many ranges;
   * `walkSkinned` the vertices the run skins. O(segments + their bones + classes + theirs), allocation-free.
   */
  private segmentSkips(flags: Uint8Array, redirect: boolean, all: boolean): number {
    const lats = this.lattices, out = this.skipBuf, to = this.skipTo, tr = this.tracker!, B = this.skeleton!.count;
    const st = this.segStart, ow = this.segOwner, sh = this.segShift, bs = this.segBoneStart, sb = this.segBones, rc = this.rChanged;
    let n = 0, skinned = 0;
    // the classes of the scattered static vertices skinned this run: a bone of theirs moved (the marks, before
    // they are cleared), or `all`; the others' outputs are last frame's, which is skinning them now
    if (this.maskN > 0) {
      const cs = this.clsSkin, cbs = this.clsBoneStart, cb = this.clsBones, cc = this.clsCount;
      let m = 0;
      for (let c = 0; c < cs.length; c++) {
        let k = all ? 1 : 0;
        for (let q = cbs[c]; k === 0 && q < cbs[c + 1]; q++) if (tr.isMarked(cb[q])) k = 1;
        cs[c] = k;
        if (k !== 0) m += cc[c];
      }
      this.maskSkinned = m;
    }
    for (let s = 0; s < ow.length; s++) {
      const a = st[s], b = st[s + 1], l = ow[s];
      let act = 0; // 0: skinned into the outputs; 1: left out; 2: skinned into the lattice's input block
      if (l < 0 && this.maskN > 0) act = 1; // (a masked range: SkinningJob.mask skins what moved of it)
      else if (l < 0 || lats[l].atRest) {
        if (!all && (l < 0 || (flags[l] & 4) === 0)) {
          act = 1;
          for (let k = bs[s]; k < bs[s + 1]; k++) if (tr.isMarked(sb[k])) { act = 0; break; }
        }
      } else if ((flags[l] & 1) === 0) act = 1;
      else if (redirect && this.residentOk[l] !== 0) {
        act = 2;
        if (!all && this.inValid[l] !== 0 && sh[s] === 0) {
          act = 1;
          for (let k = bs[s]; k < bs[s + 1]; k++) if (rc[l * B + sb[k]] !== 0) { act = 2; break; }
        }
      }
      if (act !== 1) skinned += b - a;
      if (act === 0) continue;
      const wi = act === 2 ? this.win[l] : null;
      const p = wi !== null ? wi.positions + 12 * (a - wi.base) : 0, q = wi !== null ? wi.normals + 12 * (a - wi.base) : 0;
      // merged with the range before when it ends here and goes on to the same place (the next addresses of its block)
      if (n > 0 && out[2 * n - 1] === a && (p === 0 ? to[2 * n - 2] === 0 : to[2 * n - 2] !== 0 && to[2 * n - 2] + 12 * (a - out[2 * n - 2]) === p && to[2 * n - 1] + 12 * (a - out[2 * n - 2]) === q)) {
        out[2 * n - 1] = b;
        continue;
      }
      out[2 * n] = a; out[2 * n + 1] = b; to[2 * n] = p; to[2 * n + 1] = q;
      n++;
    }
    this.walkSkinned = skinned + (this.maskN > 0 ? this.maskSkinned : 0);
    return n;
  }

  /** Output of segmentSkips: the vertices a full run skins with its skip list. */
  private walkSkinned = 0;
  /** This run's vertices of the classes in clsSkin (runBone). */
  private maskSkinned = 0;

  private runBone(): boolean {
    const sj = this.skinning!, sk = this.skeleton!, tr = this.tracker!, lt = this.latticeTracker!, lats = this.lattices;
    // the kept results in linear memory on the 'wasm' kernel (where it runs); when that changes, everything is recomputed
    const wk = this.kernel === 'wasm' && this.resBytes > 0 && this.residentResults ? wasmKernels() : null;
    if (wk !== null) this.ensureResident(wk);
    const res = wk !== null;
    if (res !== this.residentNow) { this.residentNow = res; this.force = true; }
    // a new tolerance: every kept result is recomputed (a tolerant one may be off by up to the old tolerance)
    const all = this.force || !this.reuse || this.tolerance !== this.lastTolerance;
    this.force = false;
    this.lastTolerance = this.tolerance;
    const S = sj.skinMatrices!, pal = this.palette, B = sk.count;
    // one comparison of the skin matrices for both trackers (their marks are cleared at the end of every run, so
    // the lattice tracker's are exactly the bones the other marks: the same as its own comparison would give)
    const moved = tr.markChangedMatrices(S);
    lt.markLike(tr);
    if (all) { tr.markAll(); lt.markAll(); }
    for (let i = 0; i < 16 * B; i++) pal[i] = S[i];
    const flags = this.flags, W = sk.world, wasRest = this.wasRest;
    const tol = this.tol, exact = !(this.tolerance > 0);
    tol[0] = this.tolerance;
    let written = 0, extra = 0, kept = 0, anyRest = false;
    for (let l = 0; l < lats.length; l++) {
      const lat = lats[l], space = this.spaces[l], base = 16 * B * (l + 1);
      const pathChanged = space.changed(sk);
      // tolerance 0: any change of the path; above: a change the offset bound does not cover (below)
      let dirty = (exact && pathChanged) || all;
      if (pathChanged || exact) this.freshOk[l] = 0;
      const cp = lat.volume.controlPoints, snap = this.cpSnap[l];
      // tolerance 0: any change of a control point (the snapshot follows them exactly, as before the tolerance existed)
      if (exact) for (let i = 0; i < cp.length; i++) if (cp[i] !== snap[i]) { dirty = true; snap[i] = cp[i]; }
      if (exact && lat.childOffset !== this.childSnap[l]) { dirty = true; this.childSnap[l] = lat.childOffset; }
      let out = dirty;
      const ws = this.worldSnap, o = 16 * lat.bone, so = 16 * l;
      for (let i = 0; i < 16; i++) if (W[o + i] !== ws[so + i]) { out = true; ws[so + i] = W[o + i]; }
      if (lat.atRest) {
        // the identity: its vertices are plain skinning (the skin matrices in its block), redone when their bones move
        space.copy(pal, base, S);
        flags[l] = wasRest[l] === 0 || all ? 4 : 0; // 4: all its vertices (it just came to rest)
        wasRest[l] = 1;
        anyRest = true;
      } else {
        if (wasRest[l] !== 0) { dirty = true; out = true; wasRest[l] = 0; }
        if (!exact) {
          // tolerance > 0: the snapshot is the control points, childOffset and relative matrices of the last FFD;
          // within the tolerance of it (world space, this frame's W_l) the kept result stands: the control points
          // alone (withinTolerance), or with a translation of the relative matrices / the shift (OffsetBound: its
          // share of the tolerance, the rest for the control points; see the design notes)
          if (pathChanged) this.drift[l] = 1;
          if (!dirty) {
            const d = lat.childOffset, d0 = this.childSnap[l], dir = lat.dir, ds = this.ds;
            ds[0] = d * dir[0] - d0 * dir[0]; ds[1] = d * dir[1] - d0 * dir[1]; ds[2] = d * dir[2] - d0 * dir[2];
            if (this.drift[l] === 0 && ds[0] === 0 && ds[1] === 0 && ds[2] === 0) {
              if (!withinTolerance(W, o, cp, snap, tol)) dirty = true;
            } else {
              const fresh = this.fresh[l];
              if (this.freshOk[l] === 0) { space.write(fresh, 0, sk); this.freshOk[l] = 1; }
              if (!this.bounds[l].keep(W, o, fresh, pal, base, ds, cp, snap, tol)) dirty = true; else kept++;
            }
          }
          if (dirty) {
            for (let i = 0; i < cp.length; i++) snap[i] = cp[i];
            this.childSnap[l] = lat.childOffset;
            this.drift[l] = 0;
            out = true;
          }
        }
        flags[l] = (dirty ? 1 : 0) | (out ? 2 : 0);
        // this frame's relative matrices: computed above (the same function, the same bits) or now
        if (dirty) {
          if (this.freshOk[l] !== 0) space.copy(pal, base, this.fresh[l]); else space.write(pal, base, sk);
          if (!exact) this.bounds[l].refit(snap, pal, base); // the bound's constants for this FFD (its margin: below)
        }
      }
      if ((flags[l] & 5) !== 0) extra += lat.vertexCount;
    }
    // A long list costs more in the subset gather than skinning every vertex (the same numbers per vertex):
    // then all of them, and every lattice not at rest is written again from its kept result.
    // (the fraction without `??`: the merged value was a tagged phi, a 16 B number boxed each frame)
    const count = sj.count, pend = all ? 0 : tr.pending() + lt.pending() + extra;
    // (on 'wasm' a full run leaves out the kept lattices' vertices, `skip` below: it costs the rest of the mesh)
    // (where the WebAssembly skinning runs: the JS kernel, and the 'wasm' kernel's JS fallback, skin the skipped ranges too)
    const skips = this.kernel === 'wasm' && wasmKernels() !== null;
    // (on 'wasm' a full run's skip list, segmentSkips: made here, before the choice, which weighs what that run skins)
    let skipCount = 0;
    if (skips) {
      // the relative matrices of the resident lattices re-deformed this frame whose inputs are in their block (inValid):
      // which differ from those the block was skinned with (their segments are skinned again)
      const rc = this.rChanged;
      for (let l = 0; l < lats.length; l++) {
        if ((flags[l] & 1) === 0 || !res || this.residentOk[l] === 0 || this.inValid[l] === 0) continue;
        const bones = this.spaces[l].bones, snap = this.inSnap[l], base = 16 * B * (l + 1);
        for (let k = 0; k < bones.length; k++) {
          const b = bones[k], o = 16 * b;
          let c = 0;
          for (let i = 0; i < 16; i++) if (pal[base + o + i] !== snap[o + i]) { c = 1; break; }
          rc[l * B + b] = c;
        }
      }
      skipCount = this.segmentSkips(flags, res, all);
    }
    const costAll = skips ? this.walkSkinned : count;
    const full = all || (this.fullFraction === null ? pend > FULL_FRACTION[this.kernel] * costAll : pend > this.fullFraction * count);
    let n = costAll;
    if (full) { tr.clear(); lt.clear(); } else {
      n = tr.collect();
      for (let l = 0; l < lats.length; l++) if ((flags[l] & 5) !== 0) n = tr.addVertices(lats[l].selection.indices);
      // the vertices of lattices at rest whose bones moved
      if (anyRest) {
        const m = lt.collect(), lv = lt.vertices, owner = this.owner;
        let k = 0;
        for (let q = 0; q < m; q++) { const v = lv[q]; if (lats[owner[v]].atRest) lv[k++] = v; }
        if (k > 0) n = tr.addVertices(lv, k);
      } else lt.clear();
    }
    const job = this.job;
    job.indices = full ? null : tr.vertices;
    job.indexCount = full ? -1 : n;
    // a full run leaves out the vertices of the lattices kept this frame (their bone-space skinning would be
    // thrown away: every lattice not at rest is written from its kept result below, over whatever is there)
    // and skins those of the resident lattices re-deformed this frame straight into their FFD's input block (skipTo)
    job.skip = this.skipBuf;
    job.skipTo = this.skipTo;
    job.skipCount = full ? skipCount : 0;
    job.maskCount = full && skips ? this.maskN : 0;
    this.dirtyVertices = n;
    this.skinnedVertices = n;
    if (n > 0) job.run();
    // where the WebAssembly skinning did not run (its JS fallback skins every vertex into P), the inputs are copied below
    // (a full run that skins nothing: every input of a lattice re-deformed is already in its block, segmentSkips)
    const redirected = full && skips && res && (n === 0 || job.lastPath === 'wasm');
    // what the input blocks now hold (segmentSkips' next inValid and inSnap): this run's relative matrices where
    // the run skinned into them; nothing known where they are copied from P below (or the lattice is at rest)
    for (let l = 0; l < lats.length; l++) {
      if (lats[l].atRest) { this.inValid[l] = 0; continue; }
      if ((flags[l] & 1) === 0 || !res || this.residentOk[l] === 0) continue;
      this.inValid[l] = redirected ? 1 : 0;
      if (!redirected) continue;
      const bones = this.spaces[l].bones, snap = this.inSnap[l], base = 16 * B * (l + 1);
      for (let k = 0; k < bones.length; k++) { const o = 16 * bones[k]; for (let i = 0; i < 16; i++) snap[o + i] = pal[base + o + i]; }
    }
    const P = this.positions!, N = this.normals!;
    let deformed = 0;
    const bp = this.boneP, bn = this.boneN;
    for (let l = 0; l < lats.length; l++) {
      if ((flags[l] & 1) === 0) continue;
      // FFD in bone space: P (this frame's bone-space skinning, scratch) -> boneP (kept)
      const lat = lats[l], at = this.shiftAt[l], d = lat.childOffset, dir = lat.dir, shifted = d !== 0 && at.length > 0;
      const f = this.ffd[l], inMem = res && this.residentOk[l] !== 0, wo = this.wout[l];
      const sv = this.shiftVec;
      if (shifted) { sv[0] = d * dir[0]; sv[1] = d * dir[1]; sv[2] = d * dir[2]; }
      if (inMem) {
        // resident: the inputs (the lattice's bone-space skinning) in its input block (a full run skinned them there;
        // else copied from P once), shifted and measured there (kernels.c shift_out, face_margin: the same bits as the
        // JS loops below), read there by the FFD (FFDJob.wasmInput), which writes the kept result into the output
        // block (no copy in or out)
        const k = wk as WasmKernels, wi = this.win[l];
        if (!redirected) { k.f32.set(this.inSrcP[l], wi.positions >> 2); k.f32.set(this.inSrcN[l], wi.normals >> 2); }
        const pS = k.scratch(24 * 8), F64 = k.f64, s8 = pS >> 3, ex = k.exports;
        if (shifted) { F64[s8] = sv[0]; F64[s8 + 1] = sv[1]; F64[s8 + 2] = sv[2]; ex.shift_out(wi.positions, this.shAt[l], this.shW[l], this.shKeep[l], at.length, pS); }
        if (!exact) {
          const b = this.bounds[l], vol = lat.volume, o = vol.origin, ax = vol.axes, sz = vol.size;
          for (let i = 0; i < 3; i++) { F64[s8 + 3 + i] = o[i]; F64[s8 + 15 + i] = sz[i]; }
          for (let i = 0; i < 9; i++) F64[s8 + 6 + i] = ax[i];
          ex.face_margin(pS + 18 * 8, wi.positions, this.sensAt[l], b.sensitive.length, pS + 3 * 8);
          const g = k.f64; // (the same view: face_margin allocates nothing)
          b.margin[0] = g[s8 + 18]; b.margin[1] = g[s8 + 19];
        }
        f.wasmInput = wi;
      } else {
        if (shifted) shiftOut(P, at, this.shiftW[l], this.keep[l], sv);
        // tolerance > 0: the margin of this FFD's inputs against the box faces (OffsetBound)
        if (!exact) { const b = this.bounds[l]; faceMargin(b.margin, P, b.sensitive, lat.volume); }
        f.wasmInput = null;
      }
      f.wasmOutput = inMem ? wo : null;
      f.run();
      if (shifted) {
        if (inMem) (wk as WasmKernels).exports.shift_back(wo.positions, this.shAt[l], this.shKeep[l], at.length);
        else shiftBack(bp, at, this.keep[l]);
      }
      deformed++;
    }
    for (let l = 0; l < lats.length; l++) {
      const lat = lats[l];
      if (((flags[l] & 2) === 0 && !full) || lat.atRest) continue;
      // W_l times the kept result, run by run of consecutive vertices (toWorldRange: no index loads, the same bits)
      const runs = this.runs[l], Wl = lat.world;
      if (res && this.residentOk[l] !== 0) {
        // WebAssembly (kernels.c world_f32): the same bits as toWorldRange, from the block the FFD wrote
        const wo = this.wout[l], wp = this.wp;
        this.world[l].run(wk as WasmKernels, wp, worldParams(Wl, wp), runs, runs.length, wo.positions, wo.normals, wo.base, P, N);
        this.worldPath = 'wasm';
      } else {
        if (runs.length <= this.runLimit[l]) {
          // W_l's numbers once for all runs (toWorldRange would remake them each run: the same numbers)
          const wp = this.wp, similar = worldParams(Wl, wp);
          for (let r = 0; r < runs.length; r += 2) toWorldRangeParams(wp, similar, runs[r], runs[r + 1], bp, bn, P, N);
        } else { const idx = lat.selection.indices; toWorld(Wl, idx, 0, idx.length, bp, bn, P, N); }
        this.worldPath = 'js';
      }
      written++;
    }
    this.deformedLattices = deformed;
    this.writtenLattices = written;
    this.keptByOffset = kept;
    if (this.keepSkinned && (moved > 0 || all)) this.skinPlain();
    return n > 0 || written > 0;
  }

  /** The kernel the last skinning ran on ('js' | 'wasm'; null before any): the palette job's on the 'bone' path, else the skinning job's. */
  get skinningPath(): 'js' | 'wasm' | null {
    return this.path === 'bone' ? this.job.lastPath : this.skinning?.lastPath ?? null;
  }

  /** The kernel the lattices' FFD last ran on (the first lattice that ran one; null if none did yet). */
  get ffdPath(): string | null {
    const jobs: readonly FFDJob[] = this.path === 'bone' ? this.ffd : this.lattices.map((l) => l.job);
    for (const j of jobs) if (j.lastPath !== null) return j.lastPath;
    return null;
  }

  /** Kept results of the lattice vertices, bone space, 3 per vertex (full-size, indexed like the mesh; the lattices are disjoint). */
  private boneP = new Float32Array(0);
  private boneN = new Float32Array(0);

  /** Plain skinning of the lattice vertices into skinnedPositions/skinnedNormals (the skinning job in subset mode, put back after). */
  private skinPlain(): void {
    const sj = this.skinning!;
    sj.positionsOut = this.skinnedPositions; sj.normalsOut = this.skinnedNormals;
    sj.indices = this.latticeVertices; sj.indexCount = -1;
    try { sj.run(); } finally {
      sj.positionsOut = this.positions; sj.normalsOut = this.normals;
      sj.indices = null;
    }
  }

  /** The world-space path (lattices sharing vertices): everything when a skin matrix or control point changed. */
  private runWorld(): boolean {
    const sj = this.skinning!, tr = this.tracker!;
    let changed = this.force || !this.reuse;
    if (tr.markChangedMatrices(sj.skinMatrices!) > 0) changed = true;
    tr.collect(); // clears the marks
    const lats = this.lattices;
    for (let i = 0; i < lats.length; i++) if (lats[i].changed) changed = true;
    this.skinnedVertices = 0; this.dirtyVertices = 0; this.deformedLattices = 0; this.writtenLattices = 0;
    if (!changed) return false;
    this.force = false;
    sj.run();
    const P = this.positions!, N = this.normals!;
    if (this.keepSkinned) {
      const sp = this.skinnedPositions, sn = this.skinnedNormals, lv = this.latticeVertices;
      for (let q = 0; q < lv.length; q++) {
        const o = lv[q] * 3;
        sp[o] = P[o]; sp[o + 1] = P[o + 1]; sp[o + 2] = P[o + 2];
        sn[o] = N[o]; sn[o + 1] = N[o + 1]; sn[o + 2] = N[o + 2];
      }
    }
    const count = sj.count;
    this.skinnedVertices = count; this.dirtyVertices = count;
    for (let i = 0; i < lats.length; i++) if (!lats[i].atRest) { lats[i].deform(P, N, count); this.deformedLattices++; }
    this.writtenLattices = this.deformedLattices;
    return true;
  }
}
