// The launch configuration: the form is a view of one configuration stored on the
// server (a draft until pushed); the page remembers which one across reloads.
import {
  $, api, angle, drawnOnChange, guarded, InputError, m, num, onReachability, onSecondTap, readAll,
  readNumber, requireNumber, show, signedM, when,
} from "./api.js";
import {
  clearCurves, curveInputs, fillCurves, hasFile, initCurves, showCurves, showProfiles,
} from "./curves.js";
import { clearNotes, LAUNCH, note, report, unmarkAll } from "./fields.js";
import { streamRun, StreamInterrupted } from "./scope.js";
/** @typedef {import("./api.js").Field} Field */

/** An error of the launch form, in its words, at its fields (focused: an action asked). */
export const inForm = (err) => report(LAUNCH, err);
/** The same for a save on leaving a field: marked, the focus left where the operator is,
 * and only about the fields typed in since the form was started or loaded: leaving the
 * range does not call the measured wind, not reached yet, missing (an action does). */
const touched = new Set();
const leftField = (err) => report(LAUNCH, err, { focus: false, only: touched });

// When the form is saved, as the page tells the operator.
const WHEN_SAVED = "saved when you leave a field, run, push or press Save";
const CONFIG_KEY = "ocs.config";  // the id of the configuration being edited
const RUN_KEY = "ocs.run";  // a run the page started and has not seen end

let current = null;  // the configuration as the server answered it, or null (not saved yet)
// The newest version this page wrote or read of each configuration: a save queued
// behind another to the same one is based on what that one wrote, not on what was
// current when it was queued (else the page's own save made it a conflict).
const versions = new Map();
// The form was typed in since it was filled or saved (an edit nobody has saved yet):
// counted, so a save that sent an older form does not clear a newer edit.
let edits = 0;
let editsSaved = 0;
let inFlight = 0;  // saves sent and not answered yet
let configs = [];
const hooks = [];
export const currentConfig = () => current;
/** The form holds edits the server has not taken (not saved yet, or refused). */
export const formEdited = () => edits !== editsSaved || unsaved;
/** Turning to another configuration now would lose edits: refused ones, or typed and
 * not sent. Not while a save is on its way: it sends the form as it is now (an
 * earlier refusal is of an older form), and its answer is not known yet. */
const editsWouldBeLost = () => inFlight === 0 && (unsaved || edits !== editsSaved);
/** The page opened without a configuration and none was started or loaded since. */
export const openedEmpty = () => generation === 0 && !current && edits === 0;
/** fn(config) after the configuration (or its state) changed. */
export function onConfigChange(fn) {
  hooks.push(fn);
}

// ---- the form and the configuration ----
/** The form as the API's body; every field the page finds wrong at once (InputErrors). */
function formInputs() {
  return readAll((read) => {
    const name = $("config-name", HTMLInputElement).value.trim();
    if (!name) read.fail(new InputError("name", "give the configuration a name", "config-name"));
    const range = read(readNumber, "range", "target range");
    const pitch = read(readNumber, "pitch", "γ0");
    /** @type {Record<string, any>} */
    const body = {
      name,
      notes: $("config-notes", HTMLTextAreaElement).value,
      // a measured profile is in place of the measured wind (the server refuses both)
      wind_mps: read(hasFile("wind") ? readNumber : requireNumber, "wind", "measured wind"),
      reference_wind_mps: read(readNumber, "reference-wind", "reference wind"),
      ...siteInputs(read),
      gain_rad_per_m: read(readNumber, "loop-gain", "gain k"),
      time_constant_s: read(readNumber, "loop-time-constant", "time constant T"),
      alpha_limit_rad: read(readNumber, "loop-alpha-limit", "α limit"),
      sample_period_s: read(requireNumber, "sample-period", "sample period"),
      wind_model: $("wind-model", HTMLSelectElement).value,
      reference_wind_model: $("reference-wind-model", HTMLSelectElement).value || null,
      charge_temperature_c: read(readNumber, "charge-temperature", "charge temperature"),
      ...curveInputs(),
      correction: $("correction", HTMLInputElement).checked,
    };
    const factor = read(readNumber, "drag-form-factor", "drag form factor");
    if (factor != null) body.drag_form_factor = factor;
    // (a range or γ0 that is not a number is named as such, not as missing)
    if (pitch == null && range == null && !read.failed("range") && !read.failed("pitch")) {
      read.fail(new InputError("target range or γ0", "required (the range in m, or γ0 in rad)", "range"));
    }
    if (pitch != null && !(computed() && range != null)) {
      body.pitch_rad = pitch;
      if (range != null) body.target_range_m = range;  // for the error vs target
    } else body.range_m = range;  // a computed gamma0 is the server's to solve (and record)
    return body;
  });
}

