/**
 * VRMC_springBone colliders (VRM 1.0, https://github.com/vrm-c/vrm-specification,
 * specification/VRMC_springBone-1.0): `extensions.VRMC_springBone.colliders[i]`
 * = { node, shape: { sphere: { offset, radius } } | { capsule: { offset, radius, tail } } },
 * offset and tail in the node's local space: exactly our collider's bone space
 * when the node is a joint. Read from the file's JSON (gltf-transform does not
 * keep unknown extensions). A collider on a node that is not a joint of the
 * model, or on a joint whose name is not unique, is skipped with a warning;
 * VRM 0.x `secondaryAnimation` colliders (a left-handed convention) are not read.
 */
import type { ColliderDesc } from '../core/collide/index.ts';
import { ElasticFFDError } from '../core/errors.ts';

interface Json { nodes?: { name?: string }[]; extensions?: Record<string, unknown> }

function vec3(v: unknown, where: string, fallback: [number, number, number] | null): [number, number, number] {
  if (v === undefined && fallback) return fallback;
  if (!Array.isArray(v) || v.length !== 3 || v.some((x) => typeof x !== 'number' || !Number.isFinite(x))) {
    throw new ElasticFFDError(where, `expected three finite numbers [x, y, z], got ${JSON.stringify(v)}`);
  }
  return [v[0], v[1], v[2]];
}

/** The file's VRMC_springBone colliders as bone-space colliders of the model (empty when it has none). */
export function readVrmColliders(json: unknown, boneNames: readonly string[], file: string, warnings: string[]): ColliderDesc[] {
  const j = json as Json;
  const ext = j?.extensions?.VRMC_springBone as { colliders?: unknown } | undefined;
  if (!ext || ext.colliders === undefined) return [];
  const base = `${file}: extensions.VRMC_springBone.colliders`;
  if (!Array.isArray(ext.colliders)) throw new ElasticFFDError(base, 'expected an array of colliders');
  const out: ColliderDesc[] = [];
  const nodes = j.nodes ?? [];
  ext.colliders.forEach((c: unknown, i: number) => {
    const at = `${base}[${i}]`;
    const o = c as { node?: unknown; shape?: { sphere?: Record<string, unknown>; capsule?: Record<string, unknown> } };
    if (typeof o !== 'object' || o === null) throw new ElasticFFDError(at, 'expected a collider object');
    if (!Number.isInteger(o.node) || (o.node as number) < 0 || (o.node as number) >= nodes.length) {
      throw new ElasticFFDError(`${at}.node`, `expected a node index 0..${nodes.length - 1}, got ${JSON.stringify(o.node)}`);
    }
    const shape = o.shape ?? {};
    const s = shape.sphere ?? shape.capsule;
    if (!s || (shape.sphere && shape.capsule)) throw new ElasticFFDError(`${at}.shape`, "expected exactly one of 'sphere' or 'capsule'");
    const kind = shape.sphere ? 'sphere' : 'capsule';
    const offset = vec3(s.offset, `${at}.shape.${kind}.offset`, [0, 0, 0]);
    const radius = s.radius ?? 0;
    if (typeof radius !== 'number' || !Number.isFinite(radius) || radius < 0) throw new ElasticFFDError(`${at}.shape.${kind}.radius`, `expected a radius >= 0, got ${JSON.stringify(radius)}`);
    const name = nodes[o.node as number]?.name ?? '';
    const matches = boneNames.filter((b) => b === name);
    if (matches.length !== 1) { warnings.push(`${at}: node ${o.node} ('${name}') is not a uniquely named joint; collider skipped`); return; }
    if (radius === 0) { warnings.push(`${at}: radius 0; collider skipped`); return; }
    const d: ColliderDesc = { bone: name, offset, radius, source: 'vrm' };
    if (kind === 'capsule') d.tail = vec3(s.tail, `${at}.shape.capsule.tail`, [0, 0, 0]);
    out.push(d);
  });
  return out;
}
