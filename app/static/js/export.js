// The oscilloscope as a file: one SVG drawn from the charts' data and scales (uPlot draws
// on a canvas only), and a PNG rendered from that same SVG, so both say the same thing.

import { ink as themeInk, num } from "./api.js";

const NS = "http://www.w3.org/2000/svg";
// The chart's title (its baseline at 18), then one line per legend entry (the first's
// baseline at 40: its 12 px text clear of the title's descenders), then the plot.
const PAD = { title: 18, top: 40, legend: 18, axis: 40 };  // axis: x ticks and name

function niceTicks(min, max, count = 6) {
  if (!isFinite(min) || !isFinite(max) || min === max) return [];
  const raw = (max - min) / count;
  const mag = 10 ** Math.floor(Math.log10(raw));
  // (10 * mag >= raw: one of them is)
  const step = /** @type {number} */ ([1, 2, 2.5, 5, 10].map((k) => k * mag).find((s) => s >= raw));
  const out = [];
  for (let v = Math.ceil(min / step) * step; v <= max + step * 1e-9; v += step) {
    out.push(Math.abs(v) < step * 1e-9 ? 0 : v);
  }
  return out;
}

const fmt = (v) => num(v, 3);  // (a tick at zero is 0, not "-0")
const color = (u, i) => {
  const s = u.series[i].stroke;
  return typeof s === "function" ? s(u, i) : s;
};

function el(name, attrs, text) {
  const node = document.createElementNS(NS, name);
  for (const [k, v] of Object.entries(attrs)) node.setAttribute(k, String(v));
  if (text != null) node.textContent = text;
  return node;
}

/** One chart as an SVG group at `top`; returns [group, its height]. */
function chartGroup(u, top, ink) {
  const g = el("g", { transform: `translate(0 ${top})` });
  const shown = u.series.map((s, i) => i).filter((i) => i > 0 && u.series[i].show !== false);
  g.append(el("text", { x: 8, y: PAD.title, "font-size": 14, "font-weight": 600, fill: ink.fg }, u.root.querySelector(".u-title")?.textContent || ""));
  shown.forEach((i, k) => {
    const y = PAD.top + k * PAD.legend;
    g.append(el("line", { x1: 10, x2: 34, y1: y - 4, y2: y - 4, stroke: color(u, i), "stroke-width": 2.5,
      ...(u.series[i].dash ? { "stroke-dasharray": u.series[i].dash.join(" ") } : {}) }));
    g.append(el("text", { x: 40, y, "font-size": 12, fill: ink.fg }, u.series[i].label));
  });
  const head = PAD.top + shown.length * PAD.legend;
  const ratio = u.ctx.canvas.width / u.width;  // the canvas's device pixels per CSS pixel
  const box = { left: u.bbox.left / ratio, top: u.bbox.top / ratio,
    width: u.bbox.width / ratio, height: u.bbox.height / ratio };
  const plot = el("g", { transform: `translate(0 ${head})` });
  plot.append(el("rect", { x: box.left, y: box.top, width: box.width, height: box.height,
    fill: "none", stroke: ink.line }));
  const px = (v, key) => u.valToPos(v, key, true) / ratio;
  // Axes: x below, the first y scale left, a second (α) right.
  const x = u.scales.x;
  for (const v of niceTicks(x.min, x.max)) {
    const p = px(v, "x");
    plot.append(el("line", { x1: p, x2: p, y1: box.top, y2: box.top + box.height, stroke: ink.line, "stroke-width": 0.5 }));
    plot.append(el("text", { x: p, y: box.top + box.height + 14, "font-size": 11, "text-anchor": "middle", fill: ink.fg }, fmt(v)));
  }
  plot.append(el("text", { x: box.left + box.width / 2, y: box.top + box.height + 30, "font-size": 12,
    "text-anchor": "middle", fill: ink.fg }, u.axes[0].label || ""));
  u.axes.slice(1).forEach((axis) => {
    const sc = u.scales[axis.scale];
    const right = axis.side === 1;
    const edge = right ? box.left + box.width : box.left;
    for (const v of niceTicks(sc.min, sc.max, 5)) {
      const p = px(v, axis.scale);
      if (!right) plot.append(el("line", { x1: box.left, x2: box.left + box.width, y1: p, y2: p, stroke: ink.line, "stroke-width": 0.5 }));
      plot.append(el("text", { x: edge + (right ? 6 : -6), y: p + 4, "font-size": 11,
        "text-anchor": right ? "start" : "end", fill: ink.fg }, fmt(v)));
    }
    const lx = right ? u.width - 6 : 12;
    const ly = box.top + box.height / 2;
    plot.append(el("text", { x: lx, y: ly, "font-size": 12, "text-anchor": "middle", fill: ink.fg,
      transform: `rotate(-90 ${lx} ${ly})` }, axis.label || ""));
  });
  // The series: one polyline each (a compared run's gaps spanned, as on screen).
  const xs = u.data[0];
  for (const i of shown) {
    const key = u.series[i].scale;
    const pts = [];
    for (let j = 0; j < xs.length; j++) {
      const v = u.data[i][j];
      if (v == null) continue;
      pts.push(`${px(xs[j], "x").toFixed(1)},${px(v, key).toFixed(1)}`);
    }
    plot.append(el("polyline", { points: pts.join(" "), fill: "none", stroke: color(u, i), "stroke-width": 1.5,
      "data-series": u.series[i].label,
      ...(u.series[i].dash ? { "stroke-dasharray": u.series[i].dash.join(" ") } : {}) }));
  }
  g.append(plot);
  return [g, head + box.top + box.height + PAD.axis];  // (what is drawn, not the canvas)
}

