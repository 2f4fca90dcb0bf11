"""Right-hand sides of the point-mass model for the adaptive integrator: the
state vectors around sim._equations.path_rates, the one definition of the forces.

Two systems, both closures over plain floats:

- `ballistic_rates`: the rocket alone, alpha = 0 -> [V, gamma, x, y].
- `closed_loop_rates`: the rocket, its sensor integrator and the fin lag, fed by
  the reference model's signal f_m(t) -> [V, gamma, x, y, x_sensed, alpha].

The wind is a float (a constant) or a Table of height (a profile); the air a site's
`sim.atmosphere.Air`. Each is built per smooth piece of the flight (a `MotorPiece`: a segment of the
thrust curve, or the coast), so no right-hand side contains a kink in time.
"""

from __future__ import annotations

from collections.abc import Callable
from math import cos, hypot, sin

from ._equations import path_rates
from .atmosphere import STANDARD_AIR, Air
from .correction import CorrectionLoop
from .motor import MotorPiece, Table
from .sensors import AltitudeSensor, IdealAltitudeSensor, IdealSpeedSensor, SpeedSensor
from .vehicle import Vehicle

Rates = Callable[[float, list[float]], list[float]]

# Indices into the state vectors (the ballistic one is the first four).
V, GAMMA, X, Y, X_SENSED, ALPHA = range(6)
BALLISTIC_SIZE = 4
CLOSED_LOOP_SIZE = 6


def _thrust_law(piece: MotorPiece) -> Callable[[float], float]:
    if piece.steady:  # the study's motor and the coast: no call per evaluation
        thrust = piece.thrust_n
        return lambda t: thrust
    return piece.thrust


Wind = float | Table


def ballistic_rates(
    vehicle: Vehicle, wind: Wind, piece: MotorPiece, relative: bool = False, air: Air = STANDARD_AIR
) -> Rates:
    drag_area, table = vehicle.drag_area_m2, vehicle.drag_table()
    thrust, mass = _thrust_law(piece), piece.mass
    density, speed_of_sound = air.density, air.speed_of_sound
    # (the constant, or the profile: one of them None)
    still, law = (wind, None) if isinstance(wind, float) else (0.0, wind)

    def rates(t: float, s: list[float]) -> list[float]:
        v, gamma, _, y = s
        cg, sg = cos(gamma), sin(gamma)
        sound = None if table is None else speed_of_sound(y)
        w = still if law is None else law(y)
        dv, dgamma = path_rates(
            relative,
            v,
            cg,
            sg,
            density(y),
            w,
            thrust(t),
            mass(t),
            drag_area,
            0.0,
            drag_table=table,
            sound=sound,
        )
        return [dv, dgamma, v * cg, v * sg]

    return rates


def closed_loop_rates(
    vehicle: Vehicle,
    wind: Wind,
    loop: CorrectionLoop,
    engaged: bool,
    reference_f_m: Callable[[float], float],
    speed_sensor: SpeedSensor,
    altitude_sensor: AltitudeSensor,
    piece: MotorPiece,
    relative: bool = False,
    air: Air = STANDARD_AIR,
) -> Rates:
    """Rocket + sensors + fin lag. `engaged=False` keeps alpha at 0: an
    uncorrected flight that still records what the loop would see."""
    drag_area, table = vehicle.drag_area_m2, vehicle.drag_table()
    lift_area = vehicle.reference_area_m2 * vehicle.lift_slope_per_rad
    thrust, mass = _thrust_law(piece), piece.mass
    lag_rate = loop.rate_law()
    measure_speed = speed_sensor.measure
    measure_altitude = altitude_sensor.measure
    # Ideal sensors read the truth: skipping their two calls an evaluation saves ~7 %.
    ideal_speed = type(speed_sensor) is IdealSpeedSensor
    ideal_altitude = type(altitude_sensor) is IdealAltitudeSensor
    density, speed_of_sound = air.density, air.speed_of_sound
    still, law = (wind, None) if isinstance(wind, float) else (0.0, wind)

    def rates(t: float, s: list[float]) -> list[float]:
        v, gamma, _, y, x_sensed, alpha = s
        cg, sg = cos(gamma), sin(gamma)
        sound = None if table is None else speed_of_sound(y)
        w = still if law is None else law(y)
        dv, dgamma = path_rates(
            relative,
            v,
            cg,
            sg,
            density(y),
            w,
            thrust(t),
            mass(t),
            drag_area,
            lift_area,
            alpha,
            cos(alpha),
            sin(alpha),
            drag_table=table,
            sound=sound,
        )
        vx = v * cg
        if engaged:
            y_seen = y if ideal_altitude else measure_altitude(t, y)
            dalpha = lag_rate(alpha, hypot(x_sensed, y_seen) - reference_f_m(t))
        else:
            dalpha = 0.0
        vx_seen = vx if ideal_speed else measure_speed(t, vx)
        return [dv, dgamma, vx, v * sg, vx_seen, dalpha]

    return rates
