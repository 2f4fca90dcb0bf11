"""The rocket's own sensors, as the correction unit sees them.

A speed sensor measures the horizontal ground speed, which the unit
integrates to x; a barometric altimeter gives y. Both are ideal here. They are
separate objects, called by the flight model at every evaluation, so that noise
or bias models can be substituted without touching the dynamics.
"""

from __future__ import annotations

from typing import Protocol


class SpeedSensor(Protocol):
    def measure(self, t: float, horizontal_speed_mps: float) -> float:
        """The horizontal speed the unit reads, in m/s."""
        ...


class AltitudeSensor(Protocol):
    def measure(self, t: float, altitude_m: float) -> float:
        """The altitude the unit reads, in m."""
        ...


class IdealSpeedSensor:
    """Reads the true horizontal speed."""

    def measure(self, t: float, horizontal_speed_mps: float) -> float:
        return horizontal_speed_mps


class IdealAltitudeSensor:
    """Reads the true altitude."""

    def measure(self, t: float, altitude_m: float) -> float:
        return altitude_m