/** The site's air: each field empty is null (the standard atmosphere's, the server says). */
function siteInputs(read) {
  return {
    site_altitude_m: read(readNumber, "site-altitude", "site altitude"),
    ground_temperature_c: read(readNumber, "ground-temperature", "ground temperature"),
    ground_pressure_hpa: read(readNumber, "ground-pressure", "ground pressure"),
  };
}

/** gamma0 in the field was solved from the range (Compute, or a saved range), not typed. */
const computed = () => $("pitch").dataset.computed === "1";
function setComputed(on) {
  if (on) $("pitch").dataset.computed = "1";
  else delete $("pitch").dataset.computed;
}

function fillForm(c) {
  editsSaved = edits;  // the form is that version now: nothing typed in it yet
  touched.clear();
  unmarkAll(LAUNCH);  // (another configuration's problems and notes are not this one's)
  // (a number as the input would write it; null, as the input takes it, is empty)
  const put = (/** @type {string} */ id, /** @type {number | string | null} */ v) => {
    $(id, HTMLInputElement).value = v == null ? "" : String(v);
  };
  put("config-name", c.name);
  $("config-notes", HTMLTextAreaElement).value = c.notes;
  put("range", c.range_m ?? c.target_range_m);
  const solved = c.range_m != null && c.derived;
  put("pitch", solved ? c.derived.pitch_rad.toFixed(6) : c.pitch_rad);
  setComputed(solved);
  put("wind", c.wind_mps);
  put("reference-wind", c.reference_wind_mps);
  put("site-altitude", c.site_altitude_m);
  put("ground-temperature", c.ground_temperature_c);
  put("ground-pressure", c.ground_pressure_hpa);
  put("loop-gain", c.gain_rad_per_m);
  put("loop-time-constant", c.time_constant_s);
  put("loop-alpha-limit", c.alpha_limit_rad);
  // The operator's own loop is shown, not hidden; the defaults fold it.
  $("loop-advanced", HTMLDetailsElement).open = c.gain_rad_per_m != null || c.time_constant_s != null ||
    c.alpha_limit_rad != null;
  put("sample-period", c.sample_period_s);
  $("wind-model", HTMLSelectElement).value = c.wind_model;
  $("reference-wind-model", HTMLSelectElement).value = c.reference_wind_model ?? "";
  put("charge-temperature", c.charge_temperature_c);
  put("drag-form-factor", c.drag_form_factor);
  fillCurves(c);
  describeReference();
  $("correction", HTMLInputElement).checked = c.correction;
  $("pitch-info").textContent = solved ? "solved from the target range on the low branch" : "";
}

const MODEL_TEXT = { study: "study's", relative: "air-relative" };

const STATE_TEXT = {
  draft: "draft: not pushed since its last edit",
  pushed: "pushed: the unit holds it, not verified",
  verified: "verified: the unit holds exactly this set, checked",
  void: "void: pushed earlier, no longer on the unit as saved",
};

function showConfig(c) {
  if (conflicting && (!c || c.id !== conflicting.id)) hideConflict();
  // A note that the unit stays verified is true only while it does.
  if (!c || (current && (c.id !== current.id || c.state !== current.state))) clearNotes();
  current = c;
  if (c) versions.set(c.id, c.etag);
  if (c) localStorage.setItem(CONFIG_KEY, String(c.id));
  else localStorage.removeItem(CONFIG_KEY);
  const badge = $("config-state");
  badge.textContent = c ? c.state : "new";
  badge.className = `badge ${c ? c.state : "new"}`;
  $("config-label").textContent = c
    ? `#${c.id} ${c.name} (${revisionText(c)}) — ${STATE_TEXT[c.state]}`
    : `not saved yet: ${WHEN_SAVED}`;
  $("config-reason").hidden = !(c && c.void_reason);
  $("config-reason").textContent = c && c.void_reason ? `Why: ${c.void_reason}` : "";
  const d = c && c.derived;
  derivedText = !d ? "" :
    `Flies γ0 ${angle(d.pitch_rad)}` +
    (d.pitch_solved ? `, solved from ${m(c.range_m, 0)} on the low branch` : ", as entered") +
    referenceText(c, d) +
    ` under the ${MODEL_TEXT[d.reference_wind_model]} wind model` +
    siteText(c, d) +
    (d.charge_temperature_c == null ? "" : `, the charge at ${num(d.charge_temperature_c)} °C`) +
    `; the unit's block has CRC32 ${d.crc32}.`;
  $("derived").textContent = derivedText;
  $("derived").className = "derived";
  showCurves(d ? d.vehicle : serverVehicle);
  showProfiles(d, c);
  $("site-text").textContent = d ? `flies ${airText(d)}` : "";
  $("loop-text").textContent = d && d.loop ? `flies k ${d.loop.gain_rad_per_m} rad/m, ` +
    `T ${num(d.loop.time_constant_s, 3)} s, α limit ${num(d.loop.alpha_limit_rad, 4)} rad` +
    loopSince(c, d) : "";
  if (unsaved) markUnsaved();
  for (const fn of hooks) fn(c);
}

