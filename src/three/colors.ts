/**
 * Colour ramp for displacement: t = 0 (at rest) is blue, then cyan, green,
 * yellow, and t >= 1 is red. Linear RGB in 0..1 (three.js working colour space).
 */
const STOPS = [
  [0.1, 0.3, 1.0],
  [0.0, 0.85, 0.9],
  [0.1, 0.9, 0.2],
  [1.0, 0.9, 0.0],
  [1.0, 0.1, 0.05],
];

/** Writes the ramp colour for t (clamped to [0, 1]) at out[offset..offset+2]; returns out. NaN gives red. */
export function displacementColor<T extends { [i: number]: number }>(out: T, t: number, offset = 0): T {
  const x = t >= 0 ? (t <= 1 ? t : 1) : t < 0 ? 0 : 1;
  const f = x * (STOPS.length - 1);
  const s = Math.min(STOPS.length - 2, Math.floor(f));
  const u = f - s;
  const a = STOPS[s], b = STOPS[s + 1];
  out[offset] = a[0] + (b[0] - a[0]) * u;
  out[offset + 1] = a[1] + (b[1] - a[1]) * u;
  out[offset + 2] = a[2] + (b[2] - a[2]) * u;
  return out;
}
