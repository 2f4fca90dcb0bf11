"""From an API request to a flight and back: the work behind /simulate and /runs."""

from __future__ import annotations

from typing import Any

import numpy as np

from device.hil import fly_lockstep
from sim import (
    TABLE2_PITCH_RAD,
    TABLE2_REFERENCE_WIND_MPS,
    CorrectionLoop,
    FlightConfig,
    FlightResult,
    PitchSolution,
    Site,
    TimeSeries,
    Vehicle,
    simulate,
    table2,
)
from sim.config import DEFAULT_PITCH_RAD

from .launch import Launch, checked_charge, flight_of, launch_vehicle, loop_of, solved_pitch
from .schemas import FlightRequest, _Targeted

TRAJECTORY_POINTS = 500  # decimated series in a /simulate answer
SERIES_INTERVAL_S = 0.05  # stored with a run: 20 samples per second of flight


def flight_config(request: FlightRequest, vehicle: Vehicle, loop: CorrectionLoop) -> FlightConfig:
    """The flight a request asks for. A target range is turned into gamma0 on the
    low branch, in the reference wind and the reference model's wind model: the angle
    is set before launch, from the forecast."""
    vehicle = launch_vehicle(request, vehicle)
    checked_charge(request.charge_temperature_c, vehicle)
    if request.range_m is not None:
        pitch = solved_pitch(request, vehicle)
    else:
        pitch = DEFAULT_PITCH_RAD if request.pitch_rad is None else request.pitch_rad
    return flight_of(request, vehicle, pitch, loop_of(request, loop), correction=request.correction)


def summary(result: FlightResult, request: _Targeted) -> dict[str, Any]:
    return {**result.summary(), **against_target(result.range_m, request.target)}


def against_target(range_m: float, target: float | None) -> dict[str, float | None]:
    """A flight's target and its range's miss (both None without a target)."""
    return {"target_range_m": target, "range_error_m": None if target is None else range_m - target}


def series_columns(series: TimeSeries, step: int = 1) -> dict[str, list[float]]:
    """Columns as lists, every `step`-th sample and always the last (the impact)."""
    index = np.arange(0, len(series), step)
    if index[-1] != len(series) - 1:
        index = np.append(index, len(series) - 1)
    return {name: column[index].tolist() for name, column in series.columns().items()}


def simulate_request(
    request: FlightRequest, vehicle: Vehicle, loop: CorrectionLoop
) -> dict[str, Any]:
    config = flight_config(request, vehicle, loop)
    result = simulate(config, series=True)
    series = result.series
    assert series is not None  # (series=True)
    step = max(1, len(series) // TRAJECTORY_POINTS)
    return {**summary(result, request), "trajectory": series_columns(series, step)}


def run_flight(launch: Launch) -> tuple[dict[str, Any], dict[str, list[float]]]:
    """A run's work: (summary, series every SERIES_INTERVAL_S). Runs in a worker."""
    result = simulate(launch.flight(), series=True, sample_interval_s=SERIES_INTERVAL_S)
    series = result.series
    assert series is not None  # (series=True)
    return summary(result, launch.inputs), series_columns(series)


def pitch_document(
    s: PitchSolution,
    wind_model: str | None = None,
    charge_temperature_c: float | None = None,
    site: Site | None = None,
) -> dict[str, Any]:
    """`ocsbench pitch --json` and POST /pitch. `wind_model`: the rocket's, when it is
    not the reference model's (which gamma0 is solved under: `s.wind_model`)."""
    return {
        "charge_temperature_c": charge_temperature_c,
        **(site or Site()).summary(),
        "pitch_rad": s.pitch_rad,
        "pitch_deg": s.pitch_deg,
        "range_m": s.range_m,
        "target_range_m": s.target_range_m,
        "max_range_m": s.max_range_m,
        "max_range_pitch_rad": s.max_range_pitch_rad,
        "wind_mps": s.wind_mps,
        "wind_model": wind_model or s.wind_model,
        "reference_wind_model": s.wind_model,
    }


def table2_document(
    vehicle: Vehicle, rows=None, base: FlightConfig | None = None
) -> dict[str, Any]:
    """`ocsbench table2 --json` and GET /table2. `base`: the wind models (and vehicle)
    the sweep flew, when `rows` are given."""
    base = base or FlightConfig(vehicle=vehicle)
    rows = rows if rows is not None else table2(base)
    profile = base.reference_wind_profile  # (the sweep's reference: a profile, or 10 m/s)
    return {
        "reference_wind_mps": None if profile is not None else TABLE2_REFERENCE_WIND_MPS,
        "reference_wind_profile": None
        if profile is None
        else [list(profile.altitudes_m), list(profile.winds_mps)],
        **base.site.summary(),
        "loop": base.loop.model_dump(),
        "pitch_rad": TABLE2_PITCH_RAD,
        **base.wind_models(),
        "drag_coefficient": vehicle.drag_coefficient,
        "rows": [
            {
                "wind_deviation_mps": r.wind_deviation_mps,
                "uncorrected_m": r.uncorrected_m,
                "corrected_m": r.corrected_m,
                "paper_uncorrected_m": r.paper_uncorrected_m,
                "paper_corrected_m": r.paper_corrected_m,
            }
            for r in rows
        ],
    }


def run_hil_flight(launch: Launch, unit, run_id: int) -> tuple[dict, dict]:
    """A run with the unit's RM in the loop: summary (with the timing report) and
    series every SERIES_INTERVAL_S, in the same columns as a simulated run. The
    unit flies the launch's own block (its target and sample period), so a HIL run
    of the set the unit holds leaves it unchanged; any other set is pushed back
    afterwards (app.unit.UnitTracker.changing)."""
    config = launch.flight().model_copy(update={"correction": True})
    period = launch.values["sample_period_s"]
    every = max(1, round(SERIES_INTERVAL_S / period))
    result = unit.changing(
        lambda client: fly_lockstep(
            client,
            config,
            None if config.wind_profile is not None else [config.wind_mps],
            period_s=period,
            record_every=every,
            block=launch.values,
        ),
        f"HIL run {run_id} pushed its own set",
    )
    series = result.series
    target = launch.target_range_m
    out = {
        "range_m": result.range_m[0],
        "flight_time_s": result.landing_time_s[0],
        "apogee_m": max(series["y"]),
        "max_speed_mps": max(series["v"]),
        "impact_speed_mps": series["v"][-1],
        "reference_range_m": result.reference_range_m,
        **config.summary(),
        "hil": True,
        "timing": result.timing,
        **against_target(result.range_m[0], target),
    }
    return out, series
