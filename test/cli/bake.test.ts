// `elastic-ffd bake` through the CLI dispatcher (in-process) and once as a
// real process: the written file validates and matches the printed summary;
// every bad input gives a clear error, exit code 1 and no file at all (not
// even a temporary one); the progress bar draws on a terminal only.
import { describe, expect, it, vi, beforeAll, afterAll, afterEach } from 'vitest';
import { execFile } from 'node:child_process';
import { existsSync, mkdirSync, mkdtempSync, readdirSync, readFileSync, rmSync, statSync, writeFileSync } from 'node:fs';
import { createRequire } from 'node:module';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { promisify } from 'node:util';
import { Document, NodeIO } from '@gltf-transform/core';
import { captureCli } from '../helpers/cli.ts';
import { createProgress } from '../../cli/progress.ts';
import { BUILTIN_RIG, createBuiltinCharacter } from '../../src/core/builtin/index.ts';
import { bakeToGLB } from '../../src/bake/bake.ts';

interface ValidatorReport { issues: { numErrors: number; numWarnings: number } }
const { validateBytes } = createRequire(import.meta.url)('gltf-validator') as { validateBytes(data: Uint8Array): Promise<ValidatorReport> };

const repoRoot = join(import.meta.dirname, '..', '..');

const capture = (argv: string[]) => captureCli(argv);

let base: string; // secret.bin lives here, outside the model folder
let dir: string; // inputs and outputs
let input: string; // a valid skinned .glb (a bake of the built-in character at rest)
beforeAll(async () => {
  base = mkdtempSync(join(tmpdir(), 'effd-bake-'));
  dir = join(base, 'work');
  mkdirSync(dir);
  writeFileSync(join(base, 'secret.bin'), new Uint8Array(96));
  const glb = await bakeToGLB({ model: createBuiltinCharacter(), rig: BUILTIN_RIG }, { target: [0.5, 1, 0.3], limb: null, hold: 0, duration: 0, fps: 10 });
  input = join(dir, 'input.glb');
  writeFileSync(input, glb);
  writeFileSync(join(dir, 'truncated.glb'), glb.subarray(0, Math.floor(glb.length / 2)));
  writeFileSync(join(dir, 'not-gltf.glb'), 'hello, I am not a glTF file\n');
  // a .gltf whose buffer is outside its folder
  writeFileSync(join(dir, 'escape.gltf'), JSON.stringify({
    asset: { version: '2.0' }, buffers: [{ uri: '../secret.bin', byteLength: 96 }],
  }));
  // a mesh without a skin
  const doc = new Document();
  const buf = doc.createBuffer();
  const pos = doc.createAccessor().setType('VEC3').setArray(new Float32Array([0, 0, 0, 1, 0, 0, 0, 1, 0])).setBuffer(buf);
  const mesh = doc.createMesh('tri').addPrimitive(doc.createPrimitive().setAttribute('POSITION', pos));
  doc.createScene().addChild(doc.createNode('tri').setMesh(mesh));
  writeFileSync(join(dir, 'no-skin.glb'), await new NodeIO().writeBinary(doc));
  writeFileSync(join(dir, 'bad-rig.json'), JSON.stringify({ limbs: [], lattices: [{ bone: 'no-such-bone' }] }));
});
afterAll(() => { rmSync(base, { recursive: true, force: true }); });
afterEach(() => vi.restoreAllMocks());

const REACH = ['--reach', '0.8,1.2,0.3'];
const SHORT = ['--duration', '1', '--hold', '0.5', '--fps', '10'];

