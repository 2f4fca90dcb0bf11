// Which unit the server uses: the units it finds (GET /device/units) and a switch
// (PUT /device/unit), confirmed first because it voids what the server knew of the
// unit in use.
import { $, api, guarded, show } from "./api.js";
import { refreshDevice } from "./unit.js";

const OTHER = "other";
let chosen = undefined;  // the URL a shown confirmation is for (null: the emulator)

function option(value, text) {
  return Object.assign(document.createElement("option"), { value, textContent: text });
}

async function findUnits() {
  $("unit-found").textContent = "looking for units (USB, mDNS)…";
  const found = await api("GET", "/device/units");
  const select = $("unit-choice");
  select.replaceChildren();
  for (const u of found.units) {
    const inUse = u.url === null ? found.emulated : u.url === found.current && !found.emulated;
    const where = u.url === null ? "" : ` — ${u.url}`;
    const state = u.error ? ` (${u.error})` : inUse ? " (in use)" : "";
    select.append(option(u.url === null ? "" : u.url, `${u.description}${where}${state}`));
  }
  select.append(option(OTHER, "Other URL…"));
  const serial = found.units.filter((u) => u.kind === "serial").length;
  const mdns = found.units.filter((u) => u.kind === "mdns").length;
  $("unit-found").textContent = `found ${serial} on USB, ${mdns} on the network` +
    (found.notes.length ? `; ${found.notes.join("; ")}` : "");
  pick();
}

function pick() {
  $("unit-other").hidden = $("unit-choice", HTMLSelectElement).value !== OTHER;
  hideConfirm();
}

function hideConfirm() {
  $("unit-confirm").hidden = true;
  chosen = undefined;
}

/** The URL picked, null for the emulator; an Error naming the field when it is empty. */
function pickedUrl() {
  const value = $("unit-choice", HTMLSelectElement).value;
  if (value === "") return null;
  if (value !== OTHER) return value;
  const url = $("unit-url", HTMLInputElement).value.trim();
  if (!url) throw new Error("URL: required (socket://HOST:PORT, /dev/ttyACM0 or COM3)");
  return url;
}

function askToSwitch() {
  chosen = pickedUrl();
  const name = chosen === null ? "a new embedded emulator" : chosen;
  $("unit-confirm-text").textContent = `Switch to ${name}? What the server knows of the unit ` +
    "in use is void (its verification too): push and verify on the new unit. Nothing is written to either unit.";
  $("unit-confirm").hidden = false;
  show("device-message", "confirm the switch, or cancel");
}

async function switchUnit() {
  const url = chosen;
  hideConfirm();
  show("device-message", `asking ${url ?? "a new embedded emulator"}…`);
  try {
    const d = await api("PUT", "/device/unit", { url });
    $("readback").hidden = true;  // it was the old unit's push
    show("device-message", `now using ${d.url}${d.emulated ? " (embedded emulator)" : ""}: ` +
      "push and verify on it", "pending");
    $("unit-picker", HTMLDetailsElement).open = false;
  } finally {
    await refreshDevice({ fresh: true });
  }
}

export function initUnits() {
  $("unit-picker").addEventListener("toggle", () => {
    if ($("unit-picker", HTMLDetailsElement).open)
 guarded($("unit-find"), "device-message", findUnits);
  });
  $("unit-find").addEventListener("click", (e) => guarded(e.target, "device-message", findUnits));
  $("unit-choice").addEventListener("change", pick);
  $("unit-url").addEventListener("input", hideConfirm);
  $("unit-switch").addEventListener("click", (e) => guarded(e.target, "device-message", async () => askToSwitch()));
  $("unit-switch-confirm").addEventListener("click", (e) => guarded(e.target, "device-message", switchUnit));
  $("unit-switch-cancel").addEventListener("click", () => {
    hideConfirm();
    show("device-message", "switch cancelled: the server uses the same unit");
  });
}
