"""International Standard Atmosphere (ISO 2533 / ICAO), 0-32 km.

Three layers from the standard's constants: the troposphere (lapse rate
-6.5 K/km up to 11 km), the isothermal layer (216.65 K up to 20 km) and the
first stratospheric layer (+1 K/km up to 32 km). Below sea level the
troposphere formula is continued; the integrator briefly evaluates slightly
negative altitudes while it locates the impact.
"""

from __future__ import annotations

import math

import numpy as np

G0 = 9.80665  # standard gravity, m/s^2
R_AIR = 287.05287  # specific gas constant of dry air, J/(kg K)
GAMMA_AIR = 1.4  # ratio of specific heats of dry air: the speed of sound
T0 = 288.15  # sea-level temperature, K
P0 = 101_325.0  # sea-level pressure, Pa
RHO0 = P0 / (R_AIR * T0)  # sea-level density, kg/m^3 (1.225)
LAPSE_TROPOSPHERE = -0.0065  # K/m, 0-11 km
H_TROPOPAUSE = 11_000.0
T_TROPOPAUSE = T0 + LAPSE_TROPOSPHERE * H_TROPOPAUSE  # 216.65 K
H_STRATOSPHERE = 20_000.0
LAPSE_STRATOSPHERE = 0.001  # K/m, 20-32 km
MAX_ALTITUDE_M = 32_000.0

EXP_TROPOSPHERE = -G0 / (LAPSE_TROPOSPHERE * R_AIR)  # pressure exponent, 5.2559
P_TROPOPAUSE = P0 * (T_TROPOPAUSE / T0) ** EXP_TROPOSPHERE
SCALE_ISOTHERMAL = G0 / (R_AIR * T_TROPOPAUSE)  # 1/m
P_STRATOSPHERE = P_TROPOPAUSE * math.exp(-SCALE_ISOTHERMAL * (H_STRATOSPHERE - H_TROPOPAUSE))
EXP_STRATOSPHERE = -G0 / (LAPSE_STRATOSPHERE * R_AIR)


def temperature(altitude_m: float) -> float:
    """Air temperature in K at a geopotential altitude in m."""
    if altitude_m < H_TROPOPAUSE:
        return T0 + LAPSE_TROPOSPHERE * altitude_m
    if altitude_m < H_STRATOSPHERE:
        return T_TROPOPAUSE
    return T_TROPOPAUSE + LAPSE_STRATOSPHERE * (altitude_m - H_STRATOSPHERE)


def temperature_array(altitude_m: np.ndarray) -> np.ndarray:
    """`temperature` for an array of altitudes (the same arithmetic, layer by layer)."""
    t = T0 + LAPSE_TROPOSPHERE * altitude_m
    t = np.where(altitude_m < H_TROPOPAUSE, t, T_TROPOPAUSE)
    high = T_TROPOPAUSE + LAPSE_STRATOSPHERE * (altitude_m - H_STRATOSPHERE)
    return np.where(altitude_m < H_STRATOSPHERE, t, high)


def speed_of_sound(altitude_m: float) -> float:
    """a = sqrt(gamma R T) in m/s: the Mach number's denominator."""
    return math.sqrt(GAMMA_AIR * R_AIR * temperature(altitude_m))


def speed_of_sound_array(altitude_m: np.ndarray) -> np.ndarray:
    return np.sqrt(GAMMA_AIR * R_AIR * temperature_array(altitude_m))


def pressure(altitude_m: float) -> float:
    """Static pressure in Pa at a geopotential altitude in m."""
    if altitude_m < H_TROPOPAUSE:
        return P0 * (temperature(altitude_m) / T0) ** EXP_TROPOSPHERE
    if altitude_m < H_STRATOSPHERE:
        return P_TROPOPAUSE * math.exp(-SCALE_ISOTHERMAL * (altitude_m - H_TROPOPAUSE))
    return P_STRATOSPHERE * (temperature(altitude_m) / T_TROPOPAUSE) ** EXP_STRATOSPHERE


def _troposphere_density(theta):
    """rho = rho0 * theta^(exponent - 1), theta = T/T0: one pow, the hot path of every
    flight (theta a float or an array)."""
    return RHO0 * theta ** (EXP_TROPOSPHERE - 1.0)


def density(altitude_m: float) -> float:
    """Air density in kg/m^3 at a geopotential altitude in m (ideal gas)."""
    if altitude_m < H_TROPOPAUSE:
        return _troposphere_density(1.0 + (LAPSE_TROPOSPHERE / T0) * altitude_m)
    return pressure(altitude_m) / (R_AIR * temperature(altitude_m))


def density_array(altitude_m: np.ndarray) -> np.ndarray:
    """`density` for an array of altitudes: the troposphere in one numpy expression,
    the rare values above it one by one through `density`."""
    theta = 1.0 + (LAPSE_TROPOSPHERE / T0) * altitude_m
    rho = _troposphere_density(np.maximum(theta, 1e-9))  # (theta < 0 only far above 32 km)
    high = altitude_m >= H_TROPOPAUSE
    if np.any(high):
        rho[high] = [density(v) for v in altitude_m[high]]
    return rho


def altitude_from_pressure(pressure_pa: float) -> float:
    """Inverse of `pressure` (what a barometric altimeter computes), in m."""
    if pressure_pa > P_TROPOPAUSE:
        return (T0 / LAPSE_TROPOSPHERE) * ((pressure_pa / P0) ** (1.0 / EXP_TROPOSPHERE) - 1.0)
    if pressure_pa > P_STRATOSPHERE:
        return H_TROPOPAUSE - math.log(pressure_pa / P_TROPOPAUSE) / SCALE_ISOTHERMAL
    ratio = (pressure_pa / P_STRATOSPHERE) ** (1.0 / EXP_STRATOSPHERE)
    return H_STRATOSPHERE + (T_TROPOPAUSE / LAPSE_STRATOSPHERE) * (ratio - 1.0)