let held = null;  // what the unit holds (GET /device's `holds`), null: nothing or unknown

/** The revision of configuration `c` the unit holds (GET /device's `holds`), or null:
 * it holds none of `c`'s. */
export const heldRevisionOf = (c, holds) =>
  (c && holds && holds.config_id === c.id ? holds.config_revision ?? null : null);

/** The revision of `c` the unit's set was pushed from (earlier than the one it holds
 * when the edits since left the block as it was), or null. */
export const pushedRevisionOf = (c, holds) => (heldRevisionOf(c, holds) == null ? null
  : holds.pushed_revision);

/** A configuration's revision in words: what it is against the unit's push of it. */
function revisionText(c) {
  const pushed = heldRevisionOf(c, held);
  if (pushed == null) return `revision ${c.revision}, not on the unit`;
  if (pushed === c.revision) return `revision ${c.revision}, the one on the unit`;
  const since = c.revision - pushed;
  return `revision ${c.revision}: ${since} edit${since === 1 ? "" : "s"} since revision ${pushed}, ` +
    "the one on the unit";
}

/** The reference model's wind as the saved configuration flies it. */
function referenceText(c, d) {
  if (d.reference_wind_mps != null) {
    return ` in a ${num(d.reference_wind_mps)} m/s reference wind` +
      (c.reference_wind_mps == null ? " (the measured wind)" : "");
  }
  const p = d.reference_wind_profile;
  return ` in the ${c.reference_wind_profile_file ? "forecast" : "measured"} wind profile ` +
    `(${p[0].length} rows)`;
}

const airText = (d) => `a site at ${num(d.site_altitude_m, 0)} m, ` +
  `${num(d.ground_temperature_c, 2)} °C and ${num(d.ground_pressure_hpa, 2)} hPa at the ground`;

/** The site's air, when it is not the standard atmosphere at sea level. */
function siteText(c, d) {
  const standard = c.site_altitude_m == null && c.ground_temperature_c == null &&
    c.ground_pressure_hpa == null;
  return standard ? "" : `, in the air of ${airText(d)}`;
}

let derivedText = "";  // what the saved configuration flies
let unsaved = false;  // the form holds values the server refused
let saves = 0;  // completed saves: a reply to an older request is dropped
let refusals = 0;  // forms refused before they were sent (a field that is not a number)

/** The form holds values the server refused: what it flies is still the saved one. */
function markUnsaved() {
  unsaved = true;
  $("derived").textContent = current
    ? `Not saved: the form differs from configuration #${current.id} as saved, which ` +
      derivedText.replace(/^Flies/, "flies")
    : "Not saved yet.";
  $("derived").className = "derived failed";
}

let saving = Promise.resolve();
let generation = 0;  // raised when the form switches to another configuration
// Raised when the operator throws the form's edits away (reloads the version saved
// elsewhere): a save asked before and still queued then writes nothing. (It would be
// based on the version just reloaded, and write the discarded form over it.)
let discards = 0;

/** Save the form as the current configuration (create it the first time); one save
 * at a time, so a blur and a click never create it twice. */
