"""Right-hand sides of the point-mass model, equations (1)-(6) of model.md.

Two systems, both closures over plain floats so the integrator calls them
without attribute look-ups:

- `ballistic_rates`: the rocket alone, alpha = 0 -> [V, gamma, x, y].
- `closed_loop_rates`: the rocket, its sensor integrator and the fin lag, fed by
  the reference model's signal f_m(t) -> [V, gamma, x, y, x_sensed, alpha].

Each is built per smooth piece of the flight (burning or not), so no
right-hand side contains a discontinuity in time.
"""

from __future__ import annotations

from collections.abc import Callable
from math import cos, hypot, sin

from .atmosphere import G0, density
from .correction import CorrectionLoop
from .sensors import AltitudeSensor, SpeedSensor
from .vehicle import Vehicle

Rates = Callable[[float, list[float]], list[float]]

# Indices into the state vectors (the ballistic one is the first four).
V, GAMMA, X, Y, X_SENSED, ALPHA = range(6)
BALLISTIC_SIZE = 4
CLOSED_LOOP_SIZE = 6


def _piece_constants(vehicle: Vehicle, burning: bool) -> tuple[float, float, float, float, float]:
    """(S*Cx, S*C_La, thrust, mass at t=0 of the linear law, mass flow) for one piece."""
    area = vehicle.reference_area_m2
    if burning:
        thrust, mass0, flow = vehicle.thrust_n, vehicle.mass_kg, vehicle.mass_flow_kgps
    else:
        thrust, mass0, flow = 0.0, vehicle.burnout_mass_kg, 0.0
    return area * vehicle.drag_coefficient, area * vehicle.lift_slope_per_rad, thrust, mass0, flow


def ballistic_rates(vehicle: Vehicle, wind_mps: float, burning: bool) -> Rates:
    drag_area, _, thrust, mass0, flow = _piece_constants(vehicle, burning)

    def rates(t: float, s: list[float]) -> list[float]:
        v, gamma, _, y = s
        cg, sg = cos(gamma), sin(gamma)
        va = v + wind_mps * cg  # air speed along the path, Vw > 0 headwind
        drag = 0.5 * density(y) * va * abs(va) * drag_area  # signed: a fast tailwind pushes
        return [(thrust - drag) / (mass0 - flow * t) - G0 * sg, -G0 * cg / v, v * cg, v * sg]

    return rates


def closed_loop_rates(
    vehicle: Vehicle,
    wind_mps: float,
    loop: CorrectionLoop,
    engaged: bool,
    reference_f_m: Callable[[float], float],
    speed_sensor: SpeedSensor,
    altitude_sensor: AltitudeSensor,
    burning: bool,
) -> Rates:
    """Rocket + sensors + fin lag. `engaged=False` keeps alpha at 0: an
    uncorrected flight that still records what the loop would see."""
    drag_area, lift_area, thrust, mass0, flow = _piece_constants(vehicle, burning)
    # The loop law of CorrectionLoop.alpha_rate, inlined: this runs ~1,500 times a flight.
    gain, limit = loop.gain_rad_per_m, loop.alpha_limit_rad
    inv_tau = 1.0 / loop.time_constant_s
    measure_speed = speed_sensor.measure
    measure_altitude = altitude_sensor.measure

    def rates(t: float, s: list[float]) -> list[float]:
        v, gamma, _, y, x_sensed, alpha = s
        cg, sg = cos(gamma), sin(gamma)
        va = v + wind_mps * cg
        q = 0.5 * density(y) * va * abs(va)
        mass = mass0 - flow * t
        dv = (thrust * cos(alpha) - q * drag_area) / mass - G0 * sg
        dgamma = (q * lift_area * alpha + thrust * sin(alpha)) / (mass * v) - G0 * cg / v
        vx = v * cg
        if engaged:
            cmd = -gain * (hypot(x_sensed, measure_altitude(t, y)) - reference_f_m(t))
            cmd = limit if cmd > limit else -limit if cmd < -limit else cmd
            dalpha = (cmd - alpha) * inv_tau
        else:
            dalpha = 0.0
        return [dv, dgamma, vx, v * sg, measure_speed(t, vx), dalpha]

    return rates
