// Table 2 (the study's sweep) and Monte Carlo studies of the current configuration.
import { $, angle, api, followTheme, guarded, ink, m, num, one, onReachability, readAll,
  readNumber, requireNumber, show, themedAxes } from "./api.js";
import { MONTECARLO, report } from "./fields.js";
import { studyFollower } from "./follow.js";
import { saveDraft } from "./launch.js";

export function initTable2() {
  $("compute-table2").addEventListener("click", (e) =>
    guarded(e.target, null, async () => {
      const t = await api("GET", "/table2");
      const x = t.rows.map((r) => r.wind_deviation_mps);
      const el = $("chart-table2");
      el.replaceChildren();
      followTheme(new uPlot({
        title: `the study's sweep: reference wind ${t.reference_wind_mps} m/s, γ0 ${t.pitch_rad} rad`,
        width: Math.max(el.clientWidth || 500, 300), height: 260, scales: { x: { time: false } },
        series: [
          { label: "ΔVw, m/s" },
          { label: "model, no correction, m", stroke: ink("--series-rocket") },
          { label: "model, corrected, m", stroke: ink("--series-reference") },
          { label: "study, no correction, m", stroke: ink("--series-rocket"), width: 0,
            points: { size: 7 } },
          { label: "study, corrected, m", stroke: ink("--series-reference"), width: 0,
            points: { size: 7 } },
        ],
        axes: themedAxes([{ label: "ΔVw = actual − reference wind, m/s" },
          { label: "range, m", size: 70 }]),
      }, [x, t.rows.map((r) => r.uncorrected_m), t.rows.map((r) => r.corrected_m),
          t.rows.map((r) => r.paper_uncorrected_m), t.rows.map((r) => r.paper_corrected_m)], el));
      // The same numbers as a table: what the chart shows, readable without it.
      const tbody = one($("table2-rows"), "tbody");
      tbody.replaceChildren();
      for (const r of t.rows) {
        const tr = document.createElement("tr");
        for (const v of [r.wind_deviation_mps, r.uncorrected_m, r.corrected_m,
          r.paper_uncorrected_m, r.paper_corrected_m]) {
          tr.append(Object.assign(document.createElement("td"), { textContent: num(v, 1) }));
        }
        tbody.append(tr);
      }
      $("table2-rows").hidden = false;
    })
  );
}

function describeLaunch(study) {
  const d = study.request.dispersion;
  return `γ0 ${angle(study.pitch_rad)}` +
    (study.range_m != null ? `, solved for ${m(study.range_m, 0)}` : "") +
    (study.reference_wind_mps == null
      ? `; the reference wind profile (${study.request.reference_wind_profile[0].length} rows)`
      : `; reference wind ${num(study.reference_wind_mps)} m/s`) +
    `, actual winds σ ${num(d.wind_sigma_mps)} m/s around it` +
    (d.profile_sigma_mps
      ? ` and σ ${num(d.profile_sigma_mps)} m/s along height (correlated over ${m(d.profile_correlation_m, 0)})`
      : "") +
    `; loop period ${num(d.period_s * 1000, 0)} ms` +
    (study.request.loop ? `, k ${study.request.loop.gain_rad_per_m} rad/m, ` +
      `T ${study.request.loop.time_constant_s} s, α limit ${study.request.loop.alpha_limit_rad} rad` : "") +
    (study.request.wind_model !== "study" || study.request.reference_wind_model !== "study"
      ? `; wind model ${study.request.wind_model} (rockets), ${study.request.reference_wind_model} (reference)`
      : "") +
    (study.config_id != null ? `; configuration #${study.config_id}` : "");
}

