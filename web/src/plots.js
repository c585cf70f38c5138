// Small SVG charts: lines (energy per iteration), bars (cluster-area SD per
// method) and a histogram (cluster areas). No library: a few axes and paths.

const kNs = 'http://www.w3.org/2000/svg';
export const kPalette = ['#1f77b4', '#ff7f0e', '#2ca02c', '#d62728', '#9467bd', '#8c564b', '#e377c2', '#7f7f7f'];

function el(name, attrs = {}, parent = null) {
  const node = document.createElementNS(kNs, name);
  for (const [k, v] of Object.entries(attrs)) node.setAttribute(k, v);
  if (parent) parent.appendChild(node);
  return node;
}

function text(parent, x, y, content, attrs = {}) {
  const node = el('text', { x, y, ...attrs }, parent);
  node.textContent = content;
  return node;
}

// Round tick steps (1, 2, 5 × 10^k) covering [lo, hi] with about `count` ticks.
export function niceTicks(lo, hi, count = 5) {
  // A span below the values' precision would give a step that adds nothing.
  const floor = Math.max(Math.abs(lo), Math.abs(hi)) * 1e-9 || 1e-12;
  if (!(hi - lo > floor)) hi = lo + Math.max(floor, lo === 0 ? 1 : Math.abs(lo) * 0.1);
  const raw = (hi - lo) / count;
  const power = Math.pow(10, Math.floor(Math.log10(raw)));
  const step = [1, 2, 5, 10].map((m) => m * power).find((s) => s >= raw);
  const ticks = [];
  const first = Math.ceil(lo / step);
  for (let i = 0; i <= 4 * count + 2; ++i) {
    const v = (first + i) * step;
    if (v > hi + step * 1e-9) break;
    ticks.push(Number(v.toPrecision(12)));
  }
  return ticks;
}

export function formatNumber(v) {
  if (v === 0) return '0';
  const a = Math.abs(v);
  if (a >= 1e4 || a < 1e-3) return v.toExponential(1);
  return Number(v.toPrecision(3)).toString();
}

// The frame every chart shares: margins, axes, ticks, labels, title.
function frame(container, { title, xLabel, yLabel, xRange, yRange, width = 460, height = 260, xTicks, legendRows = 0, bottom = 42 }) {
  const m = { left: 62, right: 14, top: 28 + 15 * legendRows, bottom };
  height += 15 * legendRows + (bottom - 42);
  const svg = el('svg', { viewBox: `0 0 ${width} ${height}`, class: 'chart', role: 'img' });
  if (title) el('title', {}, svg).textContent = title;
  container.appendChild(svg);
  const w = width - m.left - m.right, h = height - m.top - m.bottom;
  const sx = (x) => m.left + ((x - xRange[0]) / (xRange[1] - xRange[0] || 1)) * w;
  const sy = (y) => m.top + h - ((y - yRange[0]) / (yRange[1] - yRange[0] || 1)) * h;
  el('rect', { x: m.left, y: m.top, width: w, height: h, class: 'plot-area' }, svg);
  for (const t of niceTicks(yRange[0], yRange[1])) {
    if (t < yRange[0] || t > yRange[1]) continue;
    el('line', { x1: m.left, x2: m.left + w, y1: sy(t), y2: sy(t), class: 'grid' }, svg);
    text(svg, m.left - 6, sy(t) + 4, formatNumber(t), { class: 'tick', 'text-anchor': 'end' });
  }
  if (xTicks !== null) {
    for (const t of xTicks || niceTicks(xRange[0], xRange[1], 6)) {
      if (t < xRange[0] || t > xRange[1]) continue;
      el('line', { x1: sx(t), x2: sx(t), y1: m.top + h, y2: m.top + h + 4, class: 'axis' }, svg);
      text(svg, sx(t), m.top + h + 16, formatNumber(t), { class: 'tick', 'text-anchor': 'middle' });
    }
  }
  el('line', { x1: m.left, x2: m.left + w, y1: m.top + h, y2: m.top + h, class: 'axis' }, svg);
  el('line', { x1: m.left, x2: m.left, y1: m.top, y2: m.top + h, class: 'axis' }, svg);
  if (title) text(svg, m.left, 18, title, { class: 'chart-title' });
  if (xLabel) text(svg, m.left + w / 2, height - 6, xLabel, { class: 'label', 'text-anchor': 'middle' });
  if (yLabel) {
    text(svg, 14, m.top + h / 2, yLabel, {
      class: 'label', 'text-anchor': 'middle', transform: `rotate(-90 14 ${m.top + h / 2})`,
    });
  }
  return { svg, sx, sy, m, w, h };
}

// Legend rows under the title, left to right, wrapping at `width`.
const kLegendWidth = 460 - 62 - 14;
function legendRows(names) {
  let rows = 1, x = 0;
  for (const n of names) {
    const w = 22 + 6 * n.length;
    if (x + w > kLegendWidth && x > 0) { rows += 1; x = 0; }
    x += w;
  }
  return names.length > 1 ? rows : 0;
}
function legend(f, entries) {
  let x = 0, row = 0;
  for (const [name, colour] of entries) {
    const w = 22 + 6 * name.length;
    if (x + w > kLegendWidth && x > 0) { row += 1; x = 0; }
    const y = 32 + row * 15;
    el('rect', { x: f.m.left + x, y: y - 8, width: 10, height: 10, fill: colour }, f.svg);
    text(f.svg, f.m.left + x + 14, y + 1, name, { class: 'tick' });
    x += w;
  }
}

