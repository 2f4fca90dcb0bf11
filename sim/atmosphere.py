"""International Standard Atmosphere (ISO 2533 / ICAO), 0-32 km.

Three layers from the standard's constants: the troposphere (lapse rate
-6.5 K/km up to 11 km), the isothermal layer (216.65 K up to 20 km) and the
first stratospheric layer (+1 K/km up to 32 km). Below sea level the
troposphere formula is continued; the integrator briefly evaluates slightly
negative altitudes while it locates the impact.
"""

from __future__ import annotations

import functools
import math
from typing import overload

import numpy as np

from sim._arrays import FloatArray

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
SCALE_ISOTHERMAL = G0 / (R_AIR * T_TROPOPAUSE)  # 1/m
EXP_STRATOSPHERE = -G0 / (LAPSE_STRATOSPHERE * R_AIR)


@overload
def _troposphere_density(ground_density: float, theta: float) -> float: ...
@overload
def _troposphere_density(ground_density: float, theta: FloatArray) -> FloatArray: ...
def _troposphere_density(ground_density: float, theta: float | FloatArray) -> float | FloatArray:
    """rho = rho_ground * theta^(exponent - 1), theta = T / T_ground: one pow, the hot
    path of every flight (theta a float or an array)."""
    # (float ** float is Any to typeshed: a negative base gives a complex; theta > 0 here)
    rho: float | FloatArray = ground_density * theta ** (EXP_TROPOSPHERE - 1.0)
    return rho


class Air:
    """The air over a launch site: the standard's layers shifted.

    Heights y are above the launcher, at geopotential altitude h = site + y. The
    temperature is T_ISA(h) + dT with dT = T_ground - T_ISA(site): the standard's
    lapse rates, shifted; the pressure is integrated hydrostatically up from the
    ground pressure through that temperature profile (closed form per layer), the
    density is the ideal gas law's, the speed of sound sqrt(gamma R T). The site is
    in the troposphere (its bounds: sim.bounds.SITE_ALTITUDE_M), so y = 0 is too.

    The standard atmosphere is the standard site's (0 m, 15 °C, 1013.25 hPa):
    `STANDARD_AIR`, whose functions are this module's `temperature`, `pressure`,
    `density`: each formula is written once, here.
    """

    def __init__(
        self, site_altitude_m: float, ground_temperature_k: float, ground_pressure_pa: float
    ):
        self.site_altitude_m = site_altitude_m
        self.ground_temperature_k = t_g = ground_temperature_k
        self.ground_pressure_pa = p_g = ground_pressure_pa
        # (the site is in the troposphere: the standard's temperature there is its lapse's)
        self.temperature_shift_k = t_g - (T0 + LAPSE_TROPOSPHERE * site_altitude_m)
        y_trop = H_TROPOPAUSE - site_altitude_m  # the layers' tops above the launcher
        y_strat = H_STRATOSPHERE - site_altitude_m
        t_trop = T_TROPOPAUSE + self.temperature_shift_k
        p_trop: float = p_g * (t_trop / t_g) ** EXP_TROPOSPHERE
        scale = G0 / (R_AIR * t_trop)
        p_strat: float = p_trop * math.exp(-scale * (y_strat - y_trop))
        rho_g = p_g / (R_AIR * t_g)
        k = LAPSE_TROPOSPHERE / t_g  # theta = T / T_ground = 1 + k y in the troposphere
        self.ground_density = rho_g
        self.tropopause_pressure_pa, self.stratosphere_pressure_pa = p_trop, p_strat

        # The temperature law, for a height and for an array of them (the same
        # arithmetic, layer by layer; a test checks they agree).
        def temp(y: float) -> float:
            if y < y_trop:
                return t_g + LAPSE_TROPOSPHERE * y
            if y < y_strat:
                return t_trop
            return t_trop + LAPSE_STRATOSPHERE * (y - y_strat)

        def temp_array(y: FloatArray) -> FloatArray:
            t = np.where(y < y_trop, t_g + LAPSE_TROPOSPHERE * y, t_trop)
            return np.where(y < y_strat, t, t_trop + LAPSE_STRATOSPHERE * (y - y_strat))

        def press(y: float) -> float:
            if y < y_trop:
                ratio: float = (temp(y) / t_g) ** EXP_TROPOSPHERE  # (float ** float: Any)
                return p_g * ratio
            if y < y_strat:
                return p_trop * math.exp(-scale * (y - y_trop))
            ratio_strat: float = (temp(y) / t_trop) ** EXP_STRATOSPHERE
            return p_strat * ratio_strat

        def dens(y: float) -> float:
            if y < y_trop:
                return _troposphere_density(rho_g, 1.0 + k * y)
            return press(y) / (R_AIR * temp(y))

        def dens_array(y: FloatArray) -> FloatArray:
            # (theta < 0 only far above 32 km)
            rho = _troposphere_density(rho_g, np.maximum(1.0 + k * y, 1e-9))
            high = y >= y_trop
            if np.any(high):  # the rare heights above the troposphere one by one
                rho[high] = [dens(v) for v in y[high]]
            return rho

        self.temperature, self.temperature_array = temp, temp_array
        self.pressure, self.density, self.density_array = press, dens, dens_array

    def speed_of_sound(self, y: float) -> float:
        """a = sqrt(gamma R T) in m/s: the Mach number's denominator."""
        return math.sqrt(GAMMA_AIR * R_AIR * self.temperature(y))

    def speed_of_sound_array(self, y: FloatArray) -> FloatArray:
        return np.sqrt(GAMMA_AIR * R_AIR * self.temperature_array(y))


