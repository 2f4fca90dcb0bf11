"""Sensor errors in the sampled loop: off by default, seeded, with the signs physics wants."""

import numpy as np
import pytest
from pydantic import ValidationError

from sim import FlightConfig, fly_reference
from sim.discrete import SampledLoop
from sim.sensor_errors import BarometerErrors, SensorErrors, SpeedSensorErrors

CONFIG = FlightConfig(wind_mps=22.0, reference_wind_mps=10.0, correction=True)
REFERENCE = fly_reference(CONFIG)


def fly(sensors, n=1):
    loop = SampledLoop(CONFIG, [22.0] * n, 0.01, sensors)
    while not loop.done:
        loop.step(REFERENCE.f_m(loop.state.t))
    return loop.state.range_m


IDEAL = fly(None)[0]


def test_zero_errors_are_the_ideal_sensors():
    assert SensorErrors().ideal
    assert fly(SensorErrors(seed=7))[0] == IDEAL


@pytest.mark.slow
def test_noise_is_seeded_and_differs_between_flights():
    noisy = SensorErrors(
        speed=SpeedSensorErrors(noise_mps=0.5), barometer=BarometerErrors(noise_pa=10), seed=3
    )
    a, b = fly(noisy, 20), fly(noisy, 20)
    assert np.array_equal(a, b)  # same seed, same flights
    assert len(set(a.round(6))) == 20  # each flight its own noise
    other = fly(noisy.model_copy(update={"seed": 4}), 20)
    assert not np.array_equal(a, other)
    # Zero-mean noise averages out in the integral: the mean range stays put.
    assert abs(a.mean() - IDEAL) < 1.0 and 0.05 < a.std() < 2.0


def test_a_speed_bias_makes_the_unit_think_it_is_ahead():
    # It reads more speed, so more x: Delta > 0, negative alpha, a shorter flight.
    assert fly(SensorErrors(speed=SpeedSensorErrors(bias_mps=0.1)))[0] < IDEAL - 1.0
    assert fly(SensorErrors(speed=SpeedSensorErrors(bias_mps=-0.1)))[0] > IDEAL + 1.0


def test_a_pressure_bias_reads_lower_altitude():
    # More pressure reads as lower: f smaller, Delta < 0, positive alpha, a longer flight.
    assert fly(SensorErrors(barometer=BarometerErrors(bias_pa=30.0)))[0] > IDEAL + 1.0


@pytest.mark.parametrize(("field", "value"), [("noise_mps", -1.0), ("scale_error", 0.5)])
def test_bounds(field, value):
    with pytest.raises(ValidationError, match=field):
        SpeedSensorErrors(**{field: value})