describe('elastic-ffd bake: output', () => {
  it('bakes the built-in character (the default) to a .glb that validates; the summary line matches the file; quiet when piped', async () => {
    const out = join(dir, 'builtin.glb');
    const r = await capture(['bake', ...REACH, ...SHORT, '-o', out]);
    expect(r.err).toBe('');
    expect(r.code).toBe(0);
    expect(r.stderrWrites).toBe(0); // not a TTY under the test runner: no progress bar
    const bytes = readFileSync(out);
    const m = /built-in character, arm\.[LR]: (?:reached|did not reach) the target .*; 11 frames, 19 joints, (\d+) morph targets .*; ([\d,]+) bytes to /.exec(r.out);
    expect(m, r.out).not.toBeNull();
    expect(Number(m![2].replace(/,/g, ''))).toBe(bytes.length);
    expect(Number(m![1])).toBeGreaterThan(0);
    expect((await validateBytes(new Uint8Array(bytes))).issues.numErrors).toBe(0);
    const doc = await new NodeIO().readBinary(new Uint8Array(bytes));
    expect(doc.getRoot().listAnimations()[0].listSamplers()[0].getInput()!.getCount()).toBe(11);
  });

  it('--clip walk --clip-time 0.5: the reach on the walk, then the model\'s three clips unchanged, by name; validates', async () => {
    const out = join(dir, 'walk.glb');
    const r = await capture(['bake', ...REACH, ...SHORT, '--clip', 'walk', '--clip-time', '0.5', '-o', out]);
    expect(r.err).toBe('');
    expect(r.code).toBe(0);
    expect(r.out).toMatch(/arm\.[LR] on clip "walk": /);
    const bytes = new Uint8Array(readFileSync(out));
    expect((await validateBytes(bytes)).issues.numErrors).toBe(0);
    const doc = await new NodeIO().readBinary(bytes);
    const anims = doc.getRoot().listAnimations();
    expect(anims.map((a) => a.getName())).toEqual(['reach', 'idle', 'walk', 'wave']);
    const { createBuiltinCharacter } = await import('../../src/core/builtin/index.ts');
    const walk = createBuiltinCharacter().clips!.find((c) => c.name === 'walk')!;
    const baked = anims[2];
    expect(baked.listChannels().length).toBe(walk.channels.length);
    baked.listChannels().forEach((c, k) => {
      expect(Array.from(c.getSampler()!.getInput()!.getArray()!)).toEqual(Array.from(walk.channels[k].times));
      expect(Array.from(c.getSampler()!.getOutput()!.getArray()!)).toEqual(Array.from(walk.channels[k].values));
    });
  });

  it('writes a single-file .gltf (data embedded) that validates, and --json gives the stats', async () => {
    const out = join(dir, 'builtin.gltf');
    const r = await capture(['bake', '--builtin', ...REACH, ...SHORT, '-o', out, '--json']);
    expect(r.code).toBe(0);
    const j = JSON.parse(r.out);
    const bytes = readFileSync(out);
    expect(j.bytes).toBe(bytes.length);
    expect(j.stats.frames).toBe(11);
    expect(j.summary.limb).toMatch(/^arm\./);
    const json = JSON.parse(bytes.toString('utf8'));
    expect(json.buffers.every((b: { uri: string }) => b.uri.startsWith('data:application/octet-stream;base64,'))).toBe(true);
    expect((await validateBytes(new Uint8Array(bytes))).issues.numErrors).toBe(0);
    expect(readdirSync(dir).some((f) => f.endsWith('.tmp'))).toBe(false);
  });

  it('bakes a glTF file (auto-rigged) and says what it found', async () => {
    const out = join(dir, 'from-glb.glb');
    const r = await capture(['bake', input, ...REACH, ...SHORT, '--no-normals', '-o', out]);
    expect(r.code).toBe(0);
    expect(r.out).toMatch(/rig: auto-rigged/);
    expect(r.out).toMatch(/input, arm\.[LR]: /);
    const doc = await new NodeIO().readBinary(new Uint8Array(readFileSync(out)));
    const target = doc.getRoot().listMeshes()[0].listPrimitives()[0].listTargets()[0];
    expect(target.listSemantics()).toEqual(['POSITION']);
  });
});

