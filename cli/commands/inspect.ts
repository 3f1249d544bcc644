/**
 * `elastic-ffd inspect [model.glb | --builtin] [--json]`: what a character is
 * made of, and a rig description to start from. Prints the meshes (each merged
 * primitive and its vertex range: vertex-list files use these indices), the
 * skins, the bones as a tree with how many vertices each one mostly moves, the
 * loader's warnings and skipped parts, the model's animation clips (name,
 * duration, channels, animated joints), the limbs the auto-rigger found, and the
 * suggested rig JSON (copy it into a rig file, edit, pass it with --rig).
 * With `--rig rig.json` the given rig file is checked against the model
 * instead and printed with its defaults filled in.
 */
import { parseCommandArgs } from '../args.ts';
import { BUILTIN_RIG, createBuiltinCharacter, ElasticFFDError, type CharacterModel, MAX_INFLUENCES, autoRig, restJointPositions, type AutoRigOptions, type RigDesc, Character, type RigWarning, type LoadReport, clipBones, runScenario } from 'elastic-ffd/core';
import { loadGltf, readRigFile, GLTF_LIMITS } from 'elastic-ffd/io';
import { maxVerticesFromFlags } from './simulate.ts';

export const usage = `usage: elastic-ffd inspect [model.glb | model.gltf | --builtin] [options]

Prints the meshes, skins, bones (as a tree), vertex counts, the animation clips
(name, duration, channels, animated joints), the limbs found by the auto-rigger and a suggested rig description (JSON for a rig file).
With no file, inspects the built-in character.

options:
  --builtin        the built-in character (default when no file is given)
  --rig rig.json   check this rig file against the model and print it (defaults filled in)
  --legs           let the auto-rigger look for legs too
  --neck           ... and a neck
  --tail           ... and a tail
  --max-vertices n most vertices of a glTF model (default ${GLTF_LIMITS.maxVertices})
  --json           print everything as one JSON object`;

export interface BoneLine {
  index: number;
  name: string;
  parent: number;
  depth: number;
  /** Vertices whose largest skin weight is on this bone. */
  vertices: number;
  /** Rest joint position, world space (model units). */
  position: [number, number, number];
}

/** One line of lattice information: how many vertices a lattice deforms, its kind, degree and box. */
export interface LatticeInfo {
  bone: string;
  /** Vertices the lattice deforms (selected by its rule). */
  vertices: number;
  /** Free text: degree, box size, selection rule... */
  detail?: string;
}

/**
 * One `LatticeInfo` per lattice the character builds (the rig's, then those
 * added for elastic bones), and the rig checks' warnings, from a Character
 * built as at run time (its lattices fitted, its vertices selected).
 */
export function latticeInfo(model: CharacterModel, rig: RigDesc): { lattices: LatticeInfo[]; warnings: RigWarning[]; character: Character } {
  // cpuDeform: false: nothing here reads the mesh. The rig checks' seam test deforms this character as
  // its probe (rigWarnings' inPlace: it was built for this, nothing has run on it), instead of building a
  // second one (rigWarnings 11.8% -> 5.1% of the samples of 5 CPU profiles of inspect CesiumMan.glb),
  // and leaves it reset(); test/cli/inspect.test.ts compares the warnings with a probe copy's on the
  // built-in character and six shared models.
  const ch = new Character(model, rig, { cpuDeform: false });
  const lattices = ch.lattices.map((l) => {
    const d = l.volume.degree, sz = l.volume.size;
    return {
      bone: l.boneName,
      vertices: l.vertexCount,
      detail: `${l.elastic ? 'elastic' : 'jiggle'}, degree ${d.join('x')} (${(d[0] + 1) * (d[1] + 1) * (d[2] + 1)} control points), box ${Array.from(sz, (v) => v.toPrecision(3)).join(' x ')} (bone space)`,
    };
  });
  return { lattices, warnings: ch.rigWarnings(undefined, true), character: ch };
}

/** Suggested `--reach` targets for one limb (world space, model units). */
export interface LimbTargets {
  limb: string;
  /** Within plain reach: no stretch needed. */
  near: [number, number, number];
  /** Beyond the rest reach, within the maximum: the forearm stretches. */
  stretch: [number, number, number];
  /** Beyond the reach at full stretch: the limb reaches as far as it can and misses. */
  outOfReach: [number, number, number];
  /** Whether the reach scenario reached `stretch` (false: even a 10% stretch target was missed). */
  stretchReached: boolean;
}

