"""The motor and the drag as functions of time and Mach.

A vehicle's thrust is either the study's constant T0 over a burn time or a curve
of (time, thrust) points, linear between them, from t = 0 (the launcher's exit) to
the burnout; its drag coefficient either a constant Cx or a curve of (Mach, Cd)
rows, linear between them and held beyond the ends. Both curves arrive here as
numbers: the files they come from (RASP .eng, Mach,Cd CSV) are read in `app`.

The mass follows the impulse: m(t) = m0 - m_p * I(t) / I_total, I(t) the exact
integral of the thrust curve (quadratic within a segment), so a constant curve
gives the study's linear mass loss.

A charge temperature scales the motor: s = 1 + c (T_c - T_ref), thrust s F(s t),
burnout t_b / s, the impulse unchanged.

The integrators fly a `Motor` as pieces: one per segment of the curve, then the
coast, so no right-hand side has a kink or a jump inside a step.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from collections.abc import Iterable
from dataclasses import dataclass
from functools import lru_cache
from typing import overload

import numpy as np
from pydantic import BaseModel, ConfigDict, model_validator

from . import bounds as b
from ._arrays import FloatArray
from ._types import Real


class ThrustCurve(BaseModel):
    """A motor's thrust against time, from t = 0 to its last point (the burnout)."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    times_s: tuple[Real, ...]
    thrusts_n: tuple[Real, ...]

    @model_validator(mode="after")
    def _a_curve(self) -> ThrustCurve:
        problem = b.curve_problem(
            "times_s", self.times_s, "thrusts_n", self.thrusts_n, b.CURVE_THRUST, first=0.0
        )
        if problem is None and self.times_s[-1] > b.BURN_TIME_S.high:
            problem = f"times_s: the burnout must be at most {b.BURN_TIME_S.high:g} s"
        if problem is None and self.impulse_ns <= 0.0:
            problem = "thrusts_n: the curve gives no impulse"
        if problem:
            raise ValueError(problem)
        return self

    @property
    def impulse_ns(self) -> float:
        """The total impulse: the trapezoids of the linear segments."""
        t, f = self.times_s, self.thrusts_n
        return math.fsum((t[i + 1] - t[i]) * (f[i] + f[i + 1]) / 2 for i in range(len(t) - 1))


