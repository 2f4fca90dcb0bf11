"""The launch site's air and wind profiles: the atmosphere against values
computed by hand and by integrating the hydrostatic equation, the standard site to the
bit, profiles against constants and against the independent model, the Monte Carlo's
correlated profile dispersion."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pydantic import ValidationError
from scipy.integrate import solve_ivp

from sim import FlightConfig, Vehicle, atmosphere, fly_reference, simulate, wind_sweep
from sim.atmosphere import STANDARD_AIR, Air, site_air
from sim.discrete import SampledLoop
from sim.montecarlo import Dispersion, fly_chunk
from sim.weather import ProfileDispersion, Site, WindProfile

from . import independent_model

R, G = 287.05287, 9.80665
HOT = Site(site_altitude_m=0.0, ground_temperature_c=40.0, ground_pressure_hpa=1005.0)
COLD = Site(site_altitude_m=200.0, ground_temperature_c=-30.0, ground_pressure_hpa=1035.0)
HIGH = Site(site_altitude_m=2_500.0, ground_temperature_c=30.0, ground_pressure_hpa=760.0)


def test_the_standard_site_is_todays_atmosphere_to_the_bit():
    assert Site().air() is STANDARD_AIR
    assert site_air(0.0, 15.0, 1013.25) is STANDARD_AIR
    general = Air(0.0, 15.0 + atmosphere.KELVIN, 1013.25 * 100.0)  # the formulas, not a shortcut
    heights = np.linspace(-500.0, 32_000.0, 20_001)
    for y in heights[::50]:
        assert general.density(y) == atmosphere.density(y)
        assert general.pressure(y) == atmosphere.pressure(y)
        assert general.speed_of_sound(y) == atmosphere.speed_of_sound(y)
    assert np.array_equal(general.density_array(heights), atmosphere.density_array(heights))
    assert np.array_equal(
        general.speed_of_sound_array(heights), atmosphere.speed_of_sound_array(heights)
    )


# Worked by hand (a calculator, model.md's constants): T = T_g - 0.0065 y; p = p_g (T /
# T_g)^5.25588; rho = p / (R T); a = sqrt(1.4 R T); a hot, a cold and a high site.
HAND = [
    # site, y, T K, p Pa, rho kg/m^3, a m/s
    (HOT, 0.0, 313.15, 100_500.0, 1.118026, 354.7490),
    (HOT, 3_000.0, 293.65, 71_681.85, 0.850388, 343.5263),
    (COLD, 2_000.0, 230.15, 77_538.56, 1.173667, 304.1238),
    (COLD, 0.0, 243.15, 103_500.0, 1.482874, 312.5951),
    (COLD, 5_000.0, 210.65, 48_689.10, 0.805208, 290.9549),
    (HIGH, 0.0, 303.15, 76_000.0, 0.873362, 349.0388),
    (HIGH, 1_500.0, 293.4, 64_001.98, 0.759926, 343.3800),
    # above the shifted tropopause (8,500 m over a 2,500 m site): isothermal at
    # 216.65 + 31.25 K, p = p_trop exp(-g (y - 8500) / (R T))
    (HIGH, 9_500.0, 247.9, 22_998.47, 0.323192, 315.6336),
]


@pytest.mark.parametrize("case", range(len(HAND)))
def test_site_air_against_values_worked_by_hand(case):
    site, y, t, p, rho, a = HAND[case]
    air = site.air()
    assert air.temperature(y) == pytest.approx(t, abs=1e-9)
    assert air.pressure(y) == pytest.approx(p, rel=2e-6)
    assert air.density(y) == pytest.approx(rho, rel=2e-6)
    assert air.speed_of_sound(y) == pytest.approx(a, rel=1e-6)


@pytest.mark.parametrize("site", [HOT, COLD, HIGH], ids=["hot", "cold", "high"])
def test_the_pressure_is_the_hydrostatic_equation_integrated_from_the_ground(site):
    """dp/dy = -p g / (R T(y)), T(y) = T_ISA(site + y) + dT, from the ground pressure:
    integrated numerically through the tropopause and the isothermal layer."""
    air = site.air()
    shift = site.temperature_c + 273.15 - (288.15 - 0.0065 * site.site_altitude_m)

    def temperature(y):
        h = site.site_altitude_m + y
        isa = (
            288.15 - 0.0065 * h
            if h < 11_000
            else (216.65 if h < 20_000 else 216.65 + 0.001 * (h - 20_000))
        )
        return isa + shift

    heights = [0.0, 1_000.0, 5_000.0, 10_000.0 - site.site_altitude_m, 15_000.0, 24_000.0]
    sol = solve_ivp(
        lambda y, p: [-p[0] * G / (R * temperature(y))],
        (0.0, heights[-1]),
        [site.pressure_hpa * 100.0],
        t_eval=heights,
        rtol=1e-12,
        atol=1e-9,
        max_step=50.0,
    )
    for y, p in zip(heights, sol.y[0]):
        assert air.pressure(y) == pytest.approx(p, rel=1e-9)
        assert air.temperature(y) == pytest.approx(temperature(y), abs=1e-9)
        assert air.density(y) == pytest.approx(p / (R * temperature(y)), rel=1e-9)
    # The layers are the standard's, shifted: the tropopause at 11 km above sea level.
    top = 11_000.0 - site.site_altitude_m
    assert air.temperature(top + 1.0) == air.temperature(top + 5_000.0)


def test_a_site_refuses_what_no_real_site_has():
    with pytest.raises(
        ValidationError,
        match=r"ground_pressure_hpa: 1013.25 hPa is not a "
        r"pressure at 3000 m; allowed \[596.0, 757.1\] hPa",
    ):
        Site(site_altitude_m=3_000.0, ground_pressure_hpa=1013.25)
    with pytest.raises(ValidationError, match="site_altitude_m"):
        Site(site_altitude_m=6_000.0)
    with pytest.raises(ValidationError, match="ground_temperature_c"):
        Site(ground_temperature_c=70.0)
    # Not given: the standard atmosphere's at the site.
    site = Site(site_altitude_m=1_500.0)
    assert site.temperature_c == pytest.approx(5.25)
    assert site.pressure_hpa == pytest.approx(845.56, abs=0.01)
    assert site.air().density(0.0) == pytest.approx(atmosphere.density(1_500.0), rel=1e-14)


def test_the_air_changes_the_flight():
    base = simulate(FlightConfig()).range_m
    hot_high = simulate(FlightConfig(site=HIGH)).range_m
    cold = simulate(FlightConfig(site=COLD)).range_m
    assert hot_high - base > 500.0  # thin air: far less drag
    assert cold < base - 100.0


def test_a_constant_profile_is_the_wind():
    for rows in ([(0.0, 16.0)], [(0.0, 16.0), (2_000.0, 16.0), (9_000.0, 16.0)]):
        profile = WindProfile(altitudes_m=[r[0] for r in rows], winds_mps=[r[1] for r in rows])
        for correction in (False, True):
            wind = FlightConfig(wind_mps=16.0, reference_wind_mps=10.0, correction=correction)
            flown = wind.model_copy(update={"wind_profile": profile})
            assert simulate(flown).range_m == simulate(wind).range_m


def test_a_profile_that_differs_only_above_apogee_changes_nothing():
    config = FlightConfig(wind_mps=10.0, correction=True)
    apogee = simulate(config).apogee_m
    low = ((0.0, 6.0), (apogee / 2, 14.0), (apogee + 200.0, 12.0))
    above = (*low, (apogee + 800.0, -20.0), (apogee + 3_000.0, 25.0))

    def profile(rows):
        return WindProfile(altitudes_m=[r[0] for r in rows], winds_mps=[r[1] for r in rows])

    one, two = (
        simulate(
            config.model_copy(
                update={"wind_profile": profile(rows), "reference_wind_profile": profile(low)}
            )
        )
        for rows in (low, above)
    )
    assert one.range_m == two.range_m
    assert abs(one.range_m - simulate(config).range_m) > 10.0  # the profile itself matters


PROFILE_CSV = "altitude_m,wind_mps\n0,4\n500,9\n1500,14\n3000,11\n6000,20\n"
FORECAST_CSV = "altitude_m,wind_mps\n0,5\n1000,10\n4000,12\n"


def _profile(csv):
    heights, winds = independent_model.read_profile_csv(csv)
    return WindProfile(altitudes_m=heights, winds_mps=winds)


@pytest.mark.parametrize("site", [Site(), HIGH, COLD], ids=["standard", "hot high", "cold"])
@pytest.mark.parametrize("model", ["study", "relative"])
@pytest.mark.parametrize("correction", [False, True])
def test_site_and_profiles_match_the_independent_model(site, model, correction):
    config = FlightConfig(
        site=site,
        wind_profile=_profile(PROFILE_CSV),
        reference_wind_profile=_profile(FORECAST_CSV),
        wind_model=model,
        correction=correction,
    )
    expected_range, expected_time = independent_model.fly(
        config, wind_csv=PROFILE_CSV, reference_wind_csv=FORECAST_CSV
    )
    result = simulate(config)
    assert result.range_m == pytest.approx(expected_range, abs=0.05)
    assert result.flight_time_s == pytest.approx(expected_time, abs=1e-3)


def test_a_site_with_a_drag_curve_and_constant_winds_matches_the_independent_model():
    csv = "mach,cd\n0.3,0.5\n0.8,0.6\n1.0,0.9\n1.3,0.8\n"
    vehicle = Vehicle(
        drag_curve={"mach": [0.3, 0.8, 1.0, 1.3], "drag_coefficients": [0.5, 0.6, 0.9, 0.8]},
        drag_form_factor=2.0,
    )
    config = FlightConfig(
        vehicle=vehicle, site=HIGH, wind_mps=14.0, reference_wind_mps=10.0, correction=True
    )
    expected_range, _ = independent_model.fly(config, drag_csv=csv)
    assert simulate(config).range_m == pytest.approx(expected_range, abs=0.05)


def test_table2_adds_the_deviation_at_every_level():
    forecast = _profile(FORECAST_CSV)
    base = FlightConfig(reference_wind_profile=forecast, wind_profile=forecast)
    row = wind_sweep(base, [6.0])[0]
    shifted = base.with_wind_deviation(6.0)
    assert shifted.wind_profile.winds_mps == (11.0, 16.0, 18.0)
    assert shifted.reference_wind_profile == forecast
    assert row.uncorrected_m == simulate(shifted).range_m
    with pytest.raises(
        ValueError,
        match=r"reference_wind_profile: \+20 m/s at every level "
        r"puts row 3 \(12 m/s\) at 32 m/s; allowed \[-30, 30\] m/s",
    ):
        base.with_wind_deviation(20.0)


@pytest.mark.slow
def test_the_sampled_loop_flies_the_site_and_the_profile_alike_alone_and_in_a_batch():
    config = FlightConfig(
        site=HIGH,
        wind_profile=_profile(PROFILE_CSV),
        reference_wind_profile=_profile(FORECAST_CSV),
        correction=True,
    )

    ref = fly_reference(config)
    alone = SampledLoop(config, None, 0.01)
    batch = SampledLoop(
        config,
        ProfileDispersion(
            config.rocket_wind(), np.zeros(3), 0.0, 1_000.0, 10_000.0, np.random.default_rng(1)
        ),
        0.01,
    )
    while not (alone.done and batch.done):
        alone.step(ref.f_m(alone.state.t)) if not alone.done else None
        batch.step(ref.f_m(batch.state.t)) if not batch.done else None
    assert np.all(batch.state.range_m == alone.state.range_m[0])
    assert alone.state.range_m[0] == pytest.approx(simulate(config).range_m, abs=1.0)


def test_the_profile_dispersion_is_correlated_along_height():
    rng = np.random.default_rng(7)
    field = ProfileDispersion(
        WindProfile.constant(0.0), np.zeros(40_000), 3.0, 1_000.0, 6_000.0, rng
    )
    at = {h: field.varying(np.full(40_000, h)) for h in (0.0, 500.0, 1_000.0, 3_000.0, 5_000.0)}
    for values in at.values():
        assert values.std() == pytest.approx(3.0, rel=0.03)  # stationary from the ground up
    for dh in (500.0, 1_000.0, 3_000.0):
        r = np.corrcoef(at[0.0], at[dh])[0, 1]
        assert r == pytest.approx(math.exp(-dh / 1_000.0), abs=0.02)


@pytest.mark.slow
def test_a_montecarlo_with_profiles_is_seeded_and_spreads_wider_with_the_varying_part():
    config = FlightConfig(
        reference_wind_profile=_profile(FORECAST_CSV), wind_profile=_profile(FORECAST_CSV)
    )
    calm = Dispersion(flights=200, seed=3, wind_sigma_mps=0.0, profile_sigma_mps=0.0)
    varying = calm.model_copy(update={"profile_sigma_mps": 4.0})
    nothing = fly_chunk(config, calm, 0, 200)
    # No dispersion at all: every flight is the RM's own flight (no correction needed).
    assert np.ptp(nothing.uncorrected_m) == 0.0
    one, again = fly_chunk(config, varying, 0, 200), fly_chunk(config, varying, 0, 200)
    assert np.array_equal(one.corrected_m, again.corrected_m)
    spread = np.std(one.uncorrected_m)
    assert spread > 20.0 and np.std(one.corrected_m) < spread


def test_the_barometer_reads_the_sites_air_through_the_standard_atmosphere():
    """Zeroed at the launcher, the altimeter is exact in the standard air and reads low
    on a hot day (the warm air's pressure falls slower than the standard's)."""
    from sim.sensor_errors import BarometerErrors, SampledSensors, SensorErrors

    errors = SensorErrors(barometer=BarometerErrors(bias_pa=1e-9))
    heights = np.array([0.0, 1_000.0, 3_000.0])
    standard = SampledSensors(errors, 3, 0.01).altitude(heights)
    assert standard == pytest.approx(heights, abs=1e-6)
    hot = SampledSensors(errors, 3, 0.01, HOT.air()).altitude(heights)
    assert hot[0] == pytest.approx(0.0, abs=1e-6)
    # about dT / T of the height: 25 K / 288 K of 3 km
    assert 3_000.0 - hot[2] == pytest.approx(3_000.0 * 25.0 / 288.15, rel=0.1)
