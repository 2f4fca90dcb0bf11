// The operator's files in the launch form: the rocket's curves (a RASP .eng motor,
// Mach,Cd drag) and the winds by height (altitude_m,wind_mps: the measured profile the
// rocket flies, the forecast the unit's RM flies), sent as text with the
// configuration (the server reads and checks them); and what the saved configuration
// flies, plotted so the operator sees what was read (the server's vehicle's curves too).
import { $, followTheme, ink, InputError, num, themedAxes } from "./api.js";

const MAX_FILE_BYTES = 64 * 1024;  // the server's bound (app/curve_files.py)
// Each kind of file: the body's field, its words, what is flown without it, and the
// constant field a profile takes the place of (emptied when the file is chosen).
const KINDS = {
  thrust: { field: "thrust_curve_file", label: "thrust curve", none: "none: the server's vehicle" },
  drag: { field: "drag_curve_file", label: "drag curve", none: "none: the server's vehicle" },
  wind: { field: "wind_profile_file", label: "measured profile", none: "none: the measured wind",
    replaces: "wind" },
  forecast: { field: "reference_wind_profile_file", label: "forecast profile",
    none: "none: the reference wind", replaces: "reference-wind" },
};
const files = { thrust: null, drag: null, wind: null, forecast: null };  // { filename, text } or null

/** The file fields of a configuration's body. */
export function curveInputs() {
  return Object.fromEntries(Object.entries(KINDS).map(([kind, k]) => [k.field, files[kind]]));
}

/** Whether a profile file replaces the measured wind ("wind") or the reference ("forecast"). */
export const hasFile = (kind) => files[kind] != null;

/** The files a saved configuration carries (the inputs cannot show a chosen file). */
export function fillCurves(c) {
  for (const [kind, k] of Object.entries(KINDS)) {
    files[kind] = c[k.field] ?? null;
    $(`${kind}-file`, HTMLInputElement).value = "";
  }
  describe();
}

export function clearCurves() {
  for (const kind of Object.keys(KINDS)) {
    files[kind] = null;
    $(`${kind}-file`, HTMLInputElement).value = "";
  }
  describe();
}

function describe() {
  for (const [kind, k] of Object.entries(KINDS)) {
    const f = files[kind];
    $(`${kind}-file-info`).textContent = f ? `sent: ${f.filename}` : k.none;
    $(`${kind}-file-clear`).hidden = !f;
    if (k.replaces) $(k.replaces, HTMLInputElement).placeholder = f ? `the ${k.label}` : ($(k.replaces).dataset.empty ?? "");
  }
}

/** Read a chosen file into the body's field; then `save()` (the server checks it). */
async function choose(kind, label, save) {
  const input = $(`${kind}-file`, HTMLInputElement);
  const file = input.files && input.files[0];
  if (!file) return;
  if (file.size > MAX_FILE_BYTES) {
    input.value = "";
    throw new InputError(label, `${file.name} is larger than 64 KB (${num(file.size / 1024)} KB)`,
      `${kind}-file`);
  }
  const text = textOf(new Uint8Array(await file.arrayBuffer()));
  if (text == null) {
    input.value = "";
    throw new InputError(label, `${file.name} is not a text file (an image or another binary ` +
      "file?): choose the CSV or .eng file itself", `${kind}-file`);
  }
  const previous = files[kind];
  const mine = { filename: file.name, text };
  files[kind] = mine;
  const replaced = KINDS[kind].replaces && $(KINDS[kind].replaces, HTMLInputElement);
  const constant = replaced ? replaced.value : null;
  if (replaced) replaced.value = "";  // a profile is in place of the constant wind
  describe();
  const undo = changed();
  try {
    await save();
  } catch (/** @type {any} */ err) {
    // Refused (a 422: the file or the form): the form is left as it was, unless it
    // moved on meanwhile (another configuration loaded, a new one, a Remove). Not
    // saved for another reason (the server away, a conflict): the file stays chosen.
    if (files[kind] === mine && err.status === 422) {
      files[kind] = previous;
      if (replaced && replaced.value === "") replaced.value = constant;
      if (undo) undo();
    }
    input.value = "";
    describe();
    throw err;
  }
}

/** The file's text: UTF-8 without NUL bytes, else null (not a text file). */
function textOf(bytes) {
  if (bytes.includes(0)) return null;
  try {
    return new TextDecoder("utf-8", { fatal: true }).decode(bytes);
  } catch {
    return null;
  }
}

// The form's hook: a curve changed (a solved γ0 is stale); it returns what undoes that
// (the file refused), or null.
/** @type {() => ((() => void) | null | undefined)} */
let changed = () => null;

/** Wire the file inputs: `guarded(button, statusId, fn)` reports, `save()` saves the
 * draft, `onChange()` after a curve changed (before it is saved). */