/**
 * Directions (outward side, up, forward; the character faces +Z) and
 * distances of the suggested targets: near at 0.75 of the rest reach from the
 * limb's own root (the shoulder), stretch where a straight arm would need 40%
 * of the extra length maxStretch allows, out of reach at 1.3 x the full reach.
 * A character with a single limb (no arms: a strip, a tail) gets them along
 * the limb's rest direction instead: near is the rest hand moved sideways
 * (+Z) by a fifth of the reach, stretch and out of reach lie straight on.
 * The stretch target is moved closer until the reach scenario reaches it.
 * Measured by test/cli/inspect.test.ts with the reach scenario on the built-in
 * character and every shared model: near reaches without stretching, stretch
 * reaches with a stretch, out of reach misses.
 */
const TARGET_DIRS = { near: [0.45, -0.35, 0.82], stretch: [0.75, 0.05, 0.65], outOfReach: [0.35, 0.3, 0.9] } as const;

/**
 * One set of suggested targets per limb of `rig` on `model`. `built`: a Character of them at rest, never
 * updated (latticeInfo's), to read the limbs from and run the checks on instead of building one (it is
 * left as the last check leaves it).
 */
export function suggestTargets(model: CharacterModel, rig: RigDesc, vertexLists?: Map<string, ArrayLike<number>>, built?: Character): LimbTargets[] {
  // cpuDeform: false, here and in the checks: the skeleton, IK and lattices run, the mesh is not skinned
  // or deformed. The hand does not depend on the mesh (test/cli/inspect.test.ts checks the scenario's
  // frames are the same bits either way); the deform step was half of inspect's time on CesiumMan.
  const ch = built ?? new Character(model, rig, { cpuDeform: false }, vertexLists);
  const roots = ch.limbs.map((_, i) => ch.chainRoot([0, 0, 0], i));
  const midX = roots.reduce((a, r) => a + r[0], 0) / Math.max(1, roots.length);
  // three significant digits of the character's size (a limb's reach), not of each coordinate
  const scale = Math.max(...ch.limbs.map((_, i) => ch.restReach(i)), 1e-9);
  const step = 10 ** (Math.floor(Math.log10(scale)) - 2), digits = Math.max(0, -Math.floor(Math.log10(step)));
  const r = (x: number) => Number((Math.round(x / step) * step).toFixed(digits)) + 0;
  // The stretch target is checked with the reach scenario (hold 1.5 s at 30 fps,
  // ~45 updates): where the body's limits stop the limb short of a 40% stretch,
  // the target comes closer (30%, 20%, 10%) until it is reached.
  // Each check runs on this one character, reset() before it (and its simTime rewound, which a wind's
  // gusts follow): a reset character runs a scenario as a new one does, bit for bit
  // (test/core/character/reset.test.ts), without building one per check.
  // The scenario's summary says `reached` when the hand came within the tolerance in any held frame
  // (closest <= tolerance, src/core/character/scenario.ts), and every frame here is held: the first
  // such frame settles the answer, so the check stops there (onFrame throws), after ~11 of the 45
  // frames on every shared model, instead of running the rest (the scenarios were ~90 ms of the
  // ~500 ms of samples in a CPU profile of inspect CesiumMan.glb, 17:57 UTC).
  // test/cli/inspect.test.ts compares it with the whole scenario.
  const hands = ch.limbs.map((_, i) => ch.handPosition([0, 0, 0], i));
  const reaches = (limb: string, target: [number, number, number]) => {
    ch.reset();
    ch.simTime = 0;
    return reachesTarget(ch, limb, target);
  };
  return ch.limbs.map((l, i) => {
    const root = roots[i], hand = hands[i];
    const rest = ch.restReach(i), max = ch.maxReach(i), ms = ch.options.maxStretch;
    const elastic = ms > 1 ? (max - rest) / (ms - 1) : 0;
    // outward: away from the other limbs' roots, else the side the rest hand lies on
    const off = roots.length > 1 ? root[0] - midX : hand[0] - root[0];
    const side = off < 0 ? -1 : 1;
    const at = (d: readonly number[], dist: number): [number, number, number] => {
      const n = Math.hypot(d[0], d[1], d[2]);
      return [r(root[0] + (dist * side * d[0]) / n), r(root[1] + (dist * d[1]) / n), r(root[2] + (dist * d[2]) / n)];
    };
    if (roots.length === 1) {
      const d = [hand[0] - root[0], hand[1] - root[1], hand[2] - root[2]];
      const n = Math.hypot(d[0], d[1], d[2]) || 1;
      const along = (dist: number): [number, number, number] => [r(root[0] + (dist * d[0]) / n), r(root[1] + (dist * d[1]) / n), r(root[2] + (dist * d[2]) / n)];
      const found = [0.4, 0.3, 0.2, 0.1].map((f) => along(rest + f * (ms - 1) * elastic)).find((t) => reaches(l.name, t));
      return { limb: l.name, near: [r(hand[0]), r(hand[1]), r(hand[2] + 0.2 * rest)], stretch: found ?? along(rest + 0.4 * (ms - 1) * elastic), outOfReach: along(1.3 * max), stretchReached: !!found };
    }
    const found = [0.4, 0.3, 0.2, 0.1].map((f) => at(TARGET_DIRS.stretch, rest + f * (ms - 1) * elastic)).find((t) => reaches(l.name, t));
    return {
      limb: l.name,
      near: at(TARGET_DIRS.near, 0.75 * rest),
      stretch: found ?? at(TARGET_DIRS.stretch, rest + 0.4 * (ms - 1) * elastic),
      outOfReach: at(TARGET_DIRS.outOfReach, 1.3 * max),
      stretchReached: !!found,
    };
  });
}

