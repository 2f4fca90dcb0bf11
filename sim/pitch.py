"""Launch angle for a target range: the low-angle solution of range(gamma0) = target.

Range rises with gamma0 up to the maximum-range angle and falls beyond it; two
angles reach every shorter range. The launcher uses the low one (shorter flight,
less wind exposure), so the root is bracketed between a minimum angle and the
maximum-range angle, where range is monotone.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq, minimize_scalar

from ._equations import WindModel
from .bounds import PITCH_RAD, RANGE_M
from .config import DEFAULT_WIND_MPS, FlightConfig, Tolerance
from .flight import simulate
from .vehicle import Vehicle
from .weather import Site, WindProfile

MIN_PITCH_RAD = PITCH_RAD.low  # the launcher's limits bound the search
MAX_PITCH_RAD = PITCH_RAD.high
RANGE_TOLERANCE_M = 1.0
GRID_POINTS = 13  # the relative model's first look at the range curve, 6.6 deg apart


class UnreachableRangeError(ValueError):
    """The target range is outside what the vehicle reaches on the low branch: `field`
    says which input is at fault ("range_m", or the wind: "wind_mps", "wind_profile"),
    `reason` what, without the field's name."""

    def __init__(
        self, field: str, reason: str, max_range_m: float, max_range_pitch_rad: float
    ) -> None:
        super().__init__(f"{field}: {reason}")
        self.field, self.reason = field, reason
        self.max_range_m = max_range_m
        self.max_range_pitch_rad = max_range_pitch_rad


@dataclass(frozen=True)
class MaxRange:
    range_m: float
    pitch_rad: float


@dataclass(frozen=True)
class PitchSolution:
    pitch_rad: float
    range_m: float  # range flown at pitch_rad (within RANGE_TOLERANCE_M of the target)
    target_range_m: float
    max_range_m: float
    max_range_pitch_rad: float
    wind_mps: float | None  # None: a profile was flown
    wind_model: WindModel = "study"

    @property
    def pitch_deg(self) -> float:
        return math.degrees(self.pitch_rad)


def _range_at(base: FlightConfig, pitch: float) -> float:
    return simulate(base.model_copy(update={"pitch_rad": pitch})).range_m


def max_range(
    wind_mps: float | None,
    vehicle: Vehicle | None = None,
    tolerance: Tolerance | None = None,
    wind_model: WindModel = "study",
    charge_temperature_c: float | None = None,
    *,
    site: Site | None = None,
    wind_profile: WindProfile | None = None,
) -> MaxRange:
    """The longest uncorrected range in this wind (or `wind_profile`) and the angle that
    flies it."""
    base = _base(wind_mps, vehicle, wind_model, charge_temperature_c, site, wind_profile)
    if tolerance is not None:
        base = base.model_copy(update={"tolerance": tolerance})
    low, high = MIN_PITCH_RAD, MAX_PITCH_RAD
    if wind_model == "relative":
        # Weathercocking can give the range curve more than one peak (a tailwind
        # stronger than the launch's horizontal speed turns a low launch back
        # upwind): bracket the highest on a grid first.
        grid = np.linspace(low, high, GRID_POINTS)
        best_index = int(np.argmax([_range_at(base, g) for g in grid]))
        low, high = grid[max(best_index - 1, 0)], grid[min(best_index + 1, GRID_POINTS - 1)]
    best = minimize_scalar(
        lambda g: -_range_at(base, g),
        bounds=(low, high),
        method="bounded",
        options={"xatol": 1e-5},
    )
    return MaxRange(range_m=float(-best.fun), pitch_rad=float(best.x))


def solve_pitch(
    range_m: float,
    wind_mps: float | None,
    vehicle: Vehicle | None = None,
    tolerance: Tolerance | None = None,
    wind_model: WindModel = "study",
    charge_temperature_c: float | None = None,
    *,
    site: Site | None = None,
    wind_profile: WindProfile | None = None,
) -> PitchSolution:
    """gamma0 on the low branch that flies `range_m` (uncorrected) in `wind_mps` (or
    `wind_profile`) under `wind_model` with the charge at `charge_temperature_c` in the
    `site`'s air (for a launch: the reference model's wind and wind model)."""
    if not RANGE_M.accepts(range_m):
        raise ValueError(f"range_m: {RANGE_M.refusal(f'{range_m:g}')}")
    base = _base(wind_mps, vehicle, wind_model, charge_temperature_c, site, wind_profile)
    if tolerance is not None:
        base = base.model_copy(update={"tolerance": tolerance})
    top = max_range(
        wind_mps,
        base.vehicle,
        base.tolerance,
        wind_model,
        charge_temperature_c,
        site=base.site,
        wind_profile=wind_profile,
    )
    in_wind = "the wind profile" if wind_profile is not None else f"a {wind_mps:g} m/s wind"
    where = (
        f"{top.range_m:.0f} m at {top.pitch_rad:.4f} rad ({math.degrees(top.pitch_rad):.2f} deg)"
    )
    if top.range_m <= 0.0:
        raise UnreachableRangeError(
            "wind_profile" if wind_profile is not None else "wind_mps",
            f"no launch angle flies downrange in {in_wind} under the "
            f"{wind_model} wind model: the rocket weathercocks back upwind (the manual, "
            "'Wind models')",
            top.range_m,
            top.pitch_rad,
        )
    if range_m > top.range_m:
        raise UnreachableRangeError(
            "range_m",
            f"{range_m:.0f} m is beyond reach in {in_wind}; the maximum is {where}",
            top.range_m,
            top.pitch_rad,
        )
    shortest = _range_at(base, MIN_PITCH_RAD)
    if range_m < shortest:
        raise UnreachableRangeError(
            "range_m",
            f"{range_m:.0f} m is shorter than the {shortest:.0f} m flown at the "
            f"lowest launch angle ({math.degrees(MIN_PITCH_RAD):g} deg); "
            f"reachable: {shortest:.0f} m to {where}",
            top.range_m,
            top.pitch_rad,
        )
    pitch = brentq(lambda g: _range_at(base, g) - range_m, MIN_PITCH_RAD, top.pitch_rad, xtol=1e-10)
    return PitchSolution(
        pitch_rad=pitch,
        range_m=_range_at(base, pitch),
        target_range_m=range_m,
        max_range_m=top.range_m,
        max_range_pitch_rad=top.pitch_rad,
        wind_mps=None if wind_profile is not None else wind_mps,
        wind_model=wind_model,
    )


def _base(
    wind_mps: float | None,
    vehicle: Vehicle | None,
    wind_model: WindModel,
    charge_temperature_c: float | None,
    site: Site | None,
    wind_profile: WindProfile | None,
) -> FlightConfig:
    if wind_mps is None:  # (a profile flies: the constant is not flown)
        wind_mps = DEFAULT_WIND_MPS
    return FlightConfig(
        vehicle=vehicle or Vehicle(),
        wind_mps=wind_mps,
        wind_model=wind_model,
        charge_temperature_c=charge_temperature_c,
        site=site or Site(),
        wind_profile=wind_profile,
    )