function showStudy(study) {
  $("mc-progress", HTMLProgressElement).value = study.progress;
  $("mc-launch").textContent = `Study ${study.id} flew ${describeLaunch(study)}.`;
  const flights = num(study.request.dispersion.flights, 0);
  if (study.status === "running" && study.progress === 0) {
    // (the workers start with the server's first study, or another study has them)
    show("mc-status", `study ${study.id}: starting, no case of ${flights} flown yet`);
  } else if (study.status === "running") {
    const left = study.eta_s == null ? "estimating the time left"
      : study.eta_s < 60 ? `about ${num(Math.max(study.eta_s, 1), 0)} s left`
      : `about ${num(study.eta_s / 60, 0)} min left`;
    // (rounded down: a study under way is never "0 %" once it has flown a case, nor 100 %)
    const done = Math.floor(study.progress * 100);
    show("mc-status", `study ${study.id}: ${done < 1 ? "under 1" : done} % of ${flights} cases, ${left}`);
  } else if (study.status === "aborted") {
    show("mc-status", `study ${study.id} was interrupted: ${study.error}`, "failed");
  } else {
    show("mc-status", `study ${study.id}: ${study.status}${study.error ? ` (${study.error})` : ""}`,
      study.status === "finished" ? "" : "failed");
  }
  const r = study.result;
  if (!r) {  // (running, or ended without one: no earlier study's numbers under it)
    $("mc-stats").hidden = true;
    $("mc-numbers").hidden = true;
    $("chart-mc").replaceChildren();
    return;
  }
  const tbody = one($("mc-stats"), "tbody");
  tbody.replaceChildren();
  for (const [label, st] of [["without correction", r.uncorrected], ["with correction", r.corrected]]) {
    const tr = document.createElement("tr");
    for (const c of [label, num(st.mean_m), num(st.std_m), num(st.p5_m), num(st.p95_m)])
      tr.append(Object.assign(document.createElement("td"), { textContent: c }));
    tbody.append(tr);
  }
  $("mc-stats").hidden = false;
  const edges = r.histogram_edges_m;
  const centres = edges.slice(0, -1).map((e, i) => (e + edges[i + 1]) / 2);
  // The chart's text alternative: every bar, as a row (bins with no case left out).
  const bins = $("mc-bins");
  bins.replaceChildren();
  centres.forEach((_, i) => {
    if (!r.uncorrected_counts[i] && !r.corrected_counts[i]) return;
    const tr = document.createElement("tr");
    for (const c of [num(edges[i], 1), num(edges[i + 1], 1), num(r.uncorrected_counts[i], 0),
      num(r.corrected_counts[i], 0)]) tr.append(Object.assign(document.createElement("td"), { textContent: c }));
    bins.append(tr);
  });
  $("mc-numbers").hidden = false;
  const el = $("chart-mc");
  el.replaceChildren();
  const bars = uPlot.paths.bars({ size: [0.9, 100] });
  followTheme(new uPlot({
    title: `${num(r.flights, 0)} cases: range error vs the reference (${m(r.target_range_m, 0)})`,
    width: Math.max(el.clientWidth || 500, 300), height: 240, scales: { x: { time: false } },
    series: [
      { label: "range error, m" },
      { label: "without correction", stroke: ink("--series-rocket"), fill: "#d1495b55", paths: bars },
      { label: "with correction", stroke: ink("--series-reference"), fill: "#1f5fbf88", paths: bars },
    ],
    axes: themedAxes([{ label: "range error, m" }, { label: "cases" }]),
  }, [centres, r.uncorrected_counts, r.corrected_counts], el));
}

const monteCarlo = studyFollower({
  path: "/montecarlo", word: "study", status: "mc-status", cancel: "mc-cancel",
  render: (study) => showStudy(study), periodMs: 200,  // (the server writes it more often)
});

/** After a reload or an outage: the study last followed (or the latest). */
export const resumeStudy = () => monteCarlo.resume();

export function initMonteCarlo() {
  $("mc-cancel").dataset.manual = "1";
  $("mc-start").addEventListener("click", (e) =>
    guarded(e.target, "mc-status", async () => {
      const dispersion = readAll((read) => {
        const d = {
          flights: read(requireNumber, "mc-flights", "cases"),
          wind_sigma_mps: read(requireNumber, "mc-sigma", "wind σ"),
          seed: read(requireNumber, "mc-seed", "seed"),
        };
        // The part varying along height (a Gauss-Markov process): empty is none.
        const profile = read(readNumber, "mc-profile-sigma", "σ along height");
        const correlation = read(readNumber, "mc-profile-correlation", "correlated over");
        if (profile != null) d.profile_sigma_mps = profile;
        if (correlation != null) d.profile_correlation_m = correlation;
        return d;
      });
      const c = await saveDraft();
      const started = await api("POST", "/montecarlo", { config_id: c.id, dispersion });
      await monteCarlo.follow(started.id);
    }, (err) => report(MONTECARLO, err))
  );
  $("mc-cancel").addEventListener("click", () => guarded(null, "mc-status", monteCarlo.cancel));
  onReachability((up) => { if (up) resumeStudy().catch(() => {}); });
}
