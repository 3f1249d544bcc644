// glTF loading on the real test characters: the counts are checked against
// shared/models/stats.json (counted independently with gltf-transform), the
// rest pose against three.js's rest bounding boxes recorded there, and the
// bind-space positions vertex by vertex against the raw accessors of the file
// transformed by the mesh nodes' world matrices (read here with gltf-transform
// directly).
import { describe, expect, it } from 'vitest';
import { NodeIO } from '@gltf-transform/core';
import { mat4 } from '../../src/core/math/index.ts';
import { loadGltf } from '../../src/io/gltf.ts';
import { HAVE_MODELS, bbox, modelPath, modelStats, restWorlds, skinAtRest } from './models.ts';

const stats = modelStats();

describe.skipIf(!HAVE_MODELS)('loading the real test characters', () => {
  for (const s of stats) {
    describe(s.file, () => {
      const loaded = loadGltf(modelPath(s.file));

      it('has the vertex, triangle, joint, mesh and skin counts of stats.json', async () => {
        const { model, report } = await loaded;
        expect(model.mesh.positions.length / 3).toBe(s.vertices);
        expect(model.mesh.indices.length / 3).toBe(s.triangles);
        expect(model.skeleton.names.length).toBe(s.uniqueJoints);
        expect(report).toMatchObject({ vertices: s.vertices, triangles: s.triangles, joints: s.uniqueJoints, meshes: s.meshes, primitives: s.primitives, skins: s.skins });
        expect(report.skipped).toEqual([]);
        expect(report.parts.reduce((a, p) => a + p.vertexCount, 0)).toBe(s.vertices);
      });

      it('is a well-formed model: depth-first bones, unique names, indices in range, unit normals', async () => {
        const { model } = await loaded;
        const { parents, names } = model.skeleton;
        for (let i = 0; i < parents.length; i++) expect(parents[i]).toBeLessThan(i);
        expect(new Set(names).size).toBe(names.length);
        const nv = model.mesh.positions.length / 3;
        let maxIndex = 0;
        for (const i of model.mesh.indices) maxIndex = Math.max(maxIndex, i);
        expect(maxIndex).toBeLessThan(nv);
        let worstNormal = 0;
        for (let v = 0; v < nv; v++) {
          const l = Math.hypot(model.mesh.normals[v * 3], model.mesh.normals[v * 3 + 1], model.mesh.normals[v * 3 + 2]);
          worstNormal = Math.max(worstNormal, Math.abs(l - 1));
        }
        expect(worstNormal).toBeLessThan(1e-5);
        // groups tile the index buffer, one per source primitive
        let at = 0;
        for (const g of model.mesh.groups!) { expect(g.start).toBe(at); at += g.count; }
        expect(at).toBe(model.mesh.indices.length);
        expect(model.mesh.groups!.length).toBe(s.primitives);
      });

      it('has normalised weights (each vertex sums to 1, on joints that exist)', async () => {
        const { model } = await loaded;
        const { joints, weights } = model.mesh;
        const B = model.skeleton.names.length;
        let worst = 0, influences = 0, maxJoint = 0;
        for (let v = 0; v < weights.length / 8; v++) {
          let sum = 0, nz = 0;
          for (let k = 0; k < 8; k++) { sum += weights[v * 8 + k]; if (weights[v * 8 + k] > 0) nz++; maxJoint = Math.max(maxJoint, joints[v * 8 + k]); }
          worst = Math.max(worst, Math.abs(sum - 1));
          influences = Math.max(influences, nz);
        }
        expect(worst).toBeLessThan(1e-6);
        expect(maxJoint).toBeLessThan(B);
        expect(influences).toBeLessThanOrEqual(Math.max(1, s.maxInfluencesPerVertex));
      });

      it.skipIf(!s.threejs)("skins at rest to three.js's rest-pose bounding box", async () => {
        const { model } = await loaded;
        const box = bbox(skinAtRest(model));
        const want = s.threejs!.restPoseBox;
        const tol = 1e-3 * Math.max(...want.size) + 1e-4;
        for (let k = 0; k < 3; k++) {
          expect(Math.abs(box.min[k] - want.min[k])).toBeLessThan(tol);
          expect(Math.abs(box.max[k] - want.max[k])).toBeLessThan(tol);
        }
      });

      // Where the file's bind pose is its rest pose (W_j * IBM_j is the mesh node's world matrix for
      // every joint: checked by hand for these three), skinning at rest must give back the stored mesh
      // placed by its node. RiggedSimple, SimpleSkin and RobotExpressive's hands are bound in another
      // pose than their rest pose; for RobotExpressive the rigid parts are still checked (their bind
      // space is made by the loader from the rest pose).
      const bindIsRest = ['CesiumMan.glb', 'RiggedFigure.glb', 'BrainStem.glb'].includes(s.file);
      it.skipIf(!bindIsRest && s.file !== 'RobotExpressive.glb')('skins at rest to the mesh as stored, placed by its node (bind pose == rest pose)', async () => {
        const { model, report } = await loaded;
        const rest = skinAtRest(model);
        const doc = await new NodeIO().read(modelPath(s.file));
        const root = doc.getRoot();
        const size = Math.max(...s.threejs!.restPoseBox.size);
        const p = new Float64Array(3);
        let worst = 0;
        let checked = 0;
        for (const part of report.parts) {
          if (part.skin >= 0 && !bindIsRest) continue;
          checked += part.vertexCount;
          const mesh = root.listMeshes()[part.mesh];
          const node = root.listNodes().find((n) => n.getMesh() === mesh)!;
          const world = node.getWorldMatrix();
          const pos = mesh.listPrimitives()[part.primitive].getAttribute('POSITION')!;
          const el: number[] = [];
          for (let v = 0; v < part.vertexCount; v++) {
            pos.getElement(v, el);
            p[0] = el[0]; p[1] = el[1]; p[2] = el[2];
            mat4.transformPoint(p, world, p);
            const o = (part.firstVertex + v) * 3;
            worst = Math.max(worst, Math.abs(rest[o] - p[0]), Math.abs(rest[o + 1] - p[1]), Math.abs(rest[o + 2] - p[2]));
          }
        }
        expect(checked).toBeGreaterThan(0);
        expect(worst).toBeLessThan(1e-5 * size);
      });

      it("reproduces the joints' world matrices of the file (non-joint nodes folded in, rootMatrix above)", async () => {
        const { model } = await loaded;
        const doc = await new NodeIO().read(modelPath(s.file));
        const skinJoints = new Map<string, number[]>();
        const nodes = doc.getRoot().listNodes();
        // the loader names unnamed joints joint_<node index>
        for (const skin of doc.getRoot().listSkins()) for (const j of skin.listJoints()) {
          skinJoints.set(j.getName() || `joint_${nodes.indexOf(j)}`, j.getWorldMatrix());
        }
        const W = restWorlds(model.skeleton);
        model.skeleton.names.forEach((name, b) => {
          const want = skinJoints.get(name)!;
          expect(want).toBeDefined();
          const scale = Math.max(1, ...want.map(Math.abs));
          // The files' float32 rotations are not exactly unit quaternions (BrainStem: |q| - 1 = 4.4e-6, with
          // scales of 1.00001 that shear the joints below): the loader keeps unit rotations, which is
          // exact up to that file precision.
          for (let k = 0; k < 16; k++) expect(Math.abs(W[b * 16 + k] - want[k])).toBeLessThan(2e-5 * scale);
        });
      });
    });
  }

  it('gives stable names to unnamed joints (BrainStem: joint_<node index>)', async () => {
    const { model, report } = await loadGltf(modelPath('BrainStem.glb'));
    expect(model.skeleton.names.every((n) => /^joint_\d+$/.test(n))).toBe(true);
    expect(report.warnings.some((w) => /18 unnamed joint/.test(w))).toBe(true);
  });

  it('merges the rigid meshes of RobotExpressive bound 100% to their bone and reports it', async () => {
    const { model, report } = await loadGltf(modelPath('RobotExpressive.glb'));
    const rigid = report.parts.filter((p) => p.skin < 0);
    expect(rigid.length).toBe(15);
    const arm = rigid.find((p) => p.node === 'Arm.L')!;
    expect(arm.bone).toBe('UpperArm.L');
    const b = model.skeleton.names.indexOf('UpperArm.L');
    for (let v = arm.firstVertex; v < arm.firstVertex + arm.vertexCount; v++) {
      expect(model.mesh.joints[v * 8]).toBe(b);
      expect(model.mesh.weights[v * 8]).toBe(1);
    }
    expect(report.warnings.some((w) => /without a skin hang from a bone/.test(w))).toBe(true);
    expect(report.warnings.some((w) => /morph targets/.test(w))).toBe(true);
    expect(report.warnings.some((w) => /752 vertex weight set/.test(w))).toBe(true);
    // every animation is a clip; the Head's morph-weight channels are reported as not used
    expect(model.clips!.map((c) => c.name)).toEqual(['Dance', 'Death', 'Idle', 'Jump', 'No', 'Punch', 'Running', 'Sitting', 'Standing', 'ThumbsUp', 'Walking', 'WalkJump', 'Wave', 'Yes']);
    expect(report.warnings.some((w) => /morph-target weights channels not used .* in 14 clip\(s\)/.test(w))).toBe(true);
  });

  it('loads SimpleSkin.gltf (embedded data: URIs) exactly as SimpleSkin.glb', async () => {
    const a = await loadGltf(modelPath('SimpleSkin.gltf'));
    const b = await loadGltf(modelPath('SimpleSkin.glb'));
    expect(Array.from(a.model.mesh.positions)).toEqual(Array.from(b.model.mesh.positions));
    expect(Array.from(a.model.mesh.weights)).toEqual(Array.from(b.model.mesh.weights));
    expect(Array.from(a.model.skeleton.inverseBindMatrices)).toEqual(Array.from(b.model.skeleton.inverseBindMatrices));
    expect(a.report.warnings.some((w) => /no normals: computed/.test(w))).toBe(true);
  });
});
