/**
 * The few WebAssembly JS-API types src/core/wasm uses, declared here so that
 * the core compiles without the DOM lib (the WebAssembly global is reached
 * through `globalThis` and typed with these). Keep every WebAssembly type
 * the core needs in this one file.
 */
export interface WasmMemoryLike {
  readonly buffer: ArrayBuffer;
  grow(pages: number): number;
}

export interface WasmKernelExports {
  readonly memory: WasmMemoryLike;
  readonly __heap_base: { readonly value: number };
  ffd_f32(l: number, m: number, n: number, flags: number, P: number, D: number, pin: number, pout: number, nin: number, nout: number, blend: number, count: number, idx: number, base: number): number;
  skin_prep(mats: number, count: number, table: number): void;
  skin_f32(slots: number, mats: number, J: number, W: number, pin: number, pout: number, nin: number, nout: number, idx: number, count: number, table: number, kind: number, inFull: number): void;
  skin_f32_blocks(slots: number, mats: number, J: number, W: number, pin: number, pout: number, nin: number, nout: number, idx: number, count: number, btab: number, shift: number, table: number, kind: number, inFull: number): void;
  skin_f32_masked(slots: number, mats: number, J: number, W: number, pin: number, pout: number, nin: number, nout: number, first: number, count: number, cls: number, skin: number, table: number, kind: number): number;
  world_f32(M: number, similar: number, pin: number, nin: number, pout: number, nout: number, count: number): void;
  shift_out(P: number, at: number, w: number, keep: number, count: number, shift: number): void;
  shift_back(P: number, at: number, keep: number, count: number): void;
  face_margin(out: number, P: number, at: number, count: number, V: number): void;
}

/** The part of the WebAssembly namespace object used (validate, sync and async compile, instantiate). */
export interface WebAssemblyLike {
  validate(bytes: Uint8Array): boolean;
  Module: new (bytes: Uint8Array) => object;
  Instance: new (module: object, imports: object) => { readonly exports: object };
  compile(bytes: Uint8Array): Promise<object>;
}
