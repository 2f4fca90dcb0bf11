"""Dense output from the integrator's knots (cubic Hermite) and sampled series."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._arrays import FloatArray
from ._integrator import Segment


@dataclass(frozen=True)
class HermiteKnots:
    """The accepted steps of a flight as intervals, each with values and slopes at
    both ends. Built per piece, so a slope discontinuity (burnout) stays sharp."""

    t0: FloatArray
    t1: FloatArray
    y0: FloatArray  # (intervals, states)
    y1: FloatArray
    f0: FloatArray
    f1: FloatArray

    @classmethod
    def from_segments(cls, segments: list[Segment]) -> HermiteKnots:
        rows = [
            (seg.ts[i], seg.ts[i + 1], seg.ys[i], seg.ys[i + 1], seg.fs[i], seg.fs[i + 1])
            for seg in segments
            for i in range(len(seg.ts) - 1)
            if seg.ts[i + 1] > seg.ts[i]
        ]
        t0, t1, y0, y1, f0, f1 = (np.asarray(col, dtype=float) for col in zip(*rows))
        return cls(t0, t1, y0, y1, f0, f1)

    @property
    def start(self) -> float:
        return float(self.t0[0])

    @property
    def end(self) -> float:
        return float(self.t1[-1])

    def __call__(self, t: FloatArray) -> FloatArray:
        """States at the times t (clipped to the flight), shape (len(t), states)."""
        t = np.clip(np.asarray(t, dtype=np.float64), self.start, self.end)
        i = np.clip(np.searchsorted(self.t0, t, side="right") - 1, 0, len(self.t0) - 1)
        h = (self.t1[i] - self.t0[i])[:, None]
        s = ((t - self.t0[i]) / (self.t1[i] - self.t0[i]))[:, None]
        s2, s3 = s * s, s * s * s
        return (
            (2 * s3 - 3 * s2 + 1) * self.y0[i]
            + (s3 - 2 * s2 + s) * h * self.f0[i]
            + (-2 * s3 + 3 * s2) * self.y1[i]
            + (s3 - s2) * h * self.f1[i]
        )


@dataclass(frozen=True)
class TimeSeries:
    """A flight sampled every `interval_s` (the last sample is the impact)."""

    t: FloatArray
    x: FloatArray
    y: FloatArray
    v: FloatArray
    gamma: FloatArray
    alpha: FloatArray
    x_reference: FloatArray  # the reference model's position (the study's x_m, y_m)
    y_reference: FloatArray
    f_rocket: FloatArray  # the rocket's distance from the launcher, as sensed (the study's f)
    f_reference: FloatArray  # the reference model's distance (the study's f_m)
    delta: FloatArray  # f_rocket - f_reference

    COLUMNS = (
        "t",
        "x",
        "y",
        "v",
        "gamma",
        "alpha",
        "x_reference",
        "y_reference",
        "f_rocket",
        "f_reference",
        "delta",
    )
    UNITS = ("s", "m", "m", "m/s", "rad", "rad", "m", "m", "m", "m", "m")

    def columns(self) -> dict[str, FloatArray]:
        return {name: getattr(self, name) for name in self.COLUMNS}

    def __len__(self) -> int:
        return len(self.t)


def sample_times(start: float, end: float, interval_s: float) -> FloatArray:
    """A uniform grid from start, with the end itself as the last sample."""
    return np.append(np.arange(start, end, interval_s), end)