export function saveDraft() {
  // The form, the configuration and the generation as they are now, when it is asked:
  // a save queued behind another writes what the operator saw, where they saw it.
  let body;
  try {
    body = formInputs();
  } catch (/** @type {any} */ err) {
    refusals += 1;
    markUnsaved();
    return Promise.reject(err);
  }
  const refused = refusals;
  const target = current;
  const gen = generation;
  const epoch = discards;
  const typed = edits;
  inFlight += 1;
  const next = saving.catch(() => {}).then(async () => {
    if (epoch !== discards) throw new Error("not saved: the form was reloaded");  // (silent: below)
    let c = null;
    const into = gen === generation ? current : target;  // a save just before may have created it
    if (into) {
      try {
        const basedOn = versions.get(into.id) ?? into.etag;
        c = await api("PUT", `/configs/${into.id}`, { ...body, based_on: basedOn });
      } catch (/** @type {any} */ err) {
        if (err.status === 409 && err.data && err.data.current) {
          if (gen === generation) showConflict(err.data.current);
          throw err;  // nothing written: the operator chooses
        }
        if (err.status !== 404) throw err;  // 404: deleted meanwhile, saved anew
      }
    }
    if (!c) c = await api("POST", "/configs", body);
    saves += 1;  // answers to requests sent before this save are older than it
    versions.set(c.id, c.etag);
    // The server took the form whole: no field is wrong — unless the form was refused
    // since this save was asked (its answer is older than that refusal).
    if (refusals === refused) {
      unsaved = false;
      unmarkAll(LAUNCH);
    }
    editsSaved = Math.max(editsSaved, typed);
    if (gen === generation) hideConflict();
    if (gen === generation) showConfig(c);  // else the form shows another one by now
    await refreshConfigs();
    return c;
  }).catch((err) => {
    // Sent before the operator threw its edits away (a reload) or turned to another
    // configuration (New, load): its refusal is of a form no longer shown, and marks
    // none of this one's fields.
    if ((epoch !== discards || gen !== generation) && err && typeof err === "object") {
      err.silent = true;
    }
    throw err;
  });
  saving = next;
  next.finally(() => { inFlight -= 1; }).catch(() => {});
  next.catch(() => { if (gen === generation) markUnsaved(); });
  return next;
}

/** Another editor (a second page, a script) changed the configuration since this form
 * read it: nothing was written; the operator reloads it or overwrites it. */
let conflicting = null;

function showConflict(theirs) {
  conflicting = theirs;
  $("config-conflict-text").textContent =
    `Not saved: configuration #${theirs.id} ${theirs.name} was changed elsewhere at ` +
    `${when(theirs.updated_at)} (now revision ${theirs.revision}). Reload it to see that ` +
    "version, or overwrite it with what this form holds.";
  $("config-conflict").hidden = false;
}

function hideConflict() {
  conflicting = null;
  $("config-conflict").hidden = true;
}

function initConflict() {
  $("conflict-reload").addEventListener("click", () => {
    const theirs = conflicting;
    hideConflict();
    if (!theirs) return;
    generation += 1;  // the saves of the form before (still under way) are not this one's
    discards += 1;  // and those not sent yet are thrown away with its edits
    unsaved = false;
    fillForm(theirs);
    showConfig(theirs);
    show("form-status", `reloaded configuration #${theirs.id} as it is now (revision ${theirs.revision})`);
  });
  $("conflict-overwrite").addEventListener("click", (e) =>
    guarded(e.target, "form-status", async () => {
      const theirs = conflicting;
      hideConflict();
      if (!theirs) return;
      versions.set(theirs.id, theirs.etag);  // based on the version seen now: it replaces it
      const c = await saveDraft();
      show("form-status", `saved over the other edit: configuration #${c.id} (revision ${c.revision})`);
    }, inForm)
  );
}

/** The stored configuration again (its state changes with the unit). */
export async function reloadConfig() {
  if (!current) return;
  const gen = generation;
  const seq = saves;
  try {
    if (inFlight) return;  // (its answer is the newer version: a GET now could be older)
    const c = await api("GET", `/configs/${current.id}`);
    if (gen !== generation || seq !== saves || inFlight) return;  // switched or saved meanwhile
    if (c.etag === current.etag) {
      showConfig(c);  // its state (pushed, verified, void) follows the unit's
    } else if (edits === editsSaved && !unsaved) {
      // Edited elsewhere (another page, a script) while this form holds no edit of its
      // own: it shows that version, and says so.
      fillForm(c);
      showConfig(c);
      show("form-status", `configuration #${c.id} was changed elsewhere at ${when(c.updated_at)}: ` +
        `the form shows that version now (revision ${c.revision})`);
    } else {
      showConflict(c);  // an edit here would overwrite it unseen: the operator chooses
    }
  } catch (/** @type {any} */ err) {
    if (err.status === 404 && gen === generation) showConfig(null);
  }
}

