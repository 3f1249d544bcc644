// The Character's `kernel` option reaches its skinning and lattice jobs: the
// same reaching motion with 'wasm' and 'js' kernels gives the same mesh
// (float32 vs float64 arithmetic), switching at run time works, a bad value
// is rejected in the project's words.
import { describe, expect, it } from 'vitest';
import { BUILTIN_RIG, createBuiltinCharacter } from '../../../src/core/builtin/index.ts';
import { Character } from '../../../src/core/character/index.ts';

function reachFrames(ch: Character, frames: number): void {
  const root = ch.chainRoot(new Float64Array(3), 0);
  const r = ch.restReach(0) * 1.4;
  const target = new Float64Array([root[0] + r, root[1] + 0.1, root[2] + 0.3 * r]);
  for (let f = 0; f < frames; f++) { ch.reach(0, target); ch.update(1 / 60); }
}

describe("Character option 'kernel'", () => {
  it("'wasm' and 'js' give the same deformed mesh while reaching (within 1e-5 of the character's height)", () => {
    const a = new Character(createBuiltinCharacter(), BUILTIN_RIG, { kernel: 'wasm' });
    const b = new Character(createBuiltinCharacter(), BUILTIN_RIG, { kernel: 'js' });
    reachFrames(a, 30); reachFrames(b, 30);
    let e = 0, en = 0, moved = 0;
    const rest = createBuiltinCharacter().mesh.positions;
    for (let i = 0; i < a.positions.length; i++) {
      e = Math.max(e, Math.abs(a.positions[i] - b.positions[i]));
      moved = Math.max(moved, Math.abs(b.positions[i] - rest[i]));
      en = Math.max(en, Math.abs(a.normals[i] - b.normals[i]));
    }
    expect(moved).toBeGreaterThan(0.05); // the arm really moved
    expect(e).toBeLessThan(1.7e-5); // ~1e-5 of a 1.7 m character
    expect(en).toBeLessThan(1e-4); // unit normals
    expect(a.deformJob.skinningPath).toBe('wasm');
    expect(a.deformJob.ffdPath).toBe('wasm');
    expect(b.deformJob.skinningPath).toBe('js');
  });

  it('setOptions switches the kernel; a bad value throws naming options.kernel', () => {
    const ch = new Character(createBuiltinCharacter(), BUILTIN_RIG, { kernel: 'js' });
    reachFrames(ch, 3);
    ch.setOptions({ kernel: 'wasm' });
    reachFrames(ch, 3);
    expect(ch.deformJob.skinningPath).toBe('wasm');
    expect(() => ch.setOptions({ kernel: 'gpu' as never })).toThrow(/options\.kernel: expected one of 'wasm', 'js'/);
  });
});
