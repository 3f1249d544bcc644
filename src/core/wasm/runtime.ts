/**
 * Loader and linear-memory manager of the WebAssembly SIMD kernels
 * (kernels.c, embedded as base64 in kernels-wasm.ts by `npm run build:wasm`).
 *
 * Design note: how vertex buffers reach linear memory (measured numbers in
 * docs/wasm.md).
 * - The jobs keep taking ordinary caller-owned typed arrays. A run copies
 *   its inputs into linear memory (`TypedArray.set`, a memcpy), calls the
 *   kernel, and copies the outputs back. Measured (bench `ffd` cases
 *   path=wasm against path=wasm-kernel, the kernel alone, --cpu, on the
 *   loaded 2-core EPYC): ~6% of a tricubic run with normals at 100k
 *   vertices, 10-30% of a positions-only run at 1M (24 MB moved per run,
 *   memory bound). That is the price of keeping every caller (Character,
 *   bake, GPU pack, workers) unchanged: views into linear memory handed to
 *   callers would detach whenever the memory grows. Static per-mesh data
 *   (skin joints and weights) is packed into linear memory once, at
 *   SkinningJob.validate(), not per frame.
 * - No per-frame allocation: per-frame data goes to one shared scratch
 *   region (runs are synchronous, so all jobs of a thread can share it),
 *   laid out the same way every frame, and each job caches the typed-array
 *   views it copies through (ViewSlots), rebuilt only when the memory grows
 *   (growth detaches every view of the old buffer: views are checked against
 *   `memory.buffer` before use) or a size changes.
 * - Linear memory only grows (WebAssembly cannot shrink it): the high-water
 *   mark of the largest job stays allocated. Persistent blocks (packed skin
 *   weights) are freed when their job is garbage-collected
 *   (FinalizationRegistry) and reused by later allocations of a fitting size.
 *
 * The module's bytes: the embedded base64, decoded here on first use, unless
 * a host set a source of the bytes themselves (module-source.ts; the CLI's
 * one-script build reads dist/cli/kernels.wasm).
 *
 * Availability: `wasmKernels()` compiles synchronously on first use; where
 * the engine refuses that (Chromium's main thread refuses synchronous
 * compilation of modules over 4 KB) it returns null until
 * `initWasmKernels()` (asynchronous) has resolved; jobs asked for 'wasm' use
 * the JS kernels meanwhile (their `lastPath` says which ran). Feature
 * detection is `WebAssembly.validate` of the module itself (SIMD128 and bulk
 * memory).
 */
import type { WasmKernelExports, WebAssemblyLike } from './webassembly.d.ts';
import { KERNELS_WASM_BASE64 } from './kernels-wasm.ts';
import { kernelsModuleSource } from './module-source.ts';

/** Which kernels a job uses: 'wasm' (WebAssembly SIMD, where available; the default) or 'js'. */
export type KernelChoice = 'wasm' | 'js';
export const KERNEL_CHOICES: readonly KernelChoice[] = ['wasm', 'js'];

const B64 = 'ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/';

/** Decodes standard base64 (no atob: the core runs without DOM or Node globals). */
export function decodeBase64(s: string): Uint8Array {
  const lut = new Uint8Array(128).fill(255);
  for (let i = 0; i < 64; i++) lut[B64.charCodeAt(i)] = i;
  let len = s.length;
  while (len > 0 && s[len - 1] === '=') len--;
  const out = new Uint8Array((len * 3) >> 2);
  let acc = 0, bits = 0, o = 0;
  for (let i = 0; i < len; i++) {
    const v = lut[s.charCodeAt(i) & 127];
    if (v === 255) throw new Error(`kernels-wasm.ts: invalid base64 at ${i}`);
    acc = (acc << 6) | v; bits += 6;
    if (bits >= 8) { bits -= 8; out[o++] = (acc >> bits) & 255; }
  }
  return out;
}

const PAGE = 65536;

/**
 * Cached views, one per slot (a chunk of a run): `subarray` of a caller's
 * array, or a Float32Array on linear memory; rebuilt only when the array
 * (or the memory's buffer), the start or the length of that slot changes.
 * Allocation-free while a job's chunks stay the same from run to run.
 */
