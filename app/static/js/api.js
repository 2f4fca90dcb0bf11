// The REST API, numbers as people type them, and the server's reachability.
export const API = "/api/v1";
export const $ = (id) => document.getElementById(id);

// ---- formatting: numbers always with their units ----
/** `v` as shown to `digits` decimals: what rounds to zero is 0, never "-0". */
const shown = (v, digits) => (Number(v.toFixed(Math.min(digits, 20))) === 0 ? 0 : v);
export const num = (v, digits = 1) =>
  v == null || !isFinite(v) ? "—" : shown(v, digits).toLocaleString("en", { maximumFractionDigits: digits });
export const m = (v, d = 1) => (v == null ? "—" : `${num(v, d)} m`);
export const signedM = (v) => (v == null ? "—" : `${shown(v, 1) > 0 ? "+" : ""}${num(v, 1)} m`);
/** The decimals an axis tick needs at increment `incr` (0.25 -> 2, 20 -> 0; at most 6). */
export function tickDigits(incr) {
  for (let d = 0; d < 6; d += 1) {
    const scaled = incr * 10 ** d;
    if (Math.abs(scaled - Math.round(scaled)) < 1e-9 * Math.max(1, scaled)) return d;
  }
  return 6;
}
export const deg = (rad) => (rad * 180) / Math.PI;
export const angle = (rad) => (rad == null ? "—" : `${num(rad, 6)} rad (${num(deg(rad), 3)}°)`);
/** A curve table of the unit's block in words (the read-back, the preview, the record). */
export const CURVE_WORDS = {
  thrust_curve: "thrust curve (time, thrust)", drag_curve: "drag curve (Mach, Cd)",
  reference_wind_profile: "the RM's wind by height (height, wind)",
};
export const when = (iso) => (iso ? new Date(iso).toLocaleString("en-GB", { hour12: false }) : "—");

// ---- numbers as typed: a decimal comma is a decimal point; nothing else is forgiven ----
const PLAIN_NUMBER = /^[+-]?(\d+([.]\d*)?|[.]\d+)([eE][+-]?\d+)?$/;

/** A value the page refuses before it is sent: `reason` what is wrong with the field
 * named `label` (its input's id `field`, marked by fields.js; null: no one field). */
export class InputError extends Error {
  constructor(label, reason, field = null) {
    super(label ? `${label}: ${reason}` : reason);
    this.label = label;
    this.reason = reason;
    this.field = field;
  }
}

/** Several InputErrors of one form, in its order: every field the page finds wrong is
 * named at once, as the server's 422 names every field it refuses. */
export class InputErrors extends Error {
  constructor(errors) {
    super(errors.map((e) => e.message).join("; "));
    this.errors = errors;
  }
}

/** fn(read) with read(reader, ...args): reader's value, or null with its InputError kept
 * (and `read.failed(id)` says whether field `id` was refused); throws what was kept, one
 * InputError or InputErrors, once fn has read every field. */
export function readAll(fn) {
  const found = [];
  const read = (reader, ...args) => {
    try {
      return reader(...args);
    } catch (err) {
      if (!(err instanceof InputError)) throw err;
      found.push(err);
      return null;
    }
  };
  read.failed = (id) => found.some((e) => e.field === id);
  read.fail = (err) => { found.push(err); };
  const value = fn(read);
  if (found.length === 1) throw found[0];
  if (found.length) throw new InputErrors(found);
  return value;
}

/** The number in field `id`, null when empty; an InputError naming `label` otherwise. */
export function readNumber(id, label) {
  const text = $(id).value.trim();
  if (text === "") return null;
  const comma = (text.match(/,/g) || []).length === 1 && !text.includes(".");
  if (comma && /^[+-]?[1-9]\d{0,2},\d{3}$/.test(text)) {
    // Both readings, each as a number written plainly (no separator, a point for decimals).
    throw new InputError(label, `"${text}" is ambiguous (a thousands separator or a decimal comma?): ` +
      `write ${text.replace(",", "")} or ${Number(text.replace(",", "."))}`, id);
  }
  const normal = comma ? text.replace(",", ".") : text;
  if (!PLAIN_NUMBER.test(normal)) {
    throw new InputError(label, `"${text}" is not a number (digits with one decimal point or ` +
      "comma, or an exponent as in 1.1e4; no units)", id);
  }
  return Number(normal);
}

export function requireNumber(id, label) {
  const value = readNumber(id, label);
  if (value == null) throw new InputError(label, "required", id);
  return value;
}

// ---- the server: every call, and whether it is reachable ----
export class ServerUnreachable extends Error {}
const UNREACHABLE = "the server cannot be reached";

const listeners = [];
let online = true;
export const isOnline = () => online;
export function onReachability(fn) {
  listeners.push(fn);
}
export function setOnline(value) {
  if (value === online) return;
  online = value;
  for (const fn of listeners) fn(value);
}

export async function api(method, path, body) {
  let response;
  try {
    response = await fetch(API + path, {
      method,
      headers: body !== undefined ? { "Content-Type": "application/json" } : {},
      body: body !== undefined ? JSON.stringify(body) : undefined,
      credentials: "same-origin",
    });
  } catch (err) {
    setOnline(false);
    throw new ServerUnreachable(UNREACHABLE);
  }
  setOnline(true);
  if (response.status === 204) return null;
  const data = await response.json().catch(() => ({}));
  if (!response.ok) {
    const detail = typeof data.detail === "string" ? data.detail : JSON.stringify(data.detail);
    const error = new Error(detail || `${response.status} ${response.statusText}`);
    error.status = response.status;
    error.data = data;  // (a 409 of a stale edit carries the configuration as it is now)
    throw error;
  }
  return data;
}