/** The reach check of `suggestTargets`: its scenario (hold and duration 1.5 s at 30 fps, every frame held). */
export const TARGET_CHECK = { hold: 1.5, duration: 1.5, fps: 30 } as const;

class Reached extends Error {}

/**
 * Whether the reach scenario `TARGET_CHECK` on `ch` (from its current state)
 * reports `summary.reached`, run only up to the first frame that settles it.
 */
export function reachesTarget(ch: Character, limb: string, target: [number, number, number]): boolean {
  const tolerance = ch.options.reachedTolerance * ch.limbs[ch.limbIndex(limb, 'scenario.limb')].restReachLength;
  try {
    return runScenario(ch, { limb, target, ...TARGET_CHECK }, (f) => { if (f.target !== null && f.distance <= tolerance) throw new Reached(); }).summary.reached;
  } catch (e) {
    if (e instanceof Reached) return true;
    throw e;
  }
}

/** One animation clip of the model. */
export interface ClipLine {
  /** Index in the model's clips (what `--clip INDEX` takes). */
  index: number;
  name: string;
  /** Seconds. */
  duration: number;
  /** Channels (one per animated joint and path: translation, rotation, scale). */
  channels: number;
  /** Names of the joints the clip animates, in bone order. */
  joints: string[];
  /** Interpolations used, each once (STEP, LINEAR, CUBICSPLINE). */
  interpolations: string[];
  /** Key times, summed over channels. */
  keys: number;
}

export function clipLines(model: CharacterModel): ClipLine[] {
  return (model.clips ?? []).map((c, index) => ({
    index,
    name: c.name,
    duration: c.duration,
    channels: c.channels.length,
    joints: clipBones(c).map((b) => model.skeleton.names[b]),
    interpolations: [...new Set(c.channels.map((ch) => ch.interpolation))],
    keys: c.channels.reduce((a, ch) => a + ch.times.length, 0),
  }));
}

export interface InspectResult {
  name: string;
  source: string;
  vertices: number;
  triangles: number;
  report: LoadReport | null;
  bones: BoneLine[];
  /** The model's animation clips (glTF animations, the built-in character's clips). */
  clips: ClipLine[];
  found: string[];
  rig: RigDesc;
  /** 'auto' (auto-rigged), 'builtin' (the built-in character's rig) or the rig file's path. */
  rigSource: string;
  lattices: LatticeInfo[];
  /** The rig checks' warnings (src/core/rig/check.ts): the rig runs, but something will look wrong. */
  rigWarnings: RigWarning[];
  /** Suggested --reach targets per limb (simulate, bake). */
  targets: LimbTargets[];
}