# The standard atmosphere: the standard site's air, heights above sea level.
STANDARD_AIR = Air(0.0, T0, P0)
temperature = STANDARD_AIR.temperature  # K at a geopotential altitude in m
temperature_array = STANDARD_AIR.temperature_array
pressure = STANDARD_AIR.pressure  # Pa
density = STANDARD_AIR.density  # kg/m^3 (ideal gas)
density_array = STANDARD_AIR.density_array
speed_of_sound = STANDARD_AIR.speed_of_sound  # m/s
speed_of_sound_array = STANDARD_AIR.speed_of_sound_array
P_TROPOPAUSE = STANDARD_AIR.tropopause_pressure_pa
P_STRATOSPHERE = STANDARD_AIR.stratosphere_pressure_pa


def altitude_from_pressure(pressure_pa: float) -> float:
    """Inverse of `pressure` (what a barometric altimeter computes), in m."""
    if pressure_pa > P_TROPOPAUSE:
        theta: float = (pressure_pa / P0) ** (1.0 / EXP_TROPOSPHERE)  # (float ** float: Any)
        return (T0 / LAPSE_TROPOSPHERE) * (theta - 1.0)
    if pressure_pa > P_STRATOSPHERE:
        return H_TROPOPAUSE - math.log(pressure_pa / P_TROPOPAUSE) / SCALE_ISOTHERMAL
    ratio: float = (pressure_pa / P_STRATOSPHERE) ** (1.0 / EXP_STRATOSPHERE)
    return H_STRATOSPHERE + (T_TROPOPAUSE / LAPSE_STRATOSPHERE) * (ratio - 1.0)


KELVIN = 273.15  # 0 °C in K
STANDARD_TEMPERATURE_C = T0 - KELVIN  # 15 °C
STANDARD_PRESSURE_HPA = P0 / 100.0  # 1013.25 hPa


def isa_pressure_hpa(site_altitude_m: float) -> float:
    """The standard atmosphere's pressure at a site, hPa (what None means for a site's
    ground pressure)."""
    return pressure(site_altitude_m) / 100.0


def isa_temperature_c(site_altitude_m: float) -> float:
    return temperature(site_altitude_m) - KELVIN


@functools.lru_cache(maxsize=256)
def site_air(
    site_altitude_m: float, ground_temperature_c: float, ground_pressure_hpa: float
) -> Air:
    """The Air of a site, built once per site (every piece of every flight asks)."""
    if (site_altitude_m, ground_temperature_c, ground_pressure_hpa) == (
        0.0,
        STANDARD_TEMPERATURE_C,
        STANDARD_PRESSURE_HPA,
    ):
        return STANDARD_AIR
    return Air(site_altitude_m, ground_temperature_c + KELVIN, 100.0 * ground_pressure_hpa)
