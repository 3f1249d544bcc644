// The model's clips for tests: model.clips when the loader gives them, else a
// direct reading of the glTF document's animations (channels on joint nodes,
// matched by node name to the model's bones; other channels dropped). An
// independent reading, used only until/unless the loader's clips are there.
import type { Document } from '@gltf-transform/core';
import type { AnimationClip, ChannelPath, ClipChannel, Interpolation } from '../../src/core/anim/clip.ts';
import type { CharacterModel } from '../../src/core/model.ts';

export function clipsOf(model: CharacterModel, document: Document): AnimationClip[] {
  if (model.clips && model.clips.length) return model.clips;
  const names = model.skeleton.names;
  return document.getRoot().listAnimations().map((a, i) => {
    const channels: ClipChannel[] = [];
    let duration = 0;
    for (const c of a.listChannels()) {
      const node = c.getTargetNode(), path = c.getTargetPath() as ChannelPath, s = c.getSampler();
      if (!node || !s || (path as string) === 'weights') continue;
      const bone = names.indexOf(node.getName());
      if (bone < 0) continue;
      const times = Float32Array.from(s.getInput()!.getArray()!);
      const values = Float32Array.from(s.getOutput()!.getArray()!);
      duration = Math.max(duration, times[times.length - 1]);
      channels.push({ bone, path, interpolation: s.getInterpolation() as Interpolation, times, values });
    }
    return { name: a.getName() || `clip${i}`, duration, channels };
  });
}
