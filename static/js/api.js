// The REST API, numbers as people type them, and the server's reachability.
export const API = "/api/v1";
export const $ = (id) => document.getElementById(id);

// ---- formatting: numbers always with their units ----
export const num = (v, digits = 1) =>
  v == null || !isFinite(v) ? "—" : v.toLocaleString("en", { maximumFractionDigits: digits });
export const m = (v, d = 1) => (v == null ? "—" : `${num(v, d)} m`);
export const signedM = (v) => (v == null ? "—" : `${v >= 0 ? "+" : ""}${num(v, 1)} m`);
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

export class InputError extends Error {}

/** The number in field `id`, null when empty; an InputError naming `label` otherwise. */
export function readNumber(id, label) {
  const text = $(id).value.trim();
  if (text === "") return null;
  const comma = (text.match(/,/g) || []).length === 1 && !text.includes(".");
  if (comma && /^[+-]?[1-9]\d{0,2},\d{3}$/.test(text)) {
    throw new InputError(`${label}: "${text}" is ambiguous (a thousands separator or a decimal comma?): ` +
      `write ${text.replace(",", "")} or ${text.replace(",", ".")}`);
  }
  const normal = comma ? text.replace(",", ".") : text;
  if (!PLAIN_NUMBER.test(normal)) {
    throw new InputError(`${label}: "${text}" is not a number (digits with one decimal point or comma, no units)`);
  }
  return Number(normal);
}

export function requireNumber(id, label) {
  const value = readNumber(id, label);
  if (value == null) throw new InputError(`${label}: required`);
  return value;
}

// ---- the server: every call, and whether it is reachable ----
export class ServerUnreachable extends Error {}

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
    throw new ServerUnreachable("the server cannot be reached");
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
    b.disabled = busy.has(b) || !online;
  }
}
onReachability(refreshButtons);

/** Run work() for a button: the button is disabled meanwhile (no double submit) and
 * any error is written, whole, to the message element `where`. */
export async function guarded(button, where, work) {
  if (button && busy.has(button)) return undefined;
  if (button) busy.add(button);
  refreshButtons();
  try {
    return await work();
  } catch (err) {
    if (where) show(where, err.message, "failed");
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
 * changes its text to `ask` and says `warning` in the status element `where`.
 * `data-tap` says where it is: "armed" (a click now is the same tap), "ready" (a
 * click now is the second tap), absent (a click now is a first tap). */
export function onSecondTap(button, { ask, askLabel, warning, kept, where }, action) {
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
  return axes.map((a) => ({ ...a, stroke: ink("--fg"),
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
