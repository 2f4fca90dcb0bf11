// The printable launch record of a verified configuration (GET /configs/{id}/record).
import { $, api, CURVE_WORDS, num, one } from "./api.js";

const MODELS = { study: "the study's (thrust along the path)", relative: "air-relative (the body turns into the wind)" };

function rows(id, pairs) {
  const dl = $(id);
  for (const [term, value] of pairs) {
    dl.append(Object.assign(document.createElement("dt"), { textContent: term }),
      Object.assign(document.createElement("dd"), { textContent: value }));
  }
}

const profileText = (p) => `${p[0].length} rows, ` +
  p[0].map((h, i) => `${num(h, 0)} m: ${num(p[1][i], 1)} m/s`).join(", ");

const pointsText = (n) => `${n} point${n === 1 ? "" : "s"}`;

const utc = (iso) => iso.replace("T", " ").replace("+00:00", "");

async function show() {
  const id = Number(new URLSearchParams(location.search).get("config"));
  if (!id) throw new Error("config: give the configuration's id in the address (?config=ID)");
  const r = await api("GET", `/configs/${id}/record`);
  const c = r.config;
  const curves = (v) => [
    v.thrust_curve ? `; thrust curve of ${v.thrust_curve.times_s.length} points` : "",
    v.drag_curve ? `; Cd(Mach) of ${v.drag_curve.mach.length} rows × ${num(v.drag_form_factor)}` : "",
  ].join("");
  $("title").textContent = `Configuration #${c.id} “${c.name}”, revision ${c.revision}: verified`;
  // An edit since the push that left the unit's block as it was (the measured wind):
  // this record is the revision as it is now; the unit holds the block of the one pushed.
  const carried = r.pushed_revision !== c.revision
    ? ` Pushed and verified as revision ${r.pushed_revision}; the edits since left the unit's ` +
      `block bit for bit as it was (CRC32 ${r.crc32}).` : "";
  $("subtitle").textContent = (c.notes || "") + carried;
  rows("launch", [
    ["γ0", `${num(r.pitch_rad, 6)} rad = ${num(r.pitch_deg, 4)}°` +
      (c.derived.pitch_solved ? `, solved on the low branch from ${num(c.range_m, 1)} m` : ", as entered")],
    ["Target range", c.derived.target_range_m == null ? "not set" : `${num(c.derived.target_range_m, 1)} m`],
    ["Measured wind", c.wind_mps == null
      ? `the profile ${c.wind_profile_file.filename} (${profileText(c.derived.wind_profile)})`
      : `${num(c.wind_mps, 2)} m/s (+ headwind)`],
    ["Reference wind", c.derived.reference_wind_mps == null
      ? `the profile ${(c.reference_wind_profile_file ?? c.wind_profile_file).filename} ` +
        `(${profileText(c.derived.reference_wind_profile)}), on the unit as its wind table`
      : `${num(c.derived.reference_wind_mps, 2)} m/s` +
        (c.reference_wind_mps == null ? " (the measured wind)" : " (forecast)")],
    ["Site's air", `${num(c.derived.site_altitude_m, 1)} m above sea level, ` +
      `${num(c.derived.ground_temperature_c, 2)} °C, ${num(c.derived.ground_pressure_hpa, 2)} hPa` +
      (c.ground_temperature_c == null && c.ground_pressure_hpa == null
        ? " (the standard atmosphere's there)" : "")],
    ["Wind model", `rocket: ${MODELS[c.derived.wind_model]}; reference model: ` +
      MODELS[c.derived.reference_wind_model]],
    ["Correction loop", (c.correction ? "on" : "off") + `; k ${c.derived.loop.gain_rad_per_m} ` +
      `rad/m, T ${num(c.derived.loop.time_constant_s, 3)} s, α limit ` +
      `${num(c.derived.loop.alpha_limit_rad, 4)} rad` +
      (c.gain_rad_per_m == null && c.time_constant_s == null && c.alpha_limit_rad == null
        ? " (the defaults)" : "")],
    ["Sample period", `${num(c.sample_period_s * 1000, 3)} ms`],
    ["Charge temperature", c.derived.charge_temperature_c == null
      ? `the vehicle's reference, ${num(c.derived.vehicle.charge_reference_temperature_c)} °C`
      : `${num(c.derived.charge_temperature_c)} °C`],
    ["Vehicle", c.derived.vehicle.name + curves(c.derived.vehicle)],
    ...(c.thrust_curve_file || c.drag_curve_file ? [["Curve files", [
      c.thrust_curve_file ? `thrust: ${c.thrust_curve_file.filename}` : "",
      c.drag_curve_file ? `drag: ${c.drag_curve_file.filename}` +
        ` (× ${num(c.drag_form_factor ?? 1, 4)})` : "",
    ].filter(Boolean).join("; ")]] : []),
  ]);
  rows("unit", [
    ["Board", r.unit.board], ["Firmware", r.unit.firmware_version],
    ["Protocol", `v${r.unit.protocol_version}, table CRC32 ${r.unit.table_crc32}`],
    ["Active set", `CRC32 ${r.unit.active_crc32}`], ["Link", r.device_url ?? "—"],
  ]);
  const v = r.verification;
  rows("verification", [
    ["Result", v.ok ? "matches the model" : "DIFFERS"],
    ["Largest deviation", `${num(v.max_deviation_m * 1000, 3)} mm (tolerance ${num(v.tolerance_m * 1000, 0)} mm)`],
    ["Samples compared", num(v.samples, 0)],
    ["Landing range", `unit ${num(v.landing_range_m, 3)} m, model ${num(v.model_range_m, 3)} m`],
    ["Streamed set", `CRC32 ${v.streamed_crc32}`],
    ...(v.restored ? [["Note", v.restored]] : []),
  ]);
  $("crc").textContent = `block CRC32 ${r.crc32}`;
  // Each curve in one row (its points and CRC32: the 120 entries of its table, the
  // padding too, are what the CRC covers); its points' values under "Curve tables".
  const tbody = one($("parameters"), "tbody");
  const tables = new Map(r.tables.map((t) => [t.name, t]));
  const cell = (tr, text, label) => {
    const td = Object.assign(document.createElement("td"), { textContent: text });
    // (a narrow page stacks each row: titled by the parameter's name, the rest named)
    if (label === "parameter") td.className = "title";
    else if (label) td.dataset.label = label;
    tr.append(td);
  };
  const LABELS = [...$("parameters").querySelectorAll("thead th")].map((th) => th.textContent);
  const folded = new Set();
  r.parameters.forEach((p, i) => {
    if (p.table && folded.has(p.table)) return;
    const tr = document.createElement("tr");
    if (p.table && tables.has(p.table)) {
      folded.add(p.table);
      const t = tables.get(p.table);
      const last = r.parameters.findLastIndex((q) => q.table === p.table);
      [`${i}–${last}`, p.table, `${pointsText(t.points)}, CRC32 ${t.crc32}`, "",
        `${CURVE_WORDS[p.table] ?? p.table}: see "Curve tables"`]
        .forEach((text, k) => cell(tr, text, LABELS[k]));
    } else {
      [String(i), p.name, String(p.value), p.unit, p.description]
        .forEach((text, k) => cell(tr, text, LABELS[k]));
    }
    tbody.append(tr);
  });
  const appendix = $("curves");
  appendix.replaceChildren();
  for (const t of r.tables) {
    const names = Object.keys(t.columns);
    const table = document.createElement("table");
    const head = table.createTHead().insertRow();
    for (const name of names) head.append(Object.assign(document.createElement("th"), { textContent: name }));
    const body = table.createTBody();
    for (let k = 0; k < t.points; k++) {
      const tr = body.insertRow();
      for (const name of names) cell(tr, String(t.columns[name][k]));
    }
    const box = document.createElement("div");
    box.append(Object.assign(document.createElement("h4"),
      { textContent: `${CURVE_WORDS[t.name] ?? t.name} — ${pointsText(t.points)}, CRC32 ${t.crc32}` }), table);
    appendix.append(box);
  }
  rows("times", [
    ["Configuration saved", utc(c.updated_at)], ["Pushed", utc(r.pushed_at)],
    ["Verified", utc(r.verified_at)], ["This record", utc(r.generated_at)],
    ["Server", `OCS Bench ${r.server_version}`],
  ]);
  $("record").hidden = false;
  document.title = `Launch record — ${c.name}`;
  printedHeader(`Launch record: configuration #${c.id} “${c.name}”, revision ${c.revision}, ` +
    `block CRC32 ${r.crc32}`);
}

