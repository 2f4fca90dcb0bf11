"""The point-mass model's equations of motion, written once (model.md, and the
air-relative model of the manual's "Wind models").

`path_rates` gives dV/dt and dgamma/dt of the rocket in the vertical plane. Every
flight calls it: the adaptive integrator's right-hand sides (sim._dynamics, one
flight on Python floats), the sampled loop (sim.discrete: one flight on floats,
a batch on numpy arrays) and so the reference model. It is plain arithmetic on
its arguments, so floats and arrays both work: the caller computes the sines,
cosines and density with the library of its kind (math or numpy) and passes them.
The firmware's RM (device/firmware/OcsCore/src/ocs/reference_model.cpp) is the same algebra
in C++, checked against this by `verify` and the device tests.

Two wind models; x downrange, y up, the wind (-Vw, 0) with Vw > 0 a headwind:

- "study": the study's equations. Thrust along the ground-relative path turned by
  alpha; drag and lift from the air speed along the path, Va = V + Vw cos(gamma).
- "relative": the body follows the air-relative velocity va = (V cos(gamma) + Vw,
  V sin(gamma)) (instant weathercocking: the 3-DOF limit of a statically stable
  rocket), so thrust acts along va turned by alpha; drag acts against va and lift
  across it, both from |va|^2. In the path frame va's direction is the angle eps
  = gamma_a - gamma, taken as (cos eps, sin eps) without an arctangent.

In still air the two are the same equations (eps = 0).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Literal

from ._arrays import FloatOrArray
from .atmosphere import G0

WindModel = Literal["study", "relative"]
WIND_MODELS: tuple[WindModel, ...] = ("study", "relative")

# Added to |va|^2 before its square root: no division by zero when the rocket moves
# exactly with the wind, and no change to any |va|^2 above 1e-284 (m/s)^2.
_TINY_SQUARED_SPEED = 1e-300


def path_rates(
    relative: bool,
    v: FloatOrArray,
    cg: FloatOrArray,
    sg: FloatOrArray,
    rho: FloatOrArray,
    wind: FloatOrArray,
    thrust: FloatOrArray,
    mass: FloatOrArray,
    drag_area: float,
    lift_area: float,
    alpha: FloatOrArray | None = None,
    ca: FloatOrArray | None = None,
    sa: FloatOrArray | None = None,
    sqrt: Callable[[FloatOrArray], FloatOrArray] = math.sqrt,
    drag_table: Callable[[FloatOrArray], FloatOrArray] | None = None,
    sound: FloatOrArray | None = None,
) -> tuple[FloatOrArray, FloatOrArray]:
    """(dV/dt, dgamma/dt) for speed v, path angle gamma (cg, sg: its cosine and sine),
    air density rho, range wind `wind` (> 0 headwind), thrust, mass, S*Cx and S*C_La.
    `alpha` None: alpha = 0 (an uncorrected flight, no fin terms); otherwise ca and sa
    are its cosine and sine. Floats or numpy arrays of one shape, mixed freely; `sqrt`
    of the same library (math's and numpy's are both correctly rounded, so one flight
    on floats and the same flight in a batch agree to the bit).
    `drag_table`: S*Cd as a function of the Mach number |Va| / `sound` (the speed of
    sound at the rocket's altitude), in place of the constant drag_area."""
    if relative:
        ax = v * cg + wind  # the air-relative velocity
        ay = v * sg
        squared = ax * ax + ay * ay
        q = 0.5 * rho * squared
        speed = sqrt(squared + _TINY_SQUARED_SPEED)
        ce = (ax * cg + ay * sg) / speed  # its direction in the path frame
        se = (ay * cg - ax * sg) / speed
        if drag_table is not None:
            drag_area = drag_table(speed / sound)
        drag = q * drag_area
        if alpha is None:
            net = thrust - drag  # both along va
            along, normal = net * ce, net * se
        else:
            lift = q * lift_area * alpha
            along = thrust * (ce * ca - se * sa) - drag * ce - lift * se
            normal = thrust * (se * ca + ce * sa) - drag * se + lift * ce
    else:
        va = v + wind * cg  # air speed along the path
        q = 0.5 * rho * va * abs(va)  # signed: a fast tailwind pushes
        if drag_table is not None:
            drag_area = drag_table(abs(va) / sound)
        if alpha is None:
            return (thrust - q * drag_area) / mass - G0 * sg, -G0 * cg / v
        along = thrust * ca - q * drag_area
        normal = q * lift_area * alpha + thrust * sa
    return along / mass - G0 * sg, normal / (mass * v) - G0 * cg / v
