// The live scene (viser, embedded from /scene/): in the page's theme, its runs shown or
// hidden one by one, cleared on a second tap.
import { $, api, drawnOnChange, guarded, onSecondTap, show } from "./api.js";

// viser's own switch: `?darkMode` in its page's address forces its dark theme (the
// server's theme is light), so each viewer has the theme of the page that embeds it.
function sceneAddress() {
  return document.documentElement.dataset.theme === "dark" ? "/scene/?darkMode" : "/scene/";
}

// On a narrow frame viser shows its controls as a bottom sheet, open, over most of the
// view (its server-side minimize applies to the desktop panel only). The frame is this
// page's origin (/scene/ is relayed), so the page folds the sheet once, as a tap on its
// bar would; the bar stays, and a tap opens the controls again.
const SHEET_WAIT_MS = 15_000;

function foldViewerSheet() {
  let doc = null;
  try {
    doc = $("scene-frame", HTMLIFrameElement).contentDocument;
  } catch {
    return;  // (not this page's origin: left as viser shows it)
  }
  if (!doc) return;
  const until = Date.now() + SHEET_WAIT_MS;
  const look = () => {
    const bar = [...doc.querySelectorAll("div")].find(
      (d) => d.style.height === "3.5em" && d.style.cursor === "pointer");
    const sheet = bar && bar.closest('[style*="position: fixed"]');
    if (sheet) {
      if (sheet.getBoundingClientRect().height > 2 * bar.getBoundingClientRect().height) bar.click();
      return;
    }
    if (Date.now() < until) setTimeout(look, 250);  // (a desktop-wide frame has none)
  };
  look();
}

function followTheme() {
  const frame = $("scene-frame");
  const want = sceneAddress();
  if (frame.getAttribute("src") !== want) frame.setAttribute("src", want);
}

const sceneList = drawnOnChange();
const SCENE_POLL_MS = 3000;  // another viewer's hide, a run that waited for a player

export async function refreshSceneRuns() {
  let runs;
  try {
    runs = await api("GET", "/scene/runs");
  } catch (/** @type {any} */ err) {
    if (err.status !== 503) throw err;
    runs = null;
  }
  if (!sceneList.changed(runs)) return;
  const list = $("scene-runs");
  list.replaceChildren();
  $("scene-runs-note").textContent = runs == null ? "the live scene is not running on this server"
    : runs.length ? "shown in the scene (untick to hide a run for every viewer):"
      : "no run in the scene yet";
  for (const r of runs || []) {
    const label = Object.assign(document.createElement("label"), { className: "check" });
    const box = Object.assign(document.createElement("input"), { type: "checkbox", checked: r.visible });
    box.onchange = () => guarded(null, "scene-status", async () => {
      try {
        await api("PUT", `/scene/runs/${r.id}`, { visible: box.checked });
        show("scene-status", `run ${r.id} ${box.checked ? "shown" : "hidden"} in the scene`);
      } catch (/** @type {any} */ err) {
        box.checked = !box.checked;  // as the scene has it
        refreshSceneRuns().catch(() => {});  // (gone from the scene meanwhile: say so)
        throw err;
      }
    });
    label.append(box, document.createTextNode(`run ${r.id}: ${Math.round(r.range_m).toLocaleString("en")} m`));
    list.append(label);
  }
}

export function initScene() {
  $("scene-frame").addEventListener("load", foldViewerSheet);
  setInterval(() => { if (!document.hidden) refreshSceneRuns().catch(() => {}); }, SCENE_POLL_MS);
  followTheme();
  document.addEventListener("ocs:theme", followTheme);
  onSecondTap($("clear-scene"), {
    ask: "Clear? tap again", askLabel: "confirm: clear every run from the live scene",
    warning: "tap “Clear?” again to remove every run from the live scene (the runs stay in the history)",
    kept: "the live scene kept", where: "scene-status",
  }, () => guarded($("clear-scene"), "scene-status", async () => {
    await api("DELETE", "/scene/runs");
    show("scene-status", "the live scene cleared");
    await refreshSceneRuns();
  }));
}
