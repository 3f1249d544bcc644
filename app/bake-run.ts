/**
 * One bake of the app's current scenario, as plain data in and out, so that
 * it runs the same in the bake worker (bake-worker.ts, the normal path) and
 * on the page itself (bake.ts's fallback when module workers are missing).
 *
 * It builds nothing from the live Character: `bakeScenario` makes a fresh one
 * from the request's model, rig, vertex lists and options. For a file the
 * user dropped, the file's own bytes are read again with gltf-transform's
 * WebIO so that the bake carries its materials and textures (the model's
 * material groups index the file's `materials`, as GLTFLoader's associations
 * gave them). When gltf-transform cannot read a file that three.js could
 * (an extension it does not know), the bake goes on without the document and
 * says so in `notes`.
 */
import { WebIO, type Document } from '@gltf-transform/core';
import type { CharacterOptions, ScenarioOptions, ScenarioSummary, CharacterModel, RigDesc } from 'elastic-ffd/core';
import { bakeScenario, type BakeStage } from 'elastic-ffd/bake';

/** Everything a bake needs, structured-clonable (it is posted to the worker). */
export interface BakeRequest {
  model: CharacterModel;
  rig: RigDesc;
  vertexLists: Map<string, ArrayLike<number>>;
  /** Character options (the panel's, with timeScale 1: slow motion is not baked). */
  options: Partial<CharacterOptions>;
  scenario: ScenarioOptions;
  /** Name of the scene and mesh in the file. */
  label: string;
  /** The dropped file's bytes (a copy), or null for the built-in character. */
  file: { name: string; bytes: ArrayBuffer } | null;
}

export interface BakeOutcome {
  /** The .glb file. */
  bytes: Uint8Array;
  frames: number;
  morphTargets: number;
  morphError: number;
  morphTolerance: number;
  summary: ScenarioSummary;
  /** What of the source is not in the bake (from bakeScenario's `dropped`, and a document that could not be read). */
  notes: string[];
  /** Whether the source's materials were carried (a gltf-transform document was passed). */
  withDocument: boolean;
}

export type BakeProgress = (stage: BakeStage, done: number, total: number) => void;

const GLB_MAGIC = 0x46546c67; // 'glTF'

/** Reads the dropped file as a gltf-transform document (a .glb, or a self-contained .gltf). */
async function readDocument(file: { name: string; bytes: ArrayBuffer }): Promise<Document> {
  const io = new WebIO();
  const b = new Uint8Array(file.bytes);
  if (b.byteLength >= 12 && new DataView(file.bytes).getUint32(0, true) === GLB_MAGIC) return io.readBinary(b);
  const json = JSON.parse(new TextDecoder().decode(b)) as Record<string, unknown>;
  return io.readJSON({ json: json as never, resources: {} });
}

export async function runBakeRequest(req: BakeRequest, onProgress: BakeProgress | null): Promise<BakeOutcome> {
  const notes: string[] = [];
  let document: Document | null = null;
  if (req.file) {
    try {
      document = await readDocument(req.file);
    } catch (e) {
      notes.push(`materials of ${req.file.name} not carried: gltf-transform could not read the file (${e instanceof Error ? e.message : String(e)})`);
    }
  }
  const { document: baked, stats, summary } = bakeScenario(
    { model: req.model, rig: req.rig, vertexLists: req.vertexLists, document, label: req.label },
    req.scenario,
    { character: req.options, onProgress },
  );
  const bytes = await new WebIO().writeBinary(baked);
  notes.push(...stats.dropped);
  return {
    bytes,
    frames: stats.frames,
    morphTargets: stats.morphTargets,
    morphError: stats.morphError,
    morphTolerance: stats.morphTolerance,
    summary,
    notes,
    withDocument: document !== null,
  };
}
