// The correction unit: what it holds as the server knows it (checked at every poll),
// push with a preview of the changes and a confirmation, verify, self-test.
import { $, angle, api, CURVE_WORDS, deg, guarded, num, one, onSecondTap, show, when } from "./api.js";
import { currentConfig, heldRevisionOf, inForm, onConfigChange, refreshConfigs, reloadConfig, saveDraft, stateUnknown } from "./launch.js";

let pending = null;  // {id, crc32} of the configuration a shown preview is for
let polling = null;  // the GET /device under way (one at a time)
// What the device message and the read-back table say is true of the unit: the push
// they describe ({push_id, verified_at} of a verification shown green, {push_id} of a
// commit and its read-back). Every poll checks it; once it is not true any more, the
// green line becomes history (struck through, with its time and why) and the
// read-back table goes away.
let shownResult = null;
let held = null;  // the last GET /device answer, null when the server could not say
/** What the unit holds as the server last said (GET /device), or null: unknown. */
export const deviceState = () => held;
/** The held set was pushed back bit-identical after a HIL run or the self-test. */
export const restoredHold = (h) => Boolean(h && h.source.startsWith("restored after"));

function setText(id, text) {
  $(id).textContent = text;
}

/** The panel from GET /device: never green unless the server says verified now.
 * One request at a time: a poll while one is under way waits for that one. */
export function refreshDevice({ fresh = false } = {}) {
  if (polling && fresh) return polling.then(() => refreshDevice());  // one sent after now
  if (!polling) polling = showDevice().finally(() => { polling = null; });
  return polling;
}

async function showDevice() {
  const chip = $("chip-device");
  let d;
  try {
    d = await api("GET", "/device");
  } catch (/** @type {any} */ err) {
    chip.textContent = "device ?";
    chip.className = "chip bad";
    $("unit-state").textContent = `Unknown: ${err.message}`;
    $("unit-state").className = "unit-state failed";
    for (const id of ["d-status", "d-crc", "d-holds", "d-pitch", "d-pushed", "d-verified"]) {
      setText(id, "unknown");
    }
    $("record-link").hidden = true;
    held = null;
    stateUnknown();
    document.dispatchEvent(new CustomEvent("ocs:device", { detail: null }));
    return;
  }
  chip.textContent = d.connected ? `device ${d.emulated ? "(emulated) " : ""}connected` : "device absent";
  chip.className = `chip ${d.connected ? "ok" : "bad"}`;
  setText("d-status", d.connected ? `connected at ${d.url}` : `not answering: ${d.error}`);
  const i = d.info || {};
  setText("d-board", i.board || "—");
  setText("d-firmware", i.firmware_version || "—");
  setText("d-protocol", i.protocol_version ? `v${i.protocol_version}, table ${i.table_crc32}` : "—");
  setText("d-crc", !d.info ? "unknown (not asked: the unit is busy or absent)"
    : d.active_crc32 || "nothing active");
  const h = d.holds;
  setText("d-holds", h ? (h.config_id ? `configuration #${h.config_id} ${h.config_name ?? "(deleted)"}` +
    heldRevision(h) : h.source) + ` — CRC32 ${h.crc32}`
    : !d.info ? "unknown (not asked)"
    : !d.active_crc32 ? "nothing: the unit has no active set"
    : `a set this server has no record of (CRC32 ${d.active_crc32})`);
  setText("d-pitch", h ? angle(h.pitch_rad) : "—");
  setText("d-pushed", h ? `${when(h.pushed_at)} (${h.source})` : "—");
  const restored = restoredHold(h);
  setText("d-verified", !(h && h.verified_at && d.verified) ? "not verified" : when(h.verified_at) +
    (restored ? `; since then pushed back bit-identical (same CRC32) at ${when(h.pushed_at)}` : ""));
  const state = $("unit-state");
  if (d.verified) {
    state.textContent = `Verified: the unit holds ${h.config_name ? `“${h.config_name}”` : "the set"} ` +
      `(CRC32 ${h.crc32}), streamed back and matched its model; ` +
      (restored ? `since then only ${h.source.replace(/^restored after/, "pushed back after")}.`
        : "nothing changed since.");
    state.className = "unit-state verified";
  } else if (h && !d.void_reason) {
    state.textContent = `Pushed, not verified: the unit holds CRC32 ${h.crc32}. Press “Verify what the unit holds”.`;
    state.className = "unit-state pending";
  } else {
    state.textContent = d.void_reason ? `Not verified: ${d.void_reason}` :
      (d.connected ? "Nothing pushed yet: the unit holds no set from this server." : "Not verified.");
    // (nothing pushed yet is where every launch starts, not a failure)
    state.className = d.void_reason || !d.connected ? "unit-state failed" : "unit-state";
  }
  retireStaleResult(d);
  showLostVerification(d);
  held = d;
  await reloadConfig();  // its state follows the unit's
  await refreshConfigs().catch(() => {});
  const c = currentConfig();
  const record = $("record-link", HTMLAnchorElement);
  record.hidden = !(c && c.state === "verified" && d.verified && h && h.config_id === c.id);
  if (!record.hidden) record.href = `record.html?config=${c.id}`;
  document.dispatchEvent(new CustomEvent("ocs:device", { detail: d }));
  return d;
}

