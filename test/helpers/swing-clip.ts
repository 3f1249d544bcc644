// A synthetic clip for the built-in character (tests only): a walk-like arm
// swing and body bob, LINEAR keys every 1/30 s over a 1.2 s loop. The truth
// for the layering tests is the clip itself (the pose it gives with no reach).
import type { AnimationClip, ClipChannel } from '../../src/core/anim/clip.ts';
import type { CharacterModel } from '../../src/core/model.ts';

export function swingClip(model: CharacterModel, arms: string[], body: string, name = 'swing'): AnimationClip {
  const sk = model.skeleton;
  const period = 1.2, keys = 37;
  const times = Float32Array.from({ length: keys }, (_, k) => (k * period) / (keys - 1));
  const channels: ClipChannel[] = [];
  arms.forEach((arm, a) => {
    const bone = sk.names.indexOf(arm);
    if (bone < 0) throw new Error(`no bone ${arm}`);
    const values = new Float32Array(keys * 4);
    const r = sk.restRotations;
    for (let k = 0; k < keys; k++) {
      // rest rotation, then a swing of +-0.35 rad about the bone's local x axis
      const ang = 0.35 * Math.sin((2 * Math.PI * times[k]) / period + a * Math.PI);
      const s = Math.sin(ang / 2), c = Math.cos(ang / 2);
      const [x, y, z, w] = [r[bone * 4], r[bone * 4 + 1], r[bone * 4 + 2], r[bone * 4 + 3]];
      // q = rest * (s, 0, 0, c)
      values[k * 4] = w * s + x * c;
      values[k * 4 + 1] = y * c + z * s;
      values[k * 4 + 2] = z * c - y * s;
      values[k * 4 + 3] = w * c - x * s;
    }
    channels.push({ bone, path: 'rotation', interpolation: 'LINEAR', times, values });
  });
  const b = sk.names.indexOf(body);
  if (b < 0) throw new Error(`no bone ${body}`);
  const tv = new Float32Array(keys * 3);
  for (let k = 0; k < keys; k++) {
    tv[k * 3] = sk.restTranslations[b * 3];
    tv[k * 3 + 1] = sk.restTranslations[b * 3 + 1] + 0.03 * Math.sin((4 * Math.PI * times[k]) / period);
    tv[k * 3 + 2] = sk.restTranslations[b * 3 + 2];
  }
  channels.push({ bone: b, path: 'translation', interpolation: 'LINEAR', times, values: tv });
  return { name, duration: period, channels };
}
