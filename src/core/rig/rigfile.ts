/**
 * The rig description file (docs/rig-format.md): JSON in, a checked `RigDesc`
 * out, with the defaults filled in. Every error is an `ElasticFFDError` whose
 * `where` names the file and the field (`rig.json: limbs[0].chain[2]`) and
 * whose message says what was expected, so that a user can fix the file.
 *
 * Bone names are matched exactly first; failing that, the way three.js
 * spells them (GLTFLoader removes `[ ] . : /` and turns spaces into `_`, so
 * `Foot.L` is `FootL`; it renames duplicates `Torso` -> `Torso_1`), so one rig
 * file works for the CLI (gltf-transform keeps the file's names) and the web
 * app (three.js names). The parsed rig always holds the model's own spelling.
 *
 * Pure data checking: no file access (src/io reads the files and vertex lists).
 */
import { MAX_DEGREE } from '../bezier/bernstein.ts';
import { ElasticFFDError, describeValue, finite } from '../errors.ts';
import { CHARACTER_OPTIONS } from '../options/character.ts';
import { checkOption } from '../options/schema.ts';
import { LATTICE_RIG_DEFAULTS } from './types.ts';
import type {
  ColliderRigDesc, Degree3, DynamicsRigDesc, JointLimitDesc, LatticeDynamicsDesc, LatticeRigDesc, LimbRigDesc, RigDesc, SelectionDesc,
} from './types.ts';

/** The bones a rig refers to: names, and parents (-1 for a root) for the ancestor checks. */
export interface RigSkeleton {
  names: readonly string[];
  parents?: ArrayLike<number>;
}

export interface ParseRigOptions {
  /** When given, inline vertex lists are checked against it (0..vertexCount-1). */
  vertexCount?: number;
}

/**
 * Ranges of the rig file's own numbers: each bound keeps the simulation's
 * arithmetic far from overflow and is far beyond any useful setting
 * (docs/rig-format.md and docs/gltf.md, "What is checked"). The dynamics
 * (frequency <= 100 Hz, dampingRatio <= 100, maxStretch <= 100) are the
 * Character's options and are capped in their schema table
 * (src/core/options/springs.ts, character.ts: `cap`).
 * - padding: the lattice box grows by padding x bone length on each side;
 *   10 bone lengths already holds the whole character;
 * - vectors (effectorOffset, axes): model units within ±1e9, as glTF data.
 */
export const RIG_RANGES = Object.freeze({
  padding: [0, 10] as const,
  vector: 1e9,
});

/** three.js's `PropertyBinding.sanitizeNodeName`: spaces to `_`, `[ ] . : /` removed. */
export function threeSanitizeName(name: string): string {
  return name.replace(/\s/g, '_').replace(/[[\].:/]/g, '');
}

/**
 * Index of the bone called `name`: exact match, else the unique bone whose
 * three.js spelling matches (either side may be the sanitised one, and a
 * three.js duplicate suffix `_<n>` is tolerated). -1 when none or ambiguous.
 */
export function resolveBoneName(name: string, names: readonly string[]): number {
  const exact = names.indexOf(name);
  if (exact >= 0) return exact;
  const want = threeSanitizeName(name);
  const unique = (pred: (n: string) => boolean): number => {
    let found = -1;
    for (let i = 0; i < names.length; i++) {
      if (!pred(names[i])) continue;
      if (found >= 0) return -2;
      found = i;
    }
    return found;
  };
  let i = unique((n) => threeSanitizeName(n) === want);
  if (i >= 0) return i;
  if (i === -2) return -1;
  // three.js made a duplicate unique: `Torso` in the file is `Torso_1` in the scene (or the reverse)
  const strip = (n: string) => n.replace(/_\d+$/, '');
  i = unique((n) => {
    const s = threeSanitizeName(n);
    return (s !== strip(s) && strip(s) === want) || (want !== strip(want) && strip(want) === s);
  });
  return i >= 0 ? i : -1;
}

