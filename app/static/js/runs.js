// The run history: each run's plots again, compared over the current one, its label
// and notes (the run itself stays as flown), its CSV.
import { $, API, api, drawnOnChange, guarded, num, one, show, signedM } from "./api.js";
import { configName } from "./launch.js";
import {
  compareRun, comparedIds, MAX_COMPARED, onCompareChange, renameRun, showStoredRun, uncompareRun,
} from "./scope.js";

/** The wind models of a run (rocket/reference), shown only when not the study's. */
function modelsOf(summary) {
  const short = { study: "study", relative: "air-rel." };
  const rocket = summary.wind_model, reference = summary.reference_wind_model;
  if (!rocket || (rocket === "study" && reference === "study")) return "";
  return ` (${short[rocket]}/${short[reference]})`;
}

async function plotRun(id) {
  const run = await api("GET", `/runs/${id}`);
  showStoredRun(run);
  $("scope").scrollIntoView({ block: "start" });
}

async function toggleCompare(id) {
  if (comparedIds().includes(id)) {
    uncompareRun(id);
    return;
  }
  if (comparedIds().length >= MAX_COMPARED) {
    throw new Error(`at most ${MAX_COMPARED} runs are compared at once: remove one first`);
  }
  if (!compareRun(await api("GET", `/runs/${id}`))) {  // (filled meanwhile, by another tap)
    throw new Error(`at most ${MAX_COMPARED} runs are compared at once: remove one first`);
  }
  show("form-status", `run ${id} drawn over the oscilloscope`);
}

// ---- label and notes ----
let editing = null;  // the run whose label and notes the dialog shows

function openNotes(run) {
  editing = run;
  $("run-notes-title").textContent = `Run ${run.id}`;
  $("run-label", HTMLInputElement).value = run.label;
  $("run-notes-text", HTMLTextAreaElement).value = run.notes;
  show("run-notes-status", "");
  $("run-notes", HTMLDialogElement).showModal();
  $("run-label").focus();
}

export function initRuns() {
  $("run-notes-form").addEventListener("submit", (e) => {
    e.preventDefault();  // closed once the server kept it, not before
    guarded($("run-notes-save"), "run-notes-status", async () => {
      const body = { label: $("run-label", HTMLInputElement).value.trim(),
        notes: $("run-notes-text", HTMLTextAreaElement).value };
      const run = await api("PATCH", `/runs/${editing.id}`, body);
      renameRun(run);  // the legends and exports say the new label at once
      $("run-notes", HTMLDialogElement).close();
      show("form-status", `run ${editing.id}: label and notes saved`);
      await refreshRuns();
    });
  });
  $("run-notes-cancel").addEventListener("click", () => $("run-notes", HTMLDialogElement).close());
  onCompareChange(markCompared);
}

function markCompared(ids) {
  for (const b of document.querySelectorAll("#runs button[data-compare]")) {
    if (!(b instanceof HTMLElement)) continue;
    const on = ids.includes(Number(b.dataset.compare));
    b.setAttribute("aria-pressed", String(on));
  }
}

// ---- the table ----
const runList = drawnOnChange();

const button = (text, label, onclick) => {
  const b = Object.assign(document.createElement("button"),
    { type: "button", textContent: text, className: "secondary small" });
  b.setAttribute("aria-label", label);
  b.onclick = () => guarded(b, "form-status", () => onclick(b));
  return b;
};

// The runs table's column names, as its header writes them (a stacked row's labels).
const columnNames = () => [...$("runs").querySelectorAll("thead th")].map((th) => th.textContent);

export async function refreshRuns() {
  const runs = await api("GET", "/runs");
  // (the configuration column is a name from the configurations: redrawn when it changes)
  if (!runList.changed([runs, runs.map((r) => configName(r.request.config_id))])) return;
  const tbody = one($("runs"), "tbody");
  tbody.replaceChildren();
  // A wind is a constant, or a profile file (its name).
  const windOf = (mps, file) => (file ? `profile ${file.filename}` : num(mps));
  const names = columnNames();
  for (const r of runs) {
    const s = r.summary || {};
    const q = r.request;
    const tr = document.createElement("tr");
    const config = q.config_id != null ? `#${q.config_id} ${configName(q.config_id) ?? "(deleted)"}` : "—";
    const status = r.status === "aborted" ? "interrupted" : r.status;
    // (a narrow card stacks each row, titled by its number, the other cells named)
    tr.append(Object.assign(document.createElement("td"),
      { className: "title", textContent: `${r.id}${q.hil ? " (HIL)" : ""}` }));
    const label = Object.assign(document.createElement("td"), { className: "label", textContent: r.label });
    label.dataset.label = names[1];
    if (r.notes) label.append(Object.assign(document.createElement("small"), { className: "notes", textContent: r.notes }));
    tr.append(label);
    const cells = [status, config,
      s.pitch_rad != null ? num(s.pitch_rad, 4) : "—", windOf(q.wind_mps, q.wind_profile_file),
      q.reference_wind_mps != null || q.reference_wind_profile_file
        ? windOf(q.reference_wind_mps, q.reference_wind_profile_file)
        : windOf(q.wind_mps, q.wind_profile_file), (q.correction ? "on" : "off") + modelsOf(s), num(s.range_m),
      s.range_error_m != null ? signedM(s.range_error_m).replace(" m", "") : "—"];
    cells.forEach((c, k) => {
      const td = Object.assign(document.createElement("td"), { textContent: c });
      td.dataset.label = names[k + 2];  // (after # and label)
      tr.append(td);
    });
    const actions = Object.assign(document.createElement("td"), { className: "actions" });
    if (r.status === "finished") {
      const compare = button("compare", `compare run ${r.id} with the oscilloscope's run`, () => toggleCompare(r.id));
      compare.dataset.compare = r.id;
      compare.setAttribute("aria-pressed", String(comparedIds().includes(r.id)));
      actions.append(
        button("plot", `plot run ${r.id} on the oscilloscope`, () => plotRun(r.id)), compare);
    }
    actions.append(button("notes…", `label and notes of run ${r.id}`, () => openNotes(r)));
    if (r.status === "finished") {
      actions.append(Object.assign(document.createElement("a"),
        { href: `${API}/runs/${r.id}/trajectory.csv`, textContent: "CSV" }));
    } else if (r.error) actions.append(document.createTextNode(` ${r.error}`));
    tr.append(actions);
    tbody.append(tr);
  }
}
