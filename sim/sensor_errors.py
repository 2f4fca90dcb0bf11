"""Sensor errors of the correction unit, sampled as the unit samples its sensors.

- Speed sensor (horizontal ground speed, integrated to x by the unit): a bias, a
  scale-factor error and white noise per sample; the unit integrates what it
  reads, so the error in x is the running sum of the speed errors times the period.
- Barometric altimeter: the unit reads static pressure with a bias and white
  noise and turns it into altitude through the standard atmosphere, zeroed at the
  launcher (the height is h_ISA(p) - h_ISA(p_ground)). The pressure it reads is the
  site's air's (sim.atmosphere.Air), so at a site whose air is not the standard
  one that conversion is itself an error (a hot day reads low), as on a real unit;
  at the standard site it is exact.

Seeded and off by default (all zero: the ideal sensors).
"""

from __future__ import annotations

import math

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from ._arrays import FloatArray
from ._types import Real, Whole
from .atmosphere import STANDARD_AIR, Air, altitude_from_pressure
from .bounds import Bound

_altitude = np.vectorize(altitude_from_pressure, otypes=[float])


class SpeedSensorErrors(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    bias_mps: Real = Bound(-10, 10, "m/s").field(0.0)
    scale_error: Real = Bound(-0.1, 0.1).field(0.0, description="fraction of the speed")
    noise_mps: Real = Bound(0, 10, "m/s").field(0.0, description="1-sigma, per sample")


class BarometerErrors(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    bias_pa: Real = Bound(-2_000, 2_000, "Pa").field(0.0)
    noise_pa: Real = Bound(0, 2_000, "Pa").field(0.0, description="1-sigma, per sample")


class SensorErrors(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    speed: SpeedSensorErrors = Field(default_factory=SpeedSensorErrors)
    barometer: BarometerErrors = Field(default_factory=BarometerErrors)
    seed: Whole = Bound(0, math.inf, integer=True).field(0)

    @property
    def ideal(self) -> bool:
        return self.speed == SpeedSensorErrors() and self.barometer == BarometerErrors()


class SampledSensors:
    """The sensor errors of N flights, drawn sample by sample from one seed."""

    def __init__(
        self, errors: SensorErrors, flights: int, period_s: float, air: Air = STANDARD_AIR
    ) -> None:
        self.errors, self.period_s = errors, period_s
        self._pressure = np.vectorize(air.pressure, otypes=[float])
        self._zero = altitude_from_pressure(air.pressure(0.0))  # the launcher's reading
        self._rng = np.random.default_rng(errors.seed)
        self.x_error = np.zeros(flights)  # the unit's x minus the true x

    def _noise(self, sigma: float, n: int) -> FloatArray:
        return sigma * self._rng.standard_normal(n) if sigma else np.zeros(n)

    def integrate_speed(self, vx: FloatArray) -> None:
        """One sample of the speed sensor, integrated over the period."""
        s = self.errors.speed
        error = s.scale_error * vx + s.bias_mps + self._noise(s.noise_mps, len(vx))
        self.x_error += error * self.period_s

    def altitude(self, y: FloatArray) -> FloatArray:
        """What the altimeter reads for the true altitudes y."""
        b = self.errors.barometer
        if b.bias_pa == 0.0 and b.noise_pa == 0.0:
            return y
        pressure: FloatArray = self._pressure(y)  # (np.vectorize's call is untyped)
        read = pressure + b.bias_pa + self._noise(b.noise_pa, len(y))
        altitude: FloatArray = _altitude(read)
        return altitude - self._zero
