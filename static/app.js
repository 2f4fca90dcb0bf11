// OCS Bench dashboard: plain JavaScript over the REST API and the run WebSocket.
"use strict";

const API = "/api/v1";
const $ = (id) => document.getElementById(id);

// A token in the address (?token=…) becomes a same-site cookie for the API and WebSocket.
const urlToken = new URLSearchParams(location.search).get("token");
if (urlToken) document.cookie = `ocs_token=${encodeURIComponent(urlToken)}; path=/; SameSite=Strict`;

// ---- formatting: numbers always with their units ----
const num = (v, digits = 1) =>
  v == null || !isFinite(v) ? "—" : v.toLocaleString("en", { maximumFractionDigits: digits });
const m = (v, d = 1) => (v == null ? "—" : `${num(v, d)} m`);
const signedM = (v) => (v == null ? "—" : `${v >= 0 ? "+" : ""}${num(v, 1)} m`);

// ---- errors: every API error carries a one-line `detail` ----
function showError(message) {
  const box = $("error");
  box.textContent = message;
  box.hidden = false;
}
function clearError() {
  $("error").hidden = true;
}

async function api(method, path, body) {
  let response;
  try {
    response = await fetch(API + path, {
      method,
      headers: body ? { "Content-Type": "application/json" } : {},
      body: body ? JSON.stringify(body) : undefined,
      credentials: "same-origin",
    });
  } catch (err) {
    throw new Error(`the server cannot be reached (${err.message})`);
  }
  if (response.status === 204) return null;
  const data = await response.json().catch(() => ({}));
  if (!response.ok) {
    const detail = typeof data.detail === "string" ? data.detail : JSON.stringify(data.detail);
    throw new Error(`${response.status}: ${detail || response.statusText}`);
  }
  return data;
}

async function guarded(button, work) {
  clearError();
  if (button) button.disabled = true;
  try {
    return await work();
  } catch (err) {
    showError(err.message);
  } finally {
    if (button) button.disabled = false;
  }
}

// ---- the launch form ----
function readNumber(id, label) {
  const text = $(id).value.trim();
  if (text === "") return null;
  const value = Number(text);
  if (!isFinite(value)) throw new Error(`${label}: not a number`);
  return value;
}

function flightRequest() {
  const pitch = readNumber("pitch", "γ0");
  const range = readNumber("range", "target range");
  const body = {
    wind_mps: readNumber("wind", "measured wind"),
    reference_wind_mps: readNumber("reference-wind", "reference wind"),
    correction: $("correction").checked,
  };
  if (pitch != null) {
    body.pitch_rad = pitch;
    if (range != null) body.target_range_m = range;  // for the error vs target
  } else body.range_m = range;
  return { body, target: range };
}

$("compute-pitch").addEventListener("click", (e) =>
  guarded(e.target, async () => {
    const range = readNumber("range", "target range");
    const wind = readNumber("reference-wind", "reference wind");
    const p = await api("POST", "/pitch", { range_m: range, wind_mps: wind });
    $("pitch").value = p.pitch_rad.toFixed(6);
    $("pitch-info").textContent =
      `${num(p.pitch_deg, 3)}°, low branch; reach in a ${num(p.wind_mps)} m/s wind: ` +
      `${m(p.max_range_m, 0)} at ${num(p.max_range_pitch_rad, 4)} rad`;
  })
);

// ---- oscilloscope: f, f_m, Δ and α against time ----
function makeChart(el, title, series, scales) {
  const width = Math.max(el.clientWidth || 600, 320);
  return new uPlot(
    { title, width, height: 220, series: [{ label: "t, s" }, ...series],
      scales: { x: { time: false }, ...scales }, axes: [
      { label: "t, s" }, { scale: series[0].scale || "y", label: series[0].axis || "" },
      ...(series.some((s) => s.scale === "deg") ? [{ scale: "deg", side: 1, label: "α, deg",
        grid: { show: false } }] : []),
    ] },
    [[], ...series.map(() => [])],
    el
  );
}

const charts = {
  distance: makeChart($("chart-distance"), "distance from the launcher", [
    { label: "f (rocket), m", stroke: "#d1495b", axis: "m" },
    { label: "f_m (reference), m", stroke: "#1f5fbf", dash: [6, 4], axis: "m" },
  ]),
  delta: makeChart($("chart-delta"), "comparison and fin", [
    { label: "Δ = f − f_m, m", stroke: "#2a9d8f", axis: "Δ, m" },
    { label: "α, deg", stroke: "#e9a03b", scale: "deg" },
  ], { deg: { auto: true } }),
};