/** `unknown bone 'x' (did you mean 'y'? bones: ...)` */
export function unknownBoneMessage(name: string, names: readonly string[]): string {
  let best = '', bestD = Infinity;
  const a = name.toLowerCase();
  for (const n of names) {
    const d = editDistance(a, n.toLowerCase());
    if (d < bestD) { bestD = d; best = n; }
  }
  const hint = best && bestD <= Math.max(2, Math.floor(name.length / 3)) ? ` did you mean '${best}'?` : '';
  const shown = names.length > 40 ? `${names.slice(0, 40).join(', ')}, ... (${names.length} in all)` : names.join(', ');
  return `unknown bone '${name}' (${hint ? `${hint.trim()} ` : ''}bones: ${shown})`;
}

/** Edit distance (Levenshtein) of two short strings: the 'did you mean' of bone names and CLI flags. */
export function editDistance(a: string, b: string): number {
  const prev = new Array<number>(b.length + 1);
  for (let j = 0; j <= b.length; j++) prev[j] = j;
  for (let i = 1; i <= a.length; i++) {
    let diag = prev[0];
    prev[0] = i;
    for (let j = 1; j <= b.length; j++) {
      const up = prev[j];
      prev[j] = Math.min(prev[j] + 1, prev[j - 1] + 1, diag + (a[i - 1] === b[j - 1] ? 0 : 1));
      diag = up;
    }
  }
  return prev[b.length];
}

// --- small schema helpers ----------------------------------------------------------------------

type Obj = Record<string, unknown>;

const describe = describeValue;

function object(v: unknown, where: string, what: string): Obj {
  if (typeof v !== 'object' || v === null || Array.isArray(v)) throw new ElasticFFDError(where, `expected ${what} (a JSON object), got ${describe(v)}`);
  return v as Obj;
}

/** Keys starting with `$` and the key `comment` are free for notes; anything else unknown is an error (a typo). */
function onlyKeys(o: Obj, allowed: readonly string[], where: string, top = false): void {
  for (const k of Object.keys(o)) {
    if (k.startsWith('$') || k === 'comment' || allowed.includes(k)) continue;
    throw new ElasticFFDError(top ? `${where}: ${k}` : `${where}.${k}`, `unknown field '${k}' (expected ${allowed.map((a) => `'${a}'`).join(', ')})`);
  }
}

function array(v: unknown, where: string, what: string): unknown[] {
  if (!Array.isArray(v)) throw new ElasticFFDError(where, `expected ${what} (a JSON array), got ${describe(v)}`);
  return v;
}

function string(v: unknown, where: string, what: string): string {
  if (typeof v !== 'string' || v === '') throw new ElasticFFDError(where, `expected ${what} (a non-empty string), got ${describe(v)}`);
  return v;
}

/** A finite number in [lo, hi] (the bound named in the message). */
function ranged(v: unknown, where: string, what: string, lo: number, hi: number, loOpen = false): number {
  const x = finite(where, v, what);
  if (loOpen ? !(x > lo) : !(x >= lo)) throw new ElasticFFDError(where, `expected ${what} ${loOpen ? '>' : '>='} ${lo}, got ${x}`);
  if (!(x <= hi)) throw new ElasticFFDError(where, `expected ${what} <= ${hi}, got ${x}`);
  return x;
}

function vec3(v: unknown, where: string, what: string, nonZero = false): [number, number, number] {
  const a = array(v, where, `${what}: [x, y, z]`);
  if (a.length !== 3) throw new ElasticFFDError(where, `expected ${what}: 3 numbers [x, y, z], got ${a.length}`);
  const V = RIG_RANGES.vector;
  const out: [number, number, number] = [
    ranged(a[0], `${where}[0]`, 'a number', -V, V), ranged(a[1], `${where}[1]`, 'a number', -V, V), ranged(a[2], `${where}[2]`, 'a number', -V, V),
  ];
  if (nonZero && out[0] === 0 && out[1] === 0 && out[2] === 0) throw new ElasticFFDError(where, `expected ${what}, a non-zero vector`);
  return out;
}

function field(base: string, path: string): string {
  return `${base}: ${path}`;
}

// --- the parser ----------------------------------------------------------------------------------

/**
 * Checks a parsed rig JSON against the skeleton and returns a `RigDesc` with
 * the defaults filled in (lattice degree/padding/selection from
 * `LATTICE_RIG_DEFAULTS`; a lattice for every elastic bone that has none;
 * a limb's `elastic` defaults to the bone above its effector). `where` names
 * the source (a file name) in errors. The result shares nothing with `json`.
 *
 * `skeleton` may be just the bone names, but then the chain ancestry cannot
 * be checked: pass `{ names, parents }` (a `SkeletonDesc` fits).
 */
