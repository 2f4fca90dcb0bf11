import math

import numpy as np
import pytest
from pydantic import ValidationError
from scipy.integrate import solve_ivp

from sim import CorrectionLoop, FlightConfig, simulate


def test_behind_the_reference_commands_positive_alpha():
    loop = CorrectionLoop()
    assert loop.command_law()(-100.0) == pytest.approx(100.0 * loop.gain_rad_per_m)
    assert loop.command_law()(+100.0) == pytest.approx(-100.0 * loop.gain_rad_per_m)
    assert loop.command_law()(0.0) == 0.0


def test_command_is_limited_by_the_fin_travel():
    loop = CorrectionLoop(alpha_limit_rad=0.05)
    assert loop.command_law()(-1e6) == 0.05
    assert loop.command_law()(+1e6) == -0.05


def test_lag_moves_alpha_toward_the_command_at_rate_one_over_t():
    loop = CorrectionLoop(time_constant_s=0.5)
    cmd = loop.command_law()(-50.0)
    assert loop.rate_law()(0.0, -50.0) == pytest.approx(cmd / 0.5)
    assert loop.rate_law()(cmd, -50.0) == 0.0


@pytest.mark.parametrize("time_constant_s", [0.05, 0.2, 2.0])
def test_a_step_settles_with_the_lags_time_constant(time_constant_s):
    """The lag's step response, integrated from its rate: 1 - 1/e of the way at T, and
    it settles on the command (the gain times the gap, within the fin travel)."""
    loop = CorrectionLoop(time_constant_s=time_constant_s)
    delta = -200.0  # 200 m behind
    t = np.linspace(0.0, 8 * time_constant_s, 4001)
    alpha = solve_ivp(
        lambda _t, a: [loop.rate_law()(a[0], delta)],
        (0.0, t[-1]),
        [0.0],
        t_eval=t,
        rtol=1e-10,
        atol=1e-14,
    ).y[0]
    final = 200.0 * loop.gain_rad_per_m
    assert alpha[-1] == pytest.approx(final, rel=1e-3)
    measured = np.interp(1 - math.exp(-1), alpha / final, t)
    assert measured == pytest.approx(time_constant_s, rel=1e-3)


@pytest.mark.parametrize(("wind_mps", "behind"), [(22.0, True), (0.0, False)])
def test_the_fins_turn_toward_the_reference_and_close_most_of_the_gap(wind_mps, behind):
    """A stronger headwind than the RM's leaves the rocket behind (short of the RM's
    distance from the launcher): alpha > 0, it flies further; a weaker one, ahead:
    alpha < 0. Corrected, the rocket lands far nearer the RM's range than without."""
    config = FlightConfig(wind_mps=wind_mps, reference_wind_mps=10.0, correction=True)
    corrected = simulate(config, series=True)
    uncorrected = simulate(config.model_copy(update={"correction": False}))
    s = corrected.series
    assert np.allclose(s.delta, s.f_rocket - s.f_reference)
    flying = s.t > 0.5  # (at the launcher both are at 0: no gap yet)
    assert np.all((s.delta[flying] < 0) == behind)
    assert np.all((s.alpha[flying] > 0) == behind)
    missed = abs(uncorrected.range_m - corrected.reference_range_m)
    assert missed > 300.0  # the wind's error the loop has to remove
    assert abs(corrected.range_m - corrected.reference_range_m) < 0.2 * missed


def test_a_disengaged_loop_never_moves_the_fins():
    flight = simulate(FlightConfig(wind_mps=22.0, reference_wind_mps=10.0), series=True)
    assert np.all(flight.series.alpha == 0.0)
    assert np.abs(flight.series.delta).max() > 300.0  # while the gap is there to close


@pytest.mark.parametrize(
    ("field", "value"),
    [("gain_rad_per_m", -1e-4), ("time_constant_s", 0.0), ("alpha_limit_rad", 1.0)],
)
def test_loop_parameters_are_bounded(field, value):
    with pytest.raises(ValidationError, match=field):
        CorrectionLoop(**{field: value})
