"""The correction loop's design parameters and its actuator law.

The study's block diagram: Delta = f - f_m, a first-order lag k/(T s + 1)
from Delta to the angle of attack, the angle limited by the fin travel. The
study publishes none of k, T or the limit; the defaults below and why they
were chosen are in the manual ("The loop's parameters").
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from pydantic import BaseModel, ConfigDict

from . import bounds as b
from ._arrays import FloatOrArray
from ._types import Real


class CorrectionLoop(BaseModel):
    """k, T and the alpha limit of the fin loop."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    gain_rad_per_m: Real = b.GAIN_RAD_PER_M.field(1.0e-4, description="k: alpha per metre of Delta")
    time_constant_s: Real = b.TIME_CONSTANT_S.field(0.2, description="T of the fin lag")
    alpha_limit_rad: Real = b.ALPHA_LIMIT_RAD.field(0.0873, description="fin travel, |alpha| max")

    def command_law(self, gain_rad_per_m: float | None = None) -> Callable[[float], float]:
        """The lag's input as a function of Delta: -k*Delta clipped to the fin travel
        (`gain_rad_per_m` instead of k: 0 for a loop that is not engaged). A closure over
        floats: the adaptive integrator calls it at every evaluation.

        Negative sign: a rocket behind its reference (Delta < 0) gets positive
        alpha, more lift. Clipping the input of a first-order lag keeps its
        output inside the travel too, as a physical actuator is, with no windup.
        """
        gain = self.gain_rad_per_m if gain_rad_per_m is None else gain_rad_per_m
        limit = self.alpha_limit_rad

        def commanded(delta_m: FloatOrArray) -> FloatOrArray:
            cmd = -gain * delta_m
            if isinstance(cmd, np.ndarray):  # a batch: the same law, elementwise
                return np.clip(cmd, -limit, limit)
            return limit if cmd > limit else -limit if cmd < -limit else cmd

        return commanded

    def rate_law(self) -> Callable[[float, float], float]:
        """d(alpha)/dt of the lag, (commanded - alpha) / T, as a closure over floats:
        the adaptive integrator's."""
        commanded, inv_tau = self.command_law(), 1.0 / self.time_constant_s

        def rate(alpha: float, delta_m: float) -> float:
            return (commanded(delta_m) - alpha) * inv_tau

        return rate

    def lag_response(
        self, alpha0: FloatOrArray, commanded: FloatOrArray, dt: float
    ) -> FloatOrArray:
        """alpha a time dt after alpha0 under a held command: the lag solved exactly
        (the sampled loop's zero-order hold), so a 0.2 s lag does not limit its step."""
        return commanded + (alpha0 - commanded) * math.exp(-dt / self.time_constant_s)
