"""Adaptive Dormand-Prince 5(4) integration for small systems on Python floats.

Why not scipy.integrate.solve_ivp: its per-step overhead (array allocation,
validation) is ~20x the cost of this model's right-hand side, and a flight must
stay in a few milliseconds. This integrator keeps the state as a list of floats,
re-uses the last stage as the next step's first (FSAL), and locates zero
crossings of a chosen state component (impact: y = 0) to the integrator's own
accuracy with an exact step onto the crossing.

Discontinuities (burnout) are handled by the caller: integrate each smooth piece
separately with `t_end` on the discontinuity, so no step straddles it.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

Rates = Callable[[float, list[float]], list[float]]

# Dormand & Prince (1980) coefficients, as in Hairer, Norsett & Wanner, Table 5.2.
C2, C3, C4, C5 = 1 / 5, 3 / 10, 4 / 5, 8 / 9
A21 = 1 / 5
A31, A32 = 3 / 40, 9 / 40
A41, A42, A43 = 44 / 45, -56 / 15, 32 / 9
A51, A52, A53, A54 = 19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729
A61, A62, A63, A64, A65 = 9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656
B1, B3, B4, B5, B6 = 35 / 384, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84
# Fifth- minus fourth-order weights: the local error estimate.
E1, E3, E4, E5, E6, E7 = (
    71 / 57600,
    -71 / 16695,
    71 / 1920,
    -17253 / 339200,
    22 / 525,
    -1 / 40,
)

SAFETY = 0.9
MAX_GROWTH = 5.0
MIN_SHRINK = 0.2
MAX_STEPS = 100_000


class IntegrationError(RuntimeError):
    """The step size collapsed or the step budget ran out."""


@dataclass
class ErrorControl:
    """Mixed error control: |err_i| <= atol_i + rtol * |y_i| (RMS over i)."""

    rtol: float
    atol: Sequence[float]
    max_step: float = math.inf


@dataclass
class Segment:
    """Accepted steps of one smooth piece: knots for Hermite dense output."""

    ts: list[float] = field(default_factory=list)
    ys: list[list[float]] = field(default_factory=list)
    fs: list[list[float]] = field(default_factory=list)
    event: int | None = None  # index into `crossings` that ended the piece
    last_step: float = 0.0  # size of the last full step, to start the next piece


def _step(rates: Rates, t: float, y: list[float], k1: list[float], h: float):
    """One Dormand-Prince step: (y5, k7 = f(t+h, y5), error vector)."""
    k2 = rates(t + C2 * h, [a + h * A21 * b for a, b in zip(y, k1)])
    k3 = rates(t + C3 * h, [a + h * (A31 * b + A32 * c) for a, b, c in zip(y, k1, k2)])
    k4 = rates(
        t + C4 * h,
        [a + h * (A41 * b + A42 * c + A43 * d) for a, b, c, d in zip(y, k1, k2, k3)],
    )
    k5 = rates(
        t + C5 * h,
        [
            a + h * (A51 * b + A52 * c + A53 * d + A54 * e)
            for a, b, c, d, e in zip(y, k1, k2, k3, k4)
        ],
    )
    k6 = rates(
        t + h,
        [
            a + h * (A61 * b + A62 * c + A63 * d + A64 * e + A65 * g)
            for a, b, c, d, e, g in zip(y, k1, k2, k3, k4, k5)
        ],
    )
    y5 = [
        a + h * (B1 * b + B3 * d + B4 * e + B5 * g + B6 * p)
        for a, b, d, e, g, p in zip(y, k1, k3, k4, k5, k6)
    ]
    k7 = rates(t + h, y5)
    err = [
        h * (E1 * b + E3 * d + E4 * e + E5 * g + E6 * p + E7 * q)
        for b, d, e, g, p, q in zip(k1, k3, k4, k5, k6, k7)
    ]
    return y5, k7, err


def _error_norm(err: list[float], y0: list[float], y1: list[float], tol: ErrorControl) -> float:
    rtol = tol.rtol
    total = 0.0
    for e, a, b, atol in zip(err, y0, y1, tol.atol):
        a, b = abs(a), abs(b)
        r = e / (atol + rtol * (a if a > b else b))
        total += r * r
    return math.sqrt(total / len(err))


def hermite(t0: float, y0: float, f0: float, t1: float, y1: float, f1: float, t: float) -> float:
    """Cubic Hermite interpolation between two knots with values and slopes."""
    h = t1 - t0
    s = (t - t0) / h
    s2 = s * s
    s3 = s2 * s
    return (
        (2 * s3 - 3 * s2 + 1) * y0
        + (s3 - 2 * s2 + s) * h * f0
        + (-2 * s3 + 3 * s2) * y1
        + (s3 - s2) * h * f1
    )


def _locate(t0, y0, f0, t1, y1, f1) -> float:
    """Time of the zero of the Hermite cubic between two knots of opposite sign."""
    lo, hi = t0, t1
    for _ in range(60):  # bisection on the cubic, keeping the last point at or above 0
        mid = 0.5 * (lo + hi)
        if hermite(t0, y0, f0, t1, y1, f1, mid) >= 0.0:
            lo = mid
        else:
            hi = mid
        if hi - lo <= 1e-12 * max(1.0, abs(t1)):
            break
    return 0.5 * (lo + hi)


def integrate(
    rates: Rates,
    t0: float,
    y0: list[float],
    t_end: float,
    tol: ErrorControl,
    h0: float,
    crossings: Sequence[int] = (),
) -> Segment:
    """Integrate from t0 to t_end, or until a component in `crossings` falls through 0.

    A crossing counts only downward (from >= 0 to < 0), so a state that starts
    at 0 and rises (the launch) does not end the piece, and one that starts at 0
    and sinks at once does. The last knot of the returned segment lies on t_end
    or on the located crossing.
    """
    seg = Segment()
    t, y = t0, list(y0)
    f = rates(t, y)
    seg.ts.append(t)
    seg.ys.append(y)
    seg.fs.append(f)
    h = min(h0, tol.max_step, t_end - t0)
    for _ in range(MAX_STEPS):
        if t >= t_end:
            return seg
        last = t + h >= t_end - 1e-12 * max(1.0, abs(t_end))
        if last:
            h = t_end - t
        y_new, f_new, err = _step(rates, t, y, f, h)
        norm = _error_norm(err, y, y_new, tol)
        if norm > 1.0:
            h *= max(MIN_SHRINK, SAFETY * norm**-0.2)
            if h < 1e-10 * max(1.0, abs(t)):
                raise IntegrationError(f"step size collapsed at t = {t:.6g} s")
            continue
        t_new = t_end if last else t + h
        for index, comp in enumerate(crossings):
            if y[comp] >= 0.0 > y_new[comp]:
                t_hit = _locate(t, y[comp], f[comp], t_new, y_new[comp], f_new[comp])
                t_hit, y_hit, f_hit = _refine_crossing(rates, t, y, f, t_hit, comp)
                seg.ts.append(t_hit)
                seg.ys.append(y_hit)
                seg.fs.append(f_hit)
                seg.event = index
                seg.last_step = h
                return seg
        seg.ts.append(t_new)
        seg.ys.append(y_new)
        seg.fs.append(f_new)
        seg.last_step = h
        t, y, f = t_new, y_new, f_new
        growth = MAX_GROWTH if norm == 0.0 else min(MAX_GROWTH, SAFETY * norm**-0.2)
        h = min(h * growth, tol.max_step)
    raise IntegrationError(f"more than {MAX_STEPS} steps before t = {t_end:g} s")


def _refine_crossing(rates, t, y, f, t_hit, comp):
    """Exact steps from the last knot onto the crossing, Newton-corrected."""
    for attempt in range(3):
        y_hit, f_hit, _ = _step(rates, t, y, f, t_hit - t)
        residual, slope = y_hit[comp], f_hit[comp]
        if abs(residual) < 1e-9 or slope == 0.0 or attempt == 2:
            break
        t_hit -= residual / slope
    return t_hit, y_hit, f_hit
