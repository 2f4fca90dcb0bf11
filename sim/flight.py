"""`simulate(config) -> FlightResult`: one flight from the launcher to impact."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import _dynamics as dyn
from ._dynamics import Rates
from ._integrator import (
    ErrorControl,
    IntegrationError,
    Segment,
    hermite,
    integrate,
    locate_crossing,
)
from ._series import HermiteKnots, TimeSeries, sample_times
from .config import FlightConfig
from .motor import MotorPiece
from .reference import ReferenceTrajectory
from .sensors import AltitudeSensor, IdealAltitudeSensor, IdealSpeedSensor, SpeedSensor

MAX_FLIGHT_TIME_S = 1_000.0
FIRST_STEP_S = 0.01
DEFAULT_SAMPLE_INTERVAL_S = 0.01

# Absolute error floors per state: V, gamma, x, y, x_sensed, alpha.
_ATOL = (1e-6, 1e-9, 1e-6, 1e-6, 1e-6, 1e-5)


@dataclass(frozen=True)
class FlightResult:
    """What a flight came to. `series` only when asked for (`simulate(..., series=True)`)."""

    config: FlightConfig
    range_m: float
    flight_time_s: float
    apogee_m: float
    max_speed_mps: float
    impact_speed_mps: float
    reference_range_m: float | None  # the reference model's range, when it was flown
    steps: int
    series: TimeSeries | None = None

    def summary(self) -> dict[str, Any]:
        """The machine-readable fields of `ocsbench simulate --json`."""
        return {
            "range_m": self.range_m,
            "flight_time_s": self.flight_time_s,
            "apogee_m": self.apogee_m,
            "max_speed_mps": self.max_speed_mps,
            "impact_speed_mps": self.impact_speed_mps,
            "reference_range_m": self.reference_range_m,
            **self.config.summary(),
            "steps": self.steps,
        }


def simulate(
    config: FlightConfig,
    *,
    series: bool = False,
    sample_interval_s: float = DEFAULT_SAMPLE_INTERVAL_S,
    reference: ReferenceTrajectory | None = None,
    speed_sensor: SpeedSensor | None = None,
    altitude_sensor: AltitudeSensor | None = None,
) -> FlightResult:
    """Fly `config` to impact.

    The reference model is flown first when the loop is engaged or a series is
    asked for (f_m and Delta are part of it); pass `reference` (from
    `fly_reference`) to reuse one across flights that share it, as a sweep does.
    """
    if not sample_interval_s > 0:
        raise ValueError(f"sample_interval_s must be > 0, got {sample_interval_s}")
    closed = config.correction or series
    # (the reference followed: set exactly when the loop is closed)
    followed: ReferenceTrajectory | None = None
    if closed:
        if reference is None:
            followed = fly_reference(config)
        elif not reference.matches(config):
            raise ValueError("reference: flown for another vehicle, pitch or reference wind")
        else:
            followed = reference
    speed_sensor = speed_sensor or IdealSpeedSensor()
    altitude_sensor = altitude_sensor or IdealAltitudeSensor()
    vehicle = config.vehicle
    relative = config.wind_model == "relative"
    wind, air = config.rocket_wind().law(), config.site.air()
    state = [vehicle.launch_speed_mps, config.pitch_rad, 0.0, 0.0]
    if followed is not None:
        state += [0.0, 0.0]  # x_sensed, alpha
        reference_f_m = followed.f_m

        def rates_for(piece: MotorPiece) -> Rates:
            return dyn.closed_loop_rates(
                vehicle,
                wind,
                config.loop,
                config.correction,
                reference_f_m,
                speed_sensor,
                altitude_sensor,
                piece,
                relative,
                air,
            )
    else:

        def rates_for(piece: MotorPiece) -> Rates:
            return dyn.ballistic_rates(vehicle, wind, piece, relative, air)

    segments = _fly(config, rates_for, state)
    impact = segments[-1].ys[-1]
    return FlightResult(
        config=config,
        range_m=impact[dyn.X],
        flight_time_s=segments[-1].ts[-1],
        apogee_m=_apogee(segments),
        max_speed_mps=max(y[dyn.V] for seg in segments for y in seg.ys),
        impact_speed_mps=impact[dyn.V],
        reference_range_m=None if followed is None else followed.range_m,
        steps=sum(len(seg.ts) - 1 for seg in segments),
        series=(
            _series(segments, sample_interval_s, followed, altitude_sensor)
            if series and followed is not None
            else None
        ),
    )


def fly_reference(config: FlightConfig) -> ReferenceTrajectory:
    """Fly the reference model of `config`: its reference wind, no correction."""
    ref = config.reference()
    vehicle = ref.vehicle
    relative = ref.wind_model == "relative"
    wind, air = ref.rocket_wind().law(), ref.site.air()

    def rates_for(piece: MotorPiece) -> Rates:
        return dyn.ballistic_rates(vehicle, wind, piece, relative, air)

    state = [vehicle.launch_speed_mps, ref.pitch_rad, 0.0, 0.0]
    return ReferenceTrajectory.from_segments(ref, _fly(ref, rates_for, state))


def _fly(
    config: FlightConfig, rates_for: Callable[[MotorPiece], Rates], state: list[float]
) -> list[Segment]:
    """Integrate each piece of the motor up to its end exactly (every knot of a thrust
    curve, the burnout), then coast to impact."""
    n = len(state)
    rtol = config.tolerance.rtol_for(config.vehicle, config.wind_profile)
    tol = ErrorControl(rtol, _ATOL[:n], config.tolerance.max_step_s)
    segments: list[Segment] = []
    t, h = 0.0, FIRST_STEP_S
    for piece in config.motor().pieces:
        t_end = min(piece.end_s, MAX_FLIGHT_TIME_S)
        seg = integrate(rates_for(piece), t, state, t_end, tol, h, (dyn.Y,))
        segments.append(seg)
        if seg.event is not None:  # on the ground (while burning: a very low gamma0)
            return segments
        t, state, h = seg.ts[-1], seg.ys[-1], max(seg.last_step, FIRST_STEP_S)
    raise IntegrationError(f"no impact within {MAX_FLIGHT_TIME_S:g} s of flight")


def _apogee(segments: list[Segment]) -> float:
    """Altitude where gamma falls through zero, from the Hermite interpolant."""
    for seg in segments:
        for i in range(len(seg.ts) - 1):
            (ta, ya, fa), (tb, yb, fb) = ((seg.ts[j], seg.ys[j], seg.fs[j]) for j in (i, i + 1))
            if ya[dyn.GAMMA] > 0.0 >= yb[dyn.GAMMA]:
                g = dyn.GAMMA
                t_top = locate_crossing(ta, ya[g], fa[g], tb, yb[g], fb[g])
                return hermite(ta, ya[dyn.Y], fa[dyn.Y], tb, yb[dyn.Y], fb[dyn.Y], t_top)
    return max(y[dyn.Y] for seg in segments for y in seg.ys)


def _series(
    segments: list[Segment],
    interval_s: float,
    reference: ReferenceTrajectory,
    altitude_sensor: AltitudeSensor,
) -> TimeSeries:
    knots = HermiteKnots.from_segments(segments)
    t = sample_times(knots.start, knots.end, interval_s)
    s = knots(t)
    y_sensed = np.array([altitude_sensor.measure(ti, yi) for ti, yi in zip(t, s[:, dyn.Y])])
    f = np.hypot(s[:, dyn.X_SENSED], y_sensed)
    x_m, y_m = reference.positions(t)
    f_m = reference.f_m_series(t)
    return TimeSeries(
        t=t,
        x=s[:, dyn.X],
        y=s[:, dyn.Y],
        v=s[:, dyn.V],
        gamma=s[:, dyn.GAMMA],
        alpha=s[:, dyn.ALPHA],
        x_reference=x_m,
        y_reference=y_m,
        f_rocket=f,
        f_reference=f_m,
        delta=f - f_m,
    )
