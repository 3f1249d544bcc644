// URL parameters of the app and the first check of a dropped file (pure functions).
import { describe, expect, it } from 'vitest';
import { MAX_FRAME_DT, parseParams } from '../../app/params.ts';
import { checkGltfBytes } from '../../app/gltf-check.ts';

describe('parseParams', () => {
  it('reads dt, paused, ui, aa, gpu and model', () => {
    const { params, errors } = parseParams('?dt=0.05&paused=1&ui=0&aa=0&gpu=1&model=/m.glb');
    expect(errors).toEqual([]);
    expect(params).toEqual({ fixedDt: 0.05, paused: true, ui: false, antialias: false, gpu: true, model: '/m.glb', builtin: {}, pool: 'auto', workers: null });
    expect(parseParams('').params).toEqual({ fixedDt: null, paused: false, ui: true, antialias: true, gpu: false, model: null, builtin: {}, pool: 'auto', workers: null });
    for (const off of ['0', 'false', 'no']) expect(parseParams(`?gpu=${off}`).params.gpu).toBe(false);
  });

  it('reads the built-in mesh density, pool and workers; refuses a bad pool or workers, and says so', () => {
    const { params, errors } = parseParams('?segments=96&forearmRings=240&pool=on&workers=3');
    expect(errors).toEqual([]);
    expect([params.builtin, params.pool, params.workers]).toEqual([{ segments: 96, forearmRings: 240 }, 'on', 3]);
    expect(parseParams('?pool=0').params.pool).toBe('off');
    const bad = parseParams('?pool=maybe&workers=0');
    expect([bad.params.pool, bad.params.workers]).toEqual(['auto', null]);
    expect(bad.errors).toEqual(['?pool=maybe: expected auto, on or off; using auto', '?workers=0: expected an integer 1..16; using the default']);
  });

  it('refuses a dt that is not a positive number up to MAX_FRAME_DT, and says so', () => {
    for (const bad of ['0', '-1', 'abc', String(MAX_FRAME_DT * 2)]) {
      const { params, errors } = parseParams(`?dt=${bad}`);
      expect(params.fixedDt).toBeNull();
      expect(errors[0]).toMatch(new RegExp(`\\?dt=${bad.replace('.', '\\.')}: expected seconds`));
    }
  });
});

describe('checkGltfBytes', () => {
  const bytes = (s: string | number[]) => (typeof s === 'string' ? new TextEncoder().encode(s) : new Uint8Array(s)).buffer as ArrayBuffer;
  it('tells a .glb (magic "glTF") from a .gltf JSON', () => {
    expect(checkGltfBytes(bytes([0x67, 0x6c, 0x54, 0x46, 2, 0, 0, 0, 12, 0, 0, 0]), 'a.glb')).toBe('glb');
    expect(checkGltfBytes(bytes('  {"asset":{"version":"2.0"}}'), 'a.gltf')).toBe('gltf');
  });
  it('refuses anything else, naming the file', () => {
    expect(() => checkGltfBytes(bytes('PK\u0003\u0004 zip file'), 'bad.glb')).toThrow(/^bad\.glb: not a glTF file/);
    expect(() => checkGltfBytes(new ArrayBuffer(0), 'none.glb')).toThrow(/none\.glb: the file is empty/);
  });
});
