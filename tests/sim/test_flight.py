import math

import numpy as np
import pytest

from sim import FlightConfig, Vehicle, fly_reference, simulate

from . import independent_model


@pytest.mark.parametrize("wind", [-2.0, 10.0, 22.0])
def test_uncorrected_flight_matches_an_independent_solver(wind):
    config = FlightConfig(wind_mps=wind)
    expected_range, expected_time = independent_model.fly(config)
    result = simulate(config)
    assert result.range_m == pytest.approx(expected_range, abs=0.05)
    assert result.flight_time_s == pytest.approx(expected_time, abs=1e-3)


@pytest.mark.parametrize("wind", [-2.0, 22.0])
def test_closed_loop_flight_matches_an_independent_solver(wind):
    # The independent model flies the RM inside the same ODE; sim reads it as a signal.
    config = FlightConfig(wind_mps=wind, reference_wind_mps=10.0, correction=True)
    expected_range, _ = independent_model.fly(config)
    assert simulate(config).range_m == pytest.approx(expected_range, abs=0.1)


# The wind models' grid: gamma0 low to high, tailwinds, calm, headwinds past 20 m/s.
RELATIVE_GRID = [(p, w) for p in (0.3, 0.6, 0.785, 1.1) for w in (-15.0, -5.0, 0.0, 10.0, 22.0)]


@pytest.mark.parametrize(("pitch", "wind"), RELATIVE_GRID)
def test_the_relative_wind_model_matches_an_independent_solver(pitch, wind):
    config = FlightConfig(pitch_rad=pitch, wind_mps=wind, wind_model="relative")
    expected_range, expected_time = independent_model.fly(config)
    result = simulate(config)
    assert result.range_m == pytest.approx(expected_range, abs=0.05)
    assert result.flight_time_s == pytest.approx(expected_time, abs=1e-3)


@pytest.mark.parametrize(
    ("wind", "models"),
    [
        (22.0, ("relative", None)),
        (-8.0, ("relative", None)),
        (22.0, ("relative", "study")),
        (-8.0, ("study", "relative")),
    ],
)
def test_closed_loop_flights_of_either_model_match_an_independent_solver(wind, models):
    rocket, reference = models
    config = FlightConfig(
        wind_mps=wind,
        reference_wind_mps=10.0,
        correction=True,
        wind_model=rocket,
        reference_wind_model=reference,
    )
    expected_range, _ = independent_model.fly(config)
    assert simulate(config).range_m == pytest.approx(expected_range, abs=0.1)


@pytest.mark.parametrize("pitch", [0.3, 0.785, 1.2])
def test_in_still_air_the_two_wind_models_are_one(pitch):
    study = simulate(FlightConfig(pitch_rad=pitch, wind_mps=0.0))
    relative = simulate(FlightConfig(pitch_rad=pitch, wind_mps=0.0, wind_model="relative"))
    assert relative.range_m == pytest.approx(study.range_m, abs=1e-3)
    assert relative.apogee_m == pytest.approx(study.apogee_m, abs=1e-3)


def test_weathercocking_lowers_a_headwind_flight_and_raises_a_tailwind_one():
    def flight(wind, model):
        return simulate(FlightConfig(wind_mps=wind, wind_model=model))

    for wind, lower in ((10.0, True), (-10.0, False)):
        study, relative = flight(wind, "study"), flight(wind, "relative")
        assert (relative.apogee_m < study.apogee_m) is lower
    calm = flight(0.0, "relative").range_m
    head, tail = flight(10.0, "relative").range_m - calm, flight(-10.0, "relative").range_m - calm
    # The body turns into the wind either way: no longer the study's near-mirror image.
    assert abs(abs(head) - abs(tail)) > 0.1 * max(abs(head), abs(tail))