function extent(values) {
  let lo = Infinity, hi = -Infinity;
  for (const v of values) {
    if (!Number.isFinite(v)) continue;
    lo = Math.min(lo, v);
    hi = Math.max(hi, v);
  }
  return lo <= hi ? [lo, hi] : [0, 1];
}

// series: [{name, values, colour?, marker? (index to circle)}]; x = 1..n.
export function lineChart(container, { title, xLabel, yLabel, series }) {
  const n = Math.max(1, ...series.map((s) => s.values.length));
  let [lo, hi] = extent(series.flatMap((s) => s.values));
  const pad = (hi - lo) * 0.06 || Math.abs(hi) * 0.05 || 1;
  const rows = legendRows(series.map((s) => s.name));
  const f = frame(container, { title, xLabel, yLabel, xRange: [1, Math.max(2, n)], yRange: [lo - pad, hi + pad], legendRows: rows });
  series.forEach((s, k) => {
    const colour = s.colour || kPalette[k % kPalette.length];
    const d = s.values.map((v, i) => `${i ? 'L' : 'M'}${f.sx(i + 1).toFixed(1)},${f.sy(v).toFixed(1)}`).join('');
    el('path', { d, fill: 'none', stroke: colour, 'stroke-width': 1.8, class: 'series' }, f.svg);
    if (s.marker !== undefined && s.marker >= 0 && s.marker < s.values.length) {
      el('circle', { cx: f.sx(s.marker + 1), cy: f.sy(s.values[s.marker]), r: 3.5, fill: colour }, f.svg);
    }
  });
  if (rows) legend(f, series.map((s, k) => [s.name, s.colour || kPalette[k % kPalette.length]]));
  return f.svg;
}

// groups: [{label, values: [..per series]}], seriesNames: [..].
export function barChart(container, { title, yLabel, groups, seriesNames }) {
  const all = groups.flatMap((g) => g.values).filter(Number.isFinite);
  const hi = all.length ? Math.max(...all) : 1;
  const k = seriesNames.length;
  // Labels that do not fit their slot are slanted.
  const longest = Math.max(0, ...groups.map((g) => g.label.length));
  const slanted = 6 * longest > (460 - 76) / Math.max(1, groups.length);
  const f = frame(container, {
    title, yLabel, xRange: [0, groups.length], yRange: [0, hi * 1.08 || 1], xTicks: null,
    legendRows: k > 1 ? legendRows(seriesNames) : 0, bottom: slanted ? 30 + 5 * longest : 42,
  });
  const slot = f.w / Math.max(1, groups.length);
  const bar = (slot * 0.8) / k;
  groups.forEach((g, i) => {
    g.values.forEach((v, j) => {
      if (!Number.isFinite(v)) return;
      const x = f.m.left + i * slot + slot * 0.1 + j * bar;
      const rect = el('rect', { x, y: f.sy(v), width: Math.max(1, bar - 1), height: f.sy(0) - f.sy(v), fill: kPalette[j % kPalette.length] }, f.svg);
      el('title', {}, rect).textContent = `${g.label} ${seriesNames[j]}: ${formatNumber(v)}`;
    });
    const x = f.m.left + i * slot + slot / 2, y = f.m.top + f.h + 14;
    text(f.svg, x, y, g.label, slanted
      ? { class: 'tick', 'text-anchor': 'end', transform: `rotate(-35 ${x} ${y})` }
      : { class: 'tick', 'text-anchor': 'middle' });
  });
  if (k > 1) legend(f, seriesNames.map((s, j) => [s, kPalette[j % kPalette.length]]));
  return f.svg;
}

// A histogram of `values` with `bins` bins and optional marker lines [{at, label}].
export function histogram(container, { title, xLabel, values, bins = 30, markers = [] }) {
  let [lo, hi] = extent(values);
  for (const mk of markers) { lo = Math.min(lo, mk.at); hi = Math.max(hi, mk.at); }
  if (hi === lo) { hi = lo + 1; }
  const width = (hi - lo) / bins;
  const counts = new Array(bins).fill(0);
  for (const v of values) counts[Math.min(bins - 1, Math.max(0, Math.floor((v - lo) / width)))] += 1;
  const top = Math.max(1, ...counts);
  const f = frame(container, { title, xLabel, yLabel: 'clusters', xRange: [lo, hi], yRange: [0, top * 1.08] });
  counts.forEach((c, i) => {
    if (!c) return;
    const x0 = f.sx(lo + i * width), x1 = f.sx(lo + (i + 1) * width);
    el('rect', { x: x0, y: f.sy(c), width: Math.max(1, x1 - x0 - 1), height: f.sy(0) - f.sy(c), fill: kPalette[0] }, f.svg);
  });
  for (const mk of markers) {
    el('line', { x1: f.sx(mk.at), x2: f.sx(mk.at), y1: f.m.top, y2: f.m.top + f.h, class: 'marker' }, f.svg);
    text(f.svg, f.sx(mk.at) + 4, f.m.top + 12, mk.label, { class: 'tick' });
  }
  return f.svg;
}
