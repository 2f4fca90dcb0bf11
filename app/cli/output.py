"""Writing results: JSON to stdout, time series to CSV, the Table 2 plot to PNG."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import Any

from sim import Table2Row, TimeSeries

from ..errors import InputError
from .extras import need


def print_json(obj: Any) -> None:
    print(json.dumps(obj, indent=2, default=float))


def _open_for_writing(path: str, option: str):
    try:
        return Path(path).open("w", newline="", encoding="utf-8")
    except OSError as exc:
        raise InputError(f"{option}: cannot write {path}: {exc.strerror}") from None


def write_series_csv(series: TimeSeries, path: str) -> None:
    """One row per sample; the header carries the units (t_s, x_m, ..., alpha_rad)."""
    header = [
        f"{name}_{unit.replace('/', 'p')}" for name, unit in zip(series.COLUMNS, series.UNITS)
    ]
    columns = list(series.columns().values())
    with _open_for_writing(path, "--csv") as handle:
        writer = csv.writer(handle)
        writer.writerow(header)
        for i in range(len(series)):
            writer.writerow([f"{col[i]:.9g}" for col in columns])


def check_png_path(path: str) -> None:
    need("matplotlib")  # (before any flight: the plot is drawn after them)
    if not path.lower().endswith(".png"):
        raise InputError(f"--plot: the file must end in .png, got {path}")
    parent = Path(path).resolve().parent
    if not parent.is_dir():
        raise InputError(f"--plot: no such directory: {parent}")


def _figure():
    """A headless figure (no display here) and its axes, the size of every plot."""
    matplotlib = need("matplotlib")
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt.subplots(figsize=(8, 5), dpi=120)


def _save(fig, ax, path: str) -> None:
    import matplotlib.pyplot as plt

    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    try:
        fig.savefig(path)
    except OSError as exc:
        raise InputError(f"--plot: cannot write {path}: {exc.strerror}") from None
    finally:
        plt.close(fig)


def drag_label(vehicle, digits: int = 6) -> str:
    """'Cx = 0.990187', or 'Cd(Mach) x 2.4242' for a drag curve and its form factor."""
    if vehicle.drag_curve is not None:
        return f"Cd(Mach) × {vehicle.drag_form_factor:.{digits - 2}f}"
    return f"Cx = {vehicle.drag_coefficient:.{digits}f}"


def plot_table2(rows: list[Table2Row], path: str, drag: str) -> None:
    dv = [r.wind_deviation_mps for r in rows]
    fig, ax = _figure()
    ax.plot(dv, [r.uncorrected_m for r in rows], "-", color="tab:red", label="model, no correction")
    ax.plot(dv, [r.corrected_m for r in rows], "-", color="tab:blue", label="model, corrected")
    ax.plot(
        dv,
        [r.paper_uncorrected_m for r in rows],
        "o",
        color="tab:red",
        mfc="none",
        label="study, no correction",
    )
    ax.plot(
        dv,
        [r.paper_corrected_m for r in rows],
        "s",
        color="tab:blue",
        mfc="none",
        label="study, corrected",
    )
    ax.set_xlabel("ΔVw = actual − reference wind, m/s (positive: stronger headwind)")
    ax.set_ylabel("range, m")
    ax.set_title(f"Table 2: reference wind 10 m/s, γ0 = 0.785 rad, {drag}")
    ax.legend()
    _save(fig, ax, path)


def plot_model_error(results, path: str) -> None:
    """Corrected range vs wind deviation for every case (uncorrected dashed), each
    measured from its RM's range."""
    fig, ax = _figure()
    colours = ("black", "tab:green", "tab:olive", "tab:red", "tab:purple", "tab:blue")
    for result, colour in zip(results, colours, strict=False):
        dv = [r.wind_deviation_mps for r in result.rows]
        ref = result.reference_range_m
        ax.plot(
            dv,
            [r.corrected_m - ref for r in result.rows],
            "-o",
            ms=3,
            color=colour,
            label=result.case.label,
        )
        ax.plot(dv, [r.uncorrected_m - ref for r in result.rows], "--", lw=0.8, color=colour)
    ax.axhline(0.0, color="grey", lw=0.8)
    ax.set_xlabel("ΔVw = actual − reference wind, m/s (positive: stronger headwind)")
    ax.set_ylabel("range − the RM's range, m (dashed: no correction)")
    ax.set_title("What a wrong wind model costs the correction (Table 2 sweep)")
    ax.legend(fontsize=7)
    _save(fig, ax, path)


