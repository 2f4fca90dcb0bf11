"""Calibrating the drag coefficient to the study's one published flight.

The study gives no Cx. It gives one uncorrected flight: gamma0 = 0.785 rad into
a 10 m/s headwind lands at 11,740 m. Range falls monotonically with Cx, so the
constant Cx that reproduces it is a one-dimensional root, found by Brent's
method on the range error. A vehicle with a drag curve keeps the curve's shape:
its `drag_form_factor` is the root instead.
"""

from __future__ import annotations

from dataclasses import dataclass

from scipy.optimize import brentq

from . import bounds as b
from ._equations import WindModel
from .config import FlightConfig
from .flight import simulate
from .vehicle import Vehicle
from .weather import Site

CALIBRATION_PITCH_RAD = 0.785
CALIBRATION_WIND_MPS = 10.0
CALIBRATION_RANGE_M = 11_740.0
_BRACKET = (0.01, 10.0)


@dataclass(frozen=True)
class Calibration:
    parameter: str  # "drag_coefficient", or "drag_form_factor" for a drag curve
    value: float
    range_m: float  # the calibration flight's range with that coefficient
    target_range_m: float
    pitch_rad: float
    wind_mps: float
    flights: int
    wind_model: WindModel = "study"

    @property
    def drag_coefficient(self) -> float | None:
        return self.value if self.parameter == "drag_coefficient" else None

    @property
    def drag_form_factor(self) -> float | None:
        return self.value if self.parameter == "drag_form_factor" else None


def drag_parameter(vehicle: Vehicle) -> str:
    """The one number a calibration fits: Cx, or a drag curve's form factor."""
    return "drag_form_factor" if vehicle.drag_curve is not None else "drag_coefficient"


def calibrate_drag(
    vehicle: Vehicle | None = None,
    *,
    target_range_m: float = CALIBRATION_RANGE_M,
    pitch_rad: float = CALIBRATION_PITCH_RAD,
    wind_mps: float = CALIBRATION_WIND_MPS,
    wind_model: WindModel = "study",
    charge_temperature_c: float | None = None,
    site: Site | None = None,
    xtol: float = 1e-12,
) -> Calibration:
    """The constant drag coefficient (or a drag curve's form factor) that flies
    `vehicle` to `target_range_m` under `wind_model` (in the `site`'s air: a
    calibration flight of one's own, flown somewhere)."""
    base = FlightConfig(
        vehicle=vehicle or Vehicle(),
        pitch_rad=pitch_rad,
        wind_mps=wind_mps,
        wind_model=wind_model,
        charge_temperature_c=charge_temperature_c,
        site=site or Site(),
    )
    parameter = drag_parameter(base.vehicle)
    curve = parameter == "drag_form_factor"
    flights = 0

    def range_error(value: float) -> float:
        nonlocal flights
        flights += 1
        vehicle = base.vehicle.model_copy(update={parameter: value})
        return simulate(base.model_copy(update={"vehicle": vehicle})).range_m - target_range_m

    lo, hi = (b.DRAG_FORM_FACTOR.low, b.DRAG_FORM_FACTOR.high) if curve else _BRACKET
    if range_error(lo) < 0 or range_error(hi) > 0:
        what = "a drag form factor" if curve else "a drag coefficient"
        raise ValueError(
            f"target_range_m: {target_range_m:g} m is not reachable with {what} "
            f"in [{lo:g}, {hi:g}] for this vehicle, pitch and wind"
        )
    value = brentq(range_error, lo, hi, xtol=xtol)
    return Calibration(
        parameter=parameter,
        value=value,
        range_m=range_error(value) + target_range_m,
        target_range_m=target_range_m,
        pitch_rad=pitch_rad,
        wind_mps=wind_mps,
        flights=flights,
        wind_model=wind_model,
    )
