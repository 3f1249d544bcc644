/**
 * `elastic-ffd bake [model.glb | --builtin] --reach x,y,z -o out.glb`: runs
 * the reach / hold / release / settle scenario and writes a glTF that plays
 * it back in any viewer (bone animation + morph targets, src/bake/bake.ts).
 *
 * Everything that can be wrong with the command line is checked before the
 * model is read, and the file is written once, at the end, through
 * `writeFileAtomic`: on any error nothing is written.
 */
import { extname } from 'node:path';
import { Format, NodeIO } from '@gltf-transform/core';
import type { Document, ILogger } from '@gltf-transform/core';
import { validateScenario, findClipIndex, ElasticFFDError } from 'elastic-ffd/core';
import { bakeScenario, type BakeOptions, type BakeStage } from 'elastic-ffd/bake';
import { loadCharacterSource } from '../character-source.ts';
import { writeFileAtomic } from '../formats/atomic.ts';
import { createProgress } from '../progress.ts';
import { GLTF_LIMITS } from 'elastic-ffd/io';
import { BAKE_FLAG_GROUP, CHARACTER_FLAGS, SCENARIO_FLAG_GROUP, helpLines, parseArgsOptions, readFlags } from '../options.ts';
import { characterFromFlags, describeStretch, maxVerticesFromFlags, SCENARIO_FLAGS, scenarioFromFlags } from './simulate.ts';
import { modelFileArg, parseCommandArgs } from '../args.ts';
import { MOTION_USAGE, motionOptionsFromFlags } from '../motion-flags.ts';

export const usage = `usage: elastic-ffd bake [model.glb | model.gltf | --builtin] --reach x,y,z -o out.glb [options]

Runs the reach / hold / release / settle scenario (as 'simulate' does) and
writes a glTF that plays it back in any viewer: bone animation (translation,
rotation, scale per joint, a key per frame at --fps) and the lattice
deformation as morph targets with animated weights. The rest pose of the mesh
is the model's bind pose; materials, textures, UVs and vertex colours are kept.

options:
  -o, --output file    the .glb (binary) or .gltf (one JSON file, data embedded) to write (required)
  --builtin            the built-in character (default when no file is given)
  --rig rig.json       rig description (default: the built-in rig, or auto-rig for a glTF)
${helpLines(SCENARIO_FLAG_GROUP)}
                       (with --clip the reach is layered on that clip; every clip of the
                       model is written too, unchanged)
${helpLines(CHARACTER_FLAGS)}
  --max-vertices n     most vertices of a glTF model (default ${GLTF_LIMITS.maxVertices})
  --carry path.json    grab and carry along timed points (see 'simulate --help')
${MOTION_USAGE}
${helpLines(BAKE_FLAG_GROUP)}
  --no-normals         do not bake normal deltas (smaller file, rest-pose shading of the stretch)
  --json               print the summary as JSON`;

const quietLogger: ILogger = { debug: () => {}, info: () => {}, warn: () => {}, error: () => {} };

const STAGE_LABEL: Record<BakeStage, string> = { simulate: 'simulating', basis: 'morph basis', document: 'building glTF' };

