// `elastic-ffd inspect`: through the CLI dispatcher, on a real model and on
// the built-in character; the printed JSON is checked against stats.json and
// the suggested rig must be a valid rig file for the model.
import { describe, expect, it, vi, afterEach } from 'vitest';
import { mkdtempSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { captureCli } from '../helpers/cli.ts';
import { boneTree, compactJson, inspectCharacter, reachesTarget, TARGET_CHECK } from '../../cli/commands/inspect.ts';
import { BUILTIN_RIG, createBuiltinCharacter } from '../../src/core/builtin/index.ts';
import { Character } from '../../src/core/character/index.ts';
import { runScenario } from '../../src/core/character/scenario.ts';
import { autoRig } from '../../src/core/rig/autorig.ts';
import type { CharacterModel } from '../../src/core/model.ts';
import type { RigDesc } from '../../src/core/rig/types.ts';
import { parseRig } from '../../src/core/rig/rigfile.ts';
import { loadGltf } from '../../src/io/gltf.ts';
import { HAVE_MODELS, modelPath, modelStats } from '../io/models.ts';

const capture = (argv: string[]) => captureCli(argv);

afterEach(() => vi.restoreAllMocks());

describe('inspect', () => {
  it.skipIf(!HAVE_MODELS)('prints a glTF model as JSON: counts of stats.json, the bone tree, a rig that parses', async () => {
    const s = modelStats().find((x) => x.file === 'CesiumMan.glb')!;
    const { code, out } = await capture(['inspect', modelPath('CesiumMan.glb'), '--json']);
    expect(code).toBe(0);
    const r = JSON.parse(out);
    expect(r.report).toMatchObject({ vertices: s.vertices, triangles: s.triangles, joints: s.uniqueJoints, meshes: s.meshes, skins: s.skins });
    expect(r.bones.length).toBe(s.uniqueJoints);
    expect(r.bones.reduce((a: number, b: { vertices: number }) => a + b.vertices, 0)).toBe(s.vertices);
    expect(r.rigSource).toBe('auto');
    expect(r.found.some((f: string) => f.startsWith('arm.L'))).toBe(true);
    const { model } = await loadGltf(modelPath('CesiumMan.glb'));
    expect(parseRig(r.rig, model.skeleton, 'suggested')).toEqual(r.rig);
    // one line per lattice of the rig; each deforms exactly the vertices with weight on its bone
    expect(r.lattices.map((l: { bone: string }) => l.bone)).toEqual(r.rig.lattices.map((l: { bone: string }) => l.bone));
    for (const l of r.lattices) {
      const b = model.skeleton.names.indexOf(l.bone);
      let n = 0;
      for (let v = 0; v < model.mesh.positions.length / 3; v++) {
        let w = 0;
        for (let k = 0; k < 8; k++) if (model.mesh.joints[v * 8 + k] === b) w += model.mesh.weights[v * 8 + k];
        if (w > 0 && w >= r.rig.lattices.find((x: { bone: string }) => x.bone === l.bone).selection.threshold) n++;
      }
      expect(l.vertices).toBe(n);
      expect(n).toBeGreaterThan(0);
    }
  });

  it.skipIf(!HAVE_MODELS)('prints text: meshes with vertex ranges, the tree, warnings, found limbs, the suggested rig', async () => {
    const { code, out } = await capture(['inspect', modelPath('RobotExpressive.glb')]);
    expect(code).toBe(0);
    expect(out).toMatch(/14 mesh\(es\), 19 primitive\(s\), 2 skin\(s\); loaded 43 joints, 7214 vertices, 3237 triangles/);
    expect(out).toMatch(/meshes\[5\] 'Arm\.L'\.primitives\[0\]  node 'Arm\.L'  rigid on 'UpperArm\.L'  vertices 3950\.\.4245 \(296\)/);
    expect(out).toMatch(/│  │        ├─ Shoulder\.L/);
    expect(out).toMatch(/morph targets: ignored/);
    expect(out).toMatch(/arm\.R: by name: Abdomen > Torso > Shoulder\.R > UpperArm\.R > LowerArm\.R > Palm2\.R/);
    const json = out.slice(out.indexOf('suggested rig description'));
    expect(JSON.parse(json.slice(json.indexOf('{'))).limbs.length).toBe(2);
  });

  it('inspects the built-in character by default, with its own rig', async () => {
    const { code, out } = await capture(['inspect', '--json']);
    expect(code).toBe(0);
    const r = JSON.parse(out);
    expect(r.source).toBe('built-in character');
    expect(r.rigSource).toBe('builtin');
    expect(r.rig).toEqual(JSON.parse(JSON.stringify(BUILTIN_RIG)));
    expect(r.found.some((f: string) => /^arm\.L: by name/.test(f))).toBe(true);
    const text = await capture(['inspect', '--builtin']);
    expect(text.out).toMatch(/built-in character 'builtin': 19 bones/);
  });

  it.skipIf(!HAVE_MODELS)('lists the clips of a glTF file, in text and in --json, against the file read with gltf-transform', async () => {
    const { NodeIO } = await import('@gltf-transform/core');
    const doc = await new NodeIO().read(modelPath('RobotExpressive.glb'));
    const anims = doc.getRoot().listAnimations();
    const { code, out } = await capture(['inspect', modelPath('RobotExpressive.glb'), '--json']);
    expect(code).toBe(0);
    const r = JSON.parse(out);
    expect(r.clips.map((c: { name: string }) => c.name)).toEqual(anims.map((a) => a.getName()));
    // README of the models: Dance 3.33 s, Wave 1.83 s, 14 clips
    expect(r.clips.length).toBe(14);
    expect(r.clips.find((c: { name: string }) => c.name === 'Dance').duration).toBeCloseTo(3.333, 3);
    expect(r.clips.find((c: { name: string }) => c.name === 'Wave').duration).toBeCloseTo(1.833, 3);
    anims.forEach((a, i) => {
      const joints = a.listChannels().filter((c) => c.getTargetPath() !== 'weights');
      const c = r.clips[i];
      expect(c.index).toBe(i);
      expect(c.channels).toBe(joints.length); // every joint channel; the Head's morph weights are not a joint channel
      expect([...c.joints].sort()).toEqual([...new Set(joints.map((ch) => ch.getTargetNode()!.getName()))].sort());
      expect(c.interpolations).toEqual(['LINEAR']);
    });
    const text = await capture(['inspect', modelPath('RobotExpressive.glb')]);
    expect(text.out).toMatch(/^clips \(14\):$/m);
    expect(text.out).toMatch(/^ +12 Wave +1\.833 s +17 channels \(LINEAR\) +17 joints: Body, Head, Shoulder\.R, UpperArm\.R/m);
    const cesium = await inspectCharacter(modelPath('CesiumMan.glb'));
    expect(cesium.clips).toMatchObject([{ index: 0, name: 'clip0', channels: 57, interpolations: ['LINEAR'] }]);
    expect(cesium.clips[0].joints.length).toBe(19);
  });

  it('lists the built-in character\'s clips', async () => {
    const r = await inspectCharacter(null);
    expect(r.clips.map((c) => [c.name, c.duration])).toEqual([['idle', 4], ['walk', 1], ['wave', 2]]);
    expect(r.clips[2].joints).toContain('forearm.R');
    const text = await capture(['inspect', '--builtin']);
    expect(text.out).toMatch(/^clips \(3\):\n +0 idle +4\.000 s/m);
  });

  it('checks a rig file given with --rig', async () => {
    const dir = mkdtempSync(join(tmpdir(), 'effd-inspect-'));
    try {
      const rigPath = join(dir, 'rig.json');
      writeFileSync(rigPath, JSON.stringify({ limbs: [{ name: 'arm.L', chain: ['upperarm.L', 'forearm.L', 'hand.L'] }] }));
      const r = await inspectCharacter(null, { rig: rigPath });
      expect(r.rigSource).toBe(rigPath);
      expect(r.rig.lattices.map((l) => l.bone)).toEqual(['forearm.L']);
      writeFileSync(rigPath, JSON.stringify({ limbs: [{ name: 'arm.L', chain: ['upperarm.L', 'forearm.X'] }] }));
      const bad = await capture(['inspect', '--rig', rigPath]);
      expect(bad.code).toBe(1);
      expect(bad.err).toMatch(/rig\.json: limbs\[0\]\.chain\[1\]: unknown bone 'forearm\.X'/);
    } finally {
      rmSync(dir, { recursive: true, force: true });
    }
  });

  it('prints the rig checks: a vertex list covering the elbow half of the forearm (issue 12 probe)', async () => {
    const { Character } = await import('../../src/core/character/index.ts');
    const { createBuiltinCharacter } = await import('../../src/core/builtin/index.ts');
    const ch = new Character(createBuiltinCharacter(), BUILTIN_RIG);
    const lat = ch.lattices.find((l) => l.boneName === 'forearm.L')!;
    const half = Array.from(lat.selection.indices).filter((v) => lat.vertexTau(v) < 0.5);
    const dir = mkdtempSync(join(tmpdir(), 'effd-check-'));
    try {
      writeFileSync(join(dir, 'half.json'), JSON.stringify({ bone: 'forearm.L', vertices: half }));
      const rig = { ...BUILTIN_RIG, lattices: BUILTIN_RIG.lattices.map((l) => (l.bone === 'forearm.L' ? { ...l, selection: { mode: 'list', file: 'half.json' } } : l)) };
      writeFileSync(join(dir, 'rig.json'), JSON.stringify(rig));
      const text = await capture(['inspect', '--rig', join(dir, 'rig.json')]);
      expect(text.code).toBe(0);
      const i = BUILTIN_RIG.lattices.findIndex((l) => l.bone === 'forearm.L');
      expect(text.out).toMatch(new RegExp(`rig checks:[\\s\\S]*rig\\.lattices\\[${i}\\]: the ${half.length} selected vertices of the lattice on 'forearm\\.L' do not reach the bone's tail`));
      const json = JSON.parse((await capture(['inspect', '--rig', join(dir, 'rig.json'), '--json'])).out);
      expect(json.rigWarnings.map((w: { code: string; where: string }) => `${w.where} ${w.code}`)).toContain(`rig.lattices[${i}] tail-outside-selection`);
      expect(json.rigWarnings.map((w: { code: string; where: string }) => `${w.where} ${w.code}`)).toContain(`rig.lattices[${i}].selection seam-cut`);
    } finally {
      rmSync(dir, { recursive: true, force: true });
    }
  });

  it('fails cleanly on bad input', async () => {
    expect((await capture(['inspect', 'a.glb', 'b.glb'])).code).toBe(2);
    expect((await capture(['inspect', '--builtin', 'a.glb'])).code).toBe(2);
    const missing = await capture(['inspect', join(tmpdir(), 'does-not-exist.glb')]);
    expect(missing.code).toBe(1);
    expect(missing.err).toMatch(/does-not-exist\.glb: cannot read the file/);
    expect((await capture(['inspect', 'model.obj'])).err).toMatch(/expected a \.glb or \.gltf file/);
  });

  // inspect's target checks run the reach scenario with cpuDeform: false (no skinning, no lattice FFD): sound
  // only while the hand, the stretch and the summary do not depend on the mesh. Checked on the built-in
  // character and the shared models, each limb, a target within reach and one beyond it.
  it('the reach scenario gives the same frames, bit for bit, without the CPU deform step (what inspect relies on)', async () => {
    const cases: [string, CharacterModel, RigDesc][] = [['built-in', createBuiltinCharacter(), BUILTIN_RIG]];
    if (HAVE_MODELS) for (const f of ['CesiumMan.glb', 'RiggedFigure.glb', 'RiggedSimple.glb']) { const { model } = await loadGltf(modelPath(f)); cases.push([f, model, autoRig(model).rig]); }
    let checked = 0;
    for (const [name, model, rig] of cases) {
      const probe = new Character(model, rig);
      probe.limbs.forEach((l, i) => {
        for (const far of [0.3, 1.5]) {
          const h = probe.handPosition([0, 0, 0], i), R = probe.restReach(i);
          const target: [number, number, number] = [h[0] + far * R, h[1] + 0.1 * R, h[2] + 0.5 * R];
          const run = (cpuDeform: boolean) => runScenario(new Character(model, rig, { cpuDeform }), { limb: l.name, target, hold: 1, duration: 1.5, fps: 30 });
          const a = run(true), b = run(false);
          expect(b.frames, `${name} ${l.name} ${far}`).toEqual(a.frames);
          expect(b.summary, `${name} ${l.name} ${far}`).toEqual(a.summary);
          checked++;
        }
      });
    }
    expect(checked).toBeGreaterThanOrEqual(4);
  });

  // inspect's stretch-target check stops at the first frame that settles `summary.reached`: it must give
  // the whole scenario's answer. Targets swept from well within reach to well beyond it (the answer flips
  // on the way), on one character reset between runs as inspect does, against a new character's full run.
  it('the early-stopping reach check gives the full scenario\'s summary.reached, on both sides of the reach', async () => {
    const cases: [string, CharacterModel, RigDesc][] = [['built-in', createBuiltinCharacter(), BUILTIN_RIG]];
    if (HAVE_MODELS) for (const f of ['CesiumMan.glb', 'RiggedSimple.glb']) { const { model } = await loadGltf(modelPath(f)); cases.push([f, model, autoRig(model).rig]); }
    let reached = 0, missed = 0;
    for (const [name, model, rig] of cases) {
      const ch = new Character(model, rig, { cpuDeform: false });
      ch.limbs.forEach((l, i) => {
        const root = ch.chainRoot([0, 0, 0], i), h = ch.handPosition([0, 0, 0], i);
        const d = [h[0] - root[0], h[1] - root[1], h[2] - root[2]], n = Math.hypot(d[0], d[1], d[2]);
        for (let k = 0; k <= 12; k++) {
          const dist = 0.6 * ch.restReach(i) + (k / 12) * (1.5 * ch.maxReach(i) - 0.6 * ch.restReach(i));
          const target: [number, number, number] = [root[0] + (dist * d[0]) / n, root[1] + (dist * d[1]) / n + 0.05 * n, root[2] + (dist * d[2]) / n];
          const full = runScenario(new Character(model, rig, { cpuDeform: false }), { limb: l.name, target, ...TARGET_CHECK }).summary.reached;
          ch.reset();
          ch.simTime = 0;
          expect(reachesTarget(ch, l.name, target), `${name} ${l.name} ${dist}`).toBe(full);
          if (full) reached++; else missed++;
        }
      });
    }
    expect(reached).toBeGreaterThan(4);
    expect(missed).toBeGreaterThan(4);
  });

  // inspect's rig checks deform the character it built for the listing as their probe (rigWarnings'
  // inPlace) instead of a copy: the warnings must be the copy's, and the character must be left as a new
  // one (the suggested targets read it and run the reach checks on it). The half-forearm vertex list
  // (issue 12) gives warnings that come from the probe (seam-cut); the shared models their auto rigs.
  it('the rig checks probing the character in place give the probe copy\'s warnings and leave it as new', async () => {
    const b = createBuiltinCharacter();
    const lat = new Character(b, BUILTIN_RIG).lattices.find((l) => l.boneName === 'forearm.L')!;
    const half = Array.from(lat.selection.indices).filter((v) => lat.vertexTau(v) < 0.5);
    const halfRig: RigDesc = { ...BUILTIN_RIG, lattices: BUILTIN_RIG.lattices.map((l) => (l.bone === 'forearm.L' ? { ...l, selection: { mode: 'list' as const } } : l)) };
    const cases: [string, CharacterModel, RigDesc, Map<string, ArrayLike<number>>][] = [
      ['built-in', b, BUILTIN_RIG, new Map()], ['built-in, half forearm', b, halfRig, new Map([['forearm.L', half]])],
    ];
    if (HAVE_MODELS) for (const f of ['CesiumMan.glb', 'RiggedFigure.glb', 'RiggedSimple.glb', 'BrainStem.glb', 'RobotExpressive.glb', 'SimpleSkin.glb']) { const { model } = await loadGltf(modelPath(f)); cases.push([f, model, autoRig(model).rig, new Map()]); }
    let seams = 0;
    for (const [name, model, rig, lists] of cases) {
      const copy = new Character(model, rig, { cpuDeform: false }, lists).rigWarnings();
      const ch = new Character(model, rig, { cpuDeform: false }, lists);
      expect(ch.rigWarnings(undefined, true), name).toEqual(copy);
      seams += copy.filter((w) => w.code === 'seam-cut').length;
      // left as new: what suggestTargets reads, and a reach scenario's frames
      const fresh = new Character(model, rig, { cpuDeform: false }, lists);
      ch.limbs.forEach((l, i) => {
        expect(ch.handPosition([0, 0, 0], i), `${name} ${l.name}`).toEqual(fresh.handPosition([0, 0, 0], i));
        expect(ch.chainRoot([0, 0, 0], i), `${name} ${l.name}`).toEqual(fresh.chainRoot([0, 0, 0], i));
        const h = fresh.handPosition([0, 0, 0], i), R = fresh.restReach(i);
        const target: [number, number, number] = [h[0] + 0.3 * R, h[1] + 0.1 * R, h[2] + 0.5 * R];
        if (i === 0) expect(runScenario(ch, { limb: l.name, target, ...TARGET_CHECK }).frames, `${name} ${l.name}`).toEqual(runScenario(fresh, { limb: l.name, target, ...TARGET_CHECK }).frames);
      });
    }
    expect(seams).toBeGreaterThan(0);
  });

  it('draws a tree and keeps short arrays on one line', () => {
    const lines = boneTree([
      { index: 0, name: 'a', parent: -1, depth: 0, vertices: 1, position: [0, 0, 0] },
      { index: 1, name: 'b', parent: 0, depth: 1, vertices: 2, position: [0, 1, 0] },
      { index: 2, name: 'c', parent: 1, depth: 2, vertices: 3, position: [0, 2, 0] },
      { index: 3, name: 'd', parent: 0, depth: 1, vertices: 4, position: [1, 0, 0] },
    ]);
    expect(lines.map((l) => l.slice(2).replace(/\s+\d+ verts.*$/, ''))).toEqual(['a', '├─ b', '│  └─ c', '└─ d']);
    const obj = { a: [1, 2], b: [{ c: 'x' }] };
    expect(JSON.parse(compactJson(obj))).toEqual(obj);
    expect(compactJson(obj)).toContain('"a": [1, 2]');
  });
});
