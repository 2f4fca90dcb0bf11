"""model.md's equations written out again, independently of `sim`, and solved
with scipy's DOP853 at tight tolerance: the yardstick for the fast integrator.

Its own ISA density (tabulated constants, not sim.atmosphere's), its own burn
handling (two solve_ivp calls split at burnout), and the reference model flown
in the same ODE as the rocket rather than as an interpolated signal.

The air-relative wind model is written in the ground
frame on Cartesian velocities, forces as vectors and the body angle by atan2,
where sim works in the path frame on (V, gamma) without an arctangent.

Curves: its own readers of the RASP .eng and Mach,Cd CSV files, the
thrust by numpy's interp, the mass as a state integrated with the ODE (dm/dt =
-m_p F(t) / I_total) where sim has the closed-form quadratic, the Mach number from
its own ISA temperature.

Weather: the site's air with the pressure as a state of the ODE,
dp/dt = -rho g dy/dt with rho = p / (R T) and T = T_ISA(site + y) + dT, from the
ground pressure — the hydrostatic equation integrated along the flight, where sim
has the closed form per layer; wind profiles from its own CSV reader, by np.interp.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

G = 9.80665


def read_eng(text: str) -> tuple[float, list[float], list[float]]:
    """(propellant kg, times, thrusts) of a RASP file: ';' comments, a header line,
    then pairs; (0, 0) in front when the first time is after 0."""
    rows = [line.split(";")[0].split() for line in text.splitlines()]
    rows = [r for r in rows if r]
    propellant = float(rows[0][4])
    pairs = [(float(a), float(b)) for a, b in rows[1:]]
    if pairs[0][0] > 0:
        pairs.insert(0, (0.0, 0.0))
    return propellant, [p[0] for p in pairs], [p[1] for p in pairs]


def read_drag_csv(text: str) -> tuple[list[float], list[float]]:
    rows = []
    for line in text.splitlines():
        fields = line.split("#")[0].split(",")
        try:
            rows.append((float(fields[0]), float(fields[1])))
        except (ValueError, IndexError):
            continue  # a header or an empty line
    return [r[0] for r in rows], [r[1] for r in rows]


def isa_temperature(h: float) -> float:
    return 288.15 - 0.0065 * h if h < 11_000.0 else 216.65


def read_profile_csv(text: str) -> tuple[list[float], list[float]]:
    """(heights, winds) of an altitude_m,wind_mps file: its header skipped."""
    rows = [line.split(",") for line in text.splitlines()[1:] if line.strip()]
    return [float(r[0]) for r in rows], [float(r[1]) for r in rows]


class Weather:
    """A site's temperature by height and a wind by height (a constant or a profile)."""

    def __init__(self, site, wind: float, csv: str | None):
        self.site_m = site.site_altitude_m
        t_ground = site.temperature_c + 273.15
        self.shift = t_ground - isa_temperature(self.site_m)
        self.p_ground = site.pressure_hpa * 100.0
        self.wind, self.profile = wind, None if csv is None else read_profile_csv(csv)

    def temperature(self, y: float) -> float:
        return isa_temperature(self.site_m + y) + self.shift

    def wind_at(self, y: float) -> float:
        if self.profile is None:
            return self.wind
        return float(np.interp(y, *self.profile))


class Aero:
    """Cd against the air speed and altitude: a constant, or a Mach table."""

    def __init__(self, veh, drag_csv: str | None):
        self.constant = veh.drag_coefficient
        if drag_csv is not None:
            self.mach, cd = read_drag_csv(drag_csv)
            self.cd = [veh.drag_form_factor * c for c in cd]

    def cx(self, air_speed: float, temperature: float) -> float:
        if self.constant is not None:
            return self.constant
        mach = abs(air_speed) / math.sqrt(1.4 * 287.05287 * temperature)
        return float(np.interp(mach, self.mach, self.cd))


class Thrust:
    """F(t) at a charge temperature, linear between the file's points, 0 after."""

    def __init__(self, veh, eng: str | None, charge_c: float | None):
        if eng is None:
            self.times, self.thrusts = [0.0, veh.burn_time_s], [veh.thrust_n, veh.thrust_n]
        else:
            _, self.times, self.thrusts = read_eng(eng)
        ref, c = veh.charge_reference_temperature_c, veh.charge_temperature_coefficient_per_k
        s = 1.0 if charge_c is None else 1 + c * (charge_c - ref)
        self.s = s
        self.burnout = self.times[-1] / s
        self.impulse = float(np.trapezoid(self.thrusts, self.times))
        self.knots = [t / s for t in self.times[1:]]

    def __call__(self, t: float) -> float:
        if t >= self.burnout:
            return 0.0
        return self.s * float(np.interp(self.s * t, self.times, self.thrusts))


def _accel(v, g, alpha, m, thrust, wind, veh, aero, rho, temp):
    s = math.pi * veh.caliber_m**2 / 4
    va = v + wind * math.cos(g)
    q = 0.5 * rho * va * abs(va) * s
    dv = (thrust * math.cos(alpha) - q * aero.cx(va, temp) - m * G * math.sin(g)) / m
    lift = q * veh.lift_slope_per_rad * alpha
    dg = (lift + thrust * math.sin(alpha) - m * G * math.cos(g)) / (m * v)
    return dv, dg