/** The charts, one under the other, as an SVG document (text). */
export function chartsSvg(charts, title) {
  const ink = { fg: themeInk("--fg")(), line: themeInk("--line")(), bg: themeInk("--card")() };
  const width = Math.max(...charts.map((u) => u.width));
  const svg = el("svg", { xmlns: NS, width, "font-family": "system-ui, sans-serif" });
  svg.append(el("title", {}, title));
  const bg = el("rect", { x: 0, y: 0, width, fill: ink.bg });
  svg.append(bg);
  svg.append(el("text", { x: 8, y: 20, "font-size": 15, "font-weight": 700, fill: ink.fg }, title));
  let top = 30;
  for (const u of charts) {
    const [g, height] = chartGroup(u, top, ink);
    svg.append(g);
    top += height + 10;
  }
  svg.setAttribute("height", top);
  svg.setAttribute("viewBox", `0 0 ${width} ${top}`);
  bg.setAttribute("height", top);
  return new XMLSerializer().serializeToString(svg);
}

/** The same drawing as a PNG (at the screen's pixel density, at least 2x). */
export async function chartsPng(charts, title) {
  const text = chartsSvg(charts, title);
  const url = URL.createObjectURL(new Blob([text], { type: "image/svg+xml" }));
  try {
    const img = new Image();
    img.src = url;
    await img.decode();
    const scale = Math.max(2, window.devicePixelRatio || 1);
    const canvas = document.createElement("canvas");
    canvas.width = Math.round(img.width * scale);
    canvas.height = Math.round(img.height * scale);
    const ctx = /** @type {CanvasRenderingContext2D} */ (canvas.getContext("2d"));
    ctx.scale(scale, scale);
    ctx.drawImage(img, 0, 0);
    return await new Promise((resolve) => canvas.toBlob(resolve, "image/png"));
  } finally {
    URL.revokeObjectURL(url);
  }
}

export function download(blob, filename) {
  const a = Object.assign(document.createElement("a"), { href: URL.createObjectURL(blob), download: filename });
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(a.href), 10_000);
}
