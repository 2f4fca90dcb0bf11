// The forms' fields by the names the API gives them: the one mapping from a problem the
// server names (the `errors` of its 422 and 409 answers) or the page finds itself (an
// InputError) to the field it marks, in the form's own words.
import { $, InputError, InputErrors, maybe } from "./api.js";

/** A form: the API's field -> [the input's id, its label].
 * @typedef {Record<string, [string, string]>} Form */

/** The launch form: the API's field -> [the input's id, its label].
 * @type {Form} */
export const LAUNCH = {
  name: ["config-name", "name"],
  notes: ["config-notes", "notes"],
  range_m: ["range", "target range"],
  target_range_m: ["range", "target range"],
  pitch_rad: ["pitch", "γ0"],
  wind_mps: ["wind", "measured wind"],
  reference_wind_mps: ["reference-wind", "reference wind"],
  wind_model: ["wind-model", "wind model of the rocket"],
  reference_wind_model: ["reference-wind-model", "wind model of the reference"],
  charge_temperature_c: ["charge-temperature", "charge temperature"],
  site_altitude_m: ["site-altitude", "site altitude"],
  ground_temperature_c: ["ground-temperature", "ground temperature"],
  ground_pressure_hpa: ["ground-pressure", "ground pressure"],
  wind_profile_file: ["wind-file", "measured profile"],
  reference_wind_profile_file: ["forecast-file", "forecast profile"],
  thrust_curve_file: ["thrust-file", "thrust curve"],
  drag_curve_file: ["drag-file", "drag curve"],
  drag_form_factor: ["drag-form-factor", "drag form factor"],
  gain_rad_per_m: ["loop-gain", "gain k"],
  time_constant_s: ["loop-time-constant", "time constant T"],
  alpha_limit_rad: ["loop-alpha-limit", "α limit"],
  sample_period_s: ["sample-period", "sample period"],
  correction: ["correction", "correction loop"],
};

/** A study's cases (Monte Carlo and tuning): `prefix` the form's ids ("mc", "tune").
 * @param {string} prefix @returns {Form} */
const cases = (prefix) => ({
  "dispersion.flights": [`${prefix}-flights`, "cases"],
  "dispersion.wind_sigma_mps": [`${prefix}-sigma`, "wind σ"],
  "dispersion.seed": [`${prefix}-seed`, "seed"],
});
/** @type {Form} */
export const MONTECARLO = {
  ...cases("mc"),
  "dispersion.profile_sigma_mps": ["mc-profile-sigma", "σ along height"],
  "dispersion.profile_correlation_m": ["mc-profile-correlation", "correlated over"],
};
/** @type {Form} */
export const TUNING = { ...cases("tune"), objective: ["tune-objective", "minimise"] };

// A bound as the server states it ("must be in [-30, 30] m/s (got 45)", sim.bounds),
// in the page's words: the side the value is beyond ("at most 30 (got 45)"), its limit
// to 6 significant figures, rounded the safe way (a value within the words is within
// the bound).
const BOUND = /^must be (?:in ([[(])(.+?), (.+?)([\])])|(at least|above|at most|below) (\S+))[^(]* \(got ([^)]*)\)/;

/** @param {string} text a limit as the server writes it ("100 000", "1.48353") */
const limitOf = (text) => Number(text.replace(/ /g, ""));

/** @param {number} limit @param {boolean} upper the limit is a largest value */
function shownSafely(limit, upper) {
  let shown = Number(limit.toPrecision(6)); // (2.3 stays 2.3; 1.48352986… is 1.48353)
  if (shown !== limit && Number.isFinite(Math.log10(Math.abs(limit)))) {
    const step = 10 ** (Math.floor(Math.log10(Math.abs(limit))) - 5);
    if (upper && shown > limit) shown = Number((shown - step).toPrecision(6));
    if (!upper && shown < limit) shown = Number((shown + step).toPrecision(6));
  }
  return shown;
}

/** @param {string} message a problem's message, as the server words it */
export function inPageWords(message) {
  const m = message.match(BOUND);
  if (!m) return message;
  const [, open, lowText, highText, close, side, oneText, got] = m;
  let words = side, limitText = oneText;
  if (!side) {
    const value = Number(got);
    const high = limitOf(highText);
    const beyondHigh = close === ")" ? value >= high : value > high;
    words = beyondHigh ? (close === ")" ? "below" : "at most") : (open === "(" ? "above" : "at least");
    limitText = beyondHigh ? highText : lowText;
  }
  const limit = limitOf(limitText);
  if (!Number.isFinite(limit)) return message;
  const upper = words === "at most" || words === "below";
  return message.replace(BOUND, `${words} ${shownSafely(limit, upper)} (got ${got})`);
}