// ---- buttons: disabled while their work runs, and while the server is away ----
const busy = new Set();

export function refreshButtons() {
  for (const b of document.querySelectorAll("main button")) {
    if (b.dataset.manual) continue;  // enabled by its own logic (Cancel)
    // (`data-unavailable`: nothing for it to do yet, as its own status says)
    b.disabled = busy.has(b) || !online || "unavailable" in b.dataset;
  }
}
onReachability(refreshButtons);
// The server is back: no message says it cannot be reached any more.
onReachability((up) => {
  if (!up) return;
  for (const el of document.querySelectorAll(".status")) {
    if (!el.textContent.includes(UNREACHABLE)) continue;
    // (the request failed as the server went away: it may have been done or not)
    el.textContent = "the server is back: the request made as it went away may or may not " +
      "have been done; check the states on the page before trying again";
    el.className = "status";
  }
});

/** Run work() for a button: the button is disabled meanwhile (no double submit) and
 * any error is written, whole, to the message element `where` (as `report(err)` says
 * it: fields.js marks the fields it names). */
export async function guarded(button, where, work, report = (err) => err.message) {
  if (button && busy.has(button)) return undefined;
  if (button) busy.add(button);
  refreshButtons();
  try {
    return await work();
  } catch (err) {
    // (`silent`: work the operator withdrew, e.g. a save of edits they threw away)
    if (where && !err.silent) {
      const text = report(err);
      if (text) show(where, text, "failed");  // ("": nothing to say of the fields asked about)
    }
    return undefined;
  } finally {
    if (button) busy.delete(button);
    refreshButtons();
  }
}

/** For a list polled from the server: `changed(data)` is true only when `data` differs
 * from what was drawn last (a list drawn again under a finger loses the tap);
 * `forget()` has the next one drawn whatever it is. */
export function drawnOnChange() {
  let drawn = null;
  return {
    changed(data) {
      const text = JSON.stringify(data);
      if (text === drawn) return false;
      drawn = text;
      return true;
    },
    forget() {
      drawn = null;
    },
  };
}

const DOUBLE_CLICK_MS = 400;  // two clicks closer than this are one tap
const SECOND_TAP_MS = 5000;  // how long the first tap waits for the second

/** A button that acts on a second tap within 5 s (not a double click): the first
 * changes its text to `ask` and says `warning` in the status element `where` — only
 * while `asks()` says there is something to lose (else the first tap acts).
 * `data-tap` says where it is: "armed" (a click now is the same tap), "ready" (a
 * click now is the second tap), absent (a click now is a first tap). */
export function onSecondTap(button, { ask, askLabel, warning, kept, where, asks = () => true },
  action) {
  const text = button.textContent;
  const label = button.getAttribute("aria-label");
  let armed = null;
  let armedAt = 0;
  const reset = () => {
    armed = null;
    button.textContent = text;
    delete button.dataset.tap;
    if (label) button.setAttribute("aria-label", label);
    else button.removeAttribute("aria-label");
  };
  button.addEventListener("click", () => {
    if (!armed && !asks()) {
      action();
      return;
    }
    if (!armed) {
      button.textContent = ask;
      if (askLabel) button.setAttribute("aria-label", askLabel);
      show(where, warning, "pending");
      armedAt = Date.now();
      button.dataset.tap = "armed";
      const mine = armed = setTimeout(() => { reset(); show(where, kept); }, SECOND_TAP_MS);
      setTimeout(() => { if (armed === mine) button.dataset.tap = "ready"; }, DOUBLE_CLICK_MS);
      return;
    }
    if (Date.now() - armedAt < DOUBLE_CLICK_MS) return;  // a double click is one tap
    clearTimeout(armed);
    reset();
    action();
  });
}

export function show(id, text, kind = "") {
  const el = $(id);
  el.textContent = text;
  el.className = `status ${kind}`;
}

// ---- the theme: charts draw in its colours, and again when it changes ----
const cssVar = (name) => getComputedStyle(document.documentElement).getPropertyValue(name).trim();

/** A chart colour from the theme's variable `name`, read at every draw (uPlot's stroke). */
export const ink = (name) => () => cssVar(name);

/** uPlot axes drawn in the theme's ink and grid colours (read at every draw). */
export function themedAxes(axes) {
  return axes.map((a) => ({
    values: (u, splits, _axis, _space, incr) => splits.map((v) => num(v, tickDigits(incr))),
    ...a, stroke: ink("--fg"),
    grid: { ...(a.grid || {}), stroke: ink("--line") },
    ticks: { ...(a.ticks || {}), stroke: ink("--line") } }));
}

const themed = new Map();  // the chart in each element (a new one replaces the old)
const resized = typeof ResizeObserver === "undefined" ? null : new ResizeObserver((entries) => {
  for (const { target } of entries) {
    const chart = themed.get(target);
    const width = Math.max(target.clientWidth, 280);
    if (chart && Math.abs(chart.width - width) > 1) chart.setSize({ width, height: chart.height });
  }
});
/** Redraw `chart` whenever the theme changes, and fit it to its element's width. */
export function followTheme(chart) {
  const el = chart.root.parentElement;
  themed.set(el, chart);
  if (resized) resized.observe(el);  // (an old browser: the chart keeps its first width)
  return chart;
}
document.addEventListener("ocs:theme", () => {
  for (const chart of themed.values()) chart.redraw(false, true);
});