function plotSeries(s) {
  charts.distance.setData([s.t, s.f, s.f_m]);
  charts.delta.setData([s.t, s.delta, s.alpha.map((a) => (a * 180) / Math.PI)]);
}

function showResult(summary, target) {
  $("r-range").textContent = m(summary.range_m);
  $("r-error").textContent = target == null ? "—" : signedM(summary.range_m - target);
  $("r-apogee").textContent = m(summary.apogee_m);
  $("r-time").textContent = `${num(summary.flight_time_s, 2)} s`;
  $("r-speed").textContent = `${num(summary.max_speed_mps)} m/s`;
  $("r-ref").textContent = m(summary.reference_range_m);
}

function streamRun(runId, target) {
  return new Promise((resolve, reject) => {
    const scheme = location.protocol === "https:" ? "wss" : "ws";
    const ws = new WebSocket(`${scheme}://${location.host}${API}/runs/${runId}/stream?speed=10`);
    const s = { t: [], f: [], f_m: [], delta: [], alpha: [] };
    $("scope-status").textContent = `run ${runId}: streaming…`;
    ws.onmessage = (event) => {
      const msg = JSON.parse(event.data);
      if (msg.type === "samples") {
        for (const k of Object.keys(s)) s[k].push(...msg[k]);
        plotSeries(s);
        $("scope-status").textContent = `run ${runId}: t = ${num(s.t[s.t.length - 1], 1)} s`;
      } else if (msg.type === "end") {
        $("scope-status").textContent = `run ${runId}: landed at ${m(msg.summary.range_m)}`;
        showResult(msg.summary, target);
        resolve(msg.summary);
      } else {
        reject(new Error(msg.detail));
      }
    };
    ws.onerror = () => reject(new Error("the live stream was interrupted"));
    ws.onclose = (event) => {
      if (event.code === 4401) reject(new Error("401: the live stream needs the token"));
    };
  });
}

$("launch-form").addEventListener("submit", (e) => {
  e.preventDefault();
  guarded($("run"), async () => {
    const { body, target } = flightRequest();
    if ($("hil").checked) body.hil = true;
    const started = await api("POST", "/runs", body);
    await streamRun(started.id, target);
    await refreshRuns();
  });
});

// ---- saved configurations ----
async function refreshConfigs() {
  const list = await api("GET", "/configs");
  const ul = $("configs");
  ul.replaceChildren();
  for (const c of list) {
    const li = document.createElement("li");
    const angle = c.pitch_rad != null ? `γ0 ${num(c.pitch_rad, 4)} rad` : `target ${m(c.range_m, 0)}`;
    const label = document.createElement("span");
    label.textContent = `${c.name}: ${angle}, wind ${num(c.wind_mps)} m/s`;  // text: names are user input
    li.append(label);
    const load = Object.assign(document.createElement("button"), { textContent: "load" });
    load.onclick = () => {
      $("range").value = c.range_m ?? "";
      $("pitch").value = c.pitch_rad ?? "";
      $("wind").value = c.wind_mps;
      $("reference-wind").value = c.reference_wind_mps ?? c.wind_mps;
      $("correction").checked = c.correction;
      $("config-name").value = c.name;
    };
    const del = Object.assign(document.createElement("button"), { textContent: "delete" });
    del.onclick = () => guarded(del, async () => {
      await api("DELETE", `/configs/${c.id}`);
      await refreshConfigs();
    });
    const span = document.createElement("span");
    span.append(load, " ", del);
    li.append(span);
    ul.append(li);
  }
}

$("save-config").addEventListener("click", (e) =>
  guarded(e.target, async () => {
    const { body } = flightRequest();
    const name = $("config-name").value.trim();
    if (!name) throw new Error("name: give the configuration a name");
    const existing = (await api("GET", "/configs")).find((c) => c.name === name);
    if (existing) await api("PUT", `/configs/${existing.id}`, { ...body, name });
    else await api("POST", "/configs", { ...body, name });
    await refreshConfigs();
  })
);

