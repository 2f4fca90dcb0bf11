"""What a real launch can have: the one definition of every input's bounds.

The models here (`Vehicle`, `FlightConfig`, `CorrectionLoop`, `Dispersion`), the
API's request bodies, the command line's options and the unit's parameter table
(`device.spec`, generated into the firmware) all take their limits from this
table, and the manual's table of bounds is checked against it. A value outside
is refused with the field's name and the range; nothing is clipped.

The bounds are physical plausibility, not what the equations survive: a launch
angle of 1e-300 rad integrates, but no launcher fires at it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from . import atmosphere as _isa
from ._bound import Bound, limit_text
from ._types import Flag, Real, Whole  # re-exported: what an input must arrive as

__all__ = [
    "BOUNDS",
    "Bound",
    "Flag",
    "Real",
    "Whole",
    "limit_text",
    "markdown_table",
    "vehicle_problem",
]


DEG = math.pi / 180

# The launch.
PITCH_RAD = Bound(
    1 * DEG,
    85 * DEG,
    "rad",
    "launch angle gamma0, 1 deg to 85 deg: below, the rocket meets the ground beside "
    "the launcher; above, it falls back on it — neither has a range to correct",
)
WIND_MPS = Bound(
    -30.0,
    30.0,
    "m/s",
    "range wind, > 0 headwind: 30 m/s is a storm (Beaufort 11); launch limits for "
    "unguided rockets are far lower",
)
RANGE_M = Bound(
    100.0,
    100_000.0,
    "m",
    "target range: closer than 100 m is inside the launcher's safety zone; at 100 km "
    "the apogee (about a quarter of the range) is near the top of the model's 32 km "
    "atmosphere",
)
SAMPLE_PERIOD_S = Bound(
    0.001,
    0.1,
    "s",
    "the unit's RM step and the loop's sample period: 1 ms is about the fastest step "
    "the Due computes with time to spare (about 20 % of its CPU at 1 kHz, see 'The "
    "correction unit'); 100 ms "
    "is half the fin lag's time constant",
)
# The same as a rate (the hardware-in-the-loop bench's --rate).
SAMPLE_RATE_HZ = Bound(
    1 / SAMPLE_PERIOD_S.high, 1 / SAMPLE_PERIOD_S.low, "Hz", "1 / sample_period_s"
)
ANALOG_OFFSET_M = Bound(
    -100_000.0,
    100_000.0,
    "m",
    "f_m at the unit's analog output's lowest code: within the longest range either way",
)
ANALOG_SPAN_M = Bound(
    0.0,
    1_000_000.0,
    "m",
    "f_m across the analog output's codes: beyond the slant range of any flight the "
    "vehicle rules allow (2,300 m/s ideal: about 600 km in vacuum)",
    low_open=True,
)

# The vehicle.
MASS_KG = Bound(
    0.1,
    2_000.0,
    "kg",
    "mass at launch: a small model rocket to well above the heaviest unguided "
    "artillery rockets (~800 kg)",
)
FUEL_MASS_KG = Bound(
    0.0,
    2_000.0,
    "kg",
    "propellant; with the two rules below (lighter than the rocket, at most 90 % of it)",
)
BURN_TIME_S = Bound(
    0.01, 120.0, "s", "motor burn time: solid motors burn from tens of ms to about two minutes"
)
THRUST_N = Bound(
    0.0,
    1e6,
    "N",
    "thrust while burning: 1 MN is beyond every motor of an unguided rocket; "
    "0 is no motor (the unit refuses a motor without impulse)",
    low_open=True,
)
CURVE_THRUST = Bound(0.0, THRUST_N.high, "N", "a thrust curve's point (0 at ignition and burnout)")
CALIBER_M = Bound(0.01, 1.0, "m", "reference diameter: 10 mm to 1 m")
LENGTH_M = Bound(0.1, 20.0, "m", "body length (kept for a later 6-DOF model)")
LAUNCH_SPEED_MPS = Bound(
    1.0,
    300.0,
    "m/s",
    "speed leaving the launcher (the study's is 26.7): below 1 m/s the point mass has no "
    "path to follow off the rail; 300 m/s is a gun-launched round",
)
DRAG_COEFFICIENT = Bound(
    0.05, 3.0, "", "Cx on the caliber area: rockets have 0.2 to 1.5 across their Mach range"
)
LIFT_SLOPE_PER_RAD = Bound(
    0.0, 50.0, "1/rad", "C_L_alpha on the caliber area: finned rockets have about 2 to 20"
)
DRAG_FORM_FACTOR = Bound(
    0.1,
    10.0,
    "",
    "scales a drag curve (what `calibrate` fits): a curve 10 times off is another rocket's",
)
CHARGE_TEMPERATURE_C = Bound(
    -60.0,
    80.0,
    "°C",
    "the propellant's temperature at launch: motors are qualified for "
    "about -40 to +50 °C; a grain in the sun or at an arctic site goes beyond",
)
CHARGE_TEMPERATURE_COEFFICIENT_PER_K = Bound(
    0.0,
    0.01,
    "1/K",
    "the motor's speed-up per kelvin: solid propellants burn 0.1 to 0.5 %/K faster when warm",
)
CHARGE_REFERENCE_TEMPERATURE_C = Bound(
    CHARGE_TEMPERATURE_C.low,
    CHARGE_TEMPERATURE_C.high,
    "°C",
    "the charge temperature the motor's thrust data are for (often 15 or 20 °C)",
)
# The burn-rate factor s = 1 + c (T_c - T_ref) a flight may have (a cross-field rule).
CHARGE_SCALE = Bound(0.5, 1.5, "", "the motor's burn-rate factor s = 1 + c (T_c - T_ref)")

# Curves (thrust against time, Cd against Mach). The unit holds each in a table of
# MAX_CURVE_POINTS points, every value a parameter of its block: 60 keeps the whole
# table within the protocol's 255 parameters (device.spec; RAM in PROTOCOL.md).
MAX_CURVE_POINTS = 60
CURVE_MACH = Bound(0.0, 10.0, "", "Mach of a drag curve's row: unguided rockets fly below 5")
CURVE_CD = Bound(0.0, DRAG_COEFFICIENT.high, "", "Cd of a drag curve's row")

# The launch site's air and a wind profile.
SITE_ALTITUDE_M = Bound(
    -500.0,
    5_000.0,
    "m",
    "the launcher's altitude above sea level (geopotential): the Dead Sea shore is at "
    "-430 m; no launch range lies above 5 km",
)
GROUND_TEMPERATURE_C = Bound(
    -60.0,
    60.0,
    "°C",
    "the air at the launcher: the records are -89 °C and +57 °C; no rocket is fired "
    "outside -60 to +60 °C",
)
# The ground pressure against the standard atmosphere's at the site's altitude: the
# sea-level records are 870 hPa (typhoon Tip) and 1084 hPa, 0.86 and 1.07 of 1013.25.
GROUND_PRESSURE_RATIO = Bound(0.85, 1.08, "", "ground pressure / the standard's at the site")
GROUND_PRESSURE_HPA = Bound(
    math.ceil(GROUND_PRESSURE_RATIO.low * _isa.pressure(SITE_ALTITUDE_M.high) / 10.0) / 10.0,
    math.floor(GROUND_PRESSURE_RATIO.high * _isa.pressure(SITE_ALTITUDE_M.low) / 10.0) / 10.0,
    "hPa",
    "the station pressure at the launcher: what the rule below allows at the highest and "
    "the lowest site",
)
PROFILE_ALTITUDE_M = Bound(
    0.0,
    30_000.0,
    "m",
    "a wind profile's row, above the launcher: from the ground to the top of the model's "
    "atmosphere",
)
PROFILE_SIGMA_MPS = Bound(
    0.0, 15.0, "m/s", "Monte Carlo: the wind's varying part along altitude, 1 sigma"
)
PROFILE_CORRELATION_M = Bound(
    200.0,
    20_000.0,
    "m",
    "Monte Carlo: the height over which that part decorrelates (e^-1): wind forecast "
    "errors stay alike over hundreds of metres to kilometres",
)


def site_problem(
    site_altitude_m: float, ground_pressure_hpa: float, standard_hpa: float
) -> str | None:
    """The cross-field rule a site breaks (the pressure against its altitude), as one
    line naming the field; None if none."""
    ratio = ground_pressure_hpa / standard_hpa
    if GROUND_PRESSURE_RATIO.accepts(ratio):
        return None
    lo = math.ceil(10.0 * GROUND_PRESSURE_RATIO.low * standard_hpa) / 10.0
    hi = math.floor(10.0 * GROUND_PRESSURE_RATIO.high * standard_hpa) / 10.0
    return (
        f"ground_pressure_hpa: {ground_pressure_hpa:g} hPa is not a pressure at "
        f"{site_altitude_m:g} m; allowed [{lo:.1f}, {hi:.1f}] hPa there "
        f"({GROUND_PRESSURE_RATIO.low:g}-{GROUND_PRESSURE_RATIO.high:g} of the standard "
        f"{standard_hpa:.1f} hPa)"
    )


# Cross-field rules of the vehicle (the unit checks them at COMMIT too).
MAX_PROPELLANT_FRACTION = 0.9  # no solid-motor rocket burns more than 90 % of its mass
MAX_IDEAL_DELTA_V_MPS = 2_000.0  # unguided rockets of the class reach 0.7-1.5 km/s


def ideal_delta_v_mps(mass_kg: float, fuel_mass_kg: float, impulse: float) -> float:
    """The rocket equation's speed gain with no drag or gravity: I/m_p * ln(m0/m1),
    and I/m0 as the propellant mass goes to 0 (the firmware computes the same)."""
    if fuel_mass_kg <= 0:
        return impulse / mass_kg
    return impulse / fuel_mass_kg * math.log(mass_kg / (mass_kg - fuel_mass_kg))


def vehicle_problem(
    mass_kg: float, fuel_mass_kg: float, impulse: float, impulse_field: str = "thrust_n"
) -> str | None:
    """The cross-field rule a vehicle breaks, as one line naming the field; None if none.
    `impulse`: the motor's total impulse (thrust x burn time for a constant motor)."""
    if not fuel_mass_kg < mass_kg:
        return f"fuel_mass_kg: must be less than mass_kg ({mass_kg:g} kg), got {fuel_mass_kg:g}"
    if fuel_mass_kg > MAX_PROPELLANT_FRACTION * mass_kg:
        return (
            f"fuel_mass_kg: at most {MAX_PROPELLANT_FRACTION:.0%} of mass_kg "
            f"({MAX_PROPELLANT_FRACTION * mass_kg:g} kg), got {fuel_mass_kg:g}"
        )
    dv = ideal_delta_v_mps(mass_kg, fuel_mass_kg, impulse)
    if dv > MAX_IDEAL_DELTA_V_MPS:
        return (
            f"{impulse_field}: the motor's impulse gives an ideal speed gain of {dv:,.0f} m/s; "
            f"at most {MAX_IDEAL_DELTA_V_MPS:,.0f} m/s for an unguided rocket"
        )
    return None


