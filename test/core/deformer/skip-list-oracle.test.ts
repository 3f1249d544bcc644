// Review of session 7's full-run skip list (src/core/deformer/deform.ts `segmentSkips`), against the skip list
// before it: a twin whose segment walk runs as if every bone moved and every lattice's inputs were stale
// (`all` passed as true: it then leaves out only the vertices of the lattices kept this frame, session 6's
// keptRuns, and skins every other vertex, the resident lattices' into their input blocks). Leaving a vertex out
// must never change a number, so the two characters' outputs agree bit for bit, every frame, through what could
// leave a left-out vertex stale: a clip playing under a reach (walk-reach), the body colliders pushing the
// reaching arm's vertices (written after the deform step), an input pose turning one bone (a vertex bound to a
// moved and an unmoved bone), a pose edited by hand + refresh(), a hand-edited lattice + refresh(), reset(),
// a lattice's hierarchy offset held while the pose holds, cpuDeform off and on; with the default deform
// tolerance (its kept results, OffsetBound) and with tolerance 0 (exact). With tolerance 0 also against a twin
// that recomputes everything every frame (`reuse: false`): the pushed vertices of a frame are then redone by the
// next (Character.projectLimbs forces it; colliders follow the bones, so they cannot move while a left-out
// vertex's bones stay; that force dropped was NOT seen here: a push of an unchanged configuration is idempotent).
// Not vacuous: the character really
// skins fewer vertices than its twin on many frames (the skips happen).
// Planted once each (src/core/deformer/deform.ts segmentSkips): the static segment test without the marked-bone
// check (a segment of no lattice always left out) fails at the clip's first frames; the input-block reuse without
// the relative-matrix check (rChanged) fails at the reach.
import { describe, expect, it } from 'vitest';
import { BUILTIN_RIG, Character, createBuiltinCharacter, wasmKernels } from '../../../src/core/index.ts';
import { CHARACTER_DEFAULTS } from '../../../src/core/character/options.ts';
import { copyLocalPose, createLocalPose } from '../../../src/core/anim/pose.ts';

type Walk = (flags: Uint8Array, redirect: boolean, all: boolean) => number;

/** `ch`'s deform step with the skip list made as if everything moved (session 6's list): the oracle twin. */
function everythingMoves(ch: Character): void {
  const dj = ch.deformJob as unknown as { segmentSkips: Walk };
  const walk = Object.getPrototypeOf(dj).segmentSkips as Walk;
  dj.segmentSkips = function (this: unknown, flags, redirect) { return walk.call(this, flags, redirect, true); };
}

describe('the full run skip list against session 6\'s (everything skinned but the kept lattices)', () => {
  const cases: [number, 'session 6' | 'recompute'][] = [[CHARACTER_DEFAULTS.deformTolerance, 'session 6'], [0, 'session 6'], [0, 'recompute']];
  for (const [tol, twin] of cases) {
    it.skipIf(wasmKernels() === null)(`walk-reach, colliders pushing, input pose, pose edit + refresh, lattice edit + refresh, reset (deformTolerance ${tol}, twin: ${twin}): bit for bit every frame`, () => {
      const model = createBuiltinCharacter();
      const opts = { kernel: 'wasm' as const, colliders: 'auto' as const, deformTolerance: tol };
      const a = new Character(model, BUILTIN_RIG, opts), b = new Character(model, BUILTIN_RIG, opts);
      if (twin === 'session 6') everythingMoves(b); else b.deformJob.reuse = false;
      const all = (f: (c: Character) => void): void => { f(a); f(b); };
      const left = a.limbs.findIndex((l) => l.name === 'arm.L');
      const hand = new Float64Array(3);
      a.handPosition(hand, left);
      const input = createLocalPose(a.model.skeleton);
      let fewer = 0, pushed = 0, checked = 0, cpuOff = false;
      for (let f = 0; f < 420; f++) {
        if (f === 5) all((c) => c.play('walk', { crossFade: 0.2 }));
        if (f === 20) all((c) => c.reach(left, [hand[0] - 0.5, hand[1] + 0.1, hand[2] - 0.1])); // into the body
        if (f === 90) all((c) => c.reach(left, [hand[0] - 0.6, hand[1] + 0.2, hand[2] + 0.2]));
        if (f === 150) all((c) => c.stop(0));
        if (f === 160) { copyLocalPose(input, a.animatedPose); all((c) => c.setInputPose(input)); }
        if (f > 160 && f < 190) input.rotations[4 * (a.skeleton.count - 1)] += 0.003; // one bone turns
        if (f === 190) all((c) => c.setInputPose(null));
        if (f === 200) all((c) => c.reach(left, null));
        if (f === 230) { // a pose edited by hand (one bone), then refresh
          all((c) => { c.skeleton.localRotations[4 * 3 + 1] += 0.05; c.refresh(); });
        }
        if (f === 250) all((c) => { const cp = c.lattices[0].volume.controlPoints; cp[cp.length - 2] += 0.01; c.refresh(); });
        if (f === 270) all((c) => c.setOptions({ cpuDeform: false }));
        if (f === 280) { all((c) => c.setOptions({ cpuDeform: true })); }
        cpuOff = f >= 270 && f < 280;
        if (f === 300) all((c) => c.reset());
        if (f === 320) all((c) => c.play('wave', { crossFade: 0.1 }));
        if (f === 340) all((c) => c.reach(left, [hand[0] - 0.3, hand[1] - 0.2, hand[2] - 0.3]));
        all((c) => c.update(1 / 60));
        if (a.penetration > 0 || (a.collision?.limbs[left]?.depthBefore ?? 0) > 0) pushed++;
        if (cpuOff) continue;
        let bits = 0;
        for (let i = 0; i < a.positions.length; i++) if (!Object.is(a.positions[i], b.positions[i]) || !Object.is(a.normals[i], b.normals[i])) bits++;
        expect(bits, `frame ${f}: values that differ from the twin that skins everything`).toBe(0);
        checked++;
        if (a.deformJob.skinnedVertices < b.deformJob.skinnedVertices) fewer++;
      }
      expect(checked).toBeGreaterThan(400);
      expect(fewer).toBeGreaterThan(50); // the skips happened
      expect(pushed).toBeGreaterThan(0); // the colliders pushed vertices
    });
  }
});