export class ViewSlots {
  private readonly src: (Float32Array | ArrayBuffer | null)[] = [];
  private readonly start: number[] = [];
  private readonly len: number[] = [];
  private readonly views: (Float32Array | null)[] = [];
  private grow(slot: number): void {
    while (this.views.length <= slot) { this.src.push(null); this.start.push(-1); this.len.push(-1); this.views.push(null); }
  }
  /** a.subarray(start, start + len) (a itself when that is all of it). */
  sub(slot: number, a: Float32Array, start: number, len: number): Float32Array {
    if (start === 0 && len === a.length) return a;
    if (slot >= this.views.length) this.grow(slot);
    if (this.src[slot] !== a || this.start[slot] !== start || this.len[slot] !== len) {
      this.views[slot] = a.subarray(start, start + len);
      this.src[slot] = a; this.start[slot] = start; this.len[slot] = len;
    }
    return this.views[slot] as Float32Array;
  }
  /** len floats of linear memory at byte offset ptr. */
  mem(slot: number, k: WasmKernels, ptr: number, len: number): Float32Array {
    const b = k.exports.memory.buffer;
    if (slot >= this.views.length) this.grow(slot);
    if (this.src[slot] !== b || this.start[slot] !== ptr || this.len[slot] !== len) {
      this.views[slot] = new Float32Array(b, ptr, len);
      this.src[slot] = b; this.start[slot] = ptr; this.len[slot] = len;
    }
    return this.views[slot] as Float32Array;
  }
}

/** The instantiated kernels and their linear memory. One per thread (module-level singleton). */
export class WasmKernels {
  readonly exports: WasmKernelExports;
  private top: number;
  private readonly freeList: number[] = []; // pairs ptr, size
  private readonly sizes = new Map<number, number>();
  private scratchPtr = 0;
  private scratchSize = 0;
  private f32buf: ArrayBuffer | null = null;
  private f32view: Float32Array | null = null;
  private u16view: Uint16Array | null = null;
  private u32view: Uint32Array | null = null;
  private u8view: Uint8Array | null = null;
  private f64view: Float64Array | null = null;
  private readonly registry: { register(o: object, v: { ptr: number }): void } | null;

  constructor(exports: WasmKernelExports) {
    this.exports = exports;
    this.top = (exports.__heap_base.value + 63) & ~63;
    const FR = (globalThis as { FinalizationRegistry?: new (cb: (v: { ptr: number }) => void) => { register(o: object, v: { ptr: number }): void } }).FinalizationRegistry;
    this.registry = FR ? new FR((cell: { ptr: number }) => { if (cell.ptr !== 0) this.free(cell.ptr); }) : null;
  }

  private refresh(): void {
    const b = this.exports.memory.buffer;
    if (b !== this.f32buf) {
      this.f32buf = b;
      this.f32view = new Float32Array(b);
      this.u16view = new Uint16Array(b);
      this.u32view = new Uint32Array(b);
      this.u8view = new Uint8Array(b);
      this.f64view = new Float64Array(b);
    }
  }
  /** Whole-memory views (valid until the next allocation that grows the memory). */
  get f32(): Float32Array { this.refresh(); return this.f32view as Float32Array; }
  get u16(): Uint16Array { this.refresh(); return this.u16view as Uint16Array; }
  get u32(): Uint32Array { this.refresh(); return this.u32view as Uint32Array; }
  get u8(): Uint8Array { this.refresh(); return this.u8view as Uint8Array; }
  get f64(): Float64Array { this.refresh(); return this.f64view as Float64Array; }

  private ensureMemory(end: number): void {
    const have = this.exports.memory.buffer.byteLength;
    if (end > have) this.exports.memory.grow(Math.ceil((end - have) / PAGE));
  }

  /** A 64-byte aligned block of `bytes`; first fit from freed blocks, else from the top. */
  alloc(bytes: number): number {
    const size = (Math.max(bytes, 1) + 63) & ~63;
    const fl = this.freeList;
    for (let i = 0; i < fl.length; i += 2) {
      if (fl[i + 1] >= size) {
        const ptr = fl[i];
        if (fl[i + 1] === size) fl.splice(i, 2);
        else { fl[i] = ptr + size; fl[i + 1] -= size; }
        this.sizes.set(ptr, size);
        return ptr;
      }
    }
    const ptr = this.top;
    this.ensureMemory(ptr + size);
    this.top = ptr + size;
    this.sizes.set(ptr, size);
    return ptr;
  }