def curve_problem(
    x_name: str,
    xs: Sequence[float],
    y_name: str,
    ys: Sequence[float],
    y_bound: Bound,
    *,
    argument: Bound | None = None,
    first: float | None = None,
    minimum_points: int = 2,
) -> str | None:
    """What is wrong with a curve of points (xs strictly increasing, each y within
    y_bound), as one line naming the field and the point; None if nothing."""
    if len(xs) != len(ys):
        return f"{y_name}: {len(ys)} values for {len(xs)} points of {x_name}"
    if not minimum_points <= len(xs) <= MAX_CURVE_POINTS:
        return f"{x_name}: {len(xs)} points; a curve has {minimum_points} to {MAX_CURVE_POINTS}"
    if first is not None and xs[0] != first:
        return f"{x_name}: the first point must be at {first:g}, got {xs[0]:g}"
    for i, (x, y) in enumerate(zip(xs, ys, strict=True)):
        if argument is not None and not argument.accepts(x):
            return f"{x_name}: point {i + 1} is {x:g}, allowed {argument.allowed()}"
        if i and not x > xs[i - 1]:
            return f"{x_name}: point {i + 1} ({x:g}) is not after point {i} ({xs[i - 1]:g})"
        if not y_bound.accepts(y):
            return f"{y_name}: point {i + 1} is {y:g}, allowed {y_bound.allowed()}"
    return None