def test_a_flight_with_its_reference_wind_flies_the_reference():
    result = simulate(FlightConfig(wind_mps=10.0, correction=True), series=True)
    assert result.range_m == pytest.approx(result.reference_range_m, abs=0.01)
    assert np.max(np.abs(result.series.delta)) < 0.05
    assert np.max(np.abs(result.series.alpha)) < 1e-5


def test_burnout_is_a_knot_of_the_integration():
    vehicle = Vehicle()
    result = simulate(FlightConfig(), series=True)
    series = result.series
    # Speed peaks at burnout and the Hermite series has its maximum on that sample's neighbour.
    t_peak = series.t[np.argmax(series.v)]
    assert abs(t_peak - vehicle.burn_time_s) <= 0.01
    assert result.max_speed_mps >= series.v.max() - 1e-9


def test_headwind_shortens_and_tailwind_lengthens_the_flight():
    calm = simulate(FlightConfig(wind_mps=0.0)).range_m
    assert simulate(FlightConfig(wind_mps=10.0)).range_m < calm
    assert simulate(FlightConfig(wind_mps=-10.0)).range_m > calm


def test_correction_pulls_the_range_toward_the_reference():
    reference = simulate(FlightConfig(wind_mps=10.0)).range_m
    for wind in (-2.0, 22.0):
        open_loop = simulate(FlightConfig(wind_mps=wind, reference_wind_mps=10.0))
        closed = simulate(FlightConfig(wind_mps=wind, reference_wind_mps=10.0, correction=True))
        assert abs(closed.range_m - reference) < 0.2 * abs(open_loop.range_m - reference)


def test_a_rocket_behind_its_reference_gets_positive_alpha():
    series = simulate(
        FlightConfig(wind_mps=22.0, reference_wind_mps=10.0, correction=True), series=True
    ).series
    behind = series.delta < -1.0
    assert behind.any()
    assert np.all(series.alpha[behind][10:] > 0)  # after the lag has caught up
    assert np.max(np.abs(series.alpha)) <= FlightConfig().loop.alpha_limit_rad


def test_series_columns_are_consistent():
    result = simulate(FlightConfig(wind_mps=16.0, reference_wind_mps=10.0), series=True)
    s = result.series
    assert s.t[0] == 0.0 and s.t[-1] == pytest.approx(result.flight_time_s)
    assert np.all(np.diff(s.t) > 0)
    assert s.x[-1] == pytest.approx(result.range_m)
    assert abs(s.y[-1]) < 1e-6
    assert np.allclose(s.f_rocket, np.hypot(s.x, s.y), atol=1e-6)  # ideal sensors
    assert np.allclose(s.delta, s.f_rocket - s.f_reference)
    assert np.max(s.y) == pytest.approx(result.apogee_m, abs=0.01)
    assert np.all(s.alpha == 0.0)  # uncorrected


def test_reference_signal_holds_after_the_reference_lands():
    # Into a stronger headwind the loop lifts the rocket, which lands after the RM.
    result = simulate(
        FlightConfig(wind_mps=22.0, reference_wind_mps=10.0, correction=True), series=True
    )
    reference = fly_reference(result.config)
    assert reference.landing_time_s < result.flight_time_s
    after = result.series.t > reference.landing_time_s
    assert after.any()
    assert np.all(result.series.f_reference[after] == reference.landing_f_m)
    assert reference.landing_f_m == pytest.approx(reference.range_m, abs=1e-6)


def test_a_reference_for_another_wind_is_refused():
    reference = fly_reference(FlightConfig(wind_mps=5.0))
    with pytest.raises(ValueError, match="reference"):
        simulate(FlightConfig(wind_mps=10.0, correction=True), reference=reference)


def test_pitch_changes_the_flight():
    low = simulate(FlightConfig(pitch_rad=math.radians(20)))
    high = simulate(FlightConfig(pitch_rad=math.radians(60)))
    assert low.apogee_m < high.apogee_m
    assert low.flight_time_s < high.flight_time_s
