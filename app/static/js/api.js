// The REST API, numbers as people type them, and the server's reachability.
export const API = "/api/v1";

// ---- the page's elements, by id ----
/**
 * The element whose id is `id`, an instance of `kind` (any HTMLElement when not said):
 * an Error naming the id when the page has none, or one of another kind.
 * @template {HTMLElement} [T=HTMLElement]
 * @param {string} id
 * @param {{ new (): T, prototype: T }} [kind] its class (HTMLInputElement, ...)
 * @returns {T}
 */
export function $(id, kind) {
  const el = document.getElementById(id);
  if (!el) throw new Error(`the page has no element #${id}`);
  if (kind && !(el instanceof kind)) {
    throw new Error(`#${id} is a <${el.localName}>, not an ${kind.name}`);
  }
  return /** @type {T} */ (el);
}

/** The element whose id is `id`, or null when the page has none (what may be absent).
 * @param {string} id
 * @returns {HTMLElement | null} */
export const maybe = (id) => document.getElementById(id);

/**
 * The first element within `root` that `selector` matches, an instance of `kind` (any
 * HTMLElement when not said): an Error when there is none, or one of another kind.
 * @template {Element} [T=HTMLElement]
 * @param {ParentNode} root
 * @param {string} selector
 * @param {{ new (): T, prototype: T }} [kind]
 * @returns {T}
 */
export function one(root, selector, kind) {
  const el = root.querySelector(selector);
  if (!el) throw new Error(`nothing matches ${selector}`);
  if (kind && !(el instanceof kind)) throw new Error(`${selector} is a <${el.localName}>, not an ${kind.name}`);
  return /** @type {T} */ (el);
}

/** @typedef {HTMLInputElement | HTMLSelectElement | HTMLTextAreaElement} Field */
/** The form field (an input, a select, a textarea) whose id is `id`: an Error naming
 * the id when the page has none, or it is no field.
 * @param {string} id
 * @returns {Field} */
export function field(id) {
  const el = $(id);
  if (el instanceof HTMLInputElement || el instanceof HTMLSelectElement || el instanceof HTMLTextAreaElement) {
    return el;
  }
  throw new Error(`#${id} is a <${el.localName}>, not a form field`);
}

// ---- formatting: numbers always with their units ----
/** `v` as shown to `digits` decimals: what rounds to zero is 0, never "-0".
 * @param {number} v @param {number} digits @returns {number} */
const shown = (v, digits) => (Number(v.toFixed(Math.min(digits, 20))) === 0 ? 0 : v);
/** `v` in English digits to `digits` decimals; "—" for none (null, NaN, infinite).
 * @param {number | null | undefined} v @param {number} [digits] @returns {string} */
export const num = (v, digits = 1) =>
  v == null || !isFinite(v) ? "—" : shown(v, digits).toLocaleString("en", { maximumFractionDigits: digits });
/** @param {number | null | undefined} v metres @param {number} [d] decimals @returns {string} */
export const m = (v, d = 1) => (v == null ? "—" : `${num(v, d)} m`);
/** @param {number | null | undefined} v metres, "+" before a positive one @returns {string} */
export const signedM = (v) => (v == null ? "—" : `${shown(v, 1) > 0 ? "+" : ""}${num(v, 1)} m`);
/** The decimals an axis tick needs at increment `incr` (0.25 -> 2, 20 -> 0; at most 6).
 * @param {number} incr @returns {number} */
export function tickDigits(incr) {
  for (let d = 0; d < 6; d += 1) {
    const scaled = incr * 10 ** d;
    if (Math.abs(scaled - Math.round(scaled)) < 1e-9 * Math.max(1, scaled)) return d;
  }
  return 6;
}
/** @param {number} rad @returns {number} degrees */
export const deg = (rad) => (rad * 180) / Math.PI;
/** @param {number | null | undefined} rad @returns {string} in radians and degrees */
export const angle = (rad) => (rad == null ? "—" : `${num(rad, 6)} rad (${num(deg(rad), 3)}°)`);
/** A curve table of the unit's block in words (the read-back, the preview, the record).
 * @type {Record<string, string>} */
export const CURVE_WORDS = {
  thrust_curve: "thrust curve (time, thrust)", drag_curve: "drag curve (Mach, Cd)",
  reference_wind_profile: "the RM's wind by height (height, wind)",
};
/** @param {string | null | undefined} iso a time the server gave @returns {string} as read here */
export const when = (iso) => (iso ? new Date(iso).toLocaleString("en-GB", { hour12: false }) : "—");