/** The state badge when the server cannot say. */
export function stateUnknown() {
  $("config-state").textContent = current ? "unknown" : "new";
  $("config-state").className = "badge";
  if (current) {
    $("config-label").textContent = `#${current.id} ${current.name} — state unknown: the server ` +
      "cannot be reached";
    $("config-reason").hidden = true;
  }
  configList.forget();  // drawn again when the server answers
  for (const badge of document.querySelectorAll("#configs .badge")) {
    badge.textContent = "unknown";
    badge.className = "badge";
  }
}

function newName() {
  const now = new Date();
  const pad = (v) => String(v).padStart(2, "0");
  return `launch ${now.getFullYear()}-${pad(now.getMonth() + 1)}-${pad(now.getDate())} ` +
    `${pad(now.getHours())}:${pad(now.getMinutes())}:${pad(now.getSeconds())}`;
}

// ---- saved configurations ----
const configList = drawnOnChange();

export async function refreshConfigs() {
  configs = await api("GET", "/configs");
  const ul = $("configs");
  if (!configList.changed(configs)) return configs;
  ul.replaceChildren();
  for (const c of configs) {
    const li = document.createElement("li");
    const label = document.createElement("span");
    const angleText = c.range_m != null ? `target ${m(c.range_m, 0)}` : `γ0 ${num(c.pitch_rad, 4)} rad`;
    label.textContent = `${c.name}: ${angleText}, wind ${num(c.wind_mps)} m/s`;  // text: user input
    if (c.notes) label.append(Object.assign(document.createElement("small"), { className: "notes", textContent: c.notes }));
    // (a void badge says why beside it: the list is where it is first met)
    if (c.state === "void" && c.void_reason) {
      label.append(Object.assign(document.createElement("small"), { className: "notes", textContent: `void: ${c.void_reason}` }));
    }
    const state = Object.assign(document.createElement("span"), { textContent: c.state });
    state.className = `badge ${c.state}`;
    const load = Object.assign(document.createElement("button"), { type: "button", textContent: "load" });
    onSecondTap(load, {
      ask: "drop edits?", askLabel: `confirm: drop the form's edits and load ${c.name}`,
      warning: `the form holds edits not saved: tap “drop edits?” again to drop them and load “${c.name}”`,
      kept: "the form is as it was", where: "form-status", asks: editsWouldBeLost,
    }, () => {
      generation += 1;
      unsaved = false;  // a save of the form as it was (its field just lost focus) stays its own
      fillForm(c);
      showConfig(c);
      show("form-status", `loaded configuration #${c.id} ${c.name}`);
    });
    const del = Object.assign(document.createElement("button"), { type: "button", textContent: "delete" });
    del.className = "secondary";
    del.setAttribute("aria-label", `delete configuration ${c.name}`);
    onSecondTap(del, {
      ask: "delete? tap again", askLabel: `confirm: delete configuration ${c.name}`,
      warning: `tap “delete?” again to delete “${c.name}” and its pushes' record`,
      kept: `“${c.name}” kept`, where: "form-status",
    }, () => guarded(del, "form-status", async () => {
      await api("DELETE", `/configs/${c.id}`);
      if (current && current.id === c.id) showConfig(null);
      await refreshConfigs();
      show("form-status", `deleted configuration #${c.id} ${c.name}`);
    }));
    const actions = document.createElement("span");
    actions.className = "actions";
    actions.append(state, load, del);
    li.append(label, actions);
    ul.append(li);
  }
  return configs;
}

export const configName = (id) => (configs.find((c) => c.id === id) || {}).name;

// ---- runs ----
function showResult(summary) {
  $("r-range").textContent = m(summary.range_m);
  $("r-error").textContent = summary.range_error_m == null ? "—" : signedM(summary.range_error_m);
  $("r-apogee").textContent = m(summary.apogee_m);
  $("r-time").textContent = `${num(summary.flight_time_s, 2)} s`;
  $("r-speed").textContent = `${num(summary.max_speed_mps)} m/s`;
  $("r-ref").textContent = m(summary.reference_range_m);
}

const runHooks = [];
export function onRunEnded(fn) {
  runHooks.push(fn);
}

