// The deform step's full-run skip list (session 7, src/core/deformer/deform.ts `segmentSkips`): on 'wasm' a full
// run leaves out the vertices whose skinning would give the same numbers, among them the FFD inputs of a resident
// lattice re-deformed this frame whose relative matrices did not change (they are still in its input block). A
// vertex with a weight on a descendant of the lattice's bone is shifted in that block by the hierarchy offset
// (kernels.c shift_out), so its segment must be skinned again whenever the FFD runs. Checked on the built-in
// character's forearm lattice, driven through the job alone: the pose held (no relative matrix changes), a
// child offset of 1 cm held, a control point moved a little each frame (the FFD runs each frame); the output
// equals, bit for bit, a twin's that recomputes everything (`reuse: false`), and the run skinned fewer vertices
// than the lattice has (the inputs were reused: not vacuous). Planted once: without the shifted-segment guard the
// comparison fails at the second frame (the block's shifted inputs shifted twice).
import { describe, expect, it } from 'vitest';
import { BUILTIN_RIG, Character, createBuiltinCharacter, wasmKernels } from '../../../src/core/index.ts';

describe('the full run skip list', () => {
  it.skipIf(wasmKernels() === null)('reuses a lattice\'s FFD inputs where its relative matrices did not change, and skins its shifted ones again', () => {
    const model = createBuiltinCharacter();
    const make = (reuse: boolean): Character => {
      const ch = new Character(model, BUILTIN_RIG, { kernel: 'wasm', deformTolerance: 0 });
      ch.deformJob.reuse = reuse;
      return ch;
    };
    const a = make(true), b = make(false);
    let reusedFrames = 0;
    for (let f = 0; f < 6; f++) {
      for (const ch of [a, b]) {
        const lat = ch.lattices[0];
        lat.childOffset = 0.01; // bone-space units (metres): the shift of its wrist band
        lat.volume.controlPoints[3 * 20 + 1] += 1e-3; // an inner control point: the FFD runs
        lat.atRest = false;
        ch.deformJob.run();
      }
      let bits = 0;
      for (let i = 0; i < a.positions.length; i++) if (!Object.is(a.positions[i], b.positions[i]) || !Object.is(a.normals[i], b.normals[i])) bits++;
      expect(bits, `frame ${f}`).toBe(0);
      expect(a.deformJob.deformedLattices).toBe(1);
      if (a.deformJob.skinnedVertices < a.lattices[0].vertexCount) reusedFrames++;
    }
    expect(reusedFrames).toBeGreaterThan(3);
  });
});