/** The problems of an error, each {id, label, message, owner}: the field's input (null:
 * no field of this page), its label, what is wrong there, and the form whose field it
 * is. From the server's `errors`, else the page's own InputError(s) at their fields, else
 * the line. */
function problemsOf(form, err) {
  const listed = err && err.data && Array.isArray(err.data.errors) ? err.data.errors : null;
  if (listed && listed.length) {
    return listed.map((p) => {
      // A study names the configuration's own fields too (a 409 of its stored values).
      const own = entryOf(form, p.field);
      const at = own || entryOf(LAUNCH, p.field);
      const message = inPageWords(p.message);
      if (at) return { id: at[0], label: at[1], message, owner: own ? form : LAUNCH };
      return { id: null, label: p.field || null, message };
    });
  }
  if (err instanceof InputErrors) return err.errors.flatMap((e) => problemsOf(form, e));
  if (err instanceof InputError && err.field) {
    return [{ id: err.field, label: err.label, message: err.reason, owner: form }];
  }
  return [{ id: null, label: null, message: err.message }];
}

/** The form's entry for an API field, or for the field it is part of
 * ("thrust_curve_file.text" is the thrust curve's); undefined for none. */
function entryOf(form, field) {
  for (let path = field; path; path = path.slice(0, Math.max(path.lastIndexOf("."), 0))) {
    if (form[path]) return form[path];
  }
  return undefined;
}

/** Problems in the order their fields stand in the page (the first focused, the line
 * read top down); those of no field last. */
function inPageOrder(problems) {
  const at = (p) => (p.id ? maybe(p.id) : null);
  return problems.map((p, i) => [p, at(p), i]).sort(([, a, i], [, b, j]) => {
    if (a && b && a !== b) return a.compareDocumentPosition(b) & Node.DOCUMENT_POSITION_FOLLOWING ? -1 : 1;
    if (!a !== !b) return a ? -1 : 1;
    return i - j;
  }).map(([p]) => p);
}

// While a pointer is pressed, and until its click has landed, what is written under
// the fields waits: a problem inserted under the field just left (its save answered as
// the finger came down on Push below it) would move the button from under the finger,
// and the tap would be lost. On a touch screen the field is left only after the finger
// is lifted (the tap's mouse events follow the touch's), so the hold lasts until the
// click, or RELEASE_MS after the release when no click comes (a scroll). In order, so a
// later change never overtakes an earlier one; at most HOLD_MS in all.
const HOLD_MS = 1500;
const RELEASE_MS = 300;
let pressed = false;
let held = null;  // the timer that ends the hold
const waiting = [];

function endHold() {
  pressed = false;
  clearTimeout(held);
  held = null;
  while (waiting.length) waiting.shift()();
}

/** fn() now, or once the pointer pressed now has clicked (and after what waits). */
function onPage(fn) {
  if (!pressed && !waiting.length) fn();
  else waiting.push(fn);
}

function initHold() {
  const press = (e) => {
    if (!e.isPrimary) return;
    pressed = true;
    clearTimeout(held);
    held = setTimeout(endHold, HOLD_MS);
  };
  const release = () => {
    if (!pressed) return;
    clearTimeout(held);
    held = setTimeout(endHold, RELEASE_MS);
  };
  document.addEventListener("pointerdown", press, true);
  document.addEventListener("pointerup", release, true);
  document.addEventListener("pointercancel", release, true);
  // The click is aimed by now: what waited is written before its handlers run.
  document.addEventListener("click", endHold, true);
}

const marked = new Set();  // the ids marked now

function problemNode(input) {
  const id = `${input.id}-problem`;
  let node = maybe(id);
  if (!node) {
    node = Object.assign(document.createElement("small"), { id, className: "field-problem" });
    node.setAttribute("role", "alert");
    // Under the input (a field in a row, or a check box, under the row or its label).
    const after = input.closest(".row, label.check") || input;
    after.after(node);
  }
  return node;
}

function mark(id, message) {
  const input = maybe(id);
  if (!input) return false;
  input.setAttribute("aria-invalid", "true");
  const node = problemNode(input);
  node.textContent = node.textContent && marked.has(id) ? `${node.textContent}; ${message}` : message;
  const described = (input.getAttribute("aria-describedby") || "").split(" ").filter(Boolean);
  if (!described.includes(node.id)) input.setAttribute("aria-describedby", [...described, node.id].join(" "));
  marked.add(id);
  return true;
}