/** The device message and read-back as history once they stop describing the unit. */
/** Which revision of its configuration the unit holds, and whether it was edited since
 * (the form's configuration, when it is that one). */
function heldRevision(h) {
  if (h.config_revision == null) return "";
  const c = currentConfig();
  const revision = heldRevisionOf(c, h);
  const edited = revision != null && c.revision > revision;
  return ` (revision ${h.config_revision}` +
    (h.pushed_revision !== h.config_revision ? `, pushed as revision ${h.pushed_revision}` : "") +
    (edited ? `, before its edit to revision ${c.revision}` : "") + ")";
}

/** A page opened (or reloaded) after a verification stopped being true: the server's
 * record of it, struck through with the reason, where this page's own result would be.
 * Once: a message written since is newer. */
let historyAsked = false;
function showLostVerification(d) {
  if (historyAsked) return;
  historyAsked = true;
  const lost = d.lost_verification;
  const msg = $("device-message");
  if (!lost || shownResult || msg.textContent) return;
  const what = lost.config_id == null ? `the set with CRC32 ${lost.crc32}`
    : `configuration #${lost.config_id} ${lost.config_name ? `“${lost.config_name}” ` : ""}` +
      `(revision ${lost.config_revision}, CRC32 ${lost.crc32})`;
  msg.replaceChildren(Object.assign(document.createElement("s"),
    { textContent: `${what} verified at ${when(lost.verified_at)}` }),
    ` — no longer true since ${when(lost.voided_at)}: ${lost.void_reason}`);
  msg.className = "status history";
}

/** The last result and its read-back table gone (a new attempt replaces them). */
function clearResult() {
  $("readback").hidden = true;
  one($("readback"), "tbody").replaceChildren();
  shownResult = null;
}

function retireStaleResult(d) {
  if (!shownResult) return;
  const h = d.holds;
  // A verification stays true through a bit-identical push back (a HIL run's or the
  // self-test's restore: a new push, the same set and verification); a push's result
  // only while that push is held.
  const still = h && !d.void_reason && (shownResult.verified_at == null
    ? h.push_id === shownResult.push_id
    : d.verified && h.verified_at === shownResult.verified_at);
  if (still) return;
  const why = d.void_reason || (h ? "the unit holds another push now" : "the unit holds no set from this server");
  const msg = $("device-message");
  msg.replaceChildren(Object.assign(document.createElement("s"), { textContent: shownResult.what }),
    ` — no longer true: ${why}`);
  msg.className = "status history";
  clearResult();
}

function fmtValue(name, unit, value) {
  if (value == null) return "unknown";
  if (name === "pitch_rad") return `${num(value, 6)} rad (${num(deg(value), 3)}°)`;
  if (name === "target_range_m" && value === 0) return "not set";
  return `${num(value, 6)} ${unit}`.trim();
}

/** A parameter's cell: what it is in words, its code name (as in the API and CSV) under it. */
function nameCell(row) {
  const td = Object.assign(document.createElement("td"), { textContent: row.meaning, className: "title" });
  td.append(document.createElement("br"),
    Object.assign(document.createElement("code"), { textContent: row.name }));
  return td;
}


/**
 * The rows of a block with each curve's count and its 120 entries folded into one
 * row (at the count's place): `fold(rows)` gives, per curve, { name, meaning, rows }.
 */
function foldCurves(rows) {
  const out = [], groups = new Map();
  for (const row of rows) {
    if (!row.table) { out.push(row); continue; }
    if (!groups.has(row.table)) {
      const group = { name: row.table, meaning: CURVE_WORDS[row.table] || row.table, rows: [], curve: true };
      groups.set(row.table, group);
      out.push(group);
    }
    groups.get(row.table).rows.push(row);
  }
  return out;
}