/** Everything `inspect` prints, as data (the CLI formats it; tests read it). */
export async function inspectCharacter(file: string | null, opts: { rig?: string; auto?: Partial<AutoRigOptions>; maxVertices?: number } = {}): Promise<InspectResult> {
  let model: CharacterModel;
  let report: LoadReport | null = null;
  let builtinRig: RigDesc | null = null;
  if (file === null) {
    model = createBuiltinCharacter();
    builtinRig = BUILTIN_RIG;
  } else {
    ({ model, report } = await loadGltf(file, opts.maxVertices === undefined ? {} : { maxVertices: opts.maxVertices }));
  }
  const auto = autoRig(model, opts.auto);
  let rig: RigDesc, rigSource: string;
  if (opts.rig) {
    rig = await readRigFile(opts.rig, model.skeleton, model.mesh.positions.length / 3);
    rigSource = opts.rig;
  } else if (builtinRig) {
    rig = builtinRig;
    rigSource = 'builtin';
  } else {
    rig = auto.rig;
    rigSource = 'auto';
  }
  const built = latticeInfo(model, rig);
  return {
    name: model.name,
    source: file ?? 'built-in character',
    vertices: model.mesh.positions.length / 3,
    triangles: model.mesh.indices.length / 3,
    report,
    bones: boneLines(model),
    clips: clipLines(model),
    found: auto.found,
    rig,
    rigSource,
    lattices: built.lattices,
    rigWarnings: built.warnings,
    targets: suggestTargets(model, rig, undefined, built.character),
  };
}

export function boneLines(model: CharacterModel): BoneLine[] {
  const { names, parents } = model.skeleton;
  const counts = new Int32Array(names.length);
  const { joints, weights } = model.mesh;
  for (let v = 0; v < weights.length / MAX_INFLUENCES; v++) {
    let best = -1, bw = -1;
    for (let s = 0; s < MAX_INFLUENCES; s++) {
      const w = weights[v * MAX_INFLUENCES + s];
      if (w > bw) { bw = w; best = joints[v * MAX_INFLUENCES + s]; }
    }
    if (bw > 0) counts[best]++;
  }
  const P = restJointPositions(model.skeleton);
  const depth = new Int32Array(names.length);
  return names.map((name, i) => {
    depth[i] = parents[i] >= 0 ? depth[parents[i]] + 1 : 0;
    const r = (x: number) => Math.round(x * 1e4) / 1e4 + 0;
    return { index: i, name, parent: parents[i], depth: depth[i], vertices: counts[i], position: [r(P[i * 3]), r(P[i * 3 + 1]), r(P[i * 3 + 2])] };
  });
}

/** The bones as an indented tree (box-drawing characters). */
export function boneTree(bones: readonly BoneLine[]): string[] {
  const children: number[][] = bones.map(() => []);
  const roots: number[] = [];
  for (const b of bones) (b.parent >= 0 ? children[b.parent] : roots).push(b.index);
  const width = Math.max(...bones.map((b) => b.depth * 3 + b.name.length)) + 2;
  const lines: string[] = [];
  const walk = (i: number, prefix: string, last: boolean, top: boolean) => {
    const b = bones[i];
    const label = `${top ? '' : `${prefix}${last ? '└─ ' : '├─ '}`}${b.name}`;
    lines.push(`  ${label.padEnd(width)} ${String(b.vertices).padStart(6)} verts  at (${b.position.join(', ')})`);
    const ch = children[i];
    ch.forEach((c, k) => walk(c, top ? '' : `${prefix}${last ? '   ' : '│  '}`, k === ch.length - 1, false));
  };
  roots.forEach((r) => walk(r, '', true, true));
  return lines;
}

