"""The vehicle: the study's Table 1 plus the two coefficients it does not publish.

`drag_coefficient` is calibrated (see `sim.calibration` and the README): the
value below is what `calibrate_drag()` finds for the default vehicle, and the
test suite fails if it drifts from a fresh calibration. `lift_slope_per_rad`
is a design choice, documented in the README.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from pydantic import BaseModel, ConfigDict, Field, model_validator

from . import bounds as b
from ._types import Real

# Found by `ocsbench calibrate` (gamma0 = 0.785 rad, 10 m/s headwind -> 11,740 m).
CALIBRATED_DRAG_COEFFICIENT = 0.9901874

Vector3 = tuple[Real, Real, Real]


@dataclass(frozen=True)
class MotorPiece:
    """The motor over one smooth piece of the flight (burning, or burnt out): the
    thrust and the mass law every flight uses. The integrators fly each piece
    separately, so no right-hand side has a jump in time."""

    thrust_n: float
    mass0_kg: float  # the linear law's mass at t = 0
    flow_kgps: float

    def mass(self, t):
        """m(t) within this piece (t a float or an array)."""
        return self.mass0_kg - self.flow_kgps * t


class Vehicle(BaseModel):
    """A rocket as the point-mass model sees it; defaults are the study's Table 1."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    name: str = Field("122 mm unguided rocket (study, Table 1)", max_length=200)
    mass_kg: Real = b.MASS_KG.field(66.0, description="mass at launch")
    fuel_mass_kg: Real = b.FUEL_MASS_KG.field(20.5, description="propellant burnt, < mass_kg")
    burn_time_s: Real = b.BURN_TIME_S.field(1.67)
    thrust_n: Real = b.THRUST_N.field(23_600.0, description="constant while burning")
    caliber_m: Real = b.CALIBER_M.field(0.122)
    length_m: Real = b.LENGTH_M.field(2.87)
    launch_speed_mps: Real = b.LAUNCH_SPEED_MPS.field(26.7, description="leaving the launcher")
    drag_coefficient: Real = b.DRAG_COEFFICIENT.field(CALIBRATED_DRAG_COEFFICIENT)
    lift_slope_per_rad: Real = b.LIFT_SLOPE_PER_RAD.field(
        10.0, description="C_L_alpha on the caliber area"
    )
    # Rigid-body data, kept for a later 6-DOF model; the point-mass model ignores them.
    inertia_launch_kgm2: Vector3 = Field((0.1499, 41.58, 41.58), description="Jxx, Jyy, Jzz")
    inertia_burnout_kgm2: Vector3 = Field((0.1238, 33.83, 33.83), description="Jxx, Jyy, Jzz")
    spin_rate_radps: Vector3 = Field((37.0, 0.0, 0.0), description="initial body rates")

    @model_validator(mode="after")
    def _a_rocket_that_can_fly(self) -> Vehicle:
        problem = b.vehicle_problem(
            self.mass_kg, self.fuel_mass_kg, self.thrust_n, self.burn_time_s
        )
        if problem:
            raise ValueError(problem)
        return self

    @property
    def reference_area_m2(self) -> float:
        """Cross-section S = pi d^2 / 4, the reference area of both coefficients."""
        return math.pi * self.caliber_m**2 / 4.0

    @property
    def burnout_mass_kg(self) -> float:
        return self.mass_kg - self.fuel_mass_kg

    @property
    def mass_flow_kgps(self) -> float:
        return self.fuel_mass_kg / self.burn_time_s

    def motor(self, burning: bool) -> MotorPiece:
        """T0 and the linear mass loss while burning; no thrust and the dry mass after."""
        if burning:
            return MotorPiece(self.thrust_n, self.mass_kg, self.mass_flow_kgps)
        return MotorPiece(0.0, self.burnout_mass_kg, 0.0)

    def burning_at(self, t: float) -> bool:
        """T = T0 while t < burn time (the study's text swaps the inequality: a typo)."""
        return t < self.burn_time_s

    def mass_at(self, t: float) -> float:
        return self.motor(self.burning_at(t)).mass(t)

    def thrust_at(self, t: float) -> float:
        return self.motor(self.burning_at(t)).thrust_n
