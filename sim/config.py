"""What a flight is asked to be: the value passed to `simulate`."""

from __future__ import annotations

import math
from typing import TypedDict

from pydantic import BaseModel, ConfigDict, Field, model_validator

from . import bounds as b
from ._equations import WindModel
from ._types import Flag, Real
from .correction import CorrectionLoop
from .motor import Motor
from .vehicle import Vehicle
from .weather import Site, WindProfile

DEFAULT_PITCH_RAD = 0.785
DEFAULT_WIND_MPS = 10.0


# A drag curve's rows are kinks of the right-hand side (Cd's slope jumps as the Mach
# number crosses a row; a wind profile's rows too, as the height does): a step across
# one loses the 5(4) pair's order, and at 1e-7 the range was up to 9 cm off an
# independent solver (app/examples/cd-122mm.csv); at 1e-9 within 6 mm, for about twice
# the steps (tests/sim/test_curves.py).
KINKED_RTOL = 1e-9


class Winds(TypedDict):
    """Both winds as every answer names them: a constant (None with a profile), or a
    profile's rows ([heights m, winds m/s]; None with a constant)."""

    wind_mps: float | None
    reference_wind_mps: float | None
    wind_profile: list[list[float]] | None
    reference_wind_profile: list[list[float]] | None


class Tolerance(BaseModel):
    """Integrator accuracy. The defaults keep the range within ~1 mm of the
    converged value (see tests/sim/test_convergence.py); with a drag curve the
    relative tolerance is at most KINKED_RTOL."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    rtol: Real = b.Bound(1e-13, 1e-3).field(1e-7)
    max_step_s: Real = b.Bound(0, 60, "s", low_open=True).field(2.0)

    def rtol_for(self, vehicle: Vehicle, wind: WindProfile | None = None) -> float:
        """`wind`: the profile flown (its rows are kinks too unless it is constant)."""
        kinked = vehicle.drag_curve is not None or (wind is not None and wind.constant_mps is None)
        return min(self.rtol, KINKED_RTOL) if kinked else self.rtol


class FlightConfig(BaseModel):
    """One flight: vehicle, launch angle, actual and reference wind, loop on/off."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    vehicle: Vehicle = Field(default_factory=Vehicle)
    reference_vehicle: Vehicle | None = Field(
        None,
        description="the vehicle the reference model flies; None: the rocket's (a study "
        "of a mis-estimated rocket gives the RM another, e.g. another Cx)",
    )
    pitch_rad: Real = b.PITCH_RAD.field(DEFAULT_PITCH_RAD, description="gamma0")
    wind_mps: Real = b.WIND_MPS.field(DEFAULT_WIND_MPS, description="actual, > 0 headwind")
    reference_wind_mps: Real | None = b.WIND_MPS.field(
        None, description="the reference model's wind; None: the actual wind"
    )
    wind_profile: WindProfile | None = Field(
        None, description="the actual wind against height; when given, wind_mps is not flown"
    )
    reference_wind_profile: WindProfile | None = Field(
        None,
        description="the RM's wind against height (the forecast); None: reference_wind_mps "
        "when given, else the actual wind",
    )
    site: Site = Field(default_factory=Site, description="the launch site's air")
    wind_model: WindModel = Field(
        "study", description="the rocket's: 'study' (the study's equations) or 'relative'"
    )
    reference_wind_model: WindModel | None = Field(
        None, description="the reference model's; None: the rocket's"
    )
    charge_temperature_c: Real | None = b.CHARGE_TEMPERATURE_C.field(
        None, description="the propellant's temperature; None: the vehicle's reference"
    )
    correction: Flag = False
    loop: CorrectionLoop = Field(default_factory=CorrectionLoop)
    tolerance: Tolerance = Field(default_factory=Tolerance)

    @model_validator(mode="after")
    def _a_motor_that_burns(self) -> FlightConfig:
        if self.charge_temperature_c is None:  # the vehicles' own motors: checked by Vehicle
            return self
        for vehicle in (self.vehicle, self.reference_vehicle or self.vehicle):
            scale = vehicle.charge_scale(self.charge_temperature_c)
            if not b.CHARGE_SCALE.accepts(scale):
                raise ValueError(
                    f"charge_temperature_c: {self.charge_temperature_c:g} °C makes the motor "
                    f"burn {scale:g} times as fast; allowed {b.CHARGE_SCALE.allowed()}"
                )
            # The scaled motor must still be one a vehicle may have (and the unit holds).
            motor = vehicle.motor(self.charge_temperature_c)
            burnout = motor.burnout_s
            peak = max(max(p.thrust_n, p.thrust(p.end_s)) for p in motor.pieces[:-1])
            if burnout > b.BURN_TIME_S.high or peak > b.CURVE_THRUST.high:
                raise ValueError(
                    f"charge_temperature_c: at {self.charge_temperature_c:g} °C the motor "
                    f"burns {burnout:g} s at up to {peak:g} N; a motor burns at most "
                    f"{b.BURN_TIME_S.high:g} s at up to {b.CURVE_THRUST.high:g} N"
                )
        return self

    def motor(self) -> Motor:
        """The rocket's motor at this flight's charge temperature."""
        return self.vehicle.motor(self.charge_temperature_c)

    def motor_and_drag(self) -> dict[str, object]:
        """The motor and the drag the rocket flies, as every answer names them."""
        v = self.vehicle
        return {
            "charge_temperature_c": self.charge_temperature_c,
            "drag_coefficient": v.drag_coefficient,  # None with a drag curve
            "drag_curve": v.drag_curve is not None,
            "drag_form_factor": v.drag_form_factor,
            "thrust_curve": v.thrust_curve is not None,
            "burnout_s": self.motor().burnout_s,
        }

    @property
    def effective_reference_wind_mps(self) -> float:
        """The RM's constant wind (not flown when the RM has a profile)."""
        return self.wind_mps if self.reference_wind_mps is None else self.reference_wind_mps

    @property
    def effective_reference_wind_profile(self) -> WindProfile | None:
        """The RM's profile, None when the RM flies a constant wind."""
        if self.reference_wind_profile is not None:
            return self.reference_wind_profile
        return self.wind_profile if self.reference_wind_mps is None else None

    def rocket_wind(self) -> WindProfile:
        """The wind the rocket flies, a constant as one row."""
        return self.wind_profile or WindProfile.constant(self.wind_mps)

    def reference_wind(self) -> WindProfile:
        """The wind the RM flies, a constant as one row."""
        return self.effective_reference_wind_profile or WindProfile.constant(
            self.effective_reference_wind_mps
        )

    def winds(self) -> Winds:
        """Both winds as every answer names them: a constant, or a profile's rows."""

        def rows(profile: WindProfile | None) -> list[list[float]] | None:
            return None if profile is None else [list(profile.altitudes_m), list(profile.winds_mps)]

        return {
            "wind_mps": None if self.wind_profile is not None else self.wind_mps,
            "reference_wind_mps": (
                None
                if self.effective_reference_wind_profile is not None
                else self.effective_reference_wind_mps
            ),
            "wind_profile": rows(self.wind_profile),
            "reference_wind_profile": rows(self.effective_reference_wind_profile),
        }

    def with_wind_deviation(self, delta_mps: float) -> FlightConfig:
        """The actual wind = the RM's + delta at every level (Table 2's Delta Vw), the RM's
        pinned; validated, so a swept wind must still be within bounds."""
        data = self.model_dump()
        profile = self.effective_reference_wind_profile
        if profile is None:
            data.update(
                wind_mps=self.effective_reference_wind_mps + delta_mps,
                reference_wind_mps=self.effective_reference_wind_mps,
                wind_profile=None,
                reference_wind_profile=None,
            )
        else:
            for i, w in enumerate(profile.winds_mps):
                if not b.WIND_MPS.accepts(w + delta_mps):
                    raise ValueError(
                        f"reference_wind_profile: {delta_mps:+g} m/s at every level puts row "
                        f"{i + 1} ({w:g} m/s) at {w + delta_mps:g} m/s; allowed "
                        f"{b.WIND_MPS.allowed()}"
                    )
            data.update(
                wind_profile=profile.shifted(delta_mps).model_dump(),
                reference_wind_profile=profile.model_dump(),
            )
        return FlightConfig.model_validate(data)

    @property
    def effective_reference_wind_model(self) -> WindModel:
        return self.reference_wind_model or self.wind_model

    def wind_models(self) -> dict[str, WindModel]:
        """Both wind models as every answer names them (the RM's resolved)."""
        return {
            "wind_model": self.wind_model,
            "reference_wind_model": self.effective_reference_wind_model,
        }

    def summary(self) -> dict[str, object]:
        """What a flight of this configuration flew, as every answer about one states it
        (`ocsbench simulate --json`, a run, a HIL run): its results go beside it."""
        return {
            "pitch_rad": self.pitch_rad,
            "pitch_deg": math.degrees(self.pitch_rad),
            **self.winds(),
            **self.site.summary(),
            **self.wind_models(),
            "correction": self.correction,
            **self.motor_and_drag(),
            "lift_slope_per_rad": self.vehicle.lift_slope_per_rad,
            "loop": self.loop.model_dump(),
        }

    def reference(self) -> FlightConfig:
        """The reference model's own flight: same vehicle and pitch, reference wind and
        the RM's wind model, no loop."""
        wind, model = self.effective_reference_wind_mps, self.effective_reference_wind_model
        profile = self.effective_reference_wind_profile
        return self.model_copy(
            update={
                "vehicle": self.reference_vehicle or self.vehicle,
                "reference_vehicle": None,
                "wind_mps": wind,
                "reference_wind_mps": wind,
                "wind_profile": profile,
                "reference_wind_profile": profile,
                "wind_model": model,
                "reference_wind_model": model,
                "correction": False,
                "loop": CorrectionLoop(),
            }
        )
