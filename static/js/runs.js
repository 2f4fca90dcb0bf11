// The run history.
import { $, API, api, guarded, num, signedM } from "./api.js";
import { configName } from "./launch.js";
import { showStoredRun } from "./scope.js";

async function plotRun(id) {
  const run = await api("GET", `/runs/${id}`);
  showStoredRun(run);
  $("scope").scrollIntoView({ block: "start" });
}

export async function refreshRuns() {
  const runs = await api("GET", "/runs");
  const tbody = $("runs").querySelector("tbody");
  tbody.replaceChildren();
  for (const r of runs) {
    const s = r.summary || {};
    const q = r.request;
    const tr = document.createElement("tr");
    const config = q.config_id != null ? `#${q.config_id} ${configName(q.config_id) ?? "(deleted)"}` : "—";
    const status = r.status === "aborted" ? "interrupted" : r.status;
    const cells = [`${r.id}${q.hil ? " (HIL)" : ""}`, status, config,
      s.pitch_rad != null ? num(s.pitch_rad, 4) : "—", num(q.wind_mps),
      num(q.reference_wind_mps ?? q.wind_mps), q.correction ? "on" : "off", num(s.range_m),
      s.range_error_m != null ? signedM(s.range_error_m).replace(" m", "") : "—"];
    for (const c of cells) tr.append(Object.assign(document.createElement("td"), { textContent: c }));
    const link = document.createElement("td");
    if (r.status === "finished") {
      const plot = Object.assign(document.createElement("button"),
        { type: "button", textContent: "plot", className: "secondary small" });
      plot.setAttribute("aria-label", `plot run ${r.id} on the oscilloscope`);
      plot.onclick = () => guarded(plot, "form-status", () => plotRun(r.id));
      link.append(plot, Object.assign(document.createElement("a"),
        { href: `${API}/runs/${r.id}/trajectory.csv`, textContent: "CSV" }));
    } else if (r.error) link.textContent = r.error;
    tr.append(link);
    tbody.append(tr);
  }
}
