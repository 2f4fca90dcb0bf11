// Tuning the correction loop of the current configuration (a background study, as a
// Monte Carlo is): progress, cancel, the result and the map, and "use these gains".
import { $, api, guarded, num, one, onReachability, readAll, refreshButtons, requireNumber, show } from "./api.js";
import { report, TUNING } from "./fields.js";
import { studyFollower } from "./follow.js";
import { currentConfig, onConfigChange, saveDraft } from "./launch.js";

const OBJECTIVE = { p95_abs: "p95 |error|", sigma: "RMS error", max_abs: "max |error|" };

let shown = null;  // the tuning shown, as last read
// The configuration revision "Use these gains" saved: until that configuration changes
// again, the page keeps saying what changed (refreshes and state changes included).
let appliedTo = null;

const k = (v) => Number(v).toExponential(3);  // k spans decades: 1.000e-4
const cell = (text) => Object.assign(document.createElement("td"), { textContent: text });

function describeLaunch(study) {
  const r = study.request;
  const d = r.dispersion;
  return `${num(d.flights, 0)} cases (seed ${d.seed}), winds σ ${num(d.wind_sigma_mps)} m/s around ` +
    (study.reference_wind_mps == null ? "the reference wind profile"
      : `${num(study.reference_wind_mps)} m/s`) +
    `, loop period ${num(d.period_s * 1000, 0)} ms; started from k ${k(r.loop.gain_rad_per_m)} rad/m, ` +
    `T ${num(r.loop.time_constant_s, 3)} s; α limit ${r.loop.alpha_limit_rad} rad (kept)` +
    (study.config_id != null ? `; configuration #${study.config_id}` : "");
}

/** Whether the result can be applied to the configuration the form shows, and why not.
 * @returns {[boolean, string]} */
function applicable(study) {
  const c = currentConfig();
  const r = study.result;
  if (!r) return [false, ""];
  if (study.config_id == null) return [false, "a one-off tuning (no configuration): nothing to apply it to"];
  if (!c || c.id !== study.config_id) {
    return [false, `tuned for configuration #${study.config_id}, not the one above: open it to use these gains`];
  }
  const loop = c.derived && c.derived.loop;
  const same = loop && loop.gain_rad_per_m === r.tuned_loop.gain_rad_per_m &&
    loop.time_constant_s === r.tuned_loop.time_constant_s &&
    loop.alpha_limit_rad === r.tuned_loop.alpha_limit_rad;
  const tuned = study.request.config_revision;
  if (same) {
    const justApplied = appliedTo && appliedTo.id === c.id && appliedTo.revision === c.revision;
    return [false, justApplied
      ? `configuration #${c.id} now flies k ${k(loop.gain_rad_per_m)} rad/m, ` +
        `T ${num(loop.time_constant_s, 3)} s: ${c.state}` +
        (c.state === "draft" ? " — push and verify it" : "")
      : `configuration #${c.id} flies these gains` +
        (tuned != null && c.revision !== tuned + 1 && c.revision !== tuned
          ? ` (edited since the tuning: revision ${tuned} → ${c.revision})` : "")];
  }
  if (tuned != null && c.revision !== tuned) {
    return [false, `stale: configuration #${c.id} was edited since it was tuned (revision ` +
      `${tuned} → ${c.revision}): tune it again`];
  }
  return [true, r.best.phase === "baseline"
    ? "no loop flown did better than the configuration's own: nothing to change"
    : ""];
}

function showApply(study) {
  const [ok, why] = study ? applicable(study) : [false, ""];
  const nothing = study && study.result && study.result.best.phase === "baseline";
  $("tune-apply").toggleAttribute("data-unavailable", !ok || Boolean(nothing));
  refreshButtons();
  show("tune-apply-status", why, ok || !why || / flies (these gains|k )/.test(why) ? "" : "failed");
}

function showMap(r) {
  const table = $("tune-map");
  table.replaceChildren();
  const head = document.createElement("tr");
  head.append(Object.assign(document.createElement("th"), { textContent: "k, rad/m \\ T, s" }));
  for (const t of r.map_time_constants_s) {
    head.append(Object.assign(document.createElement("th"), { textContent: num(t, 3) }));
  }
  const thead = document.createElement("thead");
  thead.append(head);
  table.append(thead);
  const all = r.map_objective_m.flat();
  const lo = Math.log(Math.max(Math.min(...all), 1e-3));
  const hi = Math.log(Math.max(...all));
  // The map cell nearest the tuned loop (on the log of k): outlined, when the tuned
  // loop is inside the map (the starting loop, kept, may be outside it, or k = 0).
  const nearest = (values, v) => values.reduce((best, x, i) =>
    (Math.abs(x - v) < Math.abs(values[best] - v) ? i : best), 0);
  const ks = r.map_gains_rad_per_m;
  const ts = r.map_time_constants_s;
  const within = r.best.gain_rad_per_m >= ks[0] && r.best.gain_rad_per_m <= ks[ks.length - 1] &&
    r.best.time_constant_s >= ts[0] && r.best.time_constant_s <= ts[ts.length - 1];
  const bi = within ? nearest(ks.map(Math.log), Math.log(r.best.gain_rad_per_m)) : -1;
  const bj = within ? nearest(ts, r.best.time_constant_s) : -1;
  const body = document.createElement("tbody");
  r.map_gains_rad_per_m.forEach((gain, i) => {
    const tr = document.createElement("tr");
    tr.append(Object.assign(document.createElement("th"), { textContent: Number(gain).toExponential(2),
      scope: "row" }));
    r.map_objective_m[i].forEach((v, j) => {
      const td = cell(num(v, 1));
      // the better (the lower, on a log scale: it spans decades), the stronger the colour
      const share = hi > lo ? (hi - Math.log(Math.max(v, 1e-3))) / (hi - lo) : 1;
      td.style.background = `color-mix(in srgb, var(--accent) ${Math.round(45 * share)}%, var(--card))`;
      if (i === bi && j === bj) {
        td.classList.add("best");
        td.title = "the cell nearest the tuned loop";
      }
      tr.append(td);
    });
    body.append(tr);
  });
  table.append(body);
}

