// The oscilloscope: f_rocket, f_reference, Δ and α against time, fed by a run's WebSocket,
// with up to MAX_COMPARED stored runs drawn over it (each its colour, in the legends).
import { $, API, followTheme, ink, m, num, themedAxes } from "./api.js";

export const MAX_COMPARED = 4;  // runs drawn over the current one (each one more line per chart)

// Until a run's data arrive, the axes show a flight's usual extent (with their units).
// A constant series (α with the loop off) is drawn mid-chart, not on its edge.
const orEmpty = (lo, hi) => (u, min, max) => {
  if (min == null || max == null) return [lo, hi];
  if (min === max) return [min - 1, max + 1];
  return uPlot.rangeNum(min, max, 0.05, true);
};
let last = -1;  // the current run's newest sample, as an index of the charts' data
const showLatest = (u) => {
  if (u.cursor.idx == null && last >= 0) u.setLegend({ idx: last });
};

function makeChart(el, title, series, scales) {
  const width = Math.max(el.clientWidth || 600, 300);
  return followTheme(new uPlot(
    { title, width, height: 220,
      // spanGaps: compared runs share the time axis, each has values at its own instants.
      series: [{ label: "t, s" }, ...series.map((s) => ({ spanGaps: true, ...s }))],
      // One cursor on both charts: the same instant read on each.
      cursor: { sync: { key: "scope", setSeries: false } },
      hooks: { setCursor: [showLatest] },
      scales: { x: { time: false, range: orEmpty(0, 60) }, ...scales }, axes: themedAxes([
      { label: "t, s" }, { scale: series[0].scale || "y", label: series[0].axis || "" },
      ...(series.some((s) => s.scale === "deg") ? [{ scale: "deg", side: 1, label: "α, deg",
        grid: { show: false } }] : []),
    ]) },
    [[], ...series.map(() => [])],
    el
  ));
}

let charts = null;
let current = { t: [], f_rocket: [], f_reference: [], delta: [], alpha: [] };
let currentName = "";  // what the exported files and the numbers table call the current run
let currentId = null;
const compared = [];  // [{ id, name, t, f_rocket, delta }] in the order they were added
const hooks = [];
/** fn(ids) whenever the set of compared runs changes. */
export function onCompareChange(fn) {
  hooks.push(fn);
}
export const comparedIds = () => compared.map((c) => c.id);

const overlayInk = (i) => ink(`--series-compare-${i + 1}`);

function buildCharts() {
  for (const chart of Object.values(charts || {})) chart.destroy();
  const extra = (what) => compared.map((c, i) => ({
    label: `${c.name} ${what}`, stroke: overlayInk(i), width: 1.5, dash: [2, 3],
    value: (u, v) => (v == null ? "—" : num(v, 1)),  // "—": that run is not flying then
  }));
  charts = {
    distance: makeChart($("chart-distance"), "distance from the launcher", [
      { label: "f_rocket, m", stroke: ink("--series-rocket"), axis: "m" },
      { label: "f_reference, m", stroke: ink("--series-reference"), dash: [6, 4], axis: "m" },
      ...extra("f_rocket, m"),
    ], { y: { range: orEmpty(0, 12000) } }),
    delta: makeChart($("chart-delta"), "comparison and fin", [
      { label: "Δ = f_rocket − f_reference, m", stroke: ink("--series-delta"), axis: "Δ, m" },
      { label: "α, deg", stroke: ink("--series-alpha"), scale: "deg" },
      ...extra("Δ, m"),
    ], { y: { range: orEmpty(-100, 100) }, deg: { range: orEmpty(-5, 5) } }),
  };
}

export function initScope() {
  buildCharts();
  $("scope-numbers").addEventListener("toggle", drawNumbers);
}

/** Fill the gaps of a column joined onto a shared time axis, linearly between its
 * own samples (outside its flight it stays empty): every run reads at every instant. */
function interpolated(x, y) {
  let prev = -1;
  for (let i = 0; i < y.length; i++) {
    if (y[i] == null) continue;
    for (let j = prev + 1; prev >= 0 && j < i; j++) {
      y[j] = y[prev] + ((y[i] - y[prev]) * (x[j] - x[prev])) / (x[i] - x[prev]);
    }
    prev = i;
  }
  return y;
}

/** The current run's and the compared runs' columns on one time axis. */
function joined(own, key) {
  if (!compared.length) return own;
  const data = uPlot.join([own, ...compared.map((c) => [c.t, c[key]])]);
  return [data[0], ...data.slice(1).map((y) => interpolated(data[0], y))];
}

function plotSeries(s) {
  current = s;
  const deg = s.alpha.map((a) => (a * 180) / Math.PI);
  const distance = joined([s.t, s.f_rocket, s.f_reference], "f_rocket");
  charts.distance.setData(distance);
  charts.delta.setData(joined([s.t, s.delta, deg], "delta"));
  // The legends show the latest values (not "--") until the cursor picks another instant.
  const n = s.t.length - 1;
  last = n < 0 ? -1 : compared.length ? distance[0].indexOf(s.t[n]) : n;
  showLatest(charts.distance);
  showLatest(charts.delta);
  showDelta(s);
  drawNumbers();
}

/** The last Δ; once the run has landed, the one at the rocket's impact (where the
 * reference may still be in the air, short of its own landing). */
function showDelta(s) {
  const n = s.t.length - 1;
  $("scope-delta").textContent = n >= 0
    ? `Δ ${s.landed ? "at the rocket's impact" : "now"} ${num(s.delta[n], 1)} m (rocket ` +
      `${m(s.f_rocket[n], 0)}, reference ${m(s.f_reference[n], 0)})` : "";
}