function formatText(r: InspectResult): string {
  const out: string[] = [];
  const rep = r.report;
  if (rep) {
    out.push(`${r.source}: ${rep.meshes} mesh(es), ${rep.primitives} primitive(s), ${rep.skins} skin(s); loaded ${rep.joints} joints, ${rep.vertices} vertices, ${rep.triangles} triangles`);
    out.push('', 'meshes (merged in this order; vertex-list files use these vertex indices):');
    for (const p of rep.parts) {
      const bind = p.skin >= 0 ? `skin ${p.skin}` : `rigid on '${p.bone}'`;
      out.push(`  ${p.where.replace(`${rep.file}: `, '')}  node '${p.node}'  ${bind}  vertices ${p.firstVertex}..${p.firstVertex + p.vertexCount - 1} (${p.vertexCount})  triangles ${p.indexCount / 3}  material ${p.material}`);
    }
  } else {
    out.push(`${r.source} '${r.name}': ${r.bones.length} bones, ${r.vertices} vertices, ${r.triangles} triangles`);
  }
  out.push('', `skeleton (${r.bones.length} bones; verts = vertices whose largest weight is on the bone; rest positions in world space):`);
  out.push(...boneTree(r.bones));
  if (rep) {
    out.push('', 'warnings:', ...(rep.warnings.length ? rep.warnings.map((w) => `  - ${w}`) : ['  (none)']));
    out.push('', 'skipped (not elastic):', ...(rep.skipped.length ? rep.skipped.map((w) => `  - ${w}`) : ['  (none)']));
  }
  out.push('', `clips (${r.clips.length}):`);
  if (!r.clips.length) out.push('  (none)');
  const nameWidth = Math.max(0, ...r.clips.map((c) => c.name.length));
  for (const c of r.clips) {
    out.push(`  ${String(c.index).padStart(2)} ${c.name.padEnd(nameWidth)}  ${c.duration.toFixed(3)} s  ${String(c.channels).padStart(3)} channels (${c.interpolations.join(', ') || 'none'})  ${c.joints.length} joints: ${c.joints.join(', ') || '(none)'}`);
  }
  out.push('', 'auto-rig found:', ...r.found.map((f) => `  ${f}`));
  out.push('', 'lattices:');
  for (const l of r.lattices) out.push(`  ${l.bone}: ${l.vertices} vertices${l.detail ? `  ${l.detail}` : ''}`);
  out.push('', 'rig checks:', ...(r.rigWarnings.length ? r.rigWarnings.map((w) => `  - ${w.where}: ${w.message}`) : ['  (no warnings)']));
  out.push('', 'suggested targets (world space; pass one to simulate or bake as --reach x,y,z):');
  if (!r.targets.length) out.push('  (no limb)');
  for (const t of r.targets) {
    const note = t.stretchReached ? '' : ' (the limb stops short of it: a check run did not reach it)';
    out.push(`  ${t.limb}: near ${t.near.join(',')}   stretch ${t.stretch.join(',')}${note}   out of reach ${t.outOfReach.join(',')}`);
  }
  const title = r.rigSource === 'auto'
    ? 'suggested rig description (save as rig.json, edit, pass with --rig):'
    : r.rigSource === 'builtin' ? "the built-in character's rig:" : `rig file ${r.rigSource} (checked, defaults filled in):`;
  out.push('', title, compactJson(r.rig));
  return out.join('\n');
}

/** JSON with 2-space indents, but arrays of numbers and strings kept on one line. */
export function compactJson(value: unknown, indent = ''): string {
  if (Array.isArray(value)) {
    if (value.every((x) => x === null || typeof x !== 'object')) return `[${value.map((x) => JSON.stringify(x)).join(', ')}]`;
    const inner = indent + '  ';
    return `[\n${value.map((x) => inner + compactJson(x, inner)).join(',\n')}\n${indent}]`;
  }
  if (value && typeof value === 'object') {
    const entries = Object.entries(value).filter(([, v]) => v !== undefined);
    if (!entries.length) return '{}';
    const inner = indent + '  ';
    return `{\n${entries.map(([k, v]) => `${inner}${JSON.stringify(k)}: ${compactJson(v, inner)}`).join(',\n')}\n${indent}}`;
  }
  return JSON.stringify(value);
}

export async function run(args: string[]): Promise<number> {
  let parsed;
  try {
    parsed = parseCommandArgs(args, {
      builtin: { type: 'boolean' }, json: { type: 'boolean' }, rig: { type: 'string' },
      legs: { type: 'boolean' }, neck: { type: 'boolean' }, tail: { type: 'boolean' },
      'max-vertices': { type: 'string' },
    } as const);
  } catch (err) {
    console.error(`elastic-ffd inspect: ${(err as Error).message}\n\n${usage}`);
    return 2;
  }
  const { values, positionals } = parsed;
  if (positionals.length > 1) {
    console.error(`elastic-ffd inspect: expected at most one model file, got ${positionals.length}\n\n${usage}`);
    return 2;
  }
  if (values.builtin && positionals.length) {
    console.error(`elastic-ffd inspect: give either --builtin or a model file, not both\n\n${usage}`);
    return 2;
  }
  const file = positionals[0] ?? null;
  if (file !== null && !/\.(glb|gltf)$/i.test(file)) {
    throw new ElasticFFDError(file, 'expected a .glb or .gltf file');
  }
  const result = await inspectCharacter(file, {
    rig: values.rig,
    auto: { legs: !!values.legs, neck: !!values.neck, tail: !!values.tail },
    maxVertices: maxVerticesFromFlags(values),
  });
  console.log(values.json ? JSON.stringify(result, null, 2) : formatText(result));
  return 0;
}