export function parseRig(json: unknown, skeleton: RigSkeleton | readonly string[], where: string, options: ParseRigOptions = {}): RigDesc {
  const names: readonly string[] = isNameList(skeleton) ? skeleton : skeleton.names;
  const parents = isNameList(skeleton) ? undefined : skeleton.parents;
  if (parents && parents.length !== names.length) throw new ElasticFFDError(`${where}: skeleton`, `${names.length} names but ${parents.length} parents`);
  const root = object(json, where, 'a rig description');
  onlyKeys(root, ['limbs', 'lattices', 'limits', 'dynamics', 'colliders'], where, true);

  const bone = (v: unknown, at: string): string => {
    const name = string(v, field(where, at), 'a bone name');
    const i = resolveBoneName(name, names);
    if (i < 0) throw new ElasticFFDError(field(where, at), unknownBoneMessage(name, names));
    return names[i];
  };
  const isAncestor = (a: number, b: number): boolean => {
    if (!parents) return true;
    for (let p = parents[b]; p >= 0; p = parents[p]) if (p === a) return true;
    return false;
  };

  // limbs
  const limbs: LimbRigDesc[] = [];
  const limbNames = new Set<string>();
  const limbsJson = root.limbs === undefined ? [] : array(root.limbs, field(where, 'limbs'), 'a list of limbs');
  limbsJson.forEach((lj, li) => {
    const at = `limbs[${li}]`;
    const o = object(lj, field(where, at), 'a limb');
    onlyKeys(o, ['name', 'chain', 'elastic', 'effectorOffset'], field(where, at));
    const name = string(o.name, field(where, `${at}.name`), 'a limb name such as "arm.L"');
    if (limbNames.has(name)) throw new ElasticFFDError(field(where, `${at}.name`), `limb name '${name}' is used twice`);
    limbNames.add(name);
    const chainJson = array(o.chain, field(where, `${at}.chain`), 'the IK chain, bone names from root to effector');
    if (chainJson.length === 0) throw new ElasticFFDError(field(where, `${at}.chain`), 'expected at least one bone');
    const chain: string[] = [];
    chainJson.forEach((b, k) => {
      const n = bone(b, `${at}.chain[${k}]`);
      if (chain.includes(n)) throw new ElasticFFDError(field(where, `${at}.chain[${k}]`), `bone '${n}' is in the chain twice`);
      if (k > 0 && !isAncestor(names.indexOf(chain[k - 1]), names.indexOf(n))) {
        throw new ElasticFFDError(field(where, `${at}.chain[${k}]`), `'${n}' is not a descendant of '${chain[k - 1]}' (chain[${k - 1}]): a chain runs from an ancestor down to the effector`);
      }
      chain.push(n);
    });
    let elastic: string[];
    if (o.elastic === undefined) {
      elastic = [chain.length >= 2 ? chain[chain.length - 2] : chain[0]];
    } else {
      elastic = [];
      array(o.elastic, field(where, `${at}.elastic`), 'the elastic bones of the chain').forEach((b, k) => {
        const n = bone(b, `${at}.elastic[${k}]`);
        if (!chain.includes(n)) throw new ElasticFFDError(field(where, `${at}.elastic[${k}]`), `'${n}' is not in the limb's chain (${chain.join(', ')})`);
        if (elastic.includes(n)) throw new ElasticFFDError(field(where, `${at}.elastic[${k}]`), `'${n}' is listed twice`);
        elastic.push(n);
      });
    }
    const limb: LimbRigDesc = { name, chain, elastic };
    if (o.effectorOffset !== undefined) limb.effectorOffset = vec3(o.effectorOffset, field(where, `${at}.effectorOffset`), 'an offset in the effector bone\'s local space');
    limbs.push(limb);
  });

  // lattices
  const lattices: LatticeRigDesc[] = [];
  const latticeBones = new Set<string>();
  const latticesJson = root.lattices === undefined ? [] : array(root.lattices, field(where, 'lattices'), 'a list of lattices');
  latticesJson.forEach((lj, li) => {
    const at = `lattices[${li}]`;
    const o = object(lj, field(where, at), 'a lattice');
    onlyKeys(o, ['bone', 'degree', 'padding', 'selection', 'dynamics'], field(where, at));
    const b = bone(o.bone, `${at}.bone`);
    if (latticeBones.has(b)) throw new ElasticFFDError(field(where, `${at}.bone`), `bone '${b}' has two lattices`);
    latticeBones.add(b);
    const lattice = defaultLattice(b);
    if (o.degree !== undefined) lattice.degree = degree(o.degree, field(where, `${at}.degree`));
    if (o.padding !== undefined) {
      lattice.padding = ranged(o.padding, field(where, `${at}.padding`), 'a padding (fraction of the bone length)', ...RIG_RANGES.padding);
    }
    if (o.selection !== undefined) lattice.selection = selection(o.selection, field(where, `${at}.selection`), options.vertexCount);
    if (o.dynamics !== undefined) lattice.dynamics = latticeDynamics(o.dynamics, field(where, `${at}.dynamics`));
    lattices.push(lattice);
  });
  for (const limb of limbs) for (const e of limb.elastic) {
    if (!latticeBones.has(e)) { latticeBones.add(e); lattices.push(defaultLattice(e)); }
  }

  const rig: RigDesc = { limbs, lattices };

  // joint limits
  if (root.limits !== undefined) {
    const lo = object(root.limits, field(where, 'limits'), 'joint limits by bone name');
    const limits: Record<string, JointLimitDesc> = {};
    for (const key of Object.keys(lo)) {
      if (key.startsWith('$') || key === 'comment') continue;
      const at = `limits.${key}`;
      const i = resolveBoneName(key, names);
      if (i < 0) throw new ElasticFFDError(field(where, at), unknownBoneMessage(key, names));
      if (limits[names[i]]) throw new ElasticFFDError(field(where, at), `bone '${names[i]}' has two limits`);
      limits[names[i]] = jointLimit(lo[key], field(where, at));
    }
    rig.limits = limits;
  }

  // dynamics
  if (root.dynamics !== undefined) rig.dynamics = dynamics(root.dynamics, field(where, 'dynamics'));

  // colliders (issue 10)
  if (root.colliders !== undefined) {
    rig.colliders = array(root.colliders, field(where, 'colliders'), 'a list of colliders').map((cj, ci) => {
      const at = `colliders[${ci}]`;
      const o = object(cj, field(where, at), 'a collider ({"bone", "offset", "radius"} and a "tail" for a capsule)');
      onlyKeys(o, ['bone', 'shape', 'offset', 'tail', 'radius'], field(where, at));
      const c: ColliderRigDesc = {
        bone: bone(o.bone, `${at}.bone`),
        offset: o.offset === undefined ? [0, 0, 0] : vec3(o.offset, field(where, `${at}.offset`), "the centre (or a capsule's first end) in the bone's space"),
        radius: finite(field(where, `${at}.radius`), o.radius, 'a radius (model units)'),
      };
      if (!(c.radius > 0)) throw new ElasticFFDError(field(where, `${at}.radius`), `expected a radius > 0, got ${c.radius}`);
      const shape = o.shape ?? (o.tail !== undefined ? 'capsule' : 'sphere');
      if (shape !== 'sphere' && shape !== 'capsule') throw new ElasticFFDError(field(where, `${at}.shape`), `expected "sphere" or "capsule", got ${describe(shape)}`);
      if (shape === 'capsule') {
        if (o.tail === undefined) throw new ElasticFFDError(field(where, `${at}.tail`), "a capsule needs 'tail' (its second end in the bone's space)");
        c.tail = vec3(o.tail, field(where, `${at}.tail`), "a capsule's second end in the bone's space");
      } else if (o.tail !== undefined) throw new ElasticFFDError(field(where, `${at}.tail`), "a sphere has no 'tail' (use \"shape\": \"capsule\")");
      return c;
    });
  }
  return rig;
}

