"""Calibrating the drag coefficient to the study's one published flight.

The study gives no Cx. It gives one uncorrected flight: gamma0 = 0.785 rad into
a 10 m/s headwind lands at 11,740 m. Range falls monotonically with Cx, so the
constant Cx that reproduces it is a one-dimensional root, found by Brent's
method on the range error.
"""

from __future__ import annotations

from dataclasses import dataclass

from scipy.optimize import brentq

from ._equations import WindModel
from .config import FlightConfig
from .flight import simulate
from .vehicle import Vehicle

CALIBRATION_PITCH_RAD = 0.785
CALIBRATION_WIND_MPS = 10.0
CALIBRATION_RANGE_M = 11_740.0
_BRACKET = (0.01, 10.0)


@dataclass(frozen=True)
class Calibration:
    drag_coefficient: float
    range_m: float  # the calibration flight's range with that coefficient
    target_range_m: float
    pitch_rad: float
    wind_mps: float
    flights: int
    wind_model: WindModel = "study"


def calibrate_drag(
    vehicle: Vehicle | None = None,
    *,
    target_range_m: float = CALIBRATION_RANGE_M,
    pitch_rad: float = CALIBRATION_PITCH_RAD,
    wind_mps: float = CALIBRATION_WIND_MPS,
    wind_model: WindModel = "study",
    xtol: float = 1e-12,
) -> Calibration:
    """The constant drag coefficient that flies `vehicle` to `target_range_m` under
    `wind_model`."""
    base = FlightConfig(
        vehicle=vehicle or Vehicle(), pitch_rad=pitch_rad, wind_mps=wind_mps, wind_model=wind_model
    )
    flights = 0

    def range_error(cx: float) -> float:
        nonlocal flights
        flights += 1
        vehicle_cx = base.vehicle.model_copy(update={"drag_coefficient": cx})
        return simulate(base.model_copy(update={"vehicle": vehicle_cx})).range_m - target_range_m

    lo, hi = _BRACKET
    if range_error(lo) < 0 or range_error(hi) > 0:
        raise ValueError(
            f"target_range_m: {target_range_m:g} m is not reachable with a drag coefficient "
            f"in [{lo:g}, {hi:g}] for this vehicle, pitch and wind"
        )
    cx = brentq(range_error, lo, hi, xtol=xtol)
    return Calibration(
        drag_coefficient=cx,
        range_m=range_error(cx) + target_range_m,
        target_range_m=target_range_m,
        pitch_rad=pitch_rad,
        wind_mps=wind_mps,
        flights=flights,
        wind_model=wind_model,
    )
