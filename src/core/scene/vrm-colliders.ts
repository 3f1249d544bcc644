/**
 * VRMC_springBone colliders (VRM 1.0, https://github.com/vrm-c/vrm-specification,
 * specification/VRMC_springBone-1.0, schema VRMC_springBone.collider.schema.json):
 * `extensions.VRMC_springBone.colliders[i]` =
 *   { node (required, glTF node index),
 *     shape: { sphere: { offset = [0,0,0], radius = 0 } }
 *          | { capsule: { offset = [0,0,0], radius = 0, tail = [0,0,0] } } },
 * offset and tail in the node's local space (metres, as the file's units),
 * which is exactly our collider's bone space when the node is a joint.
 *
 * The one parser of the extension's JSON: the Node loader (src/io/gltf.ts,
 * gltf-transform does not keep unknown extensions, so it passes the file's
 * JSON) and the three.js route (src/three/model-from-three.ts, GLTFLoader's
 * `parser.json`) both hand the JSON to `buildCharacterModel`, which calls this
 * with the glTF node index of each bone, so both routes give the same
 * colliders on the same bones (by node index, not by name: three.js sanitises
 * and de-duplicates names, and unnamed joints are `joint_<node index>`).
 * Pure: no Node, no three.js, no DOM.
 *
 * A collider on a node that is not a joint of the loaded model, or with
 * radius 0, is skipped with a warning. VRM 0.x `extensions.VRM.secondaryAnimation`
 * colliders (a left-handed convention) are not read (a warning says so).
 */
import type { ColliderDesc } from '../collide/shapes.ts';
import { ElasticFFDError, describeValue } from '../errors.ts';

interface Json { nodes?: unknown; extensions?: unknown }

function isObject(v: unknown): v is Record<string, unknown> {
  return typeof v === 'object' && v !== null && !Array.isArray(v);
}

function vec3(v: unknown, where: string): [number, number, number] {
  if (v === undefined) return [0, 0, 0]; // the schema's default
  if (!Array.isArray(v) || v.length !== 3 || v.some((x) => typeof x !== 'number' || !Number.isFinite(x))) {
    throw new ElasticFFDError(where, `expected three finite numbers [x, y, z], got ${Array.isArray(v) ? JSON.stringify(v) : describeValue(v)}`);
  }
  return [v[0], v[1], v[2]];
}

/**
 * The file's VRMC_springBone colliders as bone-space colliders of the model
 * (empty when it has none). `jointNodes[b]` is the glTF node index of bone b,
 * `boneNames[b]` its name in the model. Throws ElasticFFDError naming the file
 * and the field path (`<file>: extensions.VRMC_springBone.colliders[2].shape.capsule.radius`).
 */
export function readVrmColliders(json: unknown, jointNodes: readonly number[], boneNames: readonly string[], file: string, warnings: string[]): ColliderDesc[] {
  if (!isObject(json)) return [];
  const j = json as Json;
  const exts = isObject(j.extensions) ? j.extensions : undefined;
  if (exts && isObject(exts.VRM) && exts.VRM.secondaryAnimation !== undefined && exts.VRMC_springBone === undefined) {
    warnings.push(`${file}: extensions.VRM.secondaryAnimation: VRM 0.x colliders are not read (only VRMC_springBone, VRM 1.0)`);
  }
  const ext = exts?.VRMC_springBone;
  if (ext === undefined) return [];
  const root = `${file}: extensions.VRMC_springBone`;
  if (!isObject(ext)) throw new ElasticFFDError(root, `expected an object, got ${describeValue(ext)}`);
  if (ext.colliders === undefined) return [];
  const base = `${root}.colliders`;
  if (!Array.isArray(ext.colliders)) throw new ElasticFFDError(base, `expected an array of colliders, got ${describeValue(ext.colliders)}`);
  const nodeCount = Array.isArray(j.nodes) ? j.nodes.length : 0;
  const boneOfNode = new Map<number, number>();
  jointNodes.forEach((n, b) => boneOfNode.set(n, b));
  const out: ColliderDesc[] = [];
  ext.colliders.forEach((c: unknown, i: number) => {
    const at = `${base}[${i}]`;
    if (!isObject(c)) throw new ElasticFFDError(at, `expected a collider object, got ${describeValue(c)}`);
    const node = c.node;
    if (typeof node !== 'number' || !Number.isInteger(node) || node < 0 || node >= nodeCount) {
      throw new ElasticFFDError(`${at}.node`, `expected a node index 0..${nodeCount - 1}, got ${describeValue(node)}`);
    }
    const shape = c.shape;
    if (!isObject(shape)) throw new ElasticFFDError(`${at}.shape`, `expected an object with 'sphere' or 'capsule', got ${describeValue(shape)}`);
    const hasSphere = shape.sphere !== undefined, hasCapsule = shape.capsule !== undefined;
    if (hasSphere === hasCapsule) throw new ElasticFFDError(`${at}.shape`, "expected exactly one of 'sphere' or 'capsule'");
    const kind = hasSphere ? 'sphere' : 'capsule';
    const s = shape[kind];
    const sw = `${at}.shape.${kind}`;
    if (!isObject(s)) throw new ElasticFFDError(sw, `expected an object, got ${describeValue(s)}`);
    const offset = vec3(s.offset, `${sw}.offset`);
    const radius = s.radius === undefined ? 0 : s.radius;
    if (typeof radius !== 'number' || !Number.isFinite(radius) || radius < 0) {
      throw new ElasticFFDError(`${sw}.radius`, `expected a radius >= 0 (a finite number), got ${describeValue(radius)}`);
    }
    const tail = kind === 'capsule' ? vec3(s.tail, `${sw}.tail`) : null;
    const b = boneOfNode.get(node);
    const nodeName = (Array.isArray(j.nodes) && isObject(j.nodes[node]) && typeof j.nodes[node].name === 'string') ? ` '${j.nodes[node].name}'` : '';
    if (b === undefined) { warnings.push(`${at}: node ${node}${nodeName} is not a joint of the loaded model; collider skipped`); return; }
    if (radius === 0) { warnings.push(`${at}: radius 0; collider skipped`); return; }
    const d: ColliderDesc = { bone: boneNames[b], offset, radius, source: 'vrm' };
    if (tail) d.tail = tail;
    out.push(d);
  });
  return out;
}