# The correction loop's design parameters (the study publishes none).
GAIN_RAD_PER_M = Bound(0.0, 1.0, "rad/m", "k: alpha per metre of range difference")
TIME_CONSTANT_S = Bound(0.01, 10.0, "s", "T of the fin lag")
ALPHA_LIMIT_RAD = Bound(
    0.0,
    0.35,
    "rad",
    "fin travel, the largest alpha either way: 20 deg, beyond it fins stall",
    low_open=True,
)

# Every bound by the name of the field it limits, for the manual's table and its test.
BOUNDS: dict[str, Bound] = {
    "pitch_rad": PITCH_RAD,
    "wind_mps": WIND_MPS,
    "range_m": RANGE_M,
    "sample_period_s": SAMPLE_PERIOD_S,
    "analog_offset_m": ANALOG_OFFSET_M,
    "analog_span_m": ANALOG_SPAN_M,
    "mass_kg": MASS_KG,
    "fuel_mass_kg": FUEL_MASS_KG,
    "burn_time_s": BURN_TIME_S,
    "thrust_n": THRUST_N,
    "caliber_m": CALIBER_M,
    "length_m": LENGTH_M,
    "launch_speed_mps": LAUNCH_SPEED_MPS,
    "drag_coefficient": DRAG_COEFFICIENT,
    "lift_slope_per_rad": LIFT_SLOPE_PER_RAD,
    "drag_form_factor": DRAG_FORM_FACTOR,
    "charge_temperature_coefficient_per_k": CHARGE_TEMPERATURE_COEFFICIENT_PER_K,
    "charge_reference_temperature_c": CHARGE_REFERENCE_TEMPERATURE_C,
    "charge_temperature_c": CHARGE_TEMPERATURE_C,
    "site_altitude_m": SITE_ALTITUDE_M,
    "ground_temperature_c": GROUND_TEMPERATURE_C,
    "ground_pressure_hpa": GROUND_PRESSURE_HPA,
    "profile_altitude_m": PROFILE_ALTITUDE_M,
    "profile_sigma_mps": PROFILE_SIGMA_MPS,
    "profile_correlation_m": PROFILE_CORRELATION_M,
    "gain_rad_per_m": GAIN_RAD_PER_M,
    "time_constant_s": TIME_CONSTANT_S,
    "alpha_limit_rad": ALPHA_LIMIT_RAD,
}