/** Every printed page says which record it is part of, and which page of how many
 * (CSS page margin boxes: Chromium prints them; a browser without them prints the page's
 * own header on the first page only). */
function printedHeader(text) {
  const quoted = `"${text.replace(/\\/g, "\\\\").replace(/"/g, '\\"').replace(/\n/g, " ")}"`;
  let style = document.getElementById("page-header");
  if (!style) {
    style = Object.assign(document.createElement("style"), { id: "page-header" });
    document.head.append(style);
  }
  style.textContent = `@page { margin: 12mm 10mm; @top-left { content: ${quoted}; font-size: 9pt; } ` +
    `@bottom-right { content: "page " counter(page) " of " counter(pages); font-size: 9pt; } }`;
}

function refuse(err) {
  $("error").textContent = `No launch record: ${err.message}`;
  $("error").hidden = false;
  $("record").hidden = true;
}

// Printing asks the server again: a record printed later must still be true then.
$("print").addEventListener("click", async () => {
  for (const id of ["launch", "unit", "verification", "times"]) $(id).replaceChildren();
  one($("parameters"), "tbody").replaceChildren();
  try {
    await show();
  } catch (err) {
    refuse(err);
    return;
  }
  window.print();
});
show().catch(refuse);
// An open record stays true: asked again every 5 s (Ctrl+P prints what is shown), and
// withdrawn the moment the configuration is no longer verified.
setInterval(async () => {
  if ($("record").hidden) return;
  const id = Number(new URLSearchParams(location.search).get("config"));
  try {
    await api("GET", `/configs/${id}/record`);
  } catch (err) {
    refuse(err);
  }
}, 5000);