def fmt_m(value: float | None) -> str:
    return "—" if value is None or not math.isfinite(value) else f"{value:,.1f} m"


def plot_montecarlo(result, path: str) -> None:
    """Histograms of the range error, without and with correction."""
    edges = result.histogram_edges_m
    fig, ax = _figure()
    ax.stairs(
        result.uncorrected_counts,
        edges,
        fill=True,
        alpha=0.45,
        color="tab:red",
        label=f"no correction (σ {result.uncorrected.std_m:.1f} m)",
    )
    ax.stairs(
        result.corrected_counts,
        edges,
        fill=True,
        alpha=0.6,
        color="tab:blue",
        label=f"corrected (σ {result.corrected.std_m:.1f} m)",
    )
    ax.set_xlabel("range error vs the reference, m")
    ax.set_ylabel("cases")
    ax.set_title(f"Monte Carlo: {result.flights:,} cases, target {result.target_range_m:,.0f} m")
    ax.legend()
    _save(fig, ax, path)


def wind_label(constant: float | None, profile) -> str:
    """'12 m/s' for a constant wind, 'the profile (5 rows)' for one by height."""
    if constant is not None:
        return f"{constant:g} m/s"
    rows = len(profile[0]) if isinstance(profile, list) else None
    return f"the profile ({rows} rows)" if rows else "the profile"


def air_label(summary: dict) -> str:
    return (
        f"site {summary['site_altitude_m']:g} m, ground "
        f"{summary['ground_temperature_c']:.2f} °C, {summary['ground_pressure_hpa']:.2f} hPa"
    )


def plot_tuning_map(result, path: str, conditions: str) -> None:
    """The objective over the k x T map (log colours: it spans decades), the loops the
    search flew, the starting loop and the tuned one."""
    import numpy as np
    from matplotlib.colors import LogNorm

    fig, ax = _figure()
    values = np.array(result.map_objective_m).T  # rows: T, columns: k
    k, t = np.log(result.map_gains_rad_per_m), np.array(result.map_time_constants_s)
    # Each value fills its cell: edges halfway between the points (k's on the log scale).
    k_edges = np.exp(
        np.concatenate(
            [[1.5 * k[0] - 0.5 * k[1]], (k[1:] + k[:-1]) / 2, [1.5 * k[-1] - 0.5 * k[-2]]]
        )
    )
    t_edges = np.concatenate(
        [[max(1.5 * t[0] - 0.5 * t[1], 0.0)], (t[1:] + t[:-1]) / 2, [1.5 * t[-1] - 0.5 * t[-2]]]
    )  # (no T below 0)
    mesh = ax.pcolormesh(
        k_edges,
        t_edges,
        values,
        shading="flat",
        cmap="viridis",
        norm=LogNorm(vmin=max(values.min(), 1e-3), vmax=values.max()),
    )
    fig.colorbar(mesh, ax=ax, label=f"{result.objective} of the corrected range error, m")
    search = [c for c in result.candidates if c.phase == "search"]
    ax.plot(
        [c.gain_rad_per_m for c in search],
        [c.time_constant_s for c in search],
        ".",
        color="white",
        markersize=4,
        label="the search's loops",
    )
    for c, marker, label in ((result.baseline, "s", "starting loop"), (result.best, "*", "tuned")):
        ax.plot(
            c.gain_rad_per_m,
            c.time_constant_s,
            marker,
            color="red" if marker == "*" else "orange",
            markersize=12,
            label=f"{label}: {c.objective_m:.1f} m",
        )
    ax.set_xscale("log")
    ax.set_xlabel("k, rad/m")
    ax.set_ylabel("T, s")
    ax.set_title(
        f"{result.flights:,} cases, {conditions}, α limit {result.alpha_limit_rad:g} rad",
        fontsize=10,
    )
    ax.legend(loc="upper right", fontsize=8)
    _save(fig, ax, path)