/** Most entries of a stiffness profile. */
export const MAX_STIFFNESS_PROFILE = 16;

/** Checks a stiffness profile (the rig's, or an option's), naming `where[k]`. */
export function checkStiffnessProfile(v: unknown, where: string): number[] {
  const a = array(v, where, 'stiffness multipliers from the root layer to the tip layer, e.g. [1, 0.6, 0.3]');
  if (a.length < 1 || a.length > MAX_STIFFNESS_PROFILE) throw new ElasticFFDError(where, `expected 1 to ${MAX_STIFFNESS_PROFILE} multipliers, got ${a.length}`);
  return a.map((x, k) => {
    const m = finite(`${where}[${k}]`, x, 'a stiffness multiplier');
    if (!(m > 0) || m > 100) throw new ElasticFFDError(`${where}[${k}]`, `expected a stiffness multiplier in (0, 100], got ${m}`);
    return m;
  });
}

function latticeDynamics(v: unknown, where: string): LatticeDynamicsDesc {
  const o = object(v, where, "the lattice's dynamics");
  onlyKeys(o, ['frequency', 'dampingRatio', 'stiffnessProfile'], where);
  const d = dynamics({ ...(o.frequency !== undefined ? { frequency: o.frequency } : {}), ...(o.dampingRatio !== undefined ? { dampingRatio: o.dampingRatio } : {}) }, where);
  const out: LatticeDynamicsDesc = {};
  if (d.frequency !== undefined) out.frequency = d.frequency;
  if (d.dampingRatio !== undefined) out.dampingRatio = d.dampingRatio;
  if (o.stiffnessProfile !== undefined) out.stiffnessProfile = checkStiffnessProfile(o.stiffnessProfile, `${where}.stiffnessProfile`);
  return out;
}

