"""The vehicle: the study's Table 1 plus the two coefficients it does not publish.

`drag_coefficient` is calibrated (see `sim.calibration` and the manual's model page): the
value below is what `calibrate_drag()` finds for the default vehicle, and the
test suite fails if it drifts from a fresh calibration. `lift_slope_per_rad`
is a design choice, documented in the manual (the model).
"""

from __future__ import annotations

import math
from typing import Any

from pydantic import BaseModel, ConfigDict, Field, model_validator

from . import bounds as b
from ._types import Real
from .motor import (
    DragCurve,
    Motor,
    Table,
    ThrustCurve,
    constant_motor,
    curve_motor,
    drag_table,
    scaled_points,
)

# Found by `ocsbench calibrate` (gamma0 = 0.785 rad, 10 m/s headwind -> 11,740 m).
CALIBRATED_DRAG_COEFFICIENT = 0.9901874

# Fields earlier versions had: rigid-body data (inertias, spin) for a 6-DOF model,
# which the point-mass model never read.
RETIRED_FIELDS = ("inertia_launch_kgm2", "inertia_burnout_kgm2", "spin_rate_radps")


class Vehicle(BaseModel):
    """A rocket as the point-mass model sees it; defaults are the study's Table 1."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    name: str = Field("122 mm unguided rocket (study, Table 1)", max_length=200)
    mass_kg: Real = b.MASS_KG.field(66.0, description="mass at launch")
    fuel_mass_kg: Real = b.FUEL_MASS_KG.field(20.5, description="propellant burnt, < mass_kg")
    burn_time_s: Real | None = b.BURN_TIME_S.field(1.67, description="absent with a thrust_curve")
    thrust_n: Real | None = b.THRUST_N.field(
        23_600.0, description="constant while burning; absent with a thrust_curve"
    )
    thrust_curve: ThrustCurve | None = Field(
        None, description="thrust against time from the launcher's exit; None: thrust_n"
    )
    charge_temperature_coefficient_per_k: Real = b.CHARGE_TEMPERATURE_COEFFICIENT_PER_K.field(
        0.0, description="c: the motor runs s = 1 + c (T_c - T_ref) times faster"
    )
    charge_reference_temperature_c: Real = b.CHARGE_REFERENCE_TEMPERATURE_C.field(
        15.0, description="T_ref: the charge temperature the thrust data are for"
    )
    caliber_m: Real = b.CALIBER_M.field(0.122)
    length_m: Real = b.LENGTH_M.field(2.87)
    launch_speed_mps: Real = b.LAUNCH_SPEED_MPS.field(26.7, description="leaving the launcher")
    drag_coefficient: Real | None = b.DRAG_COEFFICIENT.field(
        CALIBRATED_DRAG_COEFFICIENT, description="Cx; absent with a drag_curve"
    )
    drag_curve: DragCurve | None = Field(
        None, description="Cd against Mach; None: drag_coefficient"
    )
    drag_form_factor: Real = b.DRAG_FORM_FACTOR.field(1.0, description="scales the drag_curve")
    lift_slope_per_rad: Real = b.LIFT_SLOPE_PER_RAD.field(
        10.0, description="C_L_alpha on the caliber area"
    )

    @model_validator(mode="before")
    @classmethod
    def _without_retired_fields(cls, data: Any) -> Any:
        """A vehicle stored by an earlier version is read without what it no longer has
        (a vehicle file's reader says so first: app.vehicle_file)."""
        if isinstance(data, dict) and any(name in data for name in RETIRED_FIELDS):
            data = {k: v for k, v in data.items() if k not in RETIRED_FIELDS}
        return data

    @model_validator(mode="before")
    @classmethod
    def _a_curve_or_its_constants(cls, data: Any) -> Any:
        """A curve replaces its constants: given both is an error naming them, and
        with a curve the constants are None (no stale default to read)."""
        if not isinstance(data, dict):
            return data
        data = dict(data)
        for curve, constants in (
            ("thrust_curve", ("thrust_n", "burn_time_s")),
            ("drag_curve", ("drag_coefficient",)),
        ):
            if data.get(curve) is None:
                for name in constants:
                    if name in data and data[name] is None:
                        raise ValueError(f"{name}: required without a {curve}")
                continue
            given = [name for name in constants if data.get(name) is not None]
            if given:
                raise ValueError(f"{', '.join(given)}: must be absent with a {curve}")
            data.update(dict.fromkeys(constants))
        return data

    @model_validator(mode="after")
    def _a_rocket_that_can_fly(self) -> Vehicle:
        if self.drag_curve is None and self.drag_form_factor != 1.0:
            raise ValueError(
                "drag_form_factor: scales a drag_curve; with a constant "
                "drag_coefficient it must be 1 (absent)"
            )
        field = "thrust_curve" if self.thrust_curve else "thrust_n"
        problem = b.vehicle_problem(self.mass_kg, self.fuel_mass_kg, self.impulse_ns, field)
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
    def impulse_ns(self) -> float:
        if self.thrust_curve is not None:
            return self.thrust_curve.impulse_ns
        thrust, burn = self._constant_motor()
        return thrust * burn

    def _constant_motor(self) -> tuple[float, float]:
        """(T0, t_b) of a vehicle without a thrust curve (its rule: it has both)."""
        if self.thrust_n is None or self.burn_time_s is None:
            raise ValueError("thrust_n, burn_time_s: required without a thrust_curve")
        return self.thrust_n, self.burn_time_s

    def charge_scale(self, charge_temperature_c: float | None) -> float:
        """s = 1 + c (T_c - T_ref); 1 when no charge temperature is given."""
        if charge_temperature_c is None:
            return 1.0
        delta = charge_temperature_c - self.charge_reference_temperature_c
        return 1.0 + self.charge_temperature_coefficient_per_k * delta

    def motor(self, charge_temperature_c: float | None = None) -> Motor:
        """The motor's pieces at a charge temperature. Constant: T = T0 while t < burn
        time (the study's text swaps the inequality: a typo), the mass linear."""
        scale = self.charge_scale(charge_temperature_c)
        if self.thrust_curve is not None:
            return curve_motor(self.mass_kg, self.fuel_mass_kg, self.thrust_curve, scale)
        return constant_motor(self.mass_kg, self.fuel_mass_kg, *self._constant_motor(), scale)

    def thrust_points(
        self, charge_temperature_c: float | None = None
    ) -> tuple[list[float], list[float]]:
        """(times, thrusts) of the motor at a charge temperature: a curve's points, or the
        constant motor's two, (0, T0) and (t_b, T0), scaled as `motor` scales them."""
        scale = self.charge_scale(charge_temperature_c)
        if self.thrust_curve is None:
            thrust, burn = self._constant_motor()
            return scaled_points([0.0, burn], [thrust] * 2, scale)
        return scaled_points(self.thrust_curve.times_s, self.thrust_curve.thrusts_n, scale)

    def drag_table(self) -> Table | None:
        """S * form factor * Cd(Mach) as a lookup; None for a constant Cx."""
        if self.drag_curve is None:
            return None
        curve = self.drag_curve
        scale = self.reference_area_m2 * self.drag_form_factor
        return drag_table(curve.mach, curve.drag_coefficients, scale)

    @property
    def drag_area_m2(self) -> float:
        """S * Cx of a constant drag (0 with a curve: the table gives it)."""
        cx = self.drag_coefficient
        return 0.0 if cx is None else self.reference_area_m2 * cx