// ---- a text alternative: the numbers every 5 s and at the impact ----
const NUMBERS_EVERY_S = 5;

function drawNumbers() {
  if (!$("scope-numbers", HTMLDetailsElement).open) return;
  // drawn when opened (not at every live sample)
  const s = current;
  const tbody = $("scope-rows");
  tbody.replaceChildren();
  const rows = [];
  for (let i = 0, next = 0; i < s.t.length; i++) {
    if (s.t[i] >= next - 1e-9 || i === s.t.length - 1) {
      rows.push(i);
      next = (Math.floor(s.t[i] / NUMBERS_EVERY_S + 1e-9) + 1) * NUMBERS_EVERY_S;
    }
  }
  for (const i of rows) {
    const tr = document.createElement("tr");
    for (const v of [num(s.t[i], 2), num(s.f_rocket[i], 1), num(s.f_reference[i], 1),
      num(s.delta[i], 2), num((s.alpha[i] * 180) / Math.PI, 3)]) {
      tr.append(Object.assign(document.createElement("td"), { textContent: v }));
    }
    tbody.append(tr);
  }
  $("scope-numbers-note").textContent = s.t.length
    ? `${currentName || "the run"}: every ${NUMBERS_EVERY_S} s and the last sample` : "no run yet";
}

// ---- stored runs: shown, and compared ----
const runName = (run) => `run ${run.id}${run.label ? ` “${run.label}”` : ""}`;

/** A stored run's whole flight on the oscilloscope (GET /runs/{id}: its series). */
export function showStoredRun(run) {
  const { t, f_rocket, f_reference, delta, alpha } = run.series;
  currentName = runName(run);
  currentId = run.id;
  last = -1;
  plotSeries({ t, f_rocket, f_reference, delta, alpha, landed: true });
  $("scope-status").textContent = `run ${run.id} (stored): landed at ${m(run.summary.range_m)}`;
}

/** Draw stored run `run` over the current one; false (nothing changed) when
 * MAX_COMPARED runs are compared already. */
export function compareRun(run) {
  if (compared.some((c) => c.id === run.id)) return true;
  if (compared.length >= MAX_COMPARED) return false;
  const { t, f_rocket, delta } = run.series;
  compared.push({ id: run.id, name: runName(run), t, f_rocket, delta });
  changedComparison();
  return true;
}

/** A run's label changed: its name in the legends, the list and the exports follows. */
export function renameRun(run) {
  if (currentId === run.id) currentName = runName(run);
  const entry = compared.find((c) => c.id === run.id);
  if (entry) {
    entry.name = runName(run);
    changedComparison();
  } else if (currentId === run.id) drawNumbers();
}

export function uncompareRun(id) {
  const i = compared.findIndex((c) => c.id === id);
  if (i >= 0) compared.splice(i, 1);
  changedComparison();
}

function changedComparison() {
  buildCharts();
  plotSeries(current);
  const list = $("compared");
  list.replaceChildren();
  compared.forEach((c, i) => {
    const li = document.createElement("li");
    const swatch = Object.assign(document.createElement("span"), { className: "swatch" });
    swatch.style.borderColor = `var(--series-compare-${i + 1})`;
    const remove = Object.assign(document.createElement("button"),
      { type: "button", className: "secondary small", textContent: "remove" });
    remove.setAttribute("aria-label", `stop comparing ${c.name}`);
    remove.onclick = () => uncompareRun(c.id);
    li.append(swatch, document.createTextNode(`${c.name} `), remove);
    list.append(li);
  });
  $("compare-note").hidden = compared.length > 0;
  for (const fn of hooks) fn(comparedIds());
}

/** The charts and what they show, for the exports (js/export.js). */
export function scopeCharts() {
  return { charts: [charts.distance, charts.delta], name: currentName };
}

export class StreamInterrupted extends Error {}

/** Stream run `runId` into the charts; resolves with its summary at the end, rejects
 * with the reason when the run failed or the stream was cut (server gone). */
export function streamRun(runId) {
  return new Promise((resolve, reject) => {
    const scheme = location.protocol === "https:" ? "wss" : "ws";
    const ws = new WebSocket(`${scheme}://${location.host}${API}/runs/${runId}/stream?speed=10`);
    const s = { t: [], f_rocket: [], f_reference: [], delta: [], alpha: [] };
    let ended = false;
    currentName = `run ${runId}`;
    currentId = runId;
    $("scope-status").textContent = `run ${runId}: flying…`;
    $("scope-delta").textContent = "";  // (the last run's, until this one's first samples)
    last = -1;
    ws.onmessage = (event) => {
      const msg = JSON.parse(event.data);
      if (msg.type === "samples") {
        for (const k of Object.keys(s)) s[k].push(...msg[k]);
        plotSeries(s);
        $("scope-status").textContent = `run ${runId}: t = ${num(s.t[s.t.length - 1], 1)} s`;
      } else if (msg.type === "end") {
        ended = true;
        s.landed = true;
        if (current === s) showDelta(s);
        $("scope-status").textContent = `run ${runId}: landed at ${m(msg.summary.range_m)}`;
        resolve(msg.summary);
      } else {
        ended = true;
        $("scope-status").textContent = `run ${runId}: ${msg.detail}`;
        reject(new Error(msg.detail));
      }
    };
    ws.onclose = (event) => {
      if (ended) return;
      const why = event.code === 4401 ? "the live stream needs the token"
        : "the connection to the server was lost";
      $("scope-status").textContent = `run ${runId}: interrupted (${why})`;
      reject(new StreamInterrupted(`run ${runId} interrupted: ${why}`));
    };
  });
}
