import math

import numpy as np
import pytest

from sim import FlightConfig, UnreachableRangeError, Vehicle, max_range, simulate, solve_pitch
from sim.pitch import MAX_PITCH_RAD, MIN_PITCH_RAD


@pytest.mark.parametrize(("target", "wind"), [(11_000.0, 10.0), (8_000.0, 0.0), (11_900.0, -5.0)])
def test_solved_pitch_flies_the_target_range(target, wind):
    solution = solve_pitch(target, wind)
    flown = simulate(FlightConfig(pitch_rad=solution.pitch_rad, wind_mps=wind)).range_m
    assert flown == pytest.approx(target, abs=1.0)
    assert solution.range_m == pytest.approx(flown)
    assert solution.pitch_deg == pytest.approx(math.degrees(solution.pitch_rad))


def test_solution_is_on_the_low_branch():
    solution = solve_pitch(11_000.0, 10.0)
    assert solution.pitch_rad < solution.max_range_pitch_rad
    # The high branch reaches the same range too; the solver must not return it.
    high = FlightConfig(pitch_rad=2 * solution.max_range_pitch_rad - solution.pitch_rad)
    assert simulate(high).range_m > 10_000.0


def test_max_range_is_a_maximum():
    top = max_range(10.0)
    for offset in (-0.05, 0.05):
        pitch = top.pitch_rad + offset
        assert simulate(FlightConfig(pitch_rad=pitch, wind_mps=10.0)).range_m < top.range_m


def test_range_beyond_reach_names_the_maximum_and_its_angle():
    top = max_range(10.0)
    with pytest.raises(UnreachableRangeError) as info:
        solve_pitch(30_000.0, 10.0)
    message = str(info.value)
    assert message.startswith("range_m: 30000 m is beyond reach")
    assert f"{top.range_m:.0f} m at {top.pitch_rad:.4f} rad" in message
    assert info.value.max_range_m == pytest.approx(top.range_m)


def test_range_too_short_is_a_clear_error():
    fast = Vehicle(launch_speed_mps=300.0)  # flies ~760 m at the lowest angle, 1 deg
    with pytest.raises(UnreachableRangeError, match=r"shorter than .* \(1 deg\)"):
        solve_pitch(150.0, 10.0, fast)


@pytest.mark.parametrize("bad", [0.0, -5.0, 99.9, 100_001.0, float("nan")])
def test_a_range_outside_the_bounds_is_refused(bad):
    with pytest.raises(ValueError, match=r"range_m: must be in \[100, 100 000\] m"):
        solve_pitch(bad, 10.0)


@pytest.mark.parametrize("wind", [-20.0, -10.0, 10.0])
def test_the_relative_models_maximum_is_the_highest_peak(wind):
    """Weathercocking bends the range curve (a strong tailwind turns low launches back
    upwind): the maximum found is the best of a dense scan."""
    top = max_range(wind, wind_model="relative")
    base = FlightConfig(wind_mps=wind, wind_model="relative")
    scan = max(
        simulate(base.model_copy(update={"pitch_rad": g})).range_m
        for g in np.linspace(MIN_PITCH_RAD, MAX_PITCH_RAD, 120)
    )
    assert top.range_m >= scan - 0.5


def test_a_tailwind_that_turns_every_launch_back_is_said():
    with pytest.raises(UnreachableRangeError, match="no launch angle flies downrange"):
        solve_pitch(5_000.0, -30.0, wind_model="relative")