function isNameList(s: RigSkeleton | readonly string[]): s is readonly string[] {
  return Array.isArray(s);
}

function defaultLattice(bone: string): LatticeRigDesc {
  const d = LATTICE_RIG_DEFAULTS;
  return { bone, degree: [d.degree[0], d.degree[1], d.degree[2]], padding: d.padding, selection: { ...d.selection } as SelectionDesc };
}

function degree(v: unknown, where: string): Degree3 {
  const a = array(v, where, `a Bézier degree per axis [along, across, across], integers 1..${MAX_DEGREE}`);
  if (a.length !== 3) throw new ElasticFFDError(where, `expected 3 degrees [along, across, across], got ${a.length}`);
  return a.map((x, k) => {
    if (typeof x !== 'number' || !Number.isInteger(x) || x < 1 || x > MAX_DEGREE) {
      throw new ElasticFFDError(`${where}[${k}]`, `expected an integer degree 1..${MAX_DEGREE}, got ${describe(x)}`);
    }
    return x;
  }) as Degree3;
}

function selection(v: unknown, where: string, vertexCount: number | undefined): SelectionDesc {
  const o = object(v, where, "a vertex selection ({\"mode\": \"weights\"} or {\"mode\": \"list\"})");
  const mode = o.mode ?? (o.vertices !== undefined || o.file !== undefined ? 'list' : 'weights');
  if (mode === 'weights') {
    onlyKeys(o, ['mode', 'threshold', 'includeDescendants'], where);
    const def = LATTICE_RIG_DEFAULTS.selection;
    let threshold = def.mode === 'weights' ? def.threshold : 0.5;
    if (o.threshold !== undefined) {
      threshold = finite(`${where}.threshold`, o.threshold, 'a weight threshold in [0, 1]');
      if (threshold < 0 || threshold > 1) throw new ElasticFFDError(`${where}.threshold`, `expected a weight threshold in [0, 1], got ${threshold}`);
    }
    let includeDescendants = def.mode === 'weights' ? def.includeDescendants : false;
    if (o.includeDescendants !== undefined) {
      if (typeof o.includeDescendants !== 'boolean') throw new ElasticFFDError(`${where}.includeDescendants`, `expected true or false, got ${describe(o.includeDescendants)}`);
      includeDescendants = o.includeDescendants;
    }
    return { mode: 'weights', threshold, includeDescendants };
  }
  if (mode === 'list') {
    onlyKeys(o, ['mode', 'vertices', 'file'], where);
    if (o.vertices !== undefined && o.file !== undefined) throw new ElasticFFDError(where, "give either 'vertices' (inline) or 'file' (a vertex-list file), not both");
    if (o.file !== undefined) {
      const file = string(o.file, `${where}.file`, 'the path of a vertex-list file, relative to the rig file');
      return { mode: 'list', file };
    }
    if (o.vertices === undefined) throw new ElasticFFDError(where, "mode 'list' needs 'vertices' (an array of vertex indices) or 'file' (a vertex-list file)");
    const list = array(o.vertices, `${where}.vertices`, 'vertex indices');
    const seen = new Map<number, number>();
    const vertices = list.map((x, k) => {
      const at = `${where}.vertices[${k}]`;
      if (typeof x !== 'number' || !Number.isInteger(x) || x < 0) throw new ElasticFFDError(at, `expected a vertex index (an integer >= 0), got ${describe(x)}`);
      if (vertexCount !== undefined && x >= vertexCount) throw new ElasticFFDError(at, `vertex index ${x} out of range (the mesh has ${vertexCount} vertices: 0..${vertexCount - 1})`);
      if (seen.has(x)) throw new ElasticFFDError(at, `vertex ${x} is listed twice (first at vertices[${seen.get(x)}])`);
      seen.set(x, k);
      return x;
    });
    if (vertices.length === 0) throw new ElasticFFDError(`${where}.vertices`, 'expected at least one vertex index');
    return { mode: 'list', vertices };
  }
  throw new ElasticFFDError(`${where}.mode`, `expected "weights" or "list", got ${describe(mode)}`);
}

