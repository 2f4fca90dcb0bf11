// The launch checklist at the top of the page: configure and save, push, verify, print
// the record, each with its state as the server knows it (done, stale with the reason,
// not yet), each a link to the panel where it is done.
import { $, one, when } from "./api.js";
import { currentConfig, formEdited, heldRevisionOf, onConfigChange, openedEmpty, pushedRevisionOf }
  from "./launch.js";
import { deviceState, restoredHold } from "./unit.js";

const WORDS = { done: "done", stale: "stale", todo: "not yet", ready: "ready", unknown: "unknown" };

function step(id, state, why, href) {
  const li = $(id);
  const badge = one(li, ".step-state");
  badge.textContent = WORDS[state];
  badge.className = `step-state badge ${state}`;
  one(li, ".step-why").textContent = why;
  li.dataset.state = state;
  if (href) one(li, "a", HTMLAnchorElement).href = href;
}

/** The push step of the form's configuration `c` (saved) by what the unit holds `d`. */
function pushStep(c, d) {
  if (c.state === "void") return ["stale", c.void_reason];
  const pushed = pushedRevisionOf(c, d && d.holds);
  if (c.state !== "draft") {
    return ["done", pushed != null && pushed < c.revision
      ? `revision ${c.revision}: pushed as revision ${pushed} ${when(c.pushed_at)}, the ` +
        "edits since not in the unit's block"
      : `revision ${c.revision}, pushed ${when(c.pushed_at)}`];
  }
  const held = heldRevisionOf(c, d && d.holds);
  if (held != null && held < c.revision) {
    return ["stale", `the unit holds the set pushed as revision ${pushed}; edited since to ` +
      `revision ${c.revision}: push it again`];
  }
  return ["todo", `revision ${c.revision} is not on the unit`];
}

export function drawChecklist() {
  const c = currentConfig();
  const d = deviceState();
  const h = d && d.holds;
  // A form with no configuration of its own says what the unit holds, so that "not
  // yet" is not read as the unit's state.
  const onUnit = h && h.config_id != null
    ? `the unit holds #${h.config_id} ${h.config_name ?? ""} ` +
      `(${d.verified ? "verified" : "not verified"})`
    : null;
  if (!c && onUnit && openedEmpty()) {  // (another phone, a new browser)
    step("step-save", "todo", `${onUnit}: load it from the saved configurations, ` +
      "or fill in the form for another launch", "#saved");
  } else if (!c && onUnit) {  // (New pressed)
    step("step-save", "todo", "a new configuration, not saved yet: fill in the form and " +
      `press Save (${onUnit}: load it from the saved configurations to launch it)`, "#launch");
  } else if (!c) step("step-save", "todo", "nothing saved yet: fill in the form and press Save", "#launch");
  else if (formEdited()) step("step-save", "stale", `the form differs from #${c.id} as saved: save it`, "#launch");
  else step("step-save", "done", `#${c.id} ${c.name}, revision ${c.revision}`, "#launch");
  if (!c) {
    step("step-push", "todo", "after the save");
    step("step-verify", "todo", "after the push");
    step("step-record", "todo", "after the verification", "#device");
    return;
  }
  if (d === null) {  // the server cannot say now: no step is shown as done
    for (const id of ["step-push", "step-verify"]) step(id, "unknown", "the server cannot say now");
    step("step-record", "todo", "after the verification", "#device");
    return;
  }
  step("step-push", ...pushStep(c, d));
  if (c.state === "verified") {
    const back = h && h.config_id === c.id && restoredHold(h);
    step("step-verify", "done", `verified ${when(c.verified_at)}` +
      (back ? `; pushed back bit-identical (the same CRC32) ${when(c.pushed_at)}` : ""));
  }
  else if (c.state === "void") step("step-verify", "stale", c.void_reason);
  else if (c.state === "pushed") step("step-verify", "todo", "pushed: verify what the unit holds");
  else step("step-verify", "todo", "after the push");
  const record = $("record-link");
  if (c.state === "verified" && !record.hidden) {
    step("step-record", "ready", "open it, print it, sign it", record.getAttribute("href"));
    one($("step-record"), "a", HTMLAnchorElement).target = "_blank";
  } else {
    step("step-record", "todo", "after the verification", "#device");
    one($("step-record"), "a", HTMLAnchorElement).removeAttribute("target");
  }
}

export function initChecklist() {
  onConfigChange(drawChecklist);
  document.addEventListener("ocs:device", drawChecklist);
  $("launch-form").addEventListener("input", drawChecklist);
  drawChecklist();
}