/** "10 points" of a folded curve, from its count row's value in `key` (null: unknown). */
function points(group, key) {
  const count = group.rows.find((r) => !r.name.includes("["));
  if (!count || count[key] == null) return "unknown";
  return `${count[key]} point${count[key] === 1 ? "" : "s"}`;
}

/** A table cell named `label` (a narrow card stacks the cells, each with its name). */
function cell(label, content, className = "") {
  const td = Object.assign(document.createElement("td"), { className });
  td.dataset.label = label;
  if (content instanceof Node) td.append(content);
  else td.textContent = content;
  return td;
}

/** A number as read or sent, exact: to 6 decimals, the whole value one tap away when
 * it has more (a long γ0 would otherwise break the table). */
function exactNumber(value, unit) {
  const full = String(value);
  const short = typeof value === "number" ? String(Number(value.toFixed(6))) : full;
  const text = `${short} ${unit || ""}`.trim();
  if (typeof value !== "number" || Number(short) === value) {
    return Object.assign(document.createElement("span"), { className: "num", textContent: text });
  }
  const details = document.createElement("details");
  details.append(Object.assign(document.createElement("summary"), { textContent: `${text} …` }),
    Object.assign(document.createElement("span"), { textContent: `exactly ${full}` }));
  return details;
}

function hidePreview() {
  $("push-preview").hidden = true;
  pending = null;
}

async function preview() {
  const c = await saveDraft();
  const p = await api("POST", "/device/push/preview", { config_id: c.id });
  const tbody = one($("preview-table"), "tbody");
  tbody.replaceChildren();
  const rows = foldCurves(p.parameters);
  let changes = 0;
  for (const row of rows) {
    const tr = document.createElement("tr");
    const changed = row.curve ? row.rows.some((r) => r.changed) : row.changed;
    if (changed) tr.className = "changed";
    if (changed) changes += 1;
    tr.append(nameCell(row));
    const cells = row.curve ? [points(row, "holds"), points(row, "write")]
      : [fmtValue(row.name, row.unit, row.holds), fmtValue(row.name, row.unit, row.write)];
    tr.append(cell("on the unit", cells[0], "num"), cell("will be written", cells[1], "num"),
      cell("change", changed ? "changes" : "same"));
    tbody.append(tr);
  }
  const holds = p.holds_known
    ? `The unit holds ${p.holds.config_name ? `“${p.holds.config_name}”` : p.holds.source} (CRC32 ${p.active_crc32}).`
    : `The unit's current set is unknown: ${p.holds_reason}.`;
  const curves = rows.filter((r) => r.curve);
  const folded = curves.reduce((n, r) => n + r.rows.length, 0);
  $("preview-summary").textContent = `${holds} Writing “${c.name}” (CRC32 ${p.crc32}, γ0 ` +
    `${angle(p.pitch_rad)}) changes ${changes} of the ${rows.length} rows below` +
    (curves.length ? ` (each curve one row: its ${folded} table values folded)` : "") + ":";
  $("push-preview").hidden = false;
  pending = { id: c.id, crc32: p.crc32 };
  show("device-message", "check the changes, then write or cancel");
  $("push-preview").scrollIntoView({ block: "nearest" });
}

async function push() {
  const { id, crc32 } = pending;
  hidePreview();
  shownResult = null;
  show("device-message", "writing: set → read back → commit → confirm…");
  const r = await api("POST", "/device/push", { config_id: id, expected_crc32: crc32 });
  const tbody = one($("readback"), "tbody");
  tbody.replaceChildren();
  const tables = new Map((r.tables || []).map((t) => [t.name, t]));
  for (const rb of foldCurves(r.readback)) {
    const tr = document.createElement("tr");
    tr.append(nameCell(rb));
    const exact = rb.curve ? rb.rows.every((x) => x.exact) : rb.exact;
    const crc = rb.curve && tables.has(rb.name) ? `, CRC32 ${tables.get(rb.name).crc32}` : "";
    if (rb.curve) {
      tr.append(cell("sent", points(rb, "sent"), "num"),
        cell("read back", `${points(rb, "read")}, all ${rb.rows.length} values${crc}`), cell("unit", ""));
    } else {
      tr.append(cell("sent", exactNumber(rb.sent)), cell("read back", exactNumber(rb.read)),
        cell("unit", rb.unit || ""));
    }
    tr.append(cell("exact", exact ? "✓ yes" : "✗ NO", "num"));
    tbody.append(tr);
  }
  $("readback").hidden = false;
  shownResult = r.committed
    ? { push_id: r.push_id, what: `configuration #${id} written (CRC32 ${r.active_crc32}) and ` +
        `committed at ${when(new Date().toISOString())}` }
    : null;
  show("device-message", r.committed
    ? `committed: every read-back exact, CRC32 ${r.active_crc32} active. Not verified yet: press “Verify what the unit holds”.`
    : "NOT committed", r.committed ? "pending" : "failed");
}