function jointLimit(v: unknown, where: string): JointLimitDesc {
  const o = object(v, where, 'a joint limit ({"kind": "hinge", ...} or {"kind": "cone", ...})');
  if (o.kind === 'hinge') {
    onlyKeys(o, ['kind', 'axis', 'min', 'max'], where);
    const axis = vec3(o.axis, `${where}.axis`, 'the hinge axis in the joint\'s rest local frame', true);
    const min = finite(`${where}.min`, o.min, 'the smallest angle, radians');
    const max = finite(`${where}.max`, o.max, 'the largest angle, radians');
    if (min > max) throw new ElasticFFDError(`${where}.min`, `expected min <= max, got min ${min} > max ${max}`);
    if (min < -2 * Math.PI || max > 2 * Math.PI) throw new ElasticFFDError(where, `expected angles in radians within [-2π, 2π], got [${min}, ${max}]`);
    return { kind: 'hinge', axis, min, max };
  }
  if (o.kind === 'cone') {
    onlyKeys(o, ['kind', 'axis', 'maxAngle', 'maxTwist'], where);
    const maxAngle = finite(`${where}.maxAngle`, o.maxAngle, 'the cone half-angle, radians');
    if (maxAngle < 0 || maxAngle > Math.PI) throw new ElasticFFDError(`${where}.maxAngle`, `expected an angle in [0, π] radians, got ${maxAngle}`);
    const limit: JointLimitDesc = { kind: 'cone', maxAngle };
    if (o.axis !== undefined) limit.axis = vec3(o.axis, `${where}.axis`, 'the cone axis in the joint\'s rest local frame', true);
    if (o.maxTwist !== undefined) {
      const t = finite(`${where}.maxTwist`, o.maxTwist, 'the largest twist, radians');
      if (t < 0 || t > Math.PI) throw new ElasticFFDError(`${where}.maxTwist`, `expected an angle in [0, π] radians, got ${t}`);
      limit.maxTwist = t;
    }
    return limit;
  }
  throw new ElasticFFDError(`${where}.kind`, `expected "hinge" or "cone", got ${describe(o.kind)}`);
}

/** The rig file's dynamics: a subset of the Character's options, checked by the same schema (src/core/options/character.ts). */
const DYNAMICS_KEYS = ['frequency', 'dampingRatio', 'integrator', 'maxStretch', 'volumeExponent'] as const satisfies readonly (keyof DynamicsRigDesc)[];

function dynamics(v: unknown, where: string): DynamicsRigDesc {
  const o = object(v, where, 'the dynamics of the elastic lattices');
  onlyKeys(o, DYNAMICS_KEYS, where);
  const d: Record<string, unknown> = {};
  for (const k of DYNAMICS_KEYS) {
    if (o[k] === undefined) continue;
    checkOption(`${where}.${k}`, CHARACTER_OPTIONS[k], o[k]);
    d[k] = o[k];
  }
  return d as DynamicsRigDesc;
}
