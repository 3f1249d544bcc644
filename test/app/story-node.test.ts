// Issue 11, the app's pure parts in Node: objects never overlap for any model
// size or number of arms; the labels' words; the loader's first look reports
// a missing buffer and an unsupported extension as the CLI does.
import { describe, expect, it } from 'vitest';
import { readFileSync } from 'node:fs';
import { MIN_SEPARATION, placeObjects, type ArmReach } from '../../app/objects.ts';
import { labelText } from '../../app/labels.ts';
import { checkGltfBytes } from '../../app/gltf-check.ts';
import { defaultView } from '../../app/camera.ts';
import { loadGltf } from '../../src/io/gltf.ts';
import { HAVE_MODELS, MODELS_DIR } from '../io/models.ts';
import { mkdtempSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';

const arm = (limb: number, x: number, s: number, rest = 0.55, max = 1.2): ArmReach => ({ limb, root: [x * s, 1.35 * s, 0], restReach: rest * s, maxReach: max * s, maxStretch: 2.5 });

describe('objects never overlap', () => {
  const layouts: [string, ArmReach[], number][] = [
    ['two arms', [arm(0, 0.2, 1), arm(1, -0.2, 1)], 1.6],
    ['one arm (SimpleSkin: a strip, reach 1)', [{ limb: 0, root: [0, 0, 0], restReach: 1, maxReach: 2.5, maxStretch: 2.5 }], 2],
    ['one arm with a tiny reach', [arm(0, 0.2, 1, 0.05, 0.08)], 1.6],
    ['two arms on top of each other', [arm(0, 0.001, 1), arm(1, -0.001, 1)], 1.6],
  ];
  for (const [what, arms, height] of layouts) {
    for (const scale of [0.01, 1, 100]) {
      it(`${what}, scale ${scale}`, () => {
        const a = arms.map((r) => ({ ...r, root: r.root.map((v) => v * scale) as [number, number, number], restReach: r.restReach * scale, maxReach: r.maxReach * scale }));
        const specs = placeObjects(a, height * scale, 0);
        expect(specs.length).toBe(6);
        for (let i = 0; i < specs.length; i++) for (let k = 0; k < i; k++) {
          const p = specs[i].position, q = specs[k].position;
          expect(Math.hypot(p[0] - q[0], p[1] - q[1], p[2] - q[2]) / specs[i].radius, `${specs[i].name} / ${specs[k].name}`).toBeGreaterThanOrEqual(MIN_SEPARATION * 0.999);
        }
      });
    }
  }
});

describe('labels and the view', () => {
  it('says near, stretch x1.8, out of reach', () => {
    expect(labelText({ kind: 'near', plannedStretch: 0.7 })).toBe('near');
    expect(labelText({ kind: 'stretch', plannedStretch: 1.84 })).toBe('stretch ×1.8');
    expect(labelText({ kind: 'beyond', plannedStretch: 3.1 })).toBe('out of reach');
  });

  it('the default camera looks from the front-left, at the same angle for any model size', () => {
    for (const h of [0.01, 1.6, 450]) {
      const v = defaultView(h, 0, 0, 0);
      const dx = v.position[0] - v.target[0], dz = v.position[2] - v.target[2];
      expect(Math.atan2(dx, dz)).toBeCloseTo((18 * Math.PI) / 180, 9);
      expect(Math.hypot(dx, v.position[1] - v.target[1], dz) / h).toBeCloseTo(2.7, 9);
    }
  });
});

describe.skipIf(!HAVE_MODELS)('the loader reports the cause as the CLI does', () => {
  const gltf = () => JSON.parse(readFileSync(join(MODELS_DIR, 'SimpleSkin.gltf'), 'utf8'));
  const bytes = (j: unknown) => new TextEncoder().encode(JSON.stringify(j)).buffer as ArrayBuffer;
  const dir = mkdtempSync(join(tmpdir(), 'effd-loader-'));

  it('a buffer in another file', async () => {
    const j = gltf();
    j.buffers[0].uri = 'SimpleSkin0.bin';
    const app = (() => { try { checkGltfBytes(bytes(j), 'SimpleSkin.gltf'); return ''; } catch (e) { return (e as Error).message; } })();
    expect(app).toBe("SimpleSkin.gltf: buffers[0].uri: cannot read buffer 'SimpleSkin0.bin': a file dropped on the page comes alone: embed the buffers (data: URIs) or use the .glb");
    const file = join(dir, 'SimpleSkin.gltf');
    writeFileSync(file, JSON.stringify(j));
    await expect(loadGltf(file)).rejects.toThrow(`${file}: buffers[0].uri: cannot read buffer 'SimpleSkin0.bin': no such file beside SimpleSkin.gltf`);
  });

  it('a required extension that cannot be decoded', async () => {
    const j = gltf();
    j.extensionsUsed = j.extensionsRequired = ['KHR_draco_mesh_compression'];
    expect(() => checkGltfBytes(bytes(j), 'd.gltf')).toThrow(/^d\.gltf: extensionsRequired\[0\]: unsupported extension 'KHR_draco_mesh_compression': the file cannot be read without it \(it reads KHR_mesh_quantization, /);
    const file = join(dir, 'd.gltf');
    writeFileSync(file, JSON.stringify(j));
    await expect(loadGltf(file)).rejects.toThrow(`${file}: extensionsRequired[0]: unsupported extension 'KHR_draco_mesh_compression': the file cannot be read without it (it reads no glTF extension)`);
  });
});