// ---- run history ----
async function refreshRuns() {
  const runs = await api("GET", "/runs");
  const tbody = $("runs").querySelector("tbody");
  tbody.replaceChildren();
  for (const r of runs) {
    const s = r.summary || {};
    const q = r.request;
    const tr = document.createElement("tr");
    const cells = [`${r.id}${q.hil ? " (HIL)" : ""}`, r.status,
      s.pitch_rad != null ? num(s.pitch_rad, 4) : "—", num(q.wind_mps),
      num(q.reference_wind_mps ?? q.wind_mps), q.correction ? "on" : "off", num(s.range_m),
      s.range_error_m != null ? signedM(s.range_error_m).replace(" m", "") : "—"];
    for (const c of cells) tr.append(Object.assign(document.createElement("td"), { textContent: c }));
    const link = document.createElement("td");
    if (r.status === "finished") link.innerHTML = `<a href="${API}/runs/${r.id}/trajectory.csv">CSV</a>`;
    else if (r.error) link.textContent = r.error;
    tr.append(link);
    tbody.append(tr);
  }
}

// ---- device panel ----
async function refreshDevice() {
  const chip = $("chip-device");
  try {
    const d = await api("GET", "/device");
    chip.textContent = d.connected ? `device ${d.emulated ? "(emulated) " : ""}connected` : "device absent";
    chip.className = `chip ${d.connected ? "ok" : "bad"}`;
    $("d-status").textContent = d.connected ? `connected at ${d.url}` : d.error;
    const i = d.info || {};
    $("d-board").textContent = i.board || "—";
    $("d-firmware").textContent = i.firmware_version || "—";
    $("d-protocol").textContent = i.protocol_version ? `v${i.protocol_version}, table ${i.table_crc32}` : "—";
    $("d-crc").textContent = i.configured ? i.active_crc32 : "nothing active";
  } catch (err) {
    chip.textContent = "device ?";
    chip.className = "chip bad";
  }
}

$("push").addEventListener("click", (e) =>
  guarded(e.target, async () => {
    const { body } = flightRequest();
    const status = $("push-status");
    status.textContent = "pushing…";
    status.className = "status";
    const r = await api("POST", "/device/push", body);
    const tbody = $("readback").querySelector("tbody");
    tbody.replaceChildren();
    const units = { pitch_rad: "rad", reference_wind_mps: "m/s", target_range_m: "m",
      sample_period_s: "s", mass_kg: "kg", fuel_mass_kg: "kg", burn_time_s: "s", thrust_n: "N",
      caliber_m: "m", launch_speed_mps: "m/s", drag_coefficient: "" };
    for (const rb of r.readback) {
      const tr = document.createElement("tr");
      for (const c of [rb.name, rb.sent, rb.read, units[rb.name] ?? "", rb.exact ? "✓" : "✗"])
        tr.append(Object.assign(document.createElement("td"), { textContent: c }));
      tbody.append(tr);
    }
    $("readback").hidden = false;
    status.textContent = r.verified ? `verified: active CRC32 ${r.active_crc32}` : "NOT verified";
    status.className = `status ${r.verified ? "verified" : "failed"}`;
    await refreshDevice();
  })
);

$("verify").addEventListener("click", (e) =>
  guarded(e.target, async () => {
    const status = $("verify-status");
    status.textContent = "streaming the device's reference flight…";
    status.className = "status";
    const v = await api("POST", "/device/verify");
    status.textContent = `${v.ok ? "matches the model" : "DIFFERS from the model"}: largest ` +
      `deviation ${num(v.max_deviation_m * 1000, 2)} mm over ${num(v.samples, 0)} samples ` +
      `(tolerance ${num(v.tolerance_m * 1000, 0)} mm)`;
    status.className = `status ${v.ok ? "verified" : "failed"}`;
    await refreshDevice();
  })
);