export function initCurves(guarded, save, onChange) {
  changed = onChange;
  for (const [kind, { label }] of Object.entries(KINDS)) {
    $(`${kind}-file`).addEventListener("change", () =>
      guarded(null, "form-status", () => choose(kind, label, save)));
    $(`${kind}-file-clear`).addEventListener("click", (e) =>
      guarded(e.target, "form-status", async () => {
        files[kind] = null;
        if (kind === "drag") $("drag-form-factor", HTMLInputElement).value = "";
  // it scales that file only
        describe();
        changed();
        await save();
      }));
  }
  describe();
}

const charts = new Map();  // element id -> { key, chart }: redrawn only when its data change

function plot(el, title, xLabel, yLabel, xs, ys, more = []) {
  const key = JSON.stringify([title, xs, ys, more]);
  const old = charts.get(el.id);
  if (old && old.key === key) return;  // (the page refreshes the configuration every 2 s)
  if (old && old.chart) old.chart.destroy();
  charts.set(el.id, { key, chart: null });
  el.replaceChildren();
  if (!xs) {
    el.hidden = true;
    return;
  }
  el.hidden = false;
  const width = Math.max(el.clientWidth || 400, 280);
  charts.get(el.id).chart = followTheme(new uPlot({
    title, width, height: 180,
    series: [{ label: xLabel }, { label: yLabel, stroke: ink("--accent"), width: 2,
      points: { show: true, size: 5 }, spanGaps: true },
    ...more.map((s) => ({ label: s.label, stroke: ink("--muted"), width: 2, dash: [6, 4],
      points: { show: true, size: 5 }, spanGaps: true }))],
    scales: { x: { time: false } },
    axes: themedAxes([{ label: xLabel }, { label: yLabel, size: 56 }]),
    legend: { show: more.length > 0 },
  }, [xs, ys, ...more.map((s) => s.values)], el));
}

/** Two profiles [heights, winds] on one height axis (null where one has no row). */
function onOneAxis(a, b) {
  const xs = [...new Set([...(a ? a[0] : []), ...(b ? b[0] : [])])].sort((p, q) => p - q);
  const at = (p) => xs.map((x) => { const i = p ? p[0].indexOf(x) : -1; return i < 0 ? null : p[1][i]; });
  return [xs, at(a), at(b)];
}

/** Plot the winds by height the saved configuration `c` flies (`derived`), and say so. */
export function showProfiles(derived, c) {
  const measured = derived && derived.wind_profile;
  // The RM's profile is the forecast file's, or (without one) the measured profile.
  const ownForecast = Boolean(c && c.reference_wind_profile_file);
  const forecast = ownForecast ? derived.reference_wind_profile : null;
  const rows = (p) => `${p[0].length} rows to ${num(p[0].at(-1), 0)} m`;
  const rmFlies = forecast ? `forecast (the unit's RM): ${rows(forecast)}`
    : derived && derived.reference_wind_profile ? "the unit's RM flies the measured profile"
      : "the reference: a constant wind";
  $("profiles-text").textContent = !derived ? "" : [
    measured ? `measured profile: ${rows(measured)}` : "the rocket: a constant wind", rmFlies,
  ].join("; ");
  if (!forecast && !measured) {
    plot($("chart-wind"), "", "", "", null, null);
    return;
  }
  const [xs, f, w] = onOneAxis(forecast, measured);
  plot($("chart-wind"), "wind against height, as read (+ headwind)", "height above the launcher, m",
    forecast ? "forecast, m/s" : "measured, m/s", xs, forecast ? f : w,
    forecast && measured ? [{ label: "measured, m/s", values: w }] : []);
}

/** Plot what the saved configuration's vehicle flies (nothing for a constant). */
export function showCurves(vehicle) {
  const t = vehicle && vehicle.thrust_curve;
  const d = vehicle && vehicle.drag_curve;
  plot($("chart-thrust"), "thrust curve, as read", "t, s", "thrust, kN",
    t ? t.times_s : null, t ? t.thrusts_n.map((f) => f / 1000) : null);
  plot($("chart-drag"), d ? `Cd against Mach, as read (× ${num(vehicle.drag_form_factor, 4)} flown)` : "",
    "Mach", "Cd", d ? d.mach : null, d ? d.drag_coefficients : null);
  $("curves-text").textContent = [
    t ? `thrust curve: ${t.times_s.length} points, burnout ${num(t.times_s.at(-1), 3)} s` : "constant thrust",
    d ? `drag curve: ${d.mach.length} rows, Mach ${num(d.mach[0], 2)}–${num(d.mach.at(-1), 2)}` : "constant Cx",
  ].join("; ");
}
