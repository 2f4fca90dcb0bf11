"""The sampled loop against the continuous one, and its vectorisation."""

import numpy as np
import pytest

from sim import FlightConfig, fly_reference, simulate
from sim.discrete import SampledLoop


def fly(config, winds, period=0.01):
    reference = fly_reference(config)
    loop = SampledLoop(config, winds, period)
    while not loop.done:
        loop.step(reference.f_m(loop.state.t))
    return loop.state


@pytest.mark.parametrize("wind", [-2.0, 22.0])
@pytest.mark.parametrize("correction", [False, True])
@pytest.mark.parametrize("model", ["study", "relative"])
def test_sampled_at_100_hz_it_flies_the_continuous_loop(wind, correction, model):
    config = FlightConfig(
        wind_mps=wind, reference_wind_mps=10.0, correction=correction, wind_model=model
    )
    state = fly(config, [wind])
    tolerance = 0.2 if correction else 0.01  # the 10 ms hold of the command costs a few cm
    assert state.range_m[0] == pytest.approx(simulate(config).range_m, abs=tolerance)
    assert state.landing_time_s[0] == pytest.approx(simulate(config).flight_time_s, abs=0.01)


@pytest.mark.parametrize("model", ["study", "relative"])
@pytest.mark.slow
def test_a_batch_equals_its_flights_one_by_one(model):
    # A batch steps numpy arrays, one flight Python floats: the same equations.
    config = FlightConfig(wind_mps=10.0, reference_wind_mps=10.0, correction=True, wind_model=model)
    winds = [-2.0, 4.0, 10.0, 16.0, 22.0]
    batch = fly(config, winds)
    singles = [fly(config, [w]).range_m[0] for w in winds]
    assert np.array_equal(batch.range_m, singles)
    assert batch.landed.all()


def test_the_hold_of_the_command_converges_with_the_period():
    config = FlightConfig(wind_mps=22.0, reference_wind_mps=10.0, correction=True)
    exact = simulate(config).range_m
    errors = [abs(fly(config, [22.0], p).range_m[0] - exact) for p in (0.04, 0.02, 0.01)]
    assert errors[0] > errors[1] > errors[2]


def test_period_is_validated():
    with pytest.raises(ValueError, match="period_s"):
        SampledLoop(FlightConfig(), [10.0], period_s=0.5)