def _relative_accel(v, g, alpha, m, thrust, wind, veh, aero, rho, temp):
    """The air-relative model on ground-frame vectors, returned as (dV/dt, dgamma/dt)."""
    s = math.pi * veh.caliber_m**2 / 4
    vx, vy = v * math.cos(g), v * math.sin(g)
    ax, ay = vx + wind, vy  # air-relative velocity: the wind is (-Vw, 0)
    speed = math.hypot(ax, ay)
    body = math.atan2(ay, ax) + alpha
    cx = aero.cx(speed, temp)
    fx = -0.5 * rho * speed * s * cx * ax  # drag against va
    fy = -0.5 * rho * speed * s * cx * ay
    lift = 0.5 * rho * speed * s * veh.lift_slope_per_rad * alpha  # across va, +90 deg
    fx, fy = fx - lift * ay, fy + lift * ax
    fx, fy = fx + thrust * math.cos(body), fy + thrust * math.sin(body) - m * G
    dvx, dvy = fx / m, fy / m
    # Back to the path frame: V' = (v . v')/V, gamma' = (v x v')/V^2.
    return (vx * dvx + vy * dvy) / v, (vx * dvy - vy * dvx) / (v * v)


def _accel_of(model: str):
    return _relative_accel if model == "relative" else _accel


def fly(
    config,
    rtol: float = 1e-11,
    eng: str | None = None,
    drag_csv: str | None = None,
    wind_csv: str | None = None,
    reference_wind_csv: str | None = None,
) -> tuple[float, float]:
    """(range, flight time) of `config` (a sim.FlightConfig), loop included. `eng` and
    `drag_csv`: the texts of the vehicle's curve files; `wind_csv` and
    `reference_wind_csv` of the rocket's and the RM's wind profiles (read here, not
    from config; None: config's constant winds)."""
    veh, loop = config.vehicle, config.loop
    thrust_of = Thrust(veh, eng, config.charge_temperature_c)
    aero = Aero(veh, drag_csv)
    flow = veh.fuel_mass_kg / thrust_of.impulse
    rocket = Weather(config.site, config.wind_mps, wind_csv)
    ref = Weather(config.site, config.effective_reference_wind_mps, reference_wind_csv)
    accel = _accel_of(config.wind_model)
    ref_accel = _accel_of(config.reference_wind_model or config.wind_model)
    k = loop.gain_rad_per_m if config.correction else 0.0
    r_air = 287.05287

    def rhs(t, s, burning, ref_flying):
        v, g, x, y, vm, gm, xm, ym, a, m, p, pm = s
        thrust = thrust_of(t) if burning else 0.0
        temp = rocket.temperature(y)
        rho = p / (r_air * temp)
        dv, dg = accel(v, g, a, m, thrust, rocket.wind_at(y), veh, aero, rho, temp)
        dp = -rho * G * v * math.sin(g)  # hydrostatic: dp/dy = -rho g
        if ref_flying:
            temp_m = ref.temperature(ym)
            rho_m = pm / (r_air * temp_m)
            dvm, dgm = ref_accel(vm, gm, 0.0, m, thrust, ref.wind_at(ym), veh, aero, rho_m, temp_m)
            dxm, dym = vm * math.cos(gm), vm * math.sin(gm)
            dpm = -rho_m * G * dym
        else:
            dvm = dgm = dxm = dym = dpm = 0.0
        cmd = -k * (math.hypot(x, y) - math.hypot(xm, ym))
        cmd = max(-loop.alpha_limit_rad, min(loop.alpha_limit_rad, cmd))
        da = (cmd - a) / loop.time_constant_s
        dm = -flow * thrust
        return [dv, dg, v * math.cos(g), v * math.sin(g), dvm, dgm, dxm, dym, da, dm, dp, dpm]

    def ground(t, s, *args):
        return s[3]

    def ref_ground(t, s, *args):
        return s[7]

    ground.terminal = ref_ground.terminal = True
    ground.direction = ref_ground.direction = -1
    kw = dict(method="DOP853", rtol=rtol, atol=1e-9)
    v0, g0 = veh.launch_speed_mps, config.pitch_rad
    p0 = rocket.p_ground
    state = [v0, g0, 0.0, 0.0, v0, g0, 0.0, 0.0, 0.0, veh.mass_kg, p0, p0]
    t = 0.0
    for knot in thrust_of.knots:  # each segment of the curve on its own: no kink inside
        sol = solve_ivp(rhs, (t, knot), state, args=(True, True), **kw)
        t, state = knot, list(sol.y[:, -1])
    ref_flying = True
    while True:
        events = [ground, ref_ground] if ref_flying else [ground]
        sol = solve_ivp(rhs, (t, 1000.0), state, args=(False, ref_flying), events=events, **kw)
        if sol.t_events[0].size:
            return float(sol.y_events[0][0][2]), float(sol.t_events[0][0])
        t, state = float(sol.t_events[1][0]), list(sol.y_events[1][0])
        state[7] = 0.0
        ref_flying = False
