"""model.md's equations written out again, independently of `sim`, and solved
with scipy's DOP853 at tight tolerance: the yardstick for the fast integrator.

Its own ISA density (tabulated constants, not sim.atmosphere's), its own burn
handling (two solve_ivp calls split at burnout), and the reference model flown
in the same ODE as the rocket rather than as an interpolated signal.

The air-relative wind model (issue #13's definition) is written in the ground
frame on Cartesian velocities, forces as vectors and the body angle by atan2,
where sim works in the path frame on (V, gamma) without an arctangent.
"""

from __future__ import annotations

import math

from scipy.integrate import solve_ivp

G = 9.80665


def isa_density(h: float) -> float:
    if h < 11_000.0:
        t = 288.15 - 0.0065 * h
        return 101_325.0 * (t / 288.15) ** 5.255877 / (287.05287 * t)
    p11 = 22_632.06
    return p11 * math.exp(-G * (h - 11_000.0) / (287.05287 * 216.65)) / (287.05287 * 216.65)


def _accel(v, g, y, alpha, m, thrust, wind, veh):
    s = math.pi * veh.caliber_m**2 / 4
    va = v + wind * math.cos(g)
    q = 0.5 * isa_density(y) * va * abs(va) * s
    dv = (thrust * math.cos(alpha) - q * veh.drag_coefficient - m * G * math.sin(g)) / m
    lift = q * veh.lift_slope_per_rad * alpha
    dg = (lift + thrust * math.sin(alpha) - m * G * math.cos(g)) / (m * v)
    return dv, dg


def _relative_accel(v, g, y, alpha, m, thrust, wind, veh):
    """The air-relative model on ground-frame vectors, returned as (dV/dt, dgamma/dt)."""
    s = math.pi * veh.caliber_m**2 / 4
    vx, vy = v * math.cos(g), v * math.sin(g)
    ax, ay = vx + wind, vy  # air-relative velocity: the wind is (-Vw, 0)
    speed = math.hypot(ax, ay)
    rho = isa_density(y)
    body = math.atan2(ay, ax) + alpha
    fx = -0.5 * rho * speed * s * veh.drag_coefficient * ax  # drag against va
    fy = -0.5 * rho * speed * s * veh.drag_coefficient * ay
    lift = 0.5 * rho * speed * s * veh.lift_slope_per_rad * alpha  # across va, +90 deg
    fx, fy = fx - lift * ay, fy + lift * ax
    fx, fy = fx + thrust * math.cos(body), fy + thrust * math.sin(body) - m * G
    dvx, dvy = fx / m, fy / m
    # Back to the path frame: V' = (v . v')/V, gamma' = (v x v')/V^2.
    return (vx * dvx + vy * dvy) / v, (vx * dvy - vy * dvx) / (v * v)


def _accel_of(model: str):
    return _relative_accel if model == "relative" else _accel


def fly(config, rtol: float = 1e-11) -> tuple[float, float]:
    """(range, flight time) of `config` (a sim.FlightConfig), loop included."""
    veh, loop = config.vehicle, config.loop
    wind, ref_wind = config.wind_mps, config.effective_reference_wind_mps
    accel = _accel_of(config.wind_model)
    ref_accel = _accel_of(config.reference_wind_model or config.wind_model)
    k = loop.gain_rad_per_m if config.correction else 0.0

    def rhs(t, s, burning, ref_flying):
        v, g, x, y, vm, gm, xm, ym, a = s
        if burning:
            m, thrust = veh.mass_kg - veh.fuel_mass_kg / veh.burn_time_s * t, veh.thrust_n
        else:
            m, thrust = veh.mass_kg - veh.fuel_mass_kg, 0.0
        dv, dg = accel(v, g, y, a, m, thrust, wind, veh)
        if ref_flying:
            dvm, dgm = ref_accel(vm, gm, ym, 0.0, m, thrust, ref_wind, veh)
            dxm, dym = vm * math.cos(gm), vm * math.sin(gm)
        else:
            dvm = dgm = dxm = dym = 0.0
        cmd = -k * (math.hypot(x, y) - math.hypot(xm, ym))
        cmd = max(-loop.alpha_limit_rad, min(loop.alpha_limit_rad, cmd))
        da = (cmd - a) / loop.time_constant_s
        return [dv, dg, v * math.cos(g), v * math.sin(g), dvm, dgm, dxm, dym, da]

    def ground(t, s, *args):
        return s[3]

    def ref_ground(t, s, *args):
        return s[7]

    ground.terminal = ref_ground.terminal = True
    ground.direction = ref_ground.direction = -1
    kw = dict(method="DOP853", rtol=rtol, atol=1e-9)
    v0, g0 = veh.launch_speed_mps, config.pitch_rad
    state = [v0, g0, 0.0, 0.0, v0, g0, 0.0, 0.0, 0.0]
    sol = solve_ivp(rhs, (0, veh.burn_time_s), state, args=(True, True), **kw)
    t, state, ref_flying = sol.t[-1], list(sol.y[:, -1]), True
    while True:
        events = [ground, ref_ground] if ref_flying else [ground]
        sol = solve_ivp(rhs, (t, 1000.0), state, args=(False, ref_flying), events=events, **kw)
        if sol.t_events[0].size:
            return float(sol.y_events[0][0][2]), float(sol.t_events[0][0])
        t, state = float(sol.t_events[1][0]), list(sol.y_events[1][0])
        state[7] = 0.0
        ref_flying = False
