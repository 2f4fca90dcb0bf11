"""The correction loop's design parameters and its actuator law.

The study's block diagram: Delta = f - f_m, a first-order lag k/(T s + 1)
from Delta to the angle of attack, the angle limited by the fin travel. The
study publishes none of k, T or the limit; the defaults below and why they
were chosen are in the README ("Correction loop").
"""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict, Field

from ._types import Real


class CorrectionLoop(BaseModel):
    """k, T and the alpha limit of the fin loop."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    gain_rad_per_m: Real = Field(1.0e-4, ge=0, le=1.0, description="k: alpha per metre of Delta")
    time_constant_s: Real = Field(0.2, ge=0.01, le=10.0, description="T of the fin lag")
    alpha_limit_rad: Real = Field(0.0873, gt=0, le=0.35, description="fin travel, |alpha| max")

    def commanded_alpha(self, delta_m: float) -> float:
        """The lag's input: -k*Delta clipped to the fin travel.

        Negative sign: a rocket behind its reference (Delta < 0) gets positive
        alpha, more lift. Clipping the input of a first-order lag keeps its
        output inside the travel too, as a physical actuator is, with no windup.
        """
        cmd = -self.gain_rad_per_m * delta_m
        limit = self.alpha_limit_rad
        return limit if cmd > limit else -limit if cmd < -limit else cmd

    def alpha_rate(self, alpha: float, delta_m: float) -> float:
        """d(alpha)/dt of the lag: (commanded - alpha) / T."""
        return (self.commanded_alpha(delta_m) - alpha) / self.time_constant_s
