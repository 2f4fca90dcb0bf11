// The oscilloscope: f, f_m, Δ and α against time, fed by a run's WebSocket.
import { $, API, followTheme, ink, m, num, themedAxes } from "./api.js";

// Until a run's data arrive, the axes show a flight's usual extent (with their units).
// A constant series (α with the loop off) is drawn mid-chart, not on its edge.
const orEmpty = (lo, hi) => (u, min, max) => {
  if (min == null || max == null) return [lo, hi];
  if (min === max) return [min - 1, max + 1];
  return uPlot.rangeNum(min, max, 0.05, true);
};
let last = -1;  // the newest sample's index: the legends show it when no cursor is on a chart
const showLatest = (u) => {
  if (u.cursor.idx == null && last >= 0) u.setLegend({ idx: last });
};

function makeChart(el, title, series, scales) {
  const width = Math.max(el.clientWidth || 600, 300);
  return followTheme(new uPlot(
    { title, width, height: 220, series: [{ label: "t, s" }, ...series],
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

export function initScope() {
  charts = {
    distance: makeChart($("chart-distance"), "distance from the launcher", [
      { label: "f (rocket), m", stroke: ink("--series-rocket"), axis: "m" },
      { label: "f_m (reference), m", stroke: ink("--series-reference"), dash: [6, 4], axis: "m" },
    ], { y: { range: orEmpty(0, 12000) } }),
    delta: makeChart($("chart-delta"), "comparison and fin", [
      { label: "Δ = f − f_m, m", stroke: ink("--series-delta"), axis: "Δ, m" },
      { label: "α, deg", stroke: ink("--series-alpha"), scale: "deg" },
    ], { y: { range: orEmpty(-100, 100) }, deg: { range: orEmpty(-5, 5) } }),
  };
}

function plotSeries(s) {
  charts.distance.setData([s.t, s.f, s.f_m]);
  charts.delta.setData([s.t, s.delta, s.alpha.map((a) => (a * 180) / Math.PI)]);
  // The legends show the latest values (not "--") until the cursor picks another instant.
  last = s.t.length - 1;
  showLatest(charts.distance);
  showLatest(charts.delta);
  $("scope-delta").textContent = last >= 0
    ? `Δ = f − f_m now ${num(s.delta[last], 1)} m (f ${m(s.f[last], 0)}, f_m ${m(s.f_m[last], 0)})` : "";
}

/** A stored run's whole flight on the oscilloscope (GET /runs/{id}: its series). */
export function showStoredRun(run) {
  const { t, f, f_m, delta, alpha } = run.series;
  last = -1;
  plotSeries({ t, f, f_m, delta, alpha });
  $("scope-status").textContent = `run ${run.id} (stored): landed at ${m(run.summary.range_m)}`;
}

export class StreamInterrupted extends Error {}

/** Stream run `runId` into the charts; resolves with its summary at the end, rejects
 * with the reason when the run failed or the stream was cut (server gone). */
export function streamRun(runId) {
  return new Promise((resolve, reject) => {
    const scheme = location.protocol === "https:" ? "wss" : "ws";
    const ws = new WebSocket(`${scheme}://${location.host}${API}/runs/${runId}/stream?speed=10`);
    const s = { t: [], f: [], f_m: [], delta: [], alpha: [] };
    let ended = false;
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
