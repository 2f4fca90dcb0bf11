// OCS Bench dashboard: start-up, polling and the server's reachability.
import { $, api, onReachability, refreshButtons, setOnline } from "./api.js";
import { initLaunch, onRunEnded, refreshConfigs, restoreConfig, resumeRun } from "./launch.js";
import { refreshRuns } from "./runs.js";
import { initScope } from "./scope.js";
import { initMonteCarlo, initTable2, resumeStudy } from "./studies.js";
import { initUnit, refreshDevice } from "./unit.js";

// A token in the address (?token=…) becomes a same-site cookie for the API and WebSocket.
const urlToken = new URLSearchParams(location.search).get("token");
if (urlToken) document.cookie = `ocs_token=${encodeURIComponent(urlToken)}; path=/; SameSite=Strict`;

function showReachability(up) {
  $("offline").hidden = up;
  $("chip-api").textContent = up ? "API ok" : "server unreachable";
  $("chip-api").className = `chip ${up ? "ok" : "bad"}`;
}

async function refreshAll() {
  await refreshConfigs();
  await Promise.all([refreshRuns(), refreshDevice()]);
}

async function poll() {
  try {
    await api("GET", "/health");
  } catch (err) {
    if (err.status === 401) {
      $("chip-api").textContent = "token needed";
      $("chip-api").className = "chip bad";
    }
    return;  // setOnline(false) was done by api()
  }
}

initScope();
initLaunch();
initUnit();
initTable2();
initMonteCarlo();
$("clear-scene").addEventListener("click", () => api("DELETE", "/scene/runs").catch(() => {}));
onReachability(showReachability);
onRunEnded(() => { refreshRuns().catch(() => {}); refreshDevice(); });

let restored = false;  // the form holds the configuration the page was editing

async function connect() {
  if (!restored) {
    await restoreConfig();
    restored = true;
  }
  await refreshAll();
  await Promise.all([resumeRun(), resumeStudy()]);
}

onReachability((up) => { if (up) connect().catch(() => {}); });

async function start() {
  setInterval(poll, 3000);
  setInterval(() => { if (!document.hidden) refreshDevice(); }, 5000);
  try {
    await api("GET", "/health");
  } catch (err) {
    showReachability(false);
    refreshButtons();
    return;  // connect() runs when the server answers
  }
  showReachability(true);
  refreshButtons();
  await connect();
}
start();