// ---- numbers as typed: a decimal comma is a decimal point; nothing else is forgiven ----
const PLAIN_NUMBER = /^[+-]?(\d+([.]\d*)?|[.]\d+)([eE][+-]?\d+)?$/;

/** A value the page refuses before it is sent: `reason` what is wrong with the field
 * named `label` (its input's id `fieldId`, kept as `field`, marked by fields.js; null:
 * no one field). */
export class InputError extends Error {
  /** @param {string | null} label @param {string} reason @param {string | null} [fieldId] */
  constructor(label, reason, fieldId = null) {
    super(label ? `${label}: ${reason}` : reason);
    this.label = label;
    this.reason = reason;
    this.field = fieldId;
  }
}

/** Several InputErrors of one form, in its order: every field the page finds wrong is
 * named at once, as the server's 422 names every field it refuses. */
export class InputErrors extends Error {
  /** @param {InputError[]} errors */
  constructor(errors) {
    super(errors.map((e) => e.message).join("; "));
    this.errors = errors;
  }
}

/**
 * What readAll hands its function: `read(reader, ...args)` is reader's value, or null
 * with its InputError kept; `failed(id)` whether field `id` was refused; `fail(err)`
 * keeps an InputError of the function's own.
 * @typedef {(<A extends any[], R>(reader: (...args: A) => R, ...args: A) => R | null)
 *   & { failed: (id: string) => boolean, fail: (err: InputError) => void }} Reader
 */

/** fn(read) with read(reader, ...args): reader's value, or null with its InputError kept
 * (and `read.failed(id)` says whether field `id` was refused); throws what was kept, one
 * InputError or InputErrors, once fn has read every field.
 * @template T
 * @param {(read: Reader) => T} fn
 * @returns {T} */
export function readAll(fn) {
  /** @type {InputError[]} */
  const found = [];
  /** @type {Reader} */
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

/** The number in field `id`, null when empty; an InputError naming `label` otherwise.
 * @param {string} id @param {string} label @returns {number | null} */
export function readNumber(id, label) {
  const text = field(id).value.trim();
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

/** The number in field `id`; an InputError naming `label` when empty or no number.
 * @param {string} id @param {string} label @returns {number} */
export function requireNumber(id, label) {
  const value = readNumber(id, label);
  if (value == null) throw new InputError(label, "required", id);
  return value;
}

// ---- the server: every call, and whether it is reachable ----
export class ServerUnreachable extends Error {}
const UNREACHABLE = "the server cannot be reached";

/** @type {((up: boolean) => void)[]} */
const listeners = [];
let online = true;
/** @returns {boolean} whether the server answered the last request */
export const isOnline = () => online;
/** fn(up) whenever the server goes away (false) or comes back (true).
 * @param {(up: boolean) => void} fn */
export function onReachability(fn) {
  listeners.push(fn);
}
/** @param {boolean} value whether the server is reachable */
export function setOnline(value) {
  if (value === online) return;
  online = value;
  for (const fn of listeners) fn(value);
}

/** An error answer (4xx, 5xx): its status, and its JSON body (a 409's `errors`...).
 * @typedef {Error & { status: number, data: any }} ApiError */

/** The JSON answer of `method path` under /api/v1 (null for 204 No Content); an
 * ApiError for an error answer, ServerUnreachable when no answer came. The answer's
 * type is the caller's to say, from the typedefs below (`@type {ConfigOut}`...).
 * @param {"GET" | "POST" | "PUT" | "PATCH" | "DELETE"} method
 * @param {string} path from /api/v1 on ("/configs/3")
 * @param {unknown} [body] sent as JSON
 * @returns {Promise<any>} */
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
    const error = /** @type {ApiError} */ (new Error(detail || `${response.status} ${response.statusText}`));
    error.status = response.status;
    error.data = data;  // (a 409 of a stale edit carries the configuration as it is now)
    throw error;
  }
  return data;
}

// ---- buttons: disabled while their work runs, and while the server is away ----
/** @type {Set<EventTarget>} */
const busy = new Set();

