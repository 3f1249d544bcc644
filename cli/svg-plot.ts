/**
 * A small, dependency-free SVG line chart: stretch ratio and hand-to-target
 * distance over time, for `simulate --plot`. Two y axes (left: stretch, right:
 * distance), the release time marked.
 */
export interface PlotSeries { label: string; color: string; values: number[]; axis: 'left' | 'right' }

export function lineChartSVG(opts: { title: string; times: number[]; series: PlotSeries[]; markers?: { time: number; label: string }[]; width?: number; height?: number }): string {
  const W = opts.width ?? 800, H = opts.height ?? 360;
  const m = { l: 60, r: 70, t: 40, b: 45 };
  const pw = W - m.l - m.r, ph = H - m.t - m.b;
  const t0 = opts.times[0] ?? 0, t1 = opts.times[opts.times.length - 1] ?? 1;
  const x = (t: number) => m.l + ((t - t0) / (t1 - t0 || 1)) * pw;
  const range = (axis: 'left' | 'right') => {
    let lo = Infinity, hi = -Infinity;
    for (const s of opts.series) if (s.axis === axis) for (const v of s.values) if (Number.isFinite(v)) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
    if (lo === Infinity) { lo = 0; hi = 1; }
    if (axis === 'left') lo = Math.min(lo, 1);
    else lo = 0;
    if (hi - lo < 1e-9) hi = lo + 1;
    const pad = (hi - lo) * 0.05;
    return [lo - (axis === 'left' ? pad : 0), hi + pad];
  };
  const ranges = { left: range('left'), right: range('right') };
  const y = (v: number, axis: 'left' | 'right') => m.t + ph - ((v - ranges[axis][0]) / (ranges[axis][1] - ranges[axis][0])) * ph;
  const esc = (s: string) => s.replace(/&/g, '&amp;').replace(/</g, '&lt;').replace(/>/g, '&gt;');
  const fmt = (v: number) => (Math.abs(v) >= 100 ? v.toFixed(0) : Math.abs(v) >= 1 ? v.toFixed(2) : v.toFixed(3));
  const parts: string[] = [];
  parts.push(`<svg xmlns="http://www.w3.org/2000/svg" width="${W}" height="${H}" viewBox="0 0 ${W} ${H}" font-family="sans-serif" font-size="12">`);
  parts.push(`<rect width="${W}" height="${H}" fill="#fff"/>`);
  parts.push(`<text x="${W / 2}" y="22" text-anchor="middle" font-size="15">${esc(opts.title)}</text>`);
  parts.push(`<rect x="${m.l}" y="${m.t}" width="${pw}" height="${ph}" fill="none" stroke="#999"/>`);
  for (let i = 0; i <= 5; i++) {
    const t = t0 + ((t1 - t0) * i) / 5;
    parts.push(`<line x1="${x(t)}" y1="${m.t + ph}" x2="${x(t)}" y2="${m.t + ph + 5}" stroke="#999"/><text x="${x(t)}" y="${m.t + ph + 18}" text-anchor="middle">${fmt(t)}</text>`);
    for (const axis of ['left', 'right'] as const) {
      const v = ranges[axis][0] + ((ranges[axis][1] - ranges[axis][0]) * i) / 5;
      const yy = y(v, axis);
      const xx = axis === 'left' ? m.l - 6 : m.l + pw + 6;
      parts.push(`<text x="${xx}" y="${yy + 4}" text-anchor="${axis === 'left' ? 'end' : 'start'}">${fmt(v)}</text>`);
      if (axis === 'left') parts.push(`<line x1="${m.l}" y1="${yy}" x2="${m.l + pw}" y2="${yy}" stroke="#eee"/>`);
    }
  }
  parts.push(`<text x="${m.l + pw / 2}" y="${H - 8}" text-anchor="middle">time (s)</text>`);
  for (const mk of opts.markers ?? []) {
    parts.push(`<line x1="${x(mk.time)}" y1="${m.t}" x2="${x(mk.time)}" y2="${m.t + ph}" stroke="#888" stroke-dasharray="4 3"/><text x="${x(mk.time) + 4}" y="${m.t + 14}" fill="#555">${esc(mk.label)}</text>`);
  }
  opts.series.forEach((s, k) => {
    const pts = s.values.map((v, i) => (Number.isFinite(v) ? `${x(opts.times[i]).toFixed(2)},${y(v, s.axis).toFixed(2)}` : null)).filter(Boolean);
    parts.push(`<polyline fill="none" stroke="${s.color}" stroke-width="2" points="${pts.join(' ')}"/>`);
    const lx = m.l + pw - 290, ly = m.t + ph - 40 + k * 16;
    parts.push(`<rect x="${lx}" y="${ly - 5}" width="12" height="3" fill="${s.color}"/><text x="${lx + 18}" y="${ly}">${esc(s.label)} (${s.axis} axis)</text>`);
  });
  parts.push('</svg>');
  return parts.join('\n') + '\n';
}
