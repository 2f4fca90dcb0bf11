// The rocket's curves in the launch form: the operator's RASP .eng motor and Mach,Cd
// drag files, sent as text with the configuration (the server reads and checks them),
// and the curves the saved configuration flies, plotted so the operator sees what
// was read (the server's vehicle's own curves too).
import { $, followTheme, ink, InputError, num, themedAxes } from "./api.js";

const MAX_FILE_BYTES = 64 * 1024;  // the server's bound (app/curve_files.py)
const files = { thrust: null, drag: null };  // { filename, text } to send, or null

/** The curve-file fields of a configuration's body. */
export function curveInputs() {
  return { thrust_curve_file: files.thrust, drag_curve_file: files.drag };
}

/** The files a saved configuration carries (the inputs cannot show a chosen file). */
export function fillCurves(c) {
  files.thrust = c.thrust_curve_file ?? null;
  files.drag = c.drag_curve_file ?? null;
  for (const kind of ["thrust", "drag"]) $(`${kind}-file`).value = "";
  describe();
}

export function clearCurves() {
  files.thrust = files.drag = null;
  for (const kind of ["thrust", "drag"]) $(`${kind}-file`).value = "";
  describe();
}

function describe() {
  for (const kind of ["thrust", "drag"]) {
    const f = files[kind];
    $(`${kind}-file-info`).textContent = f ? `sent: ${f.filename}` : "none: the server's vehicle";
    $(`${kind}-file-clear`).hidden = !f;
  }
}

/** Read a chosen file into the body's field; then `save()` (the server checks it). */
async function choose(kind, label, save) {
  const input = $(`${kind}-file`);
  const file = input.files && input.files[0];
  if (!file) return;
  if (file.size > MAX_FILE_BYTES) {
    input.value = "";
    throw new InputError(`${label}: ${file.name} is larger than 64 KB`);
  }
  const previous = files[kind];
  const mine = { filename: file.name, text: await file.text() };
  files[kind] = mine;
  describe();
  changed();
  try {
    await save();
  } catch (err) {
    // Refused: the saved configuration keeps what it had (unless the form moved on
    // meanwhile: another configuration loaded, a new one, a Remove).
    if (files[kind] === mine) files[kind] = previous;
    input.value = "";
    describe();
    throw err;
  }
}

let changed = () => {};  // the form's hook: a curve changed (a solved γ0 is stale)

/** Wire the file inputs: `guarded(button, statusId, fn)` reports, `save()` saves the
 * draft, `onChange()` after a curve changed (before it is saved). */
export function initCurves(guarded, save, onChange) {
  changed = onChange;
  for (const [kind, label] of [["thrust", "thrust curve"], ["drag", "drag curve"]]) {
    $(`${kind}-file`).addEventListener("change", () =>
      guarded(null, "form-status", () => choose(kind, label, save)));
    $(`${kind}-file-clear`).addEventListener("click", (e) =>
      guarded(e.target, "form-status", async () => {
        files[kind] = null;
        if (kind === "drag") $("drag-form-factor").value = "";  // it scales that file only
        describe();
        changed();
        await save();
      }));
  }
  describe();
}

const charts = new Map();  // element id -> { key, chart }: redrawn only when its data change

function plot(el, title, xLabel, yLabel, xs, ys) {
  const key = JSON.stringify([title, xs, ys]);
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
      points: { show: true, size: 5 } }],
    scales: { x: { time: false } },
    axes: themedAxes([{ label: xLabel }, { label: yLabel, size: 56 }]),
    legend: { show: false },
  }, [xs, ys], el));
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