def markdown_table() -> str:
    """The manual's table of bounds (a test keeps docs/reference/bounds.md equal to it)."""
    rows = ["| field | allowed | why |", "|---|---|---|"]
    for name, bound in BOUNDS.items():
        allowed = bound.allowed()
        if name == "pitch_rad":
            allowed += f" ({bound.allowed(1 / DEG, 'deg')})"
        rows.append(f"| `{name}` | {allowed} | {bound.why} |")
    rows.append(
        f"| vehicle | `fuel_mass_kg` < `mass_kg`, at most {MAX_PROPELLANT_FRACTION:.0%} of it; "
        f"ideal speed gain ≤ {MAX_IDEAL_DELTA_V_MPS:,.0f} m/s | a solid motor burns at most "
        "~90 % of the rocket; an unguided rocket of the class gains 0.7–1.5 km/s |"
    )
    rows.append(
        f"| curves | at most {MAX_CURVE_POINTS} points each: a thrust curve from t = 0 s, "
        f"burnout at most {BURN_TIME_S.high:g} s, thrust {CURVE_THRUST.allowed()}; a drag curve "
        f"Mach {CURVE_MACH.allowed()}, Cd {CURVE_CD.allowed()}; each strictly increasing | "
        f"what the unit's tables hold; {CURVE_MACH.why.split(': ', 1)[1]} |"
    )
    rows.append(
        f"| site | `ground_pressure_hpa` {GROUND_PRESSURE_RATIO.low:g}–"
        f"{GROUND_PRESSURE_RATIO.high:g} × the standard atmosphere's at `site_altitude_m` | "
        "the sea-level records are 870 and 1084 hPa |"
    )
    rows.append(
        f"| wind profile | at most {MAX_CURVE_POINTS} rows, altitude strictly increasing, wind "
        f"{WIND_MPS.allowed()} at every row | what the unit's table holds |"
    )
    rows.append(
        f"| charge | s = 1 + c (T_c − T_ref) in {CHARGE_SCALE.allowed()} | a motor burning "
        "half or one and a half times as fast is outside its qualification |"
    )
    return "\n".join(rows)