/** Every button of the page enabled, or not (its work running, the server away). */
export function refreshButtons() {
  for (const b of document.querySelectorAll("main button")) {
    if (!(b instanceof HTMLButtonElement)) continue;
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
 * it: fields.js marks the fields it names).
 * @template T
 * @param {EventTarget | null} button (an event's target: its button)
 * @param {string | null} where the id of the message element (null: none)
 * @param {() => T | Promise<T>} work
 * @param {(err: any) => string} [report]
 * @returns {Promise<T | undefined>} work's value, undefined when it failed */
export async function guarded(button, where, work, report = (err) => err.message) {
  if (button && busy.has(button)) return undefined;
  if (button) busy.add(button);
  refreshButtons();
  try {
    return await work();
  } catch (/** @type {any} */ err) {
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
  /** @type {string | null} */
  let drawn = null;
  return {
    /** @param {unknown} data @returns {boolean} */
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
 * click now is the second tap), absent (a click now is a first tap).
 * @param {HTMLElement} button
 * @param {{ ask: string, askLabel?: string, warning: string, kept: string, where: string,
 *   asks?: () => boolean }} words `kept`: said when no second tap came
 * @param {() => void} action */
export function onSecondTap(button, { ask, askLabel, warning, kept, where, asks = () => true },
  action) {
  const text = button.textContent;
  const label = button.getAttribute("aria-label");
  /** @type {ReturnType<typeof setTimeout> | null} */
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
    clearTimeout(armed ?? undefined);
    reset();
    action();
  });
}

/** Writes `text` in the status element `id`, of kind `kind` ("failed", "pending", ...).
 * @param {string} id @param {string} text @param {string} [kind] */
export function show(id, text, kind = "") {
  const el = $(id);
  el.textContent = text;
  el.className = `status ${kind}`;
}

// ---- the theme: charts draw in its colours, and again when it changes ----
/** @param {string} name @returns {string} */
const cssVar = (name) => getComputedStyle(document.documentElement).getPropertyValue(name).trim();

/** A chart colour from the theme's variable `name`, read at every draw (uPlot's stroke).
 * @param {string} name @returns {() => string} */
export const ink = (name) => () => cssVar(name);

/** uPlot axes drawn in the theme's ink and grid colours (read at every draw).
 * @param {Record<string, any>[]} axes uPlot's axis options @returns {Record<string, any>[]} */
export function themedAxes(axes) {
  return axes.map((a) => ({
    values: (/** @type {unknown} */ u, /** @type {number[]} */ splits, /** @type {unknown} */ _axis,
      /** @type {unknown} */ _space, /** @type {number} */ incr) => splits.map((v) => num(v, tickDigits(incr))),
    ...a, stroke: ink("--fg"),
    grid: { ...(a.grid || {}), stroke: ink("--line") },
    ticks: { ...(a.ticks || {}), stroke: ink("--line") } }));
}

/** A uPlot chart, as far as this module uses it.
 * @typedef {{ root: HTMLElement, width: number, height: number,
 *   setSize: (size: { width: number, height: number }) => void,
 *   redraw: (rebuildPaths?: boolean, recalcAxes?: boolean) => void }} Chart */
/** @type {Map<Element, Chart>} */
const themed = new Map();  // the chart in each element (a new one replaces the old)
const resized = typeof ResizeObserver === "undefined" ? null : new ResizeObserver((entries) => {
  for (const { target } of entries) {
    const chart = themed.get(target);
    const width = Math.max(target.clientWidth, 280);
    if (chart && Math.abs(chart.width - width) > 1) chart.setSize({ width, height: chart.height });
  }
});
/** Redraw `chart` whenever the theme changes, and fit it to its element's width.
 * @template {Chart} C @param {C} chart @returns {C} */
export function followTheme(chart) {
  const el = /** @type {HTMLElement} */ (chart.root.parentElement);
  themed.set(el, chart);
  if (resized) resized.observe(el);  // (an old browser: the chart keeps its first width)
  return chart;
}
document.addEventListener("ocs:theme", () => {
  for (const chart of themed.values()) chart.redraw(false, true);
});

// ---- the server's answers, as its OpenAPI names them (the schemas of app/responses.py;
// tests/app/test_dashboard_js.py checks each property against /openapi.json) ----
/**
 * @typedef {object} Health
 * @property {string} status
 */
/**
 * @typedef {object} CorrectionLoop
 * @property {number} gain_rad_per_m
 * @property {number} time_constant_s
 * @property {number} alpha_limit_rad
 */
/**
 * @typedef {object} VehicleOut
 * @property {string} name
 * @property {number} mass_kg
 * @property {number} fuel_mass_kg
 * @property {number|null} burn_time_s
 * @property {number|null} thrust_n
 * @property {*} thrust_curve
 * @property {number} charge_temperature_coefficient_per_k
 * @property {number} charge_reference_temperature_c
 * @property {number} caliber_m
 * @property {number} length_m
 * @property {number} launch_speed_mps
 * @property {number|null} drag_coefficient
 * @property {*} drag_curve
 * @property {number} drag_form_factor
 * @property {number} lift_slope_per_rad
 */
/**
 * @typedef {object} PitchOut
 * @property {number} pitch_rad
 * @property {number} pitch_deg
 * @property {number} range_m
 * @property {number} target_range_m
 * @property {number} max_range_m
 * @property {number} max_range_pitch_rad
 * @property {number|null} wind_mps
 * @property {number} site_altitude_m
 * @property {number} ground_temperature_c
 * @property {number} ground_pressure_hpa
 * @property {"study"|"relative"} wind_model
 * @property {"study"|"relative"} reference_wind_model
 * @property {number|null} charge_temperature_c
 */
/**
 * @typedef {object} Table2Out
 * @property {CorrectionLoop} loop
 * @property {number|null} reference_wind_mps
 * @property {number[][]|null} reference_wind_profile
 * @property {number} site_altitude_m
 * @property {number} ground_temperature_c
 * @property {number} ground_pressure_hpa
 * @property {number} pitch_rad
 * @property {"study"|"relative"} wind_model
 * @property {"study"|"relative"} reference_wind_model
 * @property {number|null} drag_coefficient
 * @property {Table2Row[]} rows
 */
/**
 * @typedef {object} Table2Row
 * @property {number} wind_deviation_mps
 * @property {number} uncorrected_m
 * @property {number} corrected_m
 * @property {number} paper_uncorrected_m
 * @property {number} paper_corrected_m
 */
/**
 * @typedef {object} ConfigOut
 * @property {number|null} pitch_rad
 * @property {number|null} range_m
 * @property {number|null} target_range_m
 * @property {number|null} wind_mps
 * @property {number|null} reference_wind_mps
 * @property {"study"|"relative"} wind_model
 * @property {"study"|"relative"|null} reference_wind_model
 * @property {number|null} charge_temperature_c
 * @property {CurveFileOut|null} thrust_curve_file
 * @property {CurveFileOut|null} drag_curve_file
 * @property {number|null} drag_form_factor
 * @property {number|null} site_altitude_m
 * @property {number|null} ground_temperature_c
 * @property {number|null} ground_pressure_hpa
 * @property {CurveFileOut|null} wind_profile_file
 * @property {CurveFileOut|null} reference_wind_profile_file
 * @property {number|null} gain_rad_per_m
 * @property {number|null} time_constant_s
 * @property {number|null} alpha_limit_rad
 * @property {boolean} correction
 * @property {number|null} sample_period_s
 * @property {number} id
 * @property {string} name
 * @property {string} notes
 * @property {number} revision
 * @property {string} etag
 * @property {"draft"|"pushed"|"verified"|"void"} state
 * @property {string|null} void_reason
 * @property {number|null} push_id
 * @property {string|null} pushed_at
 * @property {string|null} verified_at
 * @property {Derived|null} derived
 * @property {string} created_at
 * @property {string} updated_at
 */
/**
 * @typedef {object} CurveFileOut
 * @property {string} filename
 * @property {string} text
 */
/**
 * @typedef {object} Derived
 * @property {number} pitch_rad
 * @property {number} pitch_deg
 * @property {boolean} pitch_solved
 * @property {number|null} target_range_m
 * @property {number|null} reference_wind_mps
 * @property {number[][]|null} wind_profile
 * @property {number[][]|null} reference_wind_profile
 * @property {number} site_altitude_m
 * @property {number} ground_temperature_c
 * @property {number} ground_pressure_hpa
 * @property {CorrectionLoop} loop
 * @property {"study"|"relative"} wind_model
 * @property {"study"|"relative"} reference_wind_model
 * @property {number|null} charge_temperature_c
 * @property {VehicleOut} vehicle
 * @property {ParameterValue[]} parameters
 * @property {string} crc32
 */
/**
 * @typedef {object} ParameterValue
 * @property {string} name
 * @property {number} value
 * @property {string} unit
 * @property {string} description
 * @property {string|null} table
 */
/**
 * @typedef {object} LaunchRecord
 * @property {string} generated_at
 * @property {string} server_version
 * @property {ConfigOut} config
 * @property {number} pitch_rad
 * @property {number} pitch_deg
 * @property {ParameterValue[]} parameters
 * @property {RecordTable[]} tables
 * @property {string} crc32
 * @property {UnitIdentity} unit
 * @property {string|null} device_url
 * @property {Verification} verification
 * @property {string} pushed_at
 * @property {number} pushed_revision
 * @property {string} verified_at
 */
/**
 * @typedef {object} RecordTable
 * @property {string} name
 * @property {number} points
 * @property {string} crc32
 * @property {object} columns
 */
/**
 * @typedef {object} UnitIdentity
 * @property {string} board
 * @property {string} firmware_version
 * @property {number} protocol_version
 * @property {string} table_crc32
 * @property {boolean} configured
 * @property {string|null} active_crc32
 * @property {number|null} activations
 */
/**
 * @typedef {object} Verification
 * @property {boolean} ok
 * @property {number} max_deviation_m
 * @property {number} samples
 * @property {number} landing_range_m
 * @property {number} model_range_m
 * @property {"study"|"relative"} wind_model
 * @property {"study"|"relative"} reference_wind_model
 * @property {number} tolerance_m
 * @property {string} streamed_crc32
 * @property {string|null} restored
 */
/**
 * @typedef {object} RunStarted
 * @property {number} id
 * @property {string} status
 * @property {string} url
 */
/**
 * @typedef {object} Run
 * @property {number} id
 * @property {string} status
 * @property {*} request
 * @property {FlightSummary|null} summary
 * @property {string|null} error
 * @property {string} created_at
 * @property {string|null} finished_at
 * @property {string} label
 * @property {string} notes
 * @property {*} series
 */
/**
 * @typedef {object} FlightSummary
 * @property {number} range_m
 * @property {number} flight_time_s
 * @property {number} apogee_m
 * @property {number} max_speed_mps
 * @property {number} impact_speed_mps
 * @property {number} reference_range_m
 * @property {number} pitch_rad
 * @property {number} pitch_deg
 * @property {number|null} wind_mps
 * @property {number|null} reference_wind_mps
 * @property {number[][]|null} wind_profile
 * @property {number[][]|null} reference_wind_profile
 * @property {number} site_altitude_m
 * @property {number} ground_temperature_c
 * @property {number} ground_pressure_hpa
 * @property {"study"|"relative"} wind_model
 * @property {"study"|"relative"} reference_wind_model
 * @property {boolean} correction
 * @property {number|null} charge_temperature_c
 * @property {number|null} drag_coefficient
 * @property {boolean} drag_curve
 * @property {number} drag_form_factor
 * @property {boolean} thrust_curve
 * @property {number|null} burnout_s
 * @property {number} lift_slope_per_rad
 * @property {CorrectionLoop} loop
 * @property {number|null} steps
 * @property {number|null} target_range_m
 * @property {number|null} range_error_m
 * @property {boolean} hil
 * @property {*} timing
 */
/**
 * @typedef {object} StudyStarted
 * @property {number} id
 * @property {string} status
 * @property {string} url
 * @property {number} pitch_rad
 * @property {number} pitch_deg
 */
/**
 * @typedef {object} Study
 * @property {number} id
 * @property {string} kind
 * @property {string} status
 * @property {number|null} pitch_rad
 * @property {number|null} pitch_deg
 * @property {number|null} range_m
 * @property {number|null} reference_wind_mps
 * @property {number|null} config_id
 * @property {number} progress
 * @property {number|null} eta_s
 * @property {string|null} error
 * @property {string} created_at
 * @property {string|null} finished_at
 * @property {StudyRequest} request
 * @property {*} result
 */
/**
 * @typedef {object} StudyRequest
 * @property {number|null} config_id
 * @property {number|null} pitch_rad
 * @property {number|null} range_m
 * @property {number|null} reference_wind_mps
 * @property {number[][]|null} reference_wind_profile
 * @property {number} site_altitude_m
 * @property {number} ground_temperature_c
 * @property {number} ground_pressure_hpa
 * @property {CorrectionLoop} loop
 * @property {"study"|"relative"} wind_model
 * @property {"study"|"relative"} reference_wind_model
 * @property {*} dispersion
 */
/**
 * @typedef {object} TuningStudy
 * @property {number} id
 * @property {string} kind
 * @property {string} status
 * @property {number|null} pitch_rad
 * @property {number|null} pitch_deg
 * @property {number|null} range_m
 * @property {number|null} reference_wind_mps
 * @property {number|null} config_id
 * @property {number} progress
 * @property {number|null} eta_s
 * @property {string|null} error
 * @property {string} created_at
 * @property {string|null} finished_at
 * @property {TuningRequest} request
 * @property {*} result
 */
/**
 * @typedef {object} TuningRequest
 * @property {number|null} config_id
 * @property {number|null} pitch_rad
 * @property {number|null} range_m
 * @property {number|null} reference_wind_mps
 * @property {number[][]|null} reference_wind_profile
 * @property {number} site_altitude_m
 * @property {number} ground_temperature_c
 * @property {number} ground_pressure_hpa
 * @property {CorrectionLoop} loop
 * @property {"study"|"relative"} wind_model
 * @property {"study"|"relative"} reference_wind_model
 * @property {*} dispersion
 * @property {"p95_abs"|"sigma"|"max_abs"} objective
 * @property {*} search
 * @property {number|null} config_revision
 */
/**
 * @typedef {object} DeviceStatus
 * @property {string|null} url
 * @property {boolean} emulated
 * @property {boolean} connected
 * @property {string|null} error
 * @property {DeviceInfoOut|null} info
 * @property {string|null} active_crc32
 * @property {boolean} verified
 * @property {*} holds
 * @property {string|null} void_reason
 * @property {*} lost_verification
 * @property {string|null} seen_at
 */
/**
 * @typedef {object} DeviceInfoOut
 * @property {number} protocol_version
 * @property {string} firmware_version
 * @property {string} board
 * @property {number} param_count
 * @property {string} table_crc32
 * @property {number} max_body
 * @property {boolean} configured
 * @property {string} active_crc32
 */
/**
 * @typedef {object} PushPreview
 * @property {string|null} active_crc32
 * @property {*} holds
 * @property {boolean} holds_known
 * @property {string|null} holds_reason
 * @property {string} crc32
 * @property {number} pitch_rad
 * @property {number} pitch_deg
 * @property {number} changes
 * @property {DiffRow[]} parameters
 */
/**
 * @typedef {object} DiffRow
 * @property {string} name
 * @property {string} meaning
 * @property {string|null} table
 * @property {string} unit
 * @property {number|null} holds
 * @property {number} write
 * @property {boolean} changed
 */
/**
 * @typedef {object} PushOut
 * @property {boolean} committed
 * @property {string} active_crc32
 * @property {number} push_id
 * @property {number|null} config_id
 * @property {"draft"|"pushed"|"verified"|"void"|null} config_state
 * @property {number} pitch_rad
 * @property {number} pitch_deg
 * @property {*[]} readback
 * @property {*[]} tables
 */
/**
 * @typedef {object} VerifyOut
 * @property {boolean} ok
 * @property {number} max_deviation_m
 * @property {number} samples
 * @property {number} landing_range_m
 * @property {number} model_range_m
 * @property {"study"|"relative"} wind_model
 * @property {"study"|"relative"} reference_wind_model
 * @property {number} tolerance_m
 * @property {string} streamed_crc32
 * @property {string} active_crc32
 * @property {number|null} push_id
 * @property {number|null} config_id
 * @property {string|null} verified_at
 * @property {string|null} void_reason
 */
/**
 * @typedef {object} SelfTestOut
 * @property {boolean} ok
 * @property {number} max_deviation_m
 * @property {number} samples
 * @property {number} landing_range_m
 * @property {number} model_range_m
 * @property {"study"|"relative"} wind_model
 * @property {"study"|"relative"} reference_wind_model
 * @property {number} tolerance_m
 * @property {string} streamed_crc32
 * @property {string|null} active_crc32
 * @property {number|null} push_id
 * @property {number|null} config_id
 * @property {string|null} verified_at
 * @property {string|null} void_reason
 * @property {boolean} restored
 */
/**
 * @typedef {object} UnitsOut
 * @property {string|null} current
 * @property {boolean} emulated
 * @property {UnitCandidate[]} units
 * @property {string[]} notes
 */
/**
 * @typedef {object} UnitCandidate
 * @property {string|null} url
 * @property {"emulator"|"serial"|"mdns"|"current"} kind
 * @property {string} description
 * @property {boolean} answered
 * @property {string|null} board
 * @property {string|null} error
 */
/**
 * @typedef {object} ConnectOut
 * @property {PhoneLinkOut[]} links
 * @property {string} note
 */
/**
 * @typedef {object} PhoneLinkOut
 * @property {string} address
 * @property {string} url
 * @property {boolean} token_included
 */
/**
 * @typedef {object} SceneRun
 * @property {number} id
 * @property {number} range_m
 * @property {boolean} visible
 */
/**
 * @typedef {object} SceneRunShown
 * @property {number} id
 * @property {boolean} visible
 */