async function verify() {
  show("device-message", "streaming the unit's reference flight (nothing is written)…");
  const v = await api("POST", "/device/verify", {});
  shownResult = v.push_id == null ? null : {
    push_id: v.push_id, verified_at: v.ok ? v.verified_at : null,
    what: `${v.ok ? "verified" : "NOT verified"} at ${when(new Date().toISOString())}`,
  };
  const within = v.max_deviation_m <= v.tolerance_m;
  const why = v.ok ? "verified" : v.void_reason ? `NOT verified (${v.void_reason})`
    : v.streamed_crc32 !== v.active_crc32 ? `NOT verified: the unit streamed CRC32 ${v.streamed_crc32}`
    : within ? "NOT verified" : "DIFFERS from the model";
  show("device-message", `${why}: largest deviation ` +
    `${num(v.max_deviation_m * 1000, 2)} mm over ${num(v.samples, 0)} samples (tolerance ` +
    `${num(v.tolerance_m * 1000, 0)} mm), CRC32 ${v.active_crc32}`, v.ok ? "verified" : "failed");
}

async function selfTest() {
  show("device-message", "self-test: pushing the calibration point and streaming it…");
  const v = await api("POST", "/device/self-test");
  show("device-message", `self-test ${v.ok ? "passed" : "FAILED"}: largest deviation ` +
    `${num(v.max_deviation_m * 1000, 2)} mm over ${num(v.samples, 0)} samples; ` +
    (v.restored ? "the set held before was written back" : `the unit's set changed: ${v.void_reason ?? "nothing was held"}`),
    v.ok ? "" : "failed");
}

function withRefresh(work) {
  return async () => {
    try {
      await work();
    } finally {
      await refreshDevice({ fresh: true });
    }
  };
}

/** A HIL run has started: the unit flies its own set until it ends. */
function busy(runId) {
  const state = $("unit-state");
  state.textContent = `HIL run ${runId} in progress: the unit flies the run's set; the set it ` +
    "held is pushed back when the run ends (checked then).";
  state.className = "unit-state pending";
  $("record-link").hidden = true;
}

export function initUnit() {
  document.addEventListener("ocs:unit-busy", (e) => busy(/** @type {CustomEvent} */ (e).detail));
  // A preview is of one configuration's block: another one, or an edit, cancels it.
  onConfigChange((c) => {
    if (pending && (!c || c.id !== pending.id || !c.derived || c.derived.crc32 !== pending.crc32)) {
      hidePreview();
      show("device-message", "the configuration changed: push again to preview it");
    }
    // A save may have voided what the panel says (an edit of the pushed set): asked
    // now, not at the next poll, so no green outlives it by up to two seconds.
    refreshDevice({ fresh: true });
  });
  // (A configuration whose stored values today's rules refuse: its fields are marked.)
  // A new push attempt: what the message said of the last push (and its read-back
  // table under it) is not this attempt's answer; the unit's own line above says what
  // it holds.
  $("push").addEventListener("click", (e) => {
    clearResult();
    guarded(e.target, "device-message", preview, inForm);
  });
  $("push-confirm").addEventListener("click", (e) =>
    guarded(e.target, "device-message", withRefresh(push), inForm));
  $("push-cancel").addEventListener("click", () => {
    hidePreview();
    show("device-message", "push cancelled: nothing was written");
  });
  $("verify").addEventListener("click", (e) => guarded(e.target, "device-message", withRefresh(verify)));
  // It writes its own set to the unit (then pushes the held one back): asked twice, as a
  // delete is, since it sits beside Verify.
  onSecondTap($("self-test"), {
    ask: "self-test? tap again", askLabel: "confirm: run the self-test",
    warning: "tap “self-test?” again: it writes its calibration set to the unit, streams " +
      "it, then pushes the set held now back and checks its CRC32",
    kept: "no self-test: the unit's set was not touched", where: "device-message",
  }, () => guarded($("self-test"), "device-message", withRefresh(selfTest)));
}