describe('elastic-ffd bake: bad input leaves no file', () => {
  const cases: [string, () => string[], RegExp][] = [
    ['missing -o', () => ['bake', ...REACH], /-o: is required/],
    ['an output that is not .glb/.gltf', () => ['bake', ...REACH, '-o', join(dir, 'out.obj')], /expected a \.glb or \.gltf/],
    ['a non-finite --reach (NaN)', () => ['bake', '--reach', 'NaN,1,0', '-o', join(dir, 'out.glb')], /--reach: expected three finite numbers/],
    ['a non-finite --reach (Infinity)', () => ['bake', '--reach', '1,Infinity,0', '-o', join(dir, 'out.glb')], /--reach: expected three finite numbers/],
    ['a negative --hold', () => ['bake', ...REACH, '--hold=-1', '-o', join(dir, 'out.glb')], /--hold: expected a finite number >= 0 \(s\), got/],
    ['a negative --duration', () => ['bake', ...REACH, '--duration=-2', '-o', join(dir, 'out.glb')], /--duration: expected a finite number >= 0 \(s\), got/],
    // without '=': the dispatcher joins a flag and a negative number
    ['a negative --duration written as two words', () => ['bake', ...REACH, '--duration', '-2', '-o', join(dir, 'out.glb')], /--duration: expected a finite number >= 0 \(s\), got/],
    ['not a glTF', () => ['bake', join(dir, 'not-gltf.glb'), ...REACH, '-o', join(dir, 'out.glb')], /not a glTF file/],
    ['a truncated file', () => ['bake', join(dir, 'truncated.glb'), ...REACH, '-o', join(dir, 'out.glb')], /truncated GLB/],
    ['a buffer URI outside the folder', () => ['bake', join(dir, 'escape.gltf'), ...REACH, '-o', join(dir, 'out.glb')], /refused URI '\.\.\/secret\.bin'.*outside the file's folder/],
    ['no skin', () => ['bake', join(dir, 'no-skin.glb'), ...REACH, '-o', join(dir, 'out.glb')], /no skinned mesh/],
    ['a rig naming a bone that is not there (glTF)', () => ['bake', input, '--rig', join(dir, 'bad-rig.json'), ...REACH, '-o', join(dir, 'out.glb')], /no-such-bone/],
    ['a rig naming a bone that is not there (built-in)', () => ['bake', '--builtin', '--rig', join(dir, 'bad-rig.json'), ...REACH, '-o', join(dir, 'out.glb')], /no-such-bone/],
    ['an unknown limb', () => ['bake', ...REACH, '--limb', 'tail', ...SHORT, '-o', join(dir, 'out.glb')], /unknown limb "tail"/],
    ['an unknown clip: refused with the valid ones', () => ['bake', ...REACH, '--clip', 'moonwalk', ...SHORT, '-o', join(dir, 'out.glb')], /--clip: no clip named "moonwalk" \(clips: 0 "idle", 1 "walk", 2 "wave"\)/],
    ['a clip index out of range', () => ['bake', ...REACH, '--clip', '7', ...SHORT, '-o', join(dir, 'out.glb')], /--clip: no clip named "7" \(clips: 0 "idle"/],
    ['a non-finite --clip-time', () => ['bake', ...REACH, '--clip', 'walk', '--clip-time', 'soon', ...SHORT, '-o', join(dir, 'out.glb')], /--clip-time: expected a finite number, got 'soon'/],
  ];
  for (const [what, argv, message] of cases) {
    it(what, async () => {
      const before = readdirSync(dir).sort();
      const r = await capture(argv());
      expect(r.code).toBe(1);
      expect(r.err).toMatch(/^elastic-ffd bake: /);
      expect(r.err).toMatch(message);
      expect(readdirSync(dir).sort()).toEqual(before);
      expect(existsSync(join(dir, 'out.glb'))).toBe(false);
    });
  }
});

describe('progress bar (cli/progress.ts)', () => {
  it('draws in place on a terminal, throttled, always showing the last step, and erases itself', () => {
    const writes: string[] = [];
    let now = 0;
    const p = createProgress({ isTTY: true, columns: 100, write: (s: string) => writes.push(s) }, { now: () => now, intervalMs: 100, width: 10 });
    expect(p.active).toBe(true);
    p.update('simulating', 1, 4);
    now = 50; p.update('simulating', 2, 4); // throttled
    now = 200; p.update('simulating', 3, 4);
    now = 210; p.update('simulating', 4, 4); // the last step is always drawn
    expect(writes).toEqual([
      '\r[###-------]  25% simulating 1/4\x1b[K',
      '\r[########--]  75% simulating 3/4\x1b[K',
      '\r[##########] 100% simulating 4/4\x1b[K',
    ]);
    p.done();
    expect(writes[writes.length - 1]).toBe('\r\x1b[K');
  });

  it('writes nothing when the stream is not a terminal', () => {
    const writes: string[] = [];
    const p = createProgress({ isTTY: false, write: (s: string) => writes.push(s) });
    expect(p.active).toBe(false);
    p.update('simulating', 1, 2); p.update('simulating', 2, 2); p.done();
    expect(writes).toEqual([]);
  });
});

describe('elastic-ffd bake as a process', () => {
  it('runs from bin/, piped: the summary on stdout, nothing on stderr, exit 0', async () => {
    const out = join(dir, 'process.glb');
    const { stdout, stderr } = await promisify(execFile)(process.execPath, [join(repoRoot, 'bin', 'elastic-ffd.mjs'), 'bake', ...REACH, '--duration', '0.5', '--fps', '10', '-o', out], { cwd: repoRoot });
    expect(stderr).toBe('');
    expect(stdout).toMatch(/6 frames, 19 joints/);
    expect(statSync(out).size).toBeGreaterThan(1000);
  }, 30_000);
});
