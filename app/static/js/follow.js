// A background study (a Monte Carlo, a tuning) followed in the page: polled until it
// ends, each answer shown; resumed after a reload or an outage; cancelled.
import { $, api, show } from "./api.js";

/** `path`: the API's collection ("/montecarlo"); `word`: the study in the status line;
 * `status`, `cancel`: the ids of its status line and Cancel button; `render(study)`;
 * `periodMs`: how often a running one is read; `keepResumed`: a study shown on resume
 * is the one followed from then on. */
export function studyFollower({ path, word, status, cancel, render, periodMs, keepResumed = false }) {
  let followed = null;  // the id of the study followed
  let following = false;  // a polling loop runs

  async function follow(id) {
    followed = id;
    following = true;
    $(cancel, HTMLButtonElement).disabled = false;
    try {
      for (;;) {
        let study;
        try {
          study = await api("GET", `${path}/${id}`);
        } catch (/** @type {any} */ err) {
          show(status, `${word} ${id}: ${err.message}; followed again when the server is back`, "failed");
          return;
        }
        if (followed !== id) return;  // another study is followed now
        render(study);
        if (study.status !== "running") return;
        await new Promise((r) => setTimeout(r, periodMs));
      }
    } finally {
      if (followed === id) {
        following = false;
        $(cancel, HTMLButtonElement).disabled = true;
      }
    }
  }

  /** After a reload or an outage: the study last followed (or the latest), followed
   * again if it still runs, else shown as it ended (an interrupted one as interrupted). */
  async function resume() {
    if (following) return;
    const studies = await api("GET", path);
    const study = followed != null ? studies.find((s) => s.id === followed) : studies[0];
    if (!study) return;
    if (keepResumed) followed = study.id;
    if (study.status === "running") await follow(study.id);
    else render(study);
  }

  /** Cancel the study followed (it stops after the chunks in flight). */
  async function cancelIt() {
    if (followed != null) await api("DELETE", `${path}/${followed}`);
  }

  return { follow, resume, cancel: cancelIt };
}