async function followRun(runId) {
  localStorage.setItem(RUN_KEY, String(runId));
  show("form-status", `run ${runId}: flying…`);
  try {
    const summary = await streamRun(runId);
    showResult(summary);
    show("form-status", `run ${runId} landed at ${m(summary.range_m)}`, "");
    localStorage.removeItem(RUN_KEY);
  } catch (/** @type {any} */ err) {
    if (err instanceof StreamInterrupted) {
      throw new Error(`${err.message}; it is checked again when the server is back`);
    }
    localStorage.removeItem(RUN_KEY);
    throw new Error(`run ${runId} failed: ${err.message}`);
  } finally {
    for (const fn of runHooks) fn(runId);
  }
}

/** A run the page started before a reload or an outage: follow it, or say how it ended. */
export async function resumeRun() {
  const id = Number(localStorage.getItem(RUN_KEY));
  if (!id) return;
  let run;
  try {
    run = await api("GET", `/runs/${id}`);
  } catch (/** @type {any} */ err) {
    if (err.status === 404) localStorage.removeItem(RUN_KEY);
    return;
  }
  if (run.status === "running" || run.status === "finished") {  // its flight, on the scope
    await guarded($("run"), "form-status", () => followRun(id));
    return;
  }
  localStorage.removeItem(RUN_KEY);
  if (run.status === "aborted") {
    show("form-status", `run ${id} was interrupted: ${run.error}`, "failed");
    $("scope-status").textContent = `run ${id}: interrupted`;
  } else {
    show("form-status", `run ${id} failed: ${run.error}`, "failed");
  }
}

/** A solved γ0 is cleared when what it was solved from changes; returns what puts it
 * back (that change was refused), or null. */
function clearSolvedPitch() {
  const was = { value: $("pitch", HTMLInputElement).value, computed: computed(), info: $("pitch-info").textContent };
  $("pitch-info").textContent = "";
  describeReference();
  if (computed()) {
    $("pitch", HTMLInputElement).value = "";
    setComputed(false);
    $("pitch-info").textContent = "γ0 cleared: it is solved again from the new values";
  }
  return () => {
    $("pitch", HTMLInputElement).value = was.value;
    setComputed(was.computed);
    $("pitch-info").textContent = was.info;
    describeReference();
  };
}

/** What an empty reference wind flies, said at the field. */
function describeReference() {
  let text = "";
  if ($("reference-wind", HTMLInputElement).value.trim() === "" && !hasFile("forecast")) {
    // The measured wind as the form reads it: a value refused (by the page or the
    // server, marked at its field) is not one the RM flies.
    let wind = null;
    let refused = $("wind").getAttribute("aria-invalid") === "true";
    try {
      wind = readNumber("wind", "measured wind");
    } catch {
      refused = true;
    }
    text = hasFile("wind") ? "empty: the RM flies the measured profile"
      : refused ? "empty: the RM flies the measured wind, once the form takes it"
        : wind != null ? `empty: the RM flies the measured wind, ${num(wind, 6)} m/s`
          : "empty: the RM flies the measured wind (not entered yet)";
  }
  $("reference-wind-info").textContent = text;
}

let serverVehicle = null;  // what the server flies without a configuration's own curves

/** What the charge temperature does to the server's vehicle, under its field. */
async function describeCharge() {
  const v = await api("GET", "/vehicle");
  serverVehicle = v;
  if (!current) showCurves(v);
  const c = v.charge_temperature_coefficient_per_k;
  $("charge-info").textContent = c === 0
    ? `${v.name}: its motor does not depend on it (no temperature coefficient)`
    : `${v.name}: ${num(c * 100, 3)} % faster per °C above ${num(v.charge_reference_temperature_c)} °C`;
}

let serverLoop = null;  // what an empty loop field flies when a configuration is saved

/** A configuration saved under another server loop: an empty field flies the server's
 * loop now once it is saved again (said, not done behind the operator's back). */
function loopSince(c, d) {
  if (!serverLoop || !c) return "";
  const moved = ["gain_rad_per_m", "time_constant_s", "alpha_limit_rad"]
    .filter((k) => c[k] == null && d.loop[k] !== serverLoop[k]);
  return moved.length ? ` (saved under another server loop: saved again, its empty ` +
    `${moved.join(", ")} fly the server's ${moved.map((k) => serverLoop[k]).join(", ")})` : "";
}

/** The loop an empty loop field flies: the server's (its vehicle file's, else the defaults). */
async function describeLoop() {
  const loop = await api("GET", "/loop");
  serverLoop = loop;
  for (const [id, value] of [["loop-gain", loop.gain_rad_per_m],
    ["loop-time-constant", loop.time_constant_s], ["loop-alpha-limit", loop.alpha_limit_rad]]) {
    $(id, HTMLInputElement).placeholder = String(value);
    $(`${id}-default`).textContent = String(value);
  }
}

