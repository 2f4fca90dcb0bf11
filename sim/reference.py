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
from dataclasses import dataclass

import numpy as np

from ._integrator import Segment
from .config import FlightConfig


def _cubic(t0, t1, y0, y1, f0, f1):
    """Coefficients (a, b, c, d) of the Hermite cubic in tau = t - t0."""
    h = t1 - t0
    slope = (y1 - y0) / h
    return (y0, f0, (3 * slope - 2 * f0 - f1) / h, (f0 + f1 - 2 * slope) / (h * h))


@dataclass(frozen=True)
class ReferenceTrajectory:
    """The RM's flight as a continuous signal; built by `fly_reference`."""

    config: FlightConfig  # the RM's own flight: reference wind, no correction
    range_m: float
    landing_time_s: float
    landing_f_m: float
    _times: tuple[float, ...]
    _f_m: tuple[tuple[float, float, float, float], ...]  # per-interval cubics
    _knots: tuple[np.ndarray, np.ndarray, np.ndarray]  # t, states, rates (for series)

    @classmethod
    def from_segments(cls, config: FlightConfig, segments: list[Segment]) -> ReferenceTrajectory:
        ts, ys, fs = [], [], []
        for seg in segments:
            for t, y, f in zip(seg.ts, seg.ys, seg.fs):
                if ts and t <= ts[-1]:  # a piece starts where the previous ended
                    continue
                ts.append(t)
                ys.append(y)
                fs.append(f)
        distance, rate = [], []
        for y, f in zip(ys, fs):
            x_m, y_m, dx, dy = y[2], y[3], f[2], f[3]
            d = math.hypot(x_m, y_m)
            distance.append(d)
            rate.append((x_m * dx + y_m * dy) / d if d > 0 else math.hypot(dx, dy))
        cubics = tuple(
            _cubic(ts[i], ts[i + 1], distance[i], distance[i + 1], rate[i], rate[i + 1])
            for i in range(len(ts) - 1)
        )
        return cls(
            config=config,
            range_m=ys[-1][2],
            landing_time_s=ts[-1],
            landing_f_m=distance[-1],
            _times=tuple(ts),
            _f_m=cubics,
            _knots=(np.asarray(ts), np.asarray(ys), np.asarray(fs)),
        )

    def f_m(self, t: float) -> float:
        """Distance of the RM from the launcher at time t, in m."""
        if t >= self.landing_time_s:
            return self.landing_f_m
        times = self._times
        i = max(bisect.bisect_right(times, t) - 1, 0)
        a, b, c, d = self._f_m[i]
        tau = t - times[i]
        return a + tau * (b + tau * (c + tau * d))

    def positions(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(x_m, y_m) at the times t, held at the landing point after it."""
        kt, ky, kf = self._knots
        tc = np.clip(t, kt[0], kt[-1])
        i = np.clip(np.searchsorted(kt, tc, side="right") - 1, 0, len(kt) - 2)
        h = kt[i + 1] - kt[i]
        s = (tc - kt[i]) / h
        s2, s3 = s * s, s * s * s
        out = []
        for comp in (2, 3):
            out.append(
                (2 * s3 - 3 * s2 + 1) * ky[i, comp]
                + (s3 - 2 * s2 + s) * h * kf[i, comp]
                + (-2 * s3 + 3 * s2) * ky[i + 1, comp]
                + (s3 - s2) * h * kf[i + 1, comp]
            )
        return out[0], out[1]

    def matches(self, config: FlightConfig) -> bool:
        """Whether this RM is the one `config`'s loop must follow."""
        return self.config == config.reference()
