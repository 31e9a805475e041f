// A small SVG plotting layer for the explorer: axes with round ticks, lines (solid or dashed),
// markers, labels kept off the data, rectangles, a legend above the plot area, a click handler in
// data coordinates, and an equal-aspect mode for ground-plane paths. Written here rather than
// taken from npm: the page must work offline from the binary, and the few primitives below are
// all the views need.
(function () {
"use strict";

const SVGNS = "http://www.w3.org/2000/svg";

function el(name, attrs, parent) {
  const e = document.createElementNS(SVGNS, name);
  for (const [k, v] of Object.entries(attrs || {})) e.setAttribute(k, v);
  if (parent) parent.appendChild(e);
  return e;
}

function niceStep(span, target) {
  const raw = span / Math.max(1, target);
  const mag = Math.pow(10, Math.floor(Math.log10(raw)));
  const f = raw / mag;
  return (f < 1.5 ? 1 : f < 3 ? 2 : f < 7 ? 5 : 10) * mag;
}

function ticks(lo, hi, target) {
  const step = niceStep(hi - lo, target);
  const out = [];
  for (let v = Math.ceil(lo / step - 1e-9) * step; v <= hi + step * 1e-9; v += step) {
    out.push(Math.abs(v) < step * 1e-9 ? 0 : v);
  }
  return { values: out, step };
}

function fmtTick(v, step) {
  const d = Math.max(0, -Math.floor(Math.log10(step) + 1e-9));
  return v.toFixed(Math.min(d, 6));
}

// Significant-figure formatting for labels.
function fmt(v, sig) {
  if (!isFinite(v)) return String(v);
  if (v === 0) return "0";
  const a = Math.abs(v);
  if (a >= 1e5 || a < 1e-4) return v.toExponential(sig - 1);
  return Number(v.toPrecision(sig)).toString();
}

class Plot {
  // svg: an <svg> element; opts: {xlabel, ylabel, title, equal, width, height}.
  constructor(svg, opts) {
    this.svg = svg;
    this.opts = Object.assign({ width: 460, height: 300 }, opts);
    this.items = [];
    this.onclick = null;
    svg.addEventListener("click", (ev) => {
      if (!this.onclick || !this.map) return;
      const r = svg.getBoundingClientRect();
      const sx = this.opts.width / r.width;
      const px = (ev.clientX - r.left) * sx;
      const py = (ev.clientY - r.top) * sx;
      const m = this.map;
      if (px < m.left || px > m.right || py < m.top || py > m.bottom) return;
      this.onclick(m.ix(px), m.iy(py), ev);
    });
  }
  clear() {
    this.items = [];
    return this;
  }
  // Data: a polyline (NaN breaks it). style: {cls, color, dash, width, legend}.
  line(xs, ys, style) {
    this.items.push({ kind: "line", xs, ys, style: style || {} });
    return this;
  }
  // Markers: {shape: "circle"|"square"|"diamond", color, fill, size, legend, cls}.
  points(xs, ys, style) {
    this.items.push({ kind: "points", xs, ys, style: style || {} });
    return this;
  }
  // A text label at (x, y) offset by (dx, dy) pixels, with a white halo; attrs go on the <text>.
  label(x, y, text, style) {
    this.items.push({ kind: "label", x, y, text, style: style || {} });
    return this;
  }
  // Filled rectangles in data coordinates: [[x0, y0, x1, y1], ...].
  rects(list, style) {
    this.items.push({ kind: "rects", list, style: style || {} });
    return this;
  }
  // Arrows: [[x, y, dx, dy], ...] with dx, dy already scaled to data units.
  arrows(list, style) {
    this.items.push({ kind: "arrows", list, style: style || {} });
    return this;
  }
  vline(x, style) {
    this.items.push({ kind: "vline", x, style: style || {} });
    return this;
  }
  // Polygons in data coordinates: [[[x, y], ...], ...].
  polygons(list, style) {
    this.items.push({ kind: "polygons", list, style: style || {} });
    return this;
  }
  extent() {
    let [x0, x1, y0, y1] = [Infinity, -Infinity, Infinity, -Infinity];
    const add = (x, y) => {
      if (isFinite(x)) { x0 = Math.min(x0, x); x1 = Math.max(x1, x); }
      if (isFinite(y)) { y0 = Math.min(y0, y); y1 = Math.max(y1, y); }
    };
    for (const it of this.items) {
      if (it.style.noExtent) continue;
      if (it.kind === "line" || it.kind === "points") it.xs.forEach((x, i) => add(x, it.ys[i]));
      if (it.kind === "rects") it.list.forEach((r) => { add(r[0], r[1]); add(r[2], r[3]); });
      if (it.kind === "polygons") it.list.forEach((p) => p.forEach((q) => add(q[0], q[1])));
    }
    return [x0, x1, y0, y1];
  }
  draw() {
    const o = this.opts;
    const svg = this.svg;
    while (svg.firstChild) svg.removeChild(svg.firstChild);
    svg.setAttribute("viewBox", `0 0 ${o.width} ${o.height}`);
    svg.setAttribute("xmlns", SVGNS);
    let [x0, x1, y0, y1] = this.extent();
    if (o.xlim) [x0, x1] = o.xlim;
    if (o.ylim) [y0, y1] = o.ylim;
    if (!isFinite(x0)) [x0, x1] = [0, 1];
    if (!isFinite(y0)) [y0, y1] = [0, 1];
    if (x1 - x0 < 1e-12) { x0 -= 0.5; x1 += 0.5; }
    if (y1 - y0 < 1e-12) { y0 -= 0.5; y1 += 0.5; }
    if (!o.xlim) { const p = 0.03 * (x1 - x0); x0 -= p; x1 += p; }
    if (!o.ylim) { const p = 0.06 * (y1 - y0); y0 -= p; y1 += p; }
    const legends = this.items.filter((it) => it.style.legend);
    // Legend entries packed into rows above the plot area (never on the data).
    const rows = [];
    let rowW = Infinity;
    for (const it of legends) {
      const w = 34 + 6.5 * it.style.legend.length;
      if (rowW + w > o.width - 62 - 14) { rows.push([]); rowW = 0; }
      rows[rows.length - 1].push([it, rowW]);
      rowW += w;
    }
    const top = (o.title ? 24 : 8) + 18 * rows.length + (rows.length ? 4 : 0);
    const m = { left: 62, right: o.width - 14, top, bottom: o.height - 44 };
    if (o.equal) {
      // One metre is as long across as up: widen the shorter span about its centre.
      const sx = (x1 - x0) / (m.right - m.left), sy = (y1 - y0) / (m.bottom - m.top);
      if (sx > sy) { const c = (y0 + y1) / 2, h = sx * (m.bottom - m.top) / 2; [y0, y1] = [c - h, c + h]; }
      else { const c = (x0 + x1) / 2, h = sy * (m.right - m.left) / 2; [x0, x1] = [c - h, c + h]; }
    }
    m.x = (x) => m.left + (x - x0) / (x1 - x0) * (m.right - m.left);
    m.y = (y) => m.bottom - (y - y0) / (y1 - y0) * (m.bottom - m.top);
    m.ix = (px) => x0 + (px - m.left) / (m.right - m.left) * (x1 - x0);
    m.iy = (py) => y0 + (m.bottom - py) / (m.bottom - m.top) * (y1 - y0);
    m.lim = [x0, x1, y0, y1];
    this.map = m;
    el("style", {}, svg).textContent =
      "text{font-family:DejaVu Sans,Arial,sans-serif;font-size:12px;fill:#222}" +
      ".tick{font-size:11px}.title{font-size:13px;font-weight:bold}" +
      ".halo{paint-order:stroke;stroke:#fff;stroke-width:3px;stroke-linejoin:round}";
    el("rect", { x: 0, y: 0, width: o.width, height: o.height, fill: "#fff" }, svg);
    const id = "clip" + Math.random().toString(36).slice(2);
    this.clipId = id;
    const cp = el("clipPath", { id }, el("defs", {}, svg));
    el("rect", { x: m.left, y: m.top, width: m.right - m.left, height: m.bottom - m.top }, cp);
    // Grid and ticks.
    const g = el("g", {}, svg);
    const tx = ticks(x0, x1, o.width / 80), ty = ticks(y0, y1, o.height / 50);
    for (const v of tx.values) {
      el("line", { x1: m.x(v), x2: m.x(v), y1: m.top, y2: m.bottom, stroke: "#eee" }, g);
      el("text", { x: m.x(v), y: m.bottom + 15, "text-anchor": "middle", class: "tick" }, g).textContent = fmtTick(v, tx.step);
    }
    for (const v of ty.values) {
      el("line", { x1: m.left, x2: m.right, y1: m.y(v), y2: m.y(v), stroke: "#eee" }, g);
      el("text", { x: m.left - 5, y: m.y(v) + 4, "text-anchor": "end", class: "tick" }, g).textContent = fmtTick(v, ty.step);
    }
    const data = el("g", { "clip-path": `url(#${id})` }, svg);
    const labels = el("g", {}, svg);
    for (const it of this.items) this.drawItem(it, data, labels, m);
    el("rect", { x: m.left, y: m.top, width: m.right - m.left, height: m.bottom - m.top, fill: "none", stroke: "#444" }, svg);
    if (o.xlabel) el("text", { x: (m.left + m.right) / 2, y: o.height - 8, "text-anchor": "middle" }, svg).textContent = o.xlabel;
    if (o.ylabel) {
      el("text", { x: 14, y: (m.top + m.bottom) / 2, "text-anchor": "middle", transform: `rotate(-90 14 ${(m.top + m.bottom) / 2})` }, svg).textContent = o.ylabel;
    }
    if (o.title) el("text", { x: m.left, y: 16, class: "title" }, svg).textContent = o.title;
    // The legend sits above the plot area, never on the data.
    rows.forEach((row, k) => row.forEach(([it, off]) => {
      const lx = m.left + off;
      const ly = (o.title ? 24 : 8) + 18 * k + 8;
      const s = it.style;
      if (it.kind === "line") {
        el("line", { x1: lx, x2: lx + 22, y1: ly, y2: ly, stroke: s.color || "#000", "stroke-width": s.width || 2, "stroke-dasharray": s.dash || "" }, svg);
      } else if (s.shape === "square") {
        el("rect", { x: lx + 6, y: ly - 5, width: 10, height: 10, fill: s.fill || s.color || "#000", stroke: s.color || "#000" }, svg);
      } else {
        el("circle", { cx: lx + 11, cy: ly, r: 4, fill: s.fill || s.color || "#000", stroke: s.color || "#000" }, svg);
      }
      const t = el("text", { x: lx + 26, y: ly + 4, class: "tick" }, svg);
      t.textContent = s.legend;
    }));
    return this;
  }
  drawItem(it, data, labels, m) {
    const s = it.style;
    if (it.kind === "line") {
      let d = "", pen = false;
      it.xs.forEach((x, i) => {
        const y = it.ys[i];
        if (!isFinite(x) || !isFinite(y)) { pen = false; return; }
        d += (pen ? "L" : "M") + m.x(x).toFixed(2) + " " + m.y(y).toFixed(2);
        pen = true;
      });
      el("path", { d, fill: "none", stroke: s.color || "#000", "stroke-width": s.width || 2, "stroke-dasharray": s.dash || "", class: s.cls || "" }, data);
    } else if (it.kind === "points") {
      const r = s.size || 4;
      it.xs.forEach((x, i) => {
        if (!isFinite(x) || !isFinite(it.ys[i])) return;
        const px = m.x(x), py = m.y(it.ys[i]);
        const a = { fill: s.fill || s.color || "#000", stroke: s.color || "#000", "stroke-width": 1.5, class: s.cls || "" };
        if (s.shape === "square") el("rect", Object.assign(a, { x: px - r, y: py - r, width: 2 * r, height: 2 * r }), data);
        else if (s.shape === "diamond") el("path", Object.assign(a, { d: `M${px} ${py - r}L${px + r} ${py}L${px} ${py + r}L${px - r} ${py}Z` }), data);
        else el("circle", Object.assign(a, { cx: px, cy: py, r }), data);
      });
    } else if (it.kind === "label") {
      // Kept inside the plot area: a label that would run past an edge goes to the other side.
      let anchor = s.anchor || "start", dx = s.dx || 0;
      const px = m.x(it.x), w = 6.6 * String(it.text).length;
      if (anchor === "start" && px + dx + w > m.right) { anchor = "end"; dx = -Math.abs(dx); }
      else if (anchor === "end" && px + dx - w < m.left) { anchor = "start"; dx = Math.abs(dx); }
      let py = m.y(it.y) + (s.dy || 0);
      py = Math.min(m.bottom - 3, Math.max(m.top + 12, py));
      const attrs = Object.assign({ x: px + dx, y: py, "text-anchor": anchor, class: "halo " + (s.cls || "") }, s.attrs || {});
      el("text", attrs, labels).textContent = it.text;
    } else if (it.kind === "rects") {
      let d = "";
      for (const [a, b, c, e] of it.list) {
        const xa = m.x(a), xb = m.x(c), ya = m.y(e), yb = m.y(b);
        d += `M${xa.toFixed(2)} ${ya.toFixed(2)}H${xb.toFixed(2)}V${yb.toFixed(2)}H${xa.toFixed(2)}Z`;
      }
      el("path", { d, fill: s.fill || "#cde", stroke: "none", class: s.cls || "" }, data);
    } else if (it.kind === "polygons") {
      for (const p of it.list) {
        const d = p.map((q, i) => (i ? "L" : "M") + m.x(q[0]).toFixed(2) + " " + m.y(q[1]).toFixed(2)).join("") + "Z";
        el("path", { d, fill: s.fill || "none", stroke: s.color || "#000", "stroke-width": s.width || 1, class: s.cls || "" }, data);
      }
    } else if (it.kind === "arrows") {
      let d = "";
      for (const [x, y, dx, dy] of it.list) {
        const xa = m.x(x), ya = m.y(y), xb = m.x(x + dx), yb = m.y(y + dy);
        const ang = Math.atan2(yb - ya, xb - xa), h = 3.5;
        d += `M${xa.toFixed(1)} ${ya.toFixed(1)}L${xb.toFixed(1)} ${yb.toFixed(1)}`;
        d += `M${(xb - h * Math.cos(ang - 0.5)).toFixed(1)} ${(yb - h * Math.sin(ang - 0.5)).toFixed(1)}L${xb.toFixed(1)} ${yb.toFixed(1)}L${(xb - h * Math.cos(ang + 0.5)).toFixed(1)} ${(yb - h * Math.sin(ang + 0.5)).toFixed(1)}`;
      }
      el("path", { d, fill: "none", stroke: s.color || "#999", "stroke-width": 1, class: s.cls || "" }, data);
    } else if (it.kind === "vline") {
      el("line", { x1: m.x(it.x), x2: m.x(it.x), y1: m.top, y2: m.bottom, stroke: s.color || "#888", "stroke-dasharray": s.dash || "4 3", "stroke-width": s.width || 1, class: s.cls || "" }, data);
    }
  }
}

window.SkidPlot = { Plot, fmt, el };
})();
