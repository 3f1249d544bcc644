// formatRig: what the rig editor saves passes the rig schema check (parseRig)
// and round-trips byte-stable; the parsed rig is the same data.
import { describe, expect, it } from 'vitest';
import { BUILTIN_RIG, createBuiltinCharacter } from '../../../src/core/builtin/index.ts';
import { autoRig } from '../../../src/core/rig/autorig.ts';
import { formatRig } from '../../../src/core/rig/rig-format.ts';
import { parseRig } from '../../../src/core/rig/rigfile.ts';
import type { RigDesc } from '../../../src/core/rig/types.ts';

const model = createBuiltinCharacter();
const skeleton = { names: model.skeleton.names, parents: model.skeleton.parents };
const n = model.mesh.positions.length / 3;

function roundTrip(rig: RigDesc): void {
  const text = formatRig(rig);
  const parsed = parseRig(JSON.parse(text), skeleton, 'rig.json', { vertexCount: n });
  expect(formatRig(parsed)).toBe(text);
  expect(parsed).toEqual(JSON.parse(text));
}

describe('formatRig', () => {
  it('the built-in rig and an auto-rig with legs and neck round-trip byte-stable through parseRig', () => {
    roundTrip(parseRig(JSON.parse(JSON.stringify(BUILTIN_RIG)), skeleton, 'builtin', { vertexCount: n }));
    roundTrip(autoRig(model, { legs: true, neck: true }).rig);
  });

  it('an edited rig: a leg limb, a painted vertex list, other degrees and dynamics', () => {
    const rig: RigDesc = {
      limbs: [...BUILTIN_RIG.limbs, { name: 'leg.L', chain: ['thigh.L', 'shin.L', 'foot.L'], elastic: ['shin.L'] }],
      lattices: [
        ...BUILTIN_RIG.lattices,
        { bone: 'shin.L', degree: [4, 2, 2], padding: 0.12, selection: { mode: 'list', vertices: [5, 9, 12, 40, 41] } },
      ],
      dynamics: { maxStretch: 2.2, frequency: 3 },
    };
    const text = formatRig(parseRig(JSON.parse(JSON.stringify(rig)), skeleton, 'rig.json', { vertexCount: n }));
    roundTrip(JSON.parse(text));
    expect(text).toContain('"vertices": [5, 9, 12, 40, 41]'); // a list is one line
    expect(text.endsWith('}\n')).toBe(true);
  });
});
