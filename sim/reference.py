"""The reference model (RM): the ideal flight the correction loop follows.

The RM is the same point-mass model flown with the reference (forecast) wind,
the same vehicle and gamma0, and no correction. It does not depend on the
rocket, so it is flown once and then read as a signal f_m(t) = sqrt(x_m^2 + y_m^2)
- exactly what the device streams in the hardware-in-the-loop setup. After the
RM lands, f_m holds its impact value (the reference flight is over).
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ._arrays import FloatArray
from ._integrator import Segment
from ._series import HermiteKnots
from .config import FlightConfig

X, Y = 2, 3  # position components of the ballistic state


def _distance_and_rate(y: FloatArray, f: FloatArray) -> tuple[FloatArray, FloatArray]:
    """f_m = |r| and its rate r.r'/|r| (the speed at the launcher, where |r| = 0)."""
    d = np.hypot(y[:, X], y[:, Y])
    speed = np.hypot(f[:, X], f[:, Y])
    with np.errstate(invalid="ignore", divide="ignore"):
        rate = np.where(d > 0, (y[:, X] * f[:, X] + y[:, Y] * f[:, Y]) / d, speed)
    return d, rate


def _signal(knots: HermiteKnots, landing_time: float, hold: float) -> Callable[[float], float]:
    """f_m(t) as a closure over flat per-interval cubic coefficients.

    The loop's right-hand side calls this at every evaluation, so it avoids
    attribute look-ups and numpy scalars.
    """
    d0, r0 = _distance_and_rate(knots.y0, knots.f0)
    d1, r1 = _distance_and_rate(knots.y1, knots.f1)
    h = knots.t1 - knots.t0
    slope = (d1 - d0) / h
    # (floats: ndarray.tolist() is typed Any)
    starts: list[float] = knots.t0.tolist()
    a: list[float] = d0.tolist()
    b: list[float] = r0.tolist()
    c: list[float] = ((3 * slope - 2 * r0 - r1) / h).tolist()
    e: list[float] = ((r0 + r1 - 2 * slope) / (h * h)).tolist()
    find = bisect.bisect_right

    def f_m(t: float) -> float:
        if t >= landing_time:
            return hold
        i = find(starts, t) - 1
        if i < 0:
            i = 0
        tau = t - starts[i]
        return a[i] + tau * (b[i] + tau * (c[i] + tau * e[i]))

    return f_m


@dataclass(frozen=True)
class ReferenceTrajectory:
    """The RM's flight as a continuous signal; built by `fly_reference`.

    `f_m(t)` is the distance from the launcher the loop compares against.
    """

    config: FlightConfig  # the RM's own flight: reference wind, no correction
    range_m: float
    landing_time_s: float
    landing_f_m: float
    knots: HermiteKnots = field(repr=False, compare=False)
    f_m: Callable[[float], float] = field(repr=False, compare=False)

    @classmethod
    def from_segments(cls, config: FlightConfig, segments: list[Segment]) -> ReferenceTrajectory:
        knots = HermiteKnots.from_segments(segments)
        impact = segments[-1].ys[-1]
        landing_time = segments[-1].ts[-1]
        hold = math.hypot(impact[X], impact[Y])
        return cls(
            config=config,
            range_m=impact[X],
            landing_time_s=landing_time,
            landing_f_m=hold,
            knots=knots,
            f_m=_signal(knots, landing_time, hold),
        )

    @property
    def apogee_m(self) -> float:
        """The highest knot of the RM's flight (within a step of the apogee)."""
        return float(max(self.knots.y0[:, Y].max(), self.knots.y1[:, Y].max()))

    def positions(self, t: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(x_m, y_m) at the times t, held at the landing point after it."""
        states = self.knots(t)
        return states[:, X], states[:, Y]

    def f_m_series(self, t: FloatArray) -> FloatArray:
        """f_m at many times: the same cubic the loop reads, evaluated per sample."""
        return np.fromiter((self.f_m(ti) for ti in t), dtype=float, count=len(t))

    def matches(self, config: FlightConfig) -> bool:
        """Whether this RM is the one `config`'s loop must follow."""
        return self.config == config.reference()
