// The textbook closed form of the unit-mass damped oscillator y'' = -k y - c y'
// (y = x - target), written independently of src/core/springs: the under- and
// critically damped cases in their trigonometric / polynomial forms, the
// over-damped case as a sum of the two real exponentials e^{r1 t}, e^{r2 t}.

export type Regime = 'under' | 'critical' | 'over';

export function regimeOf(ratio: number): Regime {
  return ratio < 1 ? 'under' : ratio === 1 ? 'critical' : 'over';
}

/** [y(t), v(t)] from y(0) = y0, v(0) = v0, with k = ω², c = 2 ζ ω. */
export function oscillator(omega: number, ratio: number, y0: number, v0: number, t: number): [number, number] {
  const k = omega * omega, g = ratio * omega;
  const regime = regimeOf(ratio);
  if (regime === 'under') {
    const wd = omega * Math.sqrt(1 - ratio * ratio);
    const E = Math.exp(-g * t), co = Math.cos(wd * t), si = Math.sin(wd * t);
    return [E * (y0 * co + ((v0 + g * y0) / wd) * si), E * (v0 * co - ((k * y0 + g * v0) / wd) * si)];
  }
  if (regime === 'critical') {
    const E = Math.exp(-omega * t);
    return [E * (y0 + (v0 + omega * y0) * t), E * (v0 - (omega * v0 + k * y0) * t)];
  }
  const s = omega * Math.sqrt(ratio * ratio - 1);
  const r1 = -g + s, r2 = -g - s;
  const A = (v0 - r2 * y0) / (r1 - r2), B = (r1 * y0 - v0) / (r1 - r2);
  const e1 = Math.exp(r1 * t), e2 = Math.exp(r2 * t);
  return [A * e1 + B * e2, A * r1 * e1 + B * r2 * e2];
}

/** Natural angular frequency ω = 2π f. */
export function omegaOf(hz: number): number {
  return 2 * Math.PI * hz;
}