function showTuning(study) {
  shown = study;
  $("tune-progress", HTMLProgressElement).value = study.progress;
  $("tune-launch").textContent = `Tuning ${study.id}: ${OBJECTIVE[study.request.objective]} ` +
    `of the corrected range error over ${describeLaunch(study)}.`;
  if (study.status === "running") {
    // (no time left is said: the map flies two loops at a time, the search one)
    show("tune-status", `tuning ${study.id}: ${num(study.progress * 100, 0)} % of its budget ` +
      `(${study.request.search.candidates} loops at most; the search may end sooner)`);
  } else if (study.status === "aborted") {
    show("tune-status", `tuning ${study.id} was interrupted: ${study.error}`, "failed");
  } else {
    show("tune-status", `tuning ${study.id}: ${study.status}${study.error ? ` (${study.error})` : ""}`,
      study.status === "finished" ? "" : "failed");
  }
  const r = study.result;
  $("tune-result").hidden = !r;
  $("tune-map-box").hidden = !r;
  showApply(study);
  if (!r) return;
  $("tune-objective-head").textContent = `${OBJECTIVE[r.objective]}, m`;
  const tbody = one($("tune-result"), "tbody");
  tbody.replaceChildren();
  for (const [label, c] of [["starting", r.baseline], ["tuned", r.best]]) {
    const tr = document.createElement("tr");
    for (const text of [label, k(c.gain_rad_per_m), num(c.time_constant_s, 3), num(c.objective_m, 1),
      `${num(100 * c.saturated_share, 1)} %`]) tr.append(cell(text));
    tbody.append(tr);
  }
  const none = document.createElement("tr");
  for (const text of ["no correction", "", "", num(r.uncorrected_objective_m, 1), ""]) none.append(cell(text));
  tbody.append(none);
  showMap(r);
}

const tunings = studyFollower({
  path: "/tuning", word: "tuning", status: "tune-status", cancel: "tune-cancel",
  render: (study) => showTuning(study), periodMs: 300, keepResumed: true,
});

/** After a reload or an outage: the tuning last followed (or the latest). */
export const resumeTuning = () => tunings.resume();

export function initTuning() {
  $("tune-cancel").dataset.manual = "1";
  $("tune-start").addEventListener("click", (e) =>
    guarded(e.target, "tune-status", async () => {
      const dispersion = readAll((read) => ({
        flights: read(requireNumber, "tune-flights", "cases"),
        wind_sigma_mps: read(requireNumber, "tune-sigma", "wind σ"),
        seed: read(requireNumber, "tune-seed", "seed"),
      }));
      const c = await saveDraft();
      const started = await api("POST", "/tuning", {
        config_id: c.id, dispersion, objective: $("tune-objective", HTMLSelectElement).value,
      });
      await tunings.follow(started.id);
    }, (err) => report(TUNING, err))
  );
  $("tune-cancel").addEventListener("click", () => guarded(null, "tune-status", tunings.cancel));
  // The tuned k and T into the configuration's loop fields, saved: a pushed or verified
  // configuration is a draft again (push and verify it).
  $("tune-apply").addEventListener("click", (e) =>
    guarded(e.target, "tune-apply-status", async () => {
      if (!shown) throw new Error("no tuning shown");
      // The form as it is first (an edit not saved yet is an edit since the tuning),
      // then the rules on the configuration as saved.
      await saveDraft();
      const [ok, why] = applicable(shown);
      if (!ok) {
        showApply(shown);
        throw new Error(why);
      }
      const loop = shown.result.tuned_loop;
      $("loop-gain", HTMLInputElement).value = String(loop.gain_rad_per_m);
      $("loop-time-constant", HTMLInputElement).value = String(loop.time_constant_s);
      $("loop-alpha-limit", HTMLInputElement).value = String(loop.alpha_limit_rad);
      $("loop-advanced", HTMLDetailsElement).open = true;
      const c = await saveDraft();
      appliedTo = { id: c.id, revision: c.revision };
      showApply(shown);
    })
  );
  onConfigChange(() => { if (shown) showApply(shown); });
  onReachability((up) => { if (up) resumeTuning().catch(() => {}); });
}
