/**
 * Clip playback for a Character: which of the model's clips plays, its clock
 * (speed, loop, pause, seek) and the cross-fade from the previous clip. Each
 * frame `advance(clock)` moves the clocks and `sample(out)` writes the animated
 * local pose: the sampling job (src/core/anim) on the current clip, and while
 * a cross-fade runs a second sampling job on the previous clip and a blend
 * job between the two. With no clip playing the output is the rest pose.
 *
 * Allocation: `play()` prepares the clip (once per clip object; it may
 * allocate); `advance()` and `sample()` allocate nothing. The two samplers
 * swap roles on each play(), so a clip being faded out is not prepared again.
 */
import type { AnimationClip } from '../anim/clip.ts';
import { copyLocalPose, createLocalPose, type LocalPose } from '../anim/pose.ts';
import { BlendJob, SamplingJob } from '../anim/sample.ts';
import { ElasticFFDError } from '../errors.ts';
import type { SkeletonDesc } from '../model.ts';

export interface PlayOptions {
  /** Wrap the clip's time (default true); otherwise it holds its last pose. */
  loop?: boolean;
  /** Clock speed, 1 = authored (default: the Character's `clipSpeed` option). */
  speed?: number;
  /** Seconds of cross-fade from what played before (default: the `crossFade` option; 0 = a cut). */
  crossFade?: number;
  /** Clip time to start at, seconds (default 0). */
  time?: number;
}

export class ClipPlayer {
  readonly clips: readonly AnimationClip[];
  /** Index of the playing clip in `clips`, -1 for none (the rest pose). */
  current = -1;
  /** Clip time of the playing clip, seconds (not wrapped: the sampler wraps it). */
  time = 0;
  speed = 1;
  loop = true;
  paused = false;
  private prev = -1;
  private prevTime = 0;
  private prevSpeed = 1;
  private fadeTime = 0;
  private fadeDuration = 0;
  private a = new SamplingJob();
  private b = new SamplingJob();
  private readonly blend = new BlendJob();
  private readonly rest: LocalPose;
  private readonly scratch: LocalPose;
  /** The pose `sample()` writes (owned by the caller). */
  readonly output: LocalPose;

  constructor(skeleton: SkeletonDesc, clips: readonly AnimationClip[], output: LocalPose) {
    this.clips = clips;
    this.output = output;
    this.rest = createLocalPose(skeleton);
    this.scratch = createLocalPose(skeleton);
    for (const s of [this.a, this.b]) { s.rest = this.rest; }
    this.blend.rotation = 'slerp';
  }

  /** The clip's index from its name or index; throws naming the valid ones. */
  clipIndex(clip: string | number, where = 'clip'): number {
    return findClipIndex(this.clips, clip, where);
  }

  /** Name of the playing clip, or null. */
  get currentName(): string | null {
    return this.current >= 0 ? this.clips[this.current].name : null;
  }

  /** True while a cross-fade runs. */
  get fading(): boolean {
    return this.fadeTime < this.fadeDuration;
  }

  /** `defaults`: the speed and cross-fade when `options` gives none (the Character's options). */
  play(clip: string | number, options: PlayOptions, defaults: { readonly clipSpeed: number; readonly crossFade: number }): void {
    const i = this.clipIndex(clip);
    const speed = options.speed ?? defaults.clipSpeed, fade = options.crossFade ?? defaults.crossFade, time = options.time ?? 0;
    if (!Number.isFinite(speed)) throw new ElasticFFDError('play.speed', `expected a finite number, got ${speed}`);
    if (!(fade >= 0) || !Number.isFinite(fade)) throw new ElasticFFDError('play.crossFade', `expected a finite number of seconds >= 0, got ${fade}`);
    if (!Number.isFinite(time)) throw new ElasticFFDError('play.time', `expected a finite number of seconds, got ${time}`);
    // what plays now fades out (swap the samplers: the outgoing clip stays prepared)
    this.prev = this.current; this.prevTime = this.time; this.prevSpeed = this.paused ? 0 : this.speed;
    this.swap();
    this.current = i; this.time = time; this.speed = speed; this.loop = options.loop ?? true; this.paused = false;
    const s = this.a;
    s.clip = this.clips[i]; s.loop = this.loop; s.time = time;
    s.validate();
    this.fadeTime = 0; this.fadeDuration = fade; // from the previous clip, or from rest (prev -1)
  }