  free(ptr: number): void {
    const size = this.sizes.get(ptr);
    if (size === undefined) return;
    this.sizes.delete(ptr);
    this.freeList.push(ptr, size);
  }

  /**
   * Frees `cell.ptr` (the block it holds then; 0 for none) when `owner` is
   * garbage-collected, where FinalizationRegistry exists. `cell` must not
   * reference `owner`.
   */
  freeWith(owner: object, cell: { ptr: number }): void {
    this.registry?.register(owner, cell);
  }

  /**
   * The shared per-run scratch region, at least `bytes` long: valid until the
   * next scratch() call (so only within one synchronous run). Grows (moves)
   * only when a larger one is asked for.
   */
  scratch(bytes: number): number {
    if (bytes > this.scratchSize) {
      if (this.scratchSize > 0) this.free(this.scratchPtr);
      const size = Math.max(bytes, this.scratchSize * 2, 1 << 16);
      this.scratchPtr = this.alloc(size);
      this.scratchSize = size;
    }
    return this.scratchPtr;
  }

  /** Bytes of linear memory in use by blocks and the scratch region (tests and docs). */
  get memoryBytes(): number { return this.exports.memory.buffer.byteLength; }
}

let api: WebAssemblyLike | null | undefined;
let instance: WasmKernels | null = null;
let failed: string | null = null;
let syncRefused = false;

function webAssembly(): WebAssemblyLike | null {
  if (api === undefined) api = (globalThis as { WebAssembly?: WebAssemblyLike }).WebAssembly ?? null;
  return api;
}

let bytesCache: Uint8Array | null = null;
/** The module's bytes: from the source a host set (module-source.ts), else decoded from the embedded base64. */
function moduleBytes(): Uint8Array {
  if (bytesCache === null) {
    const source = kernelsModuleSource();
    bytesCache = source !== null ? source() : decodeBase64(KERNELS_WASM_BASE64);
  }
  return bytesCache;
}

function instantiate(W: WebAssemblyLike, module: object): WasmKernels {
  const inst = new W.Instance(module, {});
  return new WasmKernels(inst.exports as unknown as WasmKernelExports);
}

/** Whether this engine can run the kernels at all (WebAssembly with SIMD128 and bulk memory). */
export function wasmSimdSupported(): boolean {
  const W = webAssembly();
  if (W === null || typeof W.validate !== 'function') return false;
  try { return W.validate(moduleBytes()); } catch { return false; }
}

/**
 * The kernels, instantiated on first call (synchronously), or null where
 * WebAssembly SIMD is unavailable or synchronous compilation is refused and
 * initWasmKernels() has not finished yet. Never throws.
 */
export function wasmKernels(): WasmKernels | null {
  if (instance !== null) return instance;
  if (failed !== null || syncRefused) return null;
  if (!wasmSimdSupported()) { failed = 'WebAssembly SIMD128 is not supported by this engine'; return null; }
  const W = webAssembly() as WebAssemblyLike;
  try {
    instance = instantiate(W, new W.Module(moduleBytes()));
  } catch {
    syncRefused = true; // e.g. a browser main thread: initWasmKernels() compiles asynchronously
  }
  return instance;
}

/** Compiles the kernels asynchronously (for browser main threads); resolves to them, or null where unsupported. */
export async function initWasmKernels(): Promise<WasmKernels | null> {
  if (instance !== null) return instance;
  if (!wasmSimdSupported()) return null;
  const W = webAssembly() as WebAssemblyLike;
  try {
    instance = instantiate(W, await W.compile(moduleBytes()));
  } catch (e) {
    failed = String(e);
  }
  return instance;
}

/**
 * Tests only: forget the instance and use `override` as the WebAssembly
 * namespace (null: behave as an engine without WebAssembly; undefined: the
 * real global again).
 */
export function resetWasmKernelsForTesting(override?: WebAssemblyLike | null): void {
  api = override === undefined ? undefined : override;
  instance = null; failed = null; syncRefused = false;
}
