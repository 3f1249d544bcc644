// Vertex-list files (paper section 3, selection mode b): the list comes back
// as given, and each bad entry is reported at its array index.
import { describe, expect, it } from 'vitest';
import { ElasticFFDError } from '../../../src/core/errors.ts';
import { formatVertexList, parseVertexList } from '../../../src/core/rig/vertex-list.ts';

const bones = ['hips', 'forearm.L', 'hand.L'];

function error(fn: () => unknown): ElasticFFDError {
  try { fn(); } catch (e) { if (e instanceof ElasticFFDError) return e; throw e; }
  throw new Error('expected an ElasticFFDError');
}

describe('parseVertexList', () => {
  it('returns the bone index and the vertices in the file order', () => {
    const list = parseVertexList({ bone: 'forearm.L', vertices: [12, 13, 3, 0, 99] }, bones, 100, 'list.json');
    expect(list.bone).toBe(1);
    expect(list.vertices).toBeInstanceOf(Uint32Array);
    expect(Array.from(list.vertices)).toEqual([12, 13, 3, 0, 99]);
  });

  it('reads back what formatVertexList writes', () => {
    const text = formatVertexList('hand.L', [5, 1, 7]);
    expect(parseVertexList(JSON.parse(text), bones, 8, 'l')).toEqual({ bone: 2, vertices: Uint32Array.from([5, 1, 7]) });
  });

  it('accepts the three.js spelling of the bone name', () => {
    expect(parseVertexList({ bone: 'forearmL', vertices: [1] }, bones, 10, 'l').bone).toBe(1);
  });

  const bad: [string, unknown, string, RegExp][] = [
    ['out of range', { bone: 'hips', vertices: [1, 2, 100] }, 'list.json: vertices[2]', /vertex index 100 out of range \(the mesh has 100 vertices: 0\.\.99\)/],
    ['negative', { bone: 'hips', vertices: [-1] }, 'list.json: vertices[0]', /out of range/],
    ['duplicate', { bone: 'hips', vertices: [4, 5, 6, 5] }, 'list.json: vertices[3]', /vertex 5 is listed twice \(first at vertices\[1\]\)/],
    ['non-integer', { bone: 'hips', vertices: [1, 2.5] }, 'list.json: vertices[1]', /expected an integer vertex index, got 2\.5/],
    ['a string', { bone: 'hips', vertices: ['3'] }, 'list.json: vertices[0]', /got "3"/],
    ['null', { bone: 'hips', vertices: [0, null] }, 'list.json: vertices[1]', /got null/],
    ['unknown bone', { bone: 'forearm.X', vertices: [1] }, 'list.json: bone', /unknown bone 'forearm\.X' \(did you mean 'forearm\.L'\?/],
    ['no bone', { vertices: [1] }, 'list.json: bone', /name of the bone/],
    ['no vertices', { bone: 'hips' }, 'list.json: vertices', /array of vertex indices/],
    ['empty', { bone: 'hips', vertices: [] }, 'list.json: vertices', /at least one/],
    ['extra field', { bone: 'hips', vertices: [1], verts: [2] }, 'list.json: verts', /unknown field/],
    ['not an object', [1, 2, 3], 'list.json', /expected a vertex list/],
  ];
  for (const [what, json, where, message] of bad) {
    it(`rejects ${what} at ${where}`, () => {
      const e = error(() => parseVertexList(json, bones, 100, 'list.json'));
      expect(e.where).toBe(where);
      expect(e.message).toMatch(message);
    });
  }
});
