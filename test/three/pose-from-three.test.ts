// ThreePoseJob on a scene built in code: local TRS read back from world
// matrices (a helper Object3D between two bones folds into the child), the
// field named on bad input, and no allocation per run().
import { describe, expect, it } from 'vitest';
import { execFileSync } from 'node:child_process';
import { join } from 'node:path';
import { Bone, Group, Object3D } from 'three';
import { createLocalPose } from '../../src/core/anim/index.ts';
import type { SkeletonDesc } from '../../src/core/model.ts';
import { ThreePoseJob } from '../../src/three/pose-from-three.ts';

const root = join(import.meta.dirname, '../..');

function scene(): { top: Group; bones: Object3D[]; skeleton: SkeletonDesc } {
  const top = new Group(); top.position.set(0, 1, 0); top.scale.setScalar(2);
  const a = new Bone(), helper = new Object3D(), b = new Bone();
  a.position.set(0.5, 0, 0); helper.rotation.set(0, 0, Math.PI / 2); b.position.set(0, 1, 0); b.scale.set(1, 1.5, 1);
  top.add(a); a.add(helper); helper.add(b);
  top.updateMatrixWorld(true);
  const skeleton: SkeletonDesc = {
    names: ['a', 'b'], parents: Int32Array.from([-1, 0]),
    restTranslations: new Float64Array(6), restRotations: Float64Array.from([0, 0, 0, 1, 0, 0, 0, 1]), restScales: new Float64Array(6).fill(1),
    inverseBindMatrices: new Float64Array(32), rootMatrix: Float64Array.from(top.matrixWorld.elements),
  };
  return { top, bones: [a, b], skeleton };
}

describe('ThreePoseJob', () => {
  it('reads each bone relative to its parent bone (helpers folded in) and the root relative to rootMatrix', () => {
    const { top, bones, skeleton } = scene();
    bones[0].quaternion.setFromAxisAngle({ x: 0, y: 1, z: 0 } as never, 0.4);
    top.updateMatrixWorld(true);
    const job = new ThreePoseJob();
    job.skeleton = skeleton; job.bones = bones; job.output = createLocalPose(skeleton);
    job.validate(); job.run();
    const o = job.output;
    expect(Array.from(o.translations.subarray(0, 3)).map((x) => +x.toFixed(9))).toEqual([0.5, 0, 0]);
    expect(o.rotations[1]).toBeCloseTo(Math.sin(0.2), 12); expect(o.rotations[3]).toBeCloseTo(Math.cos(0.2), 12);
    // b under the helper's quarter turn about z: its translation (0, 1, 0) turns to (-1, 0, 0), its rotation gains the turn
    expect(o.translations[3]).toBeCloseTo(-1, 12); expect(o.translations[4]).toBeCloseTo(0, 12);
    expect(o.rotations[6]).toBeCloseTo(Math.SQRT1_2, 12); expect(o.rotations[7]).toBeCloseTo(Math.SQRT1_2, 12);
    expect(o.scales[4]).toBeCloseTo(1.5, 12);
  });

  it('names the field at fault', () => {
    const { bones, skeleton } = scene();
    const job = new ThreePoseJob();
    expect(() => job.validate()).toThrow(/^ThreePoseJob.skeleton/);
    job.skeleton = skeleton;
    job.bones = bones.slice(0, 1);
    expect(() => job.validate()).toThrow(/^ThreePoseJob.bones: expected 2 objects/);
    job.bones = bones;
    expect(() => job.validate()).toThrow(/^ThreePoseJob.output/);
  });

  it('allocates no object per bone per run()', () => {
    const script = `
      import { Bone, Group } from 'three';
      import { createLocalPose } from './src/core/anim/index.ts';
      import { ThreePoseJob } from './src/three/pose-from-three.ts';
      const top = new Group(); const bones = [];
      let parent = top;
      for (let i = 0; i < 40; i++) { const b = new Bone(); b.position.set(0, 0.1, 0); parent.add(b); bones.push(b); parent = b; }
      top.updateMatrixWorld(true);
      const n = bones.length;
      const skeleton = { names: bones.map((_, i) => 'b' + i), parents: Int32Array.from(bones, (_, i) => i - 1),
        restTranslations: new Float64Array(3 * n), restRotations: new Float64Array(4 * n), restScales: new Float64Array(3 * n),
        inverseBindMatrices: new Float64Array(16 * n) };
      const job = new ThreePoseJob();
      job.skeleton = skeleton; job.bones = bones; job.output = createLocalPose(skeleton); job.validate();
      for (let i = 0; i < 3000; i++) job.run();
      globalThis.gc();
      const before = process.memoryUsage().heapUsed;
      for (let i = 0; i < 10000; i++) job.run();
      console.log(JSON.stringify({ growth: process.memoryUsage().heapUsed - before }));
    `;
    const out = execFileSync(process.execPath, ['--expose-gc', '--max-semi-space-size=512', '--import', 'tsx', '--input-type=module', '-e', script], { cwd: root, encoding: 'utf8' });
    const { growth } = JSON.parse(out.trim().split('\n').pop()!);
    // measured ~120 B per run: V8's 16-byte boxes of doubles passed across calls, not objects; the bound, 256 B,
    // is below one 16-byte object per bone (40 bones: 640 B), let alone a matrix or a typed array per bone
    expect(growth / 10000).toBeLessThan(256);
  });
});