class DragCurve(BaseModel):
    """Cd on the caliber area against the Mach number; one row is a constant."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    mach: tuple[Real, ...]
    drag_coefficients: tuple[Real, ...]

    @model_validator(mode="after")
    def _a_curve(self) -> DragCurve:
        problem = b.curve_problem(
            "mach",
            self.mach,
            "drag_coefficients",
            self.drag_coefficients,
            b.CURVE_CD,
            argument=b.CURVE_MACH,
            minimum_points=1,
        )
        if problem:
            raise ValueError(problem)
        return self


class Table:
    """y(x), linear between the points and held beyond the ends, for a float or a
    numpy array: the same arithmetic both ways, so one flight on floats and the same
    flight in a batch agree to the bit."""

    def __init__(self, xs: Iterable[float], ys: Iterable[float], scale: float = 1.0):
        self.xs = [float(x) for x in xs]
        self.ys = [scale * float(y) for y in ys]
        self.slopes = [
            (self.ys[i + 1] - self.ys[i]) / (self.xs[i + 1] - self.xs[i])
            for i in range(len(self.xs) - 1)
        ]
        self._x, self._y = np.array(self.xs, dtype=np.float64), np.array(self.ys, dtype=np.float64)
        self._slope = np.array([*self.slopes, 0.0], dtype=np.float64)

    @overload
    def __call__(self, x: float) -> float: ...
    @overload
    def __call__(self, x: FloatArray) -> FloatArray: ...
    def __call__(self, x: float | FloatArray) -> float | FloatArray:
        if isinstance(x, np.ndarray):
            js = np.clip(np.searchsorted(self._x, x, side="right") - 1, 0, len(self.xs) - 1)
            inside = self._y[js] + (x - self._x[js]) * self._slope[js]
            return np.where(x <= self._x[0], self._y[0], inside)
        xs = self.xs
        if x <= xs[0]:
            return self.ys[0]
        j = bisect_right(xs, x) - 1
        if j >= len(self.slopes):
            return self.ys[-1]
        return self.ys[j] + (x - xs[j]) * self.slopes[j]


@lru_cache(maxsize=64)
def drag_table(mach: tuple[float, ...], cds: tuple[float, ...], scale: float) -> Table:
    """The Table of a drag curve at a scale, built once: every piece of every flight (a
    γ0 solve flies ~60, a curve has up to 59 pieces) asks for it. A Table is not
    changed after it is built."""
    return Table(mach, cds, scale)


@dataclass(frozen=True)
class MotorPiece:
    """The motor over one smooth piece [start_s, end_s): thrust linear, mass quadratic
    in tau = t - start_s. The integrators fly each piece separately."""

    start_s: float
    end_s: float  # math.inf for the coast
    thrust_n: float  # at start_s
    thrust_slope: float  # N/s
    mass0_kg: float  # at start_s
    flow_kgps: float  # the mass flow at start_s
    flow_slope: float  # its change per second (the thrust's slope in kg/s^2)

    @overload
    def thrust(self, t: float) -> float: ...
    @overload
    def thrust(self, t: FloatArray) -> FloatArray: ...
    def thrust(self, t: float | FloatArray) -> float | FloatArray:
        return self.thrust_n + self.thrust_slope * (t - self.start_s)

    @overload
    def mass(self, t: float) -> float: ...
    @overload
    def mass(self, t: FloatArray) -> FloatArray: ...
    def mass(self, t: float | FloatArray) -> float | FloatArray:
        """m(t) within this piece (t a float or an array)."""
        tau = t - self.start_s
        return self.mass0_kg - tau * (self.flow_kgps + 0.5 * self.flow_slope * tau)

    @property
    def steady(self) -> bool:
        """Constant thrust (the study's motor, or the coast)."""
        return self.thrust_slope == 0.0


@dataclass(frozen=True)
class Motor:
    """A flight's motor: the burning pieces in time order, then the coast."""

    pieces: tuple[MotorPiece, ...]

    @property
    def burnout_s(self) -> float:
        return self.pieces[-1].start_s

    @property
    def knots_s(self) -> tuple[float, ...]:
        """Where the pieces meet: the times an integrator must land on."""
        return tuple(p.end_s for p in self.pieces[:-1])

    def piece_at(self, t: float) -> MotorPiece:
        for piece in self.pieces:
            if t < piece.end_s:
                return piece
        return self.pieces[-1]

    def thrust_at(self, t: float) -> float:
        return self.piece_at(t).thrust(t)

    def mass_at(self, t: float) -> float:
        return self.piece_at(t).mass(t)


def scaled_points(
    times: Iterable[float], thrusts: Iterable[float], scale: float
) -> tuple[list[float], list[float]]:
    """A motor's points at a charge scale s: times / s, thrusts * s (the same impulse)."""
    return [t / scale for t in times], [scale * f for f in thrusts]


def constant_motor(
    mass_kg: float, fuel_mass_kg: float, thrust_n: float, burn_time_s: float, scale: float = 1.0
) -> Motor:
    """The study's motor: T0 while t < t_b, the mass falling linearly."""
    burn = burn_time_s / scale
    flow = fuel_mass_kg / burn
    return Motor(
        (
            MotorPiece(0.0, burn, scale * thrust_n, 0.0, mass_kg, flow, 0.0),
            MotorPiece(burn, math.inf, 0.0, 0.0, mass_kg - fuel_mass_kg, 0.0, 0.0),
        )
    )


def curve_motor(
    mass_kg: float, fuel_mass_kg: float, curve: ThrustCurve, scale: float = 1.0
) -> Motor:
    """A thrust curve's motor, a piece per segment; the mass from the impulse so far."""
    times, thrusts = scaled_points(curve.times_s, curve.thrusts_n, scale)
    per_impulse = fuel_mass_kg / curve.impulse_ns
    pieces: list[MotorPiece] = []
    impulse = 0.0
    for i in range(len(times) - 1):
        dt = times[i + 1] - times[i]
        slope = (thrusts[i + 1] - thrusts[i]) / dt
        mass = mass_kg - per_impulse * impulse
        pieces.append(
            MotorPiece(
                times[i],
                times[i + 1],
                thrusts[i],
                slope,
                mass,
                per_impulse * thrusts[i],
                per_impulse * slope,
            )
        )
        impulse += dt * (thrusts[i] + thrusts[i + 1]) / 2
    pieces.append(MotorPiece(times[-1], math.inf, 0.0, 0.0, mass_kg - fuel_mass_kg, 0.0, 0.0))
    return Motor(tuple(pieces))