export function initLaunch() {
  initConflict();
  document.addEventListener("ocs:device", (e) => {
    const key = (h) => (h ? `${h.push_id}/${h.config_revision}` : null);
    const before = key(held);
    const { detail } = /** @type {CustomEvent} */ (e);
    held = detail ? detail.holds : null;
    if (current && key(held) !== before) showConfig(current);
  });
  describeCharge().catch(() => {});  // (the page works without the hint)
  describeLoop().catch(() => {});
  initCurves((button, where, work) => guarded(button, where, work, button ? inForm : leftField),
    saveDraft, clearSolvedPitch);
  $("drag-form-factor").addEventListener("input", clearSolvedPitch);
  onReachability((up) => { if (up) describeCharge().catch(() => {}); });
  $("launch-form").addEventListener("submit", (e) => {
    e.preventDefault();
    guarded($("run"), "form-status", async () => {
      const c = await saveDraft();
      const hil = $("hil", HTMLInputElement).checked;
      const started = await api("POST", "/runs", { config_id: c.id, hil });
      if (hil) document.dispatchEvent(new CustomEvent("ocs:unit-busy", { detail: started.id }));
      await followRun(started.id);
    }, inForm);
  });

  // A gamma0 solved from the range is only true for the range and wind (and the
  // rocket) it was solved from: when they change it is cleared (solved again when
  // saved); a typed one stays.
  for (const id of ["range", "wind", "reference-wind", "wind-model", "reference-wind-model",
    "charge-temperature", "site-altitude", "ground-temperature", "ground-pressure"]) {
    $(id).addEventListener("input", () => {
      if (id === "wind" && $("reference-wind", HTMLInputElement).value.trim() !== "") return;  // not its wind
      if (id === "wind-model" && $("reference-wind-model", HTMLSelectElement).value !== "") return;  // not its model
      clearSolvedPitch();
    });
  }
  $("launch-form").addEventListener("input", (e) => {
    edits += 1;
    const target = /** @type {Field} */ (e.target);
    if (target.id) touched.add(target.id);
  });
  $("wind").addEventListener("input", describeReference);
  // (marked or cleared as refused: what the reference says of it follows)
  new MutationObserver(describeReference).observe($("wind"), { attributeFilter: ["aria-invalid"] });
  $("reference-wind").addEventListener("input", describeReference);
  $("pitch").addEventListener("input", () => {
    setComputed(false);  // typed: taken as entered
    $("pitch-info").textContent = "";
  });
  // Leaving a changed field saves the draft (an edit of a pushed one voids it: shown).
  $("launch-form").addEventListener("change", (e) => {
    const target = /** @type {Field} */ (e.target);
    if (target.id === "hil") return;  // a run option, not part of the configuration
    if (target.type === "file") return;  // read first, then saved (curves.js)
    guarded(null, "form-status", async () => {
      const before = current ? current.state : null;
      const revision = current ? current.revision : null;
      const shown = $("form-status").textContent;
      const c = await saveDraft();
      // An edit outside the unit's block (the measured wind): the unit still holds it.
      const kept = before && before !== "draft" && c.state === before && c.revision !== revision;
      if (kept) {
        note(target.id, `not in the unit's block (CRC32 ${c.derived.crc32} unchanged): the ` +
          `unit stays ${c.state}`);
      }
      // A message written meanwhile (a Run refused, a result) is newer: it stays. (One the
      // save itself took away — a field's problem it fixed — is not.)
      const now = $("form-status").textContent;
      if (now !== shown && now !== "") return;
      show("form-status", before && before !== "draft" && c.state === "draft"
        ? `saved: configuration #${c.id} is a draft again (it was ${before}); push and verify it again`
        : kept ? `saved as revision ${c.revision} of #${c.id}: the unit's block is unchanged, ` +
          `the unit stays ${c.state}`
          : `saved as #${c.id}`, before && before !== c.state ? "failed" : "");
    }, leftField);
  });

  $("compute-pitch").addEventListener("click", (e) =>
    guarded(e.target, "form-status", async () => {
      // gamma0 is the reference model's: its wind (a constant or a profile, the
      // forecast's, else the measured one's) and its wind model, in the site's air.
      const files = curveInputs();
      const inputs = readAll((read) => {
        const range = read(requireNumber, "range", "target range");
        const reference = read(readNumber, "reference-wind", "reference wind");
        const measured = read(readNumber, "wind", "measured wind");
        const profile = reference == null && !read.failed("reference-wind")
          ? (files.reference_wind_profile_file ?? (measured == null ? files.wind_profile_file : null))
          : null;
        if (!profile && reference == null && measured == null && !read.failed("wind") &&
            !read.failed("reference-wind")) {
          read.fail(new InputError("measured wind", "required", "wind"));
        }
        return {
          range, profile, wind: profile ? null : (reference ?? measured),
          charge: read(readNumber, "charge-temperature", "charge temperature"),
          factor: read(readNumber, "drag-form-factor", "drag form factor"),
          site: siteInputs(read),
        };
      });
      const { range, profile, wind, charge, factor } = inputs;
      const model = $("reference-wind-model", HTMLSelectElement).value || $("wind-model", HTMLSelectElement).value;
      const p = await api("POST", "/pitch", {
        range_m: range, wind_mps: wind, wind_model: model, charge_temperature_c: charge,
        thrust_curve_file: files.thrust_curve_file, drag_curve_file: files.drag_curve_file,
        reference_wind_profile_file: profile, ...inputs.site,
        ...(factor == null ? {} : { drag_form_factor: factor }),
      });
      $("pitch", HTMLInputElement).value = p.pitch_rad.toFixed(6);
      setComputed(true);
      $("pitch-info").textContent =
        `${num(p.pitch_deg, 3)}°, low branch (${MODEL_TEXT[p.wind_model]} wind model); ` +
        `reach in ${p.wind_mps == null ? "the wind profile" : `a ${num(p.wind_mps)} m/s wind`}: ` +
        `${m(p.max_range_m, 0)} at ${num(p.max_range_pitch_rad, 4)} rad`;
      await saveDraft();
      show("form-status", "γ0 computed and saved");
    }, inForm)
  );

  $("save-config").addEventListener("click", (e) =>
    guarded(e.target, "form-status", async () => {
      const c = await saveDraft();
      show("form-status", `saved as #${c.id} (${c.state})`);
    }, inForm)
  );

  onSecondTap($("new-config"), {
    ask: "drop edits?", askLabel: "confirm: drop the form's edits and start a new configuration",
    warning: "the form holds edits not saved: tap “drop edits?” again to drop them and " +
      "start a new configuration", kept: "the form is as it was", where: "form-status",
    asks: editsWouldBeLost,
  }, () => {
    generation += 1;
    unsaved = false;
    editsSaved = edits;  // (the edits dropped are not this form's)
    touched.clear();
    showConfig(null);
    setComputed(false);
    $("config-name", HTMLInputElement).value = newName();
    $("config-notes", HTMLTextAreaElement).value = "";
    clearCurves();
    $("drag-form-factor", HTMLInputElement).value = "";
    // The launch's own inputs start empty: a value typed for another launch is not this
    // one's (the site's air and the loop neither).
    for (const id of ["range", "pitch", "wind", "reference-wind", "charge-temperature",
      "site-altitude", "ground-temperature", "ground-pressure", "loop-gain",
      "loop-time-constant", "loop-alpha-limit"]) $(id, HTMLInputElement).value = "";
    // The rest as the page starts them (a value the last form had refused among them).
    $("sample-period", HTMLInputElement).value = $("sample-period", HTMLInputElement).defaultValue;
    for (const id of ["wind-model", "reference-wind-model"]) {
      for (const option of $(id, HTMLSelectElement).options) option.selected = option.defaultSelected;
    }
    $("correction", HTMLInputElement).checked = $("correction", HTMLInputElement).defaultChecked;
    $("pitch-info").textContent = "";
    unmarkAll(LAUNCH);
    describeReference();
    $("loop-advanced", HTMLDetailsElement).open = false;
    show("form-status", `a new configuration: ${WHEN_SAVED}`);
  });

  onReachability((up) => { if (up) resumeRun(); });
}

/** At start-up: the configuration the page was editing, from the server. */
export async function restoreConfig() {
  const id = Number(localStorage.getItem(CONFIG_KEY));
  if (id) {
    try {
      const c = await api("GET", `/configs/${id}`);
      fillForm(c);
      showConfig(c);
      return;
    } catch (/** @type {any} */ err) {
      if (err.status !== 404) throw err;
    }
  }
  showConfig(null);
  $("config-name", HTMLInputElement).value = newName();
}

