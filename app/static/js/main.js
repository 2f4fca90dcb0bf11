// OCS Bench dashboard: start-up, polling and the server's reachability.
import { $, api, guarded, onReachability, refreshButtons } from "./api.js";
import { initChecklist } from "./checklist.js";
import { chartsPng, chartsSvg, download } from "./export.js";
import { initFields } from "./fields.js";
import { initLaunch, onRunEnded, refreshConfigs, restoreConfig, resumeRun } from "./launch.js";
import { initRuns, refreshRuns } from "./runs.js";
import { initScene, refreshSceneRuns } from "./scene.js";
import { initScope, scopeCharts } from "./scope.js";
import { initMonteCarlo, initTable2, resumeStudy } from "./studies.js";
import { initTuning, resumeTuning } from "./tuning.js";
import { initUnit, refreshDevice } from "./unit.js";
import { initUnits } from "./units.js";
import { initConnect } from "./connect.js";

// (A `?token=` link is turned into an HttpOnly cookie by the server, which then
// redirects to the clean address: the page never handles the token.)

let tokenNeeded = false;  // the server answers, but 401: this page has no token

function showReachability(up) {
  $("offline").hidden = up && !tokenNeeded;
  $("offline").textContent = tokenNeeded
    ? "This server is on the network and needs its token: open the address it printed at " +
      "start with ?token=… added (the token is printed on its terminal)."
    : "The server cannot be reached: nothing can be run, pushed or saved until it is back. " +
      "Retrying every few seconds. What was saved is kept on the server; an edit made " +
      "meanwhile stays in this form, not saved: press Save once the server is back.";
  $("chip-api").textContent = tokenNeeded ? "token needed" : up ? "API ok" : "server unreachable";
  $("chip-api").className = `chip ${up && !tokenNeeded ? "ok" : "bad"}`;
}

async function refreshAll() {
  await refreshConfigs();
  await Promise.all([refreshRuns(), refreshDevice(), refreshSceneRuns().catch(() => {})]);
}

async function poll() {
  try {
    await api("GET", "/health");
    if (tokenNeeded) {
      tokenNeeded = false;
      showReachability(true);
      refreshButtons();
      connect().catch(() => {});
    }
  } catch (/** @type {any} */ err) {
    if (err.status === 401 && !tokenNeeded) {
      tokenNeeded = true;
      showReachability(true);
      lockButtons();
    }
  }
}

function lockButtons() {
  for (const b of document.querySelectorAll("main button")) {
    if (b instanceof HTMLButtonElement) b.disabled = true;
  }
}

initScope();
initRuns();
initFields();
initLaunch();
initUnit();
initChecklist();
initUnits();
initConnect();
if (window.ocsTheme) {  // (theme.js did not run: the light page, without the choice)
  const theme = window.ocsTheme;
  const choice = $("theme", HTMLSelectElement);
  choice.value = theme.chosen();
  choice.addEventListener("change", () => theme.set(choice.value));
} else {
  $("theme", HTMLSelectElement).disabled = true;
}
initTable2();
initMonteCarlo();
initTuning();
initScene();

function exportScope(kind) {
  const { charts, name } = scopeCharts();
  const title = `OCS Bench oscilloscope — ${name || "no run"}`;
  const file = `oscilloscope${name ? `-${name.split(" ").slice(0, 2).join("-")}` : ""}.${kind}`;
  return kind === "svg"
    ? download(new Blob([chartsSvg(charts, title)], { type: "image/svg+xml" }), file)
    : chartsPng(charts, title).then((blob) => download(blob, file));
}
$("export-svg").addEventListener("click", (e) => guarded(e.target, "export-status", () => exportScope("svg")));
$("export-png").addEventListener("click", (e) => guarded(e.target, "export-status", () => exportScope("png")));
onReachability(showReachability);
onRunEnded(() => {
  refreshRuns().catch(() => {});
  refreshDevice();
  setTimeout(() => refreshSceneRuns().catch(() => {}), 500);  // (the scene starts drawing it)
});

let restored = false;  // the form holds the configuration the page was editing

async function connect() {
  if (!restored) {
    await restoreConfig();
    restored = true;
  }
  await refreshAll();
  await Promise.all([resumeRun(), resumeStudy(), resumeTuning()]);
}

onReachability((up) => { if (up) connect().catch(() => {}); });

async function start() {
  setInterval(poll, 3000);
  setInterval(() => { if (!document.hidden) refreshDevice(); }, 2000);
  try {
    await api("GET", "/health");
  } catch (/** @type {any} */ err) {
    tokenNeeded = err.status === 401;
    showReachability(tokenNeeded);
    refreshButtons();
    if (tokenNeeded) lockButtons();
    return;  // connect() runs when the server answers
  }
  showReachability(true);
  refreshButtons();
  await connect();
}
start();
