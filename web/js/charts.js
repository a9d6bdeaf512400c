// Small SVG charts: the joint energy bars (the paper's Fig. 2) and channel curves (Fig. 4/7).
const NS = 'http://www.w3.org/2000/svg';

function el(name, attrs = {}, parent = null) {
  const e = document.createElementNS(NS, name);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  if (parent) parent.appendChild(e);
  return e;
}

// One horizontal bar per joint (file order), length = energy E(j), coloured by group
// (cluster 0 = major). onHover(jointIndex or -1). Returns {svg, highlight(i)}.
export function energyChart(joints, { onHover = () => {} } = {}) {
  const rowH = 16, labelW = 150, barW = 260, valueW = 60;
  const h = joints.length * rowH + 28;
  const svg = el('svg', { class: 'energy-chart', width: labelW + barW + valueW, height: h,
    viewBox: `0 0 ${labelW + barW + valueW} ${h}` });
  const max = Math.max(...joints.map((j) => j.energy), 1e-12);
  el('text', { x: labelW, y: 12, class: 'axis' }, svg).textContent = 'E(j) — joint energy';
  const rows = joints.map((j, i) => {
    const g = el('g', { class: 'bar-row' + (j.cluster === 0 ? ' major' : ' minor'),
      transform: `translate(0, ${22 + i * rowH})`, 'data-joint': i }, svg);
    el('rect', { x: 0, y: 0, width: labelW + barW + valueW, height: rowH, class: 'hit' }, g);
    const label = el('text', { x: labelW - 6, y: rowH - 4, 'text-anchor': 'end', class: 'label' }, g);
    label.textContent = j.name;
    el('rect', { x: labelW, y: 2, height: rowH - 4,
      width: Math.max(1, (j.energy / max) * barW), class: 'bar' }, g);
    el('text', { x: labelW + barW + 4, y: rowH - 4, class: 'value' }, g).textContent =
      j.energy.toPrecision(3);
    g.addEventListener('mouseenter', () => onHover(i));
    g.addEventListener('mouseleave', () => onHover(-1));
    return g;
  });
  return {
    svg,
    highlight(i) { rows.forEach((g, k) => g.classList.toggle('lit', k === i)); },
  };
}

// Line chart of series [{name, cls, points: [[x, y], ...]}] with vertical markers
// [{x, label}] (e.g. t1, t0, t2).
export function lineChart(series, markers = [], { width = 560, height = 220, xLabel = '', yLabel = '' } = {}) {
  const pad = { l: 52, r: 12, t: 24, b: 30 };
  const svg = el('svg', { class: 'line-chart', width, height, viewBox: `0 0 ${width} ${height}` });
  const all = series.flatMap((s) => s.points);
  if (!all.length) return svg;
  let [x0, x1] = [Math.min(...all.map((p) => p[0])), Math.max(...all.map((p) => p[0]))];
  let [y0, y1] = [Math.min(...all.map((p) => p[1])), Math.max(...all.map((p) => p[1]))];
  if (y1 - y0 < 1e-9) { y0 -= 1; y1 += 1; }
  if (x1 - x0 < 1e-9) x1 = x0 + 1;
  const X = (x) => pad.l + ((x - x0) / (x1 - x0)) * (width - pad.l - pad.r);
  const Y = (y) => height - pad.b - ((y - y0) / (y1 - y0)) * (height - pad.t - pad.b);
  el('rect', { x: pad.l, y: pad.t, width: width - pad.l - pad.r, height: height - pad.t - pad.b, class: 'plot' }, svg);
  for (let k = 0; k <= 4; k++) {
    const y = y0 + ((y1 - y0) * k) / 4;
    el('line', { x1: pad.l, x2: width - pad.r, y1: Y(y), y2: Y(y), class: 'gridline' }, svg);
    el('text', { x: pad.l - 4, y: Y(y) + 4, 'text-anchor': 'end', class: 'tick' }, svg).textContent = y.toFixed(1);
  }
  for (const m of markers) {
    el('line', { x1: X(m.x), x2: X(m.x), y1: pad.t, y2: height - pad.b, class: 'marker' }, svg);
    el('text', { x: X(m.x) + 3, y: pad.t - 4, class: 'tick' }, svg).textContent = m.label;
  }
  for (const s of series) {
    if (!s.points.length) continue;
    const d = s.points.map((p, i) => (i ? 'L' : 'M') + X(p[0]).toFixed(1) + ' ' + Y(p[1]).toFixed(1)).join(' ');
    el('path', { d, class: 'series ' + s.cls }, svg);
  }
  el('text', { x: width - pad.r, y: height - 6, 'text-anchor': 'end', class: 'tick' }, svg).textContent = xLabel;
  el('text', { x: 4, y: 12, class: 'tick' }, svg).textContent = yLabel;
  let lx = pad.l + 8;
  for (const s of series) {
    el('line', { x1: lx, x2: lx + 16, y1: height - 10, y2: height - 10, class: 'series ' + s.cls }, svg);
    el('text', { x: lx + 20, y: height - 6, class: 'tick' }, svg).textContent = s.name;
    lx += 30 + s.name.length * 6.5;
  }
  return svg;
}

// A stick figure in a 2D canvas, seen from the side (x, y), for the library's small previews.
export function drawPreview(canvas, poses, frame) {
  const { meta, positions } = poses;
  const P = meta.points, ctx = canvas.getContext('2d');
  const w = canvas.width, h = canvas.height;
  if (!canvas._box) {
    let minX = Infinity, maxX = -Infinity, minY = Infinity, maxY = -Infinity;
    for (let i = 0; i < positions.length; i += 3) {
      minX = Math.min(minX, positions[i]); maxX = Math.max(maxX, positions[i]);
      minY = Math.min(minY, positions[i + 1]); maxY = Math.max(maxY, positions[i + 1]);
    }
    canvas._box = { minX, maxX, minY, maxY };
  }
  const b = canvas._box;
  const s = 0.9 * Math.min(w / Math.max(b.maxX - b.minX, 1e-9), h / Math.max(b.maxY - b.minY, 1e-9));
  const ox = w / 2 - ((b.minX + b.maxX) / 2) * s, oy = h / 2 + ((b.minY + b.maxY) / 2) * s;
  ctx.fillStyle = '#161a21';
  ctx.fillRect(0, 0, w, h);
  ctx.strokeStyle = '#c9d1de';
  ctx.lineWidth = 1.5;
  ctx.beginPath();
  const o = frame * P * 3;
  for (let i = 0; i < P; i++) {
    const p = meta.parents[i];
    if (p < 0) continue;
    ctx.moveTo(ox + positions[o + p * 3] * s, oy - positions[o + p * 3 + 1] * s);
    ctx.lineTo(ox + positions[o + i * 3] * s, oy - positions[o + i * 3 + 1] * s);
  }
  ctx.stroke();
}
