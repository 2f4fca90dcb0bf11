"""Adaptive Dormand-Prince 5(4) integration for small systems on Python floats.

Why not scipy.integrate.solve_ivp: its per-step overhead (numpy arrays for a
4- to 6-element state, validation) dominates this model's cheap right-hand side.
On the same right-hand side an uncorrected flight took 2.7 ms with solve_ivp's
RK45 and 0.43 ms here (medians, 2026-12-13). This integrator keeps the state as
a list of floats, unrolls each step per component, re-uses the last stage as the
next step's first (FSAL), and locates zero crossings of a chosen state component
(impact: y = 0) to the integrator's own accuracy with an exact step onto it.

Discontinuities (burnout) are handled by the caller: integrate each smooth piece
separately with `t_end` on the discontinuity, so no step straddles it.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

Rates = Callable[[float, list[float]], list[float]]
# step(rates, t, y, k1, h, atol, rtol) -> (y5, k7, RMS error norm): `_stepper`'s
Stepper = Callable[
    [Rates, float, list[float], list[float], float, Sequence[float], float],
    tuple[list[float], list[float], float],
]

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


_STAGES = (  # (c_i, row i of A) for stages 2..6; stage 7 is at t + h on the 5th-order result
    (C2, (A21,)),
    (C3, (A31, A32)),
    (C4, (A41, A42, A43)),
    (C5, (A51, A52, A53, A54)),
    (1.0, (A61, A62, A63, A64, A65)),
)
_B = (B1, 0.0, B3, B4, B5, B6)
_E = (E1, 0.0, E3, E4, E5, E6, E7)


def _combination(weights: Sequence[float], i: int) -> str:
    return " + ".join(f"{w!r} * k{j + 1}_{i}" for j, w in enumerate(weights) if w)


@functools.cache
def _stepper(n: int) -> Stepper:
    """A Dormand-Prince step for n states, generated with every component unrolled.

    step(rates, t, y, k1, h, atol, rtol) -> (y5, k7 = f(t + h, y5), RMS error norm).
    Unrolling removes the per-component zip/list machinery, which otherwise costs
    as much as the model's right-hand side; the arithmetic is the textbook one.
    """
    unpack = ", ".join
    lines = ["def step(rates, t, y, k1, h, atol, rtol):"]
    lines.append(f"    {unpack(f's{i}' for i in range(n))}, = y")
    lines.append(f"    {unpack(f'k1_{i}' for i in range(n))}, = k1")
    for stage, (c, row) in enumerate(_STAGES, start=2):
        state = unpack(f"s{i} + h * ({_combination(row, i)})" for i in range(n))
        ks = unpack(f"k{stage}_{i}" for i in range(n))
        lines.append(f"    {ks}, = rates(t + {c!r} * h, [{state}])")
    lines.append(f"    out = [{unpack(f's{i} + h * ({_combination(_B, i)})' for i in range(n))}]")
    lines.append("    k7 = rates(t + h, out)")
    lines.append(f"    {unpack(f'k7_{i}' for i in range(n))}, = k7")
    lines.append("    total = 0.0")
    for i in range(n):
        lines.append(f"    lo = abs(s{i}); hi = abs(out[{i}])")
        err = f"h * ({_combination(_E, i)})"
        lines.append(f"    r = {err} / (atol[{i}] + rtol * (lo if lo > hi else hi))")
        lines.append("    total += r * r")
    lines.append(f"    return out, k7, (total / {n}) ** 0.5")
    namespace: dict[str, Stepper] = {}
    exec(compile("\n".join(lines), f"<dopri5 stepper, {n} states>", "exec"), namespace)
    return namespace["step"]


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


def locate_crossing(t0: float, y0: float, f0: float, t1: float, y1: float, f1: float) -> float:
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
    step = _stepper(len(y))
    atol, rtol = tol.atol, tol.rtol
    for _ in range(MAX_STEPS):
        if t >= t_end:
            return seg
        last = t + h >= t_end - 1e-12 * max(1.0, abs(t_end))
        if last:
            h = t_end - t
        y_new, f_new, norm = step(rates, t, y, f, h, atol, rtol)
        if norm > 1.0:
            h *= max(MIN_SHRINK, SAFETY * norm**-0.2)
            if h < 1e-10 * max(1.0, abs(t)):
                raise IntegrationError(f"step size collapsed at t = {t:.6g} s")
            continue
        t_new = t_end if last else t + h
        for index, comp in enumerate(crossings):
            if y[comp] >= 0.0 > y_new[comp]:
                t_hit = locate_crossing(t, y[comp], f[comp], t_new, y_new[comp], f_new[comp])
                t_hit, y_hit, f_hit = _refine_crossing(step, rates, t, y, f, t_hit, comp, tol)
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


def _refine_crossing(
    step: Stepper,
    rates: Rates,
    t: float,
    y: list[float],
    f: list[float],
    t_hit: float,
    comp: int,
    tol: ErrorControl,
) -> tuple[float, list[float], list[float]]:
    """Exact steps from the last knot onto the crossing, Newton-corrected."""
    for attempt in range(3):
        y_hit, f_hit, _ = step(rates, t, y, f, t_hit - t, tol.atol, tol.rtol)
        residual, slope = y_hit[comp], f_hit[comp]
        if abs(residual) < 1e-9 or slope == 0.0 or attempt == 2:
            break
        t_hit -= residual / slope
    return t_hit, y_hit, f_hit