export async function run(args: string[]): Promise<number> {
  const { values, positionals } = parseCommandArgs(args, {
    ...SCENARIO_FLAGS,
    output: { type: 'string', short: 'o' },
    ...parseArgsOptions(BAKE_FLAG_GROUP),
    'no-normals': { type: 'boolean' },
    json: { type: 'boolean' },
  } as const);
  // ---- everything about the command line, before reading anything
  const modelFile = modelFileArg(positionals, values.builtin as boolean | undefined, args);
  const output = values.output;
  if (!output) throw new ElasticFFDError('-o', 'is required: the .glb or .gltf file to write');
  const ext = extname(output).toLowerCase();
  if (ext !== '.glb' && ext !== '.gltf') throw new ElasticFFDError('-o', `expected a .glb or .gltf file name, got '${output}'`);
  const scenario = scenarioFromFlags(values);
  const maxVertices = maxVerticesFromFlags(values);
  validateScenario(scenario);
  const character = { ...characterFromFlags(values), ...motionOptionsFromFlags(values) }; // + --gravity, --wind, --colliders
  const bake = readFlags(BAKE_FLAG_GROUP, values) as Partial<BakeOptions>;

  // ---- the character
  const file = modelFile;
  const src = await loadCharacterSource(file, values.rig ?? null, maxVertices);
  const document: Document | null = src.document;
  if (scenario.clip != null) scenario.clip = findClipIndex(src.model.clips ?? [], scenario.clip, '--clip'); // refused, listing the valid ones

  // ---- bake
  const progress = createProgress(process.stderr);
  const t0 = performance.now();
  let bytes: Uint8Array;
  let result: ReturnType<typeof bakeScenario>;
  try {
    result = bakeScenario({ ...src, document }, scenario, {
      character, ...bake, normals: !values['no-normals'],
      onProgress: (stage, done, total) => progress.update(STAGE_LABEL[stage], done, total),
    });
    progress.update('writing', 0, 1);
    checkFiniteDocument(result.document); // written only when every value is finite
    bytes = ext === '.glb' ? await new NodeIO().setLogger(quietLogger).writeBinary(result.document) : await embeddedGltf(result.document);
    await writeFileAtomic(output, bytes);
  } finally {
    progress.done();
  }
  const ms = performance.now() - t0;

  // ---- report
  const { summary, stats } = result;
  if (values.json) {
    console.log(JSON.stringify({ source: src.label, output, bytes: bytes.length, wallMs: ms, summary, stats }));
    return 0;
  }
  for (const n of src.notes) console.log(n);
  if (stats.dropped.length) console.log('from the source, not in the bake:');
  for (const d of stats.dropped) console.log(`  ${d}`);
  if (!stats.morphConverged) console.log(`warning: ${stats.morphTargets} morph targets (--max-targets) leave an error of ${fmt(stats.morphError)}, above the tolerance ${fmt(stats.morphTolerance)}`);
  const reached = summary.reached ? `reached the target (closest ${summary.closest.toPrecision(3)})` : `did not reach the target (closest ${summary.closest.toPrecision(3)})`;
  // measured error first, then the tolerance, and which side of it the error is
  const accuracy = stats.morphError <= stats.morphTolerance
    ? `morph error ${fmt(stats.morphError)}, within the tolerance ${fmt(stats.morphTolerance)}`
    : `morph error ${fmt(stats.morphError)}, above the tolerance ${fmt(stats.morphTolerance)}`;
  console.log(
    `${src.label}, ${summary.limb}${scenario.clip != null ? ` on clip "${src.model.clips![scenario.clip as number].name}"` : ''}: ${reached}; ${describeStretch(summary, scenario.duration > scenario.hold)}; ` +
    `${stats.frames} frames, ${stats.joints} joints, ${stats.morphTargets} morph targets (${accuracy}); ` +
    `${bytes.length.toLocaleString('en-US')} bytes to ${output} in ${(ms / 1000).toFixed(2)} s`,
  );
  return 0;
}

function fmt(x: number): string {
  return x.toPrecision(2);
}

/** A single-file .gltf: the JSON with its buffers and images as base64 data: URIs. */
async function embeddedGltf(doc: Document): Promise<Uint8Array> {
  const io = new NodeIO().setLogger(quietLogger);
  const { json, resources } = await io.writeJSON(doc, { format: Format.GLTF });
  const dataUri = (uri: string, mime: string): string => {
    const bytes = resources[uri];
    if (!bytes) throw new ElasticFFDError('-o', `internal: resource '${uri}' missing from the written glTF`);
    return `data:${mime};base64,${Buffer.from(bytes).toString('base64')}`;
  };
  for (const b of json.buffers ?? []) if (b.uri) b.uri = dataUri(b.uri, 'application/octet-stream');
  for (const im of json.images ?? []) if (im.uri) im.uri = dataUri(im.uri, im.mimeType ?? 'image/png');
  return new TextEncoder().encode(JSON.stringify(json));
}

/** Every accessor of the baked document holds finite values, or nothing is written (a failure is the bake's fault). */
function checkFiniteDocument(doc: Document): void {
  doc.getRoot().listAccessors().forEach((acc, i) => {
    const a = acc.getArray();
    if (!a) return;
    for (let k = 0; k < a.length; k++) {
      if (!Number.isFinite(a[k])) {
        throw new ElasticFFDError(`bake: accessors[${i}]${acc.getName() ? ` '${acc.getName()}'` : ''}[${Math.floor(k / acc.getElementSize())}]`,
          'internal error: the bake produced a non-finite value; nothing written (please report this with the command line and input files)');
      }
    }
  });
}