// ---- Table 2 ----
$("compute-table2").addEventListener("click", (e) =>
  guarded(e.target, async () => {
    const t = await api("GET", "/table2");
    const x = t.rows.map((r) => r.wind_deviation_mps);
    const el = $("chart-table2");
    el.replaceChildren();
    new uPlot({
      title: `reference wind ${t.reference_wind_mps} m/s, γ0 ${t.pitch_rad} rad`,
      width: Math.max(el.clientWidth || 500, 320), height: 260, scales: { x: { time: false } },
      series: [
        { label: "ΔVw, m/s" },
        { label: "model, no correction, m", stroke: "#d1495b" },
        { label: "model, corrected, m", stroke: "#1f5fbf" },
        { label: "study, no correction, m", stroke: "#d1495b", width: 0, points: { size: 7 } },
        { label: "study, corrected, m", stroke: "#1f5fbf", width: 0, points: { size: 7 } },
      ],
      axes: [{ label: "ΔVw = actual − reference wind, m/s" }, { label: "range, m", size: 70 }],
    }, [x, t.rows.map((r) => r.uncorrected_m), t.rows.map((r) => r.corrected_m),
        t.rows.map((r) => r.paper_uncorrected_m), t.rows.map((r) => r.paper_corrected_m)], el);
  })
);

// ---- Monte Carlo ----
let mcStudy = null;

function showStudy(study) {
  $("mc-progress").value = study.progress;
  const r = study.result;
  $("mc-status").textContent = study.status === "running"
    ? `study ${study.id}: ${num(study.progress * 100, 0)} % of ${num(study.request.dispersion.flights, 0)} cases`
    : `study ${study.id}: ${study.status}${study.error ? ` (${study.error})` : ""}`;
  if (!r) return;
  const tbody = $("mc-stats").querySelector("tbody");
  tbody.replaceChildren();
  for (const [label, st] of [["without correction", r.uncorrected], ["with correction", r.corrected]]) {
    const tr = document.createElement("tr");
    for (const c of [label, num(st.mean_m), num(st.std_m), num(st.p5_m), num(st.p95_m)])
      tr.append(Object.assign(document.createElement("td"), { textContent: c }));
    tbody.append(tr);
  }
  $("mc-stats").hidden = false;
  const edges = r.histogram_edges_m;
  const centres = edges.slice(0, -1).map((e, i) => (e + edges[i + 1]) / 2);
  const el = $("chart-mc");
  el.replaceChildren();
  const bars = uPlot.paths.bars({ size: [0.9, 100] });
  new uPlot({
    title: `${num(r.flights, 0)} cases: range error vs the reference`,
    width: Math.max(el.clientWidth || 500, 320), height: 240, scales: { x: { time: false } },
    series: [
      { label: "range error, m" },
      { label: "without correction", stroke: "#d1495b", fill: "#d1495b55", paths: bars },
      { label: "with correction", stroke: "#1f5fbf", fill: "#1f5fbf88", paths: bars },
    ],
    axes: [{ label: "range error, m" }, { label: "cases" }],
  }, [centres, r.uncorrected_counts, r.corrected_counts], el);
}

async function followStudy(id) {
  mcStudy = id;
  $("mc-cancel").disabled = false;
  try {
    for (;;) {
      const study = await api("GET", `/montecarlo/${id}`);
      showStudy(study);
      if (study.status !== "running") return study;
      await new Promise((r) => setTimeout(r, 300));
    }
  } finally {
    $("mc-cancel").disabled = true;
    mcStudy = null;
  }
}

$("mc-start").addEventListener("click", (e) =>
  guarded(e.target, async () => {
    const dispersion = {
      flights: readNumber("mc-flights", "cases"),
      wind_sigma_mps: readNumber("mc-sigma", "wind σ"),
      seed: readNumber("mc-seed", "seed"),
    };
    const started = await api("POST", "/montecarlo", {
      reference_wind_mps: readNumber("reference-wind", "reference wind"),
      dispersion,
    });
    await followStudy(started.id);
  })
);

$("mc-cancel").addEventListener("click", () =>
  guarded(null, async () => {
    if (mcStudy != null) await api("DELETE", `/montecarlo/${mcStudy}`);
  })
);

// ---- live scene ----
$("clear-scene").addEventListener("click", (e) =>
  guarded(e.target, () => api("DELETE", "/scene/runs"))
);

// ---- start-up ----
async function start() {
  try {
    await api("GET", "/health");
    $("chip-api").textContent = "API ok";
    $("chip-api").className = "chip ok";
    await Promise.all([refreshConfigs(), refreshRuns(), refreshDevice()]);
  } catch (err) {
    $("chip-api").textContent = "API unreachable";
    $("chip-api").className = "chip bad";
    showError(err.message);
  }
  setInterval(refreshDevice, 5000);
}
start();
