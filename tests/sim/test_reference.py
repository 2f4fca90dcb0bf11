import math

import numpy as np
import pytest

from sim import FlightConfig, fly_reference, simulate


@pytest.fixture(scope="module")
def reference():
    return fly_reference(FlightConfig(wind_mps=10.0))


def test_reference_is_the_uncorrected_flight_in_the_reference_wind(reference):
    open_loop = simulate(FlightConfig(wind_mps=10.0))
    assert reference.range_m == pytest.approx(open_loop.range_m, abs=1e-9)
    assert reference.landing_time_s == pytest.approx(open_loop.flight_time_s, abs=1e-9)


def test_signal_is_the_distance_from_the_launcher(reference):
    t = np.linspace(0.0, reference.landing_time_s, 500)
    x_m, y_m = reference.positions(t)
    assert np.allclose(reference.f_m_series(t), np.hypot(x_m, y_m), atol=0.05)
    assert reference.f_m(0.0) == 0.0


def test_signal_holds_its_landing_value(reference):
    for late in (reference.landing_time_s, reference.landing_time_s + 5.0, 1e4):
        assert reference.f_m(late) == reference.landing_f_m
    assert reference.landing_f_m == pytest.approx(reference.range_m, abs=1e-6)


def test_signal_grows_while_the_reference_flies(reference):
    t = np.linspace(0.0, reference.landing_time_s, 2_000)
    assert np.all(np.diff(reference.f_m_series(t)) > 0)


def test_reference_config_ignores_the_actual_wind_and_the_loop():
    a = FlightConfig(wind_mps=22.0, reference_wind_mps=10.0, correction=True)
    b = FlightConfig(wind_mps=-2.0, reference_wind_mps=10.0)
    assert a.reference() == b.reference()
    assert fly_reference(a).matches(b)
    assert math.isclose(fly_reference(a).range_m, fly_reference(b).range_m)
