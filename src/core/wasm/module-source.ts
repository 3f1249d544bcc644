/**
 * Where the kernels' module bytes come from when a host has them as bytes:
 * runtime.ts decodes the base64 that kernels-wasm.ts embeds unless a source
 * was set here before the kernels' first use. The CLI's one-script build
 * (scripts/build-cli.mjs) sets one that reads dist/cli/kernels.wasm, the same
 * bytes: decoding the base64 in JavaScript was ~3% of the samples of 5 CPU
 * profiles of `elastic-ffd inspect CesiumMan.glb` (19:02 UTC), and the build's
 * former replacement made that base64 from the file's bytes at the script's
 * start (~9 ms on the loaded host, timed alone). Its own
 * module (imports nothing), so that the replacement of kernels-wasm.ts in
 * that build can set it without an import cycle through runtime.ts.
 */
let source: (() => Uint8Array) | null = null;

/** Sets (or, with null, clears) the function that returns the kernels' module bytes (called once, on first use). */
export function setKernelsModuleSource(s: (() => Uint8Array) | null): void {
  source = s;
}

/** The source set with setKernelsModuleSource, or null (then the embedded base64 is decoded). */
export function kernelsModuleSource(): (() => Uint8Array) | null {
  return source;
}
