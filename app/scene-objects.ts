/**
 * Meshes of the clickable objects (see objects.ts for where they go): each is
 * a group with the object itself, a thin pedestal to the ground (or a string,
 * for the balloon) and a blob shadow. Only the object itself is pickable.
 */
import * as THREE from 'three';
import type { ObjectSpec } from './objects.ts';
import type { Stage } from './stage.ts';

export interface SceneObject {
  spec: ObjectSpec;
  group: THREE.Group;
  /** The object's own mesh (its material glows while held). */
  body: THREE.Mesh;
  material: THREE.MeshStandardMaterial;
  /** Limb holding or reaching for it, or -1 (the first of `limbs`). */
  limb: number;
  /** Every limb holding or reaching for it: none, one, or two for a two-hand grip. */
  limbs: number[];
  held: boolean;
}

function bodyGeometry(spec: ObjectSpec): THREE.BufferGeometry {
  const r = spec.radius;
  switch (spec.shape) {
    case 'sphere': return new THREE.SphereGeometry(r, 24, 16);
    case 'cup': return new THREE.CylinderGeometry(0.8 * r, 0.65 * r, 1.5 * r, 20, 1, false);
    case 'box': return new THREE.BoxGeometry(1.3 * r, 1.3 * r, 1.3 * r);
    case 'gem': return new THREE.IcosahedronGeometry(r, 0);
    case 'cone': return new THREE.ConeGeometry(0.8 * r, 1.8 * r, 20);
    case 'balloon': return new THREE.SphereGeometry(r * 1.2, 24, 16).scale(1, 1.2, 1);
  }
}

export function createSceneObject(spec: ObjectSpec, stage: Stage, groundY: number): SceneObject {
  const group = new THREE.Group();
  group.name = `object:${spec.name}`;
  const material = new THREE.MeshStandardMaterial({ color: spec.color, roughness: 0.45, metalness: 0.05 });
  const body = new THREE.Mesh(bodyGeometry(spec), material);
  body.name = spec.name;
  body.position.set(...spec.position);
  group.add(body);
  const height = spec.position[1] - groundY;
  if (spec.shape === 'balloon') {
    const string = new THREE.Line(
      new THREE.BufferGeometry().setFromPoints([new THREE.Vector3(spec.position[0], groundY, spec.position[2]), new THREE.Vector3(...spec.position)]),
      new THREE.LineBasicMaterial({ color: 0x666666 }),
    );
    string.name = `${spec.name}-string`;
    string.raycast = () => {}; // a line picks within Raycaster.params.Line.threshold (1 unit!): not pickable
    group.add(string);
  } else if (height > 2 * spec.radius) {
    const stem = height - 1.1 * spec.radius;
    const pedestal = new THREE.Mesh(
      new THREE.CylinderGeometry(0.12 * spec.radius, 0.35 * spec.radius, stem, 10),
      new THREE.MeshStandardMaterial({ color: 0xb8b0a0, roughness: 0.8 }),
    );
    pedestal.position.set(spec.position[0], groundY + stem / 2, spec.position[2]);
    pedestal.name = `${spec.name}-pedestal`;
    // Not pickable: a pedestal may pass in front of another object on screen.
    pedestal.raycast = () => {};
    group.add(pedestal);
  }
  const shadow = stage.blobShadow(1.6 * spec.radius);
  shadow.position.x = spec.position[0];
  shadow.position.z = spec.position[2];
  shadow.raycast = () => {}; // not pickable
  group.add(shadow);
  group.userData.objectName = spec.name;
  return { spec, group, body, material, limb: -1, limbs: [], held: false };
}

/** Updates the glow of an object from its state (reaching: faint, held: bright). */
export function styleSceneObject(o: SceneObject, time: number): void {
  const e = o.material.emissive;
  if (o.held) e.setRGB(0.35, 0.35, 0.2);
  else if (o.limb >= 0) e.setScalar(0.12 + 0.08 * Math.sin(time * 8));
  else e.setScalar(0);
}

export function disposeSceneObject(o: SceneObject): void {
  o.group.removeFromParent();
  o.group.traverse((c) => {
    if (c.name === 'blob-shadow') return; // shared with the stage
    const m = c as THREE.Mesh;
    if (m.geometry) m.geometry.dispose();
    const mat = m.material as THREE.Material | undefined;
    if (mat && !Array.isArray(mat)) mat.dispose();
  });
}