/** A word under field `id` that is not a problem (what its last edit did); it goes
 * with the field's next edit. */
export function note(id, text) {
  onPage(() => writeNote(id, text));
}

function writeNote(id, text) {
  const input = maybe(id);
  if (!input) return;
  let node = maybe(`${id}-note`);
  if (!node) {
    node = Object.assign(document.createElement("small"), { id: `${id}-note`, className: "field-note" });
    node.setAttribute("role", "status");
    (input.closest(".row, label.check") || input).after(node);
  }
  node.textContent = text;
}

/** Removes every note (what they said of the unit may not be true any more). */
export function clearNotes() {
  onPage(() => { for (const node of document.querySelectorAll(".field-note")) node.remove(); });
}

/** Clears the mark of field `id` (its value changed: the problem is the old value's). */
export function unmark(id) {
  onPage(() => clearMark(id));
}

function clearMark(id) {
  const noted = maybe(`${id}-note`);
  if (noted) noted.remove();
  if (!marked.has(id)) return;
  marked.delete(id);
  const input = $(id);
  input.removeAttribute("aria-invalid");
  const node = maybe(`${id}-problem`);
  if (node) node.remove();
  const rest = (input.getAttribute("aria-describedby") || "").split(" ")
    .filter((d) => d && d !== `${id}-problem`);
  if (rest.length) input.setAttribute("aria-describedby", rest.join(" "));
  else input.removeAttribute("aria-describedby");
}

// The lines about a form's fields written in a status (under Push, Run, a study's
// Start): once the fields are unmarked they are no longer true, and go with the marks.
const reported = new Map();  // form -> Set of those lines

/** Clears every mark in `form` (a save or a run it made went through), and its lines. */
export function unmarkAll(form) {
  onPage(() => clearAll(form));
}

function clearAll(form) {
  for (const [id] of Object.values(form)) clearMark(id);
  const lines = reported.get(form);
  if (!lines || !lines.size) return;
  for (const el of document.querySelectorAll(".status.failed")) {
    if (lines.has(el.textContent)) {
      el.textContent = "";
      el.className = "status";
    }
  }
  lines.clear();
}

/** Marks the fields `err` names in `form` (clearing the form's earlier marks), the
 * first one focused when `focus` (an action the operator asked for, not a field left);
 * returns the error's line in the form's words ("target range: …").
 * @param {Form} form the form's fields (LAUNCH, ...)
 * @param {any} err an ApiError, an InputError or InputErrors, or any other Error
 * @param {{ focus?: boolean, only?: Set<string> | null }} [options]
 * @returns {string} */
export function report(form, err, { focus = true, only = null } = {}) {
  // `only`: the fields to speak of (a field the operator has not reached yet is not
  // wrong for being empty); a problem of no field always counts. The marks (and lines)
  // of the other fields stay as they were: this answer says nothing new of them.
  if (only) for (const id of only) unmark(id);
  else unmarkAll(form);
  const problems = inPageOrder(problemsOf(form, err).filter((p) => !only || !p.id || only.has(p.id)));
  onPage(() => {
    let first = null;
    for (const { id, message } of problems) {
      if (id && mark(id, message) && !first) first = $(id);
    }
    if (first && focus) {
      const details = first.closest("details");
      if (details) details.open = true;  // (a field in a folded section is shown)
      first.focus({ preventScroll: true });
      first.scrollIntoView({ block: "center" });
    }
  });
  // One rule about several fields is one phrase: "reference wind, forecast profile: …".
  const phrases = [];
  for (const p of problems) {
    const same = phrases.find((q) => q.message === p.message && p.label && q.labels.length);
    if (same) same.labels.push(p.label);
    else phrases.push({ message: p.message, labels: p.label ? [p.label] : [] });
  }
  const line = phrases.map((q) => (q.labels.length ? `${q.labels.join(", ")}: ${q.message}` : q.message))
    .join("; ");
  // Under each form whose field it names (a study's answer may name the launch's).
  onPage(() => {
    for (const owner of new Set(problems.filter((p) => p.id).map((p) => p.owner))) {
      if (!reported.has(owner)) reported.set(owner, new Set());
      reported.get(owner).add(line);
    }
  });
  return line;
}

/** The forms' inputs lose their mark as soon as they are edited. */
export function initFields() {
  initHold();
  for (const form of [LAUNCH, MONTECARLO, TUNING]) {
    for (const [id] of Object.values(form)) {
      const input = maybe(id);
      if (!input) continue;
      const clear = () => unmark(id);
      input.addEventListener("input", clear);
      input.addEventListener("change", clear);
    }
  }
}
