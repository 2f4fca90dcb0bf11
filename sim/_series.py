"""Uniformly sampled time series from the integrator's knots (cubic Hermite)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._integrator import Segment


@dataclass(frozen=True)
class TimeSeries:
    """A flight sampled every `interval_s` (the last sample is the impact)."""

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    v: np.ndarray
    gamma: np.ndarray
    alpha: np.ndarray
    x_m: np.ndarray
    y_m: np.ndarray
    f: np.ndarray
    f_m: np.ndarray
    delta: np.ndarray

    COLUMNS = ("t", "x", "y", "v", "gamma", "alpha", "x_m", "y_m", "f", "f_m", "delta")
    UNITS = ("s", "m", "m", "m/s", "rad", "rad", "m", "m", "m", "m", "m")

    def columns(self) -> dict[str, np.ndarray]:
        return {name: getattr(self, name) for name in self.COLUMNS}

    def __len__(self) -> int:
        return len(self.t)


def resample(segments: list[Segment], interval_s: float) -> tuple[np.ndarray, np.ndarray]:
    """(times, states) on a uniform grid from 0 to the last knot, last knot included."""
    starts, ends, y0, y1, f0, f1 = [], [], [], [], [], []
    for seg in segments:
        for i in range(len(seg.ts) - 1):
            if seg.ts[i + 1] > seg.ts[i]:
                starts.append(seg.ts[i])
                ends.append(seg.ts[i + 1])
                y0.append(seg.ys[i])
                y1.append(seg.ys[i + 1])
                f0.append(seg.fs[i])
                f1.append(seg.fs[i + 1])
    t_first, t_last = segments[0].ts[0], segments[-1].ts[-1]
    grid = np.arange(t_first, t_last, interval_s)
    grid = np.append(grid, t_last)
    starts_a = np.asarray(starts)
    idx = np.clip(np.searchsorted(starts_a, grid, side="right") - 1, 0, len(starts) - 1)
    ta, tb = starts_a[idx], np.asarray(ends)[idx]
    h = (tb - ta)[:, None]
    s = ((grid - ta) / (tb - ta))[:, None]
    s2, s3 = s * s, s * s * s
    states = (
        (2 * s3 - 3 * s2 + 1) * np.asarray(y0)[idx]
        + (s3 - 2 * s2 + s) * h * np.asarray(f0)[idx]
        + (-2 * s3 + 3 * s2) * np.asarray(y1)[idx]
        + (s3 - s2) * h * np.asarray(f1)[idx]
    )
    return grid, states