  /** Stops playback: the pose goes to rest over `crossFade` seconds. */
  stop(crossFade: number): void {
    if (!(crossFade >= 0) || !Number.isFinite(crossFade)) throw new ElasticFFDError('stop.crossFade', `expected a finite number of seconds >= 0, got ${crossFade}`);
    if (this.current < 0) return;
    this.prev = this.current; this.prevTime = this.time; this.prevSpeed = this.paused ? 0 : this.speed;
    this.swap();
    this.current = -1; this.time = 0;
    this.fadeTime = 0; this.fadeDuration = crossFade;
  }

  seek(time: number): void {
    if (!Number.isFinite(time)) throw new ElasticFFDError('seek', `expected a finite time in seconds, got ${time}`);
    this.time = time;
  }

  /**
   * Moves the clocks by dt = `clock[0]` seconds (scaled by each clip's speed;
   * the cross-fade in plain seconds). dt comes in a typed array, not as a float
   * argument, which V8 boxes (16 B) where it does not inline the call.
   */
  advance(clock: Float64Array): void {
    const dt = clock[0];
    if (!this.paused) this.time += this.speed * dt;
    if (this.fading) { this.prevTime += this.prevSpeed * dt; this.fadeTime += dt; }
  }

  /** Writes the animated local pose into `output` (rest where nothing plays). */
  sample(): void {
    const out = this.output;
    if (this.current >= 0) {
      const s = this.a;
      s.time = this.time; s.loop = this.loop;
      s.run();
    } else copyLocalPose(out, this.rest);
    if (this.fading && this.fadeDuration > 0) {
      if (this.prev >= 0) {
        const s = this.b;
        s.time = this.prevTime;
        s.run();
      } else copyLocalPose(this.scratch, this.rest);
      const bl = this.blend;
      bl.a = this.scratch; bl.b = out; bl.output = out;
      bl.weight = Math.min(1, this.fadeTime / this.fadeDuration);
      bl.run();
    }
  }

  /** The current sampler becomes the outgoing one (output: scratch); the other will sample the next clip into `output`. */
  private swap(): void {
    const t = this.a; this.a = this.b; this.b = t;
    this.b.loop = this.loop;
    this.a.output = this.output; this.b.output = this.scratch;
    if (this.b.clip) this.b.validate();
  }
}

/**
 * Index of `clip` in `clips`: a name, an index, or a string of digits naming
 * an index (for command lines; a clip named so wins). Throws ElasticFFDError
 * at `where` listing the valid clips.
 */
export function findClipIndex(clips: readonly AnimationClip[], clip: string | number, where = 'clip'): number {
  const n = clips.length;
  // (no closure, and the list of clips only for the error: play() runs during playback)
  if (typeof clip === 'number') {
    if (Number.isInteger(clip) && clip >= 0 && clip < n) return clip;
    throw new ElasticFFDError(where, `no clip with index ${clip} (${clipList(clips)})`);
  }
  for (let i = 0; i < n; i++) if (clips[i].name === clip) return i;
  if (/^\d+$/.test(clip) && Number(clip) < n) return Number(clip);
  throw new ElasticFFDError(where, `no clip named ${JSON.stringify(clip)} (${clipList(clips)})`);
}

function clipList(clips: readonly AnimationClip[]): string {
  return clips.length === 0 ? 'the model has no clips' : `clips: ${clips.map((c, i) => `${i} "${c.name}"`).join(', ')}`;
}
