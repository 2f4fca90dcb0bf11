"""Numerical convergence: tightening the integrator moves the range by < 0.1 m."""

import pytest

from sim import FlightConfig, Tolerance, simulate

CASES = [
    pytest.param(10.0, False, id="calibration-point"),
    pytest.param(-2.0, True, id="tailwind-corrected"),
    pytest.param(22.0, True, id="headwind-corrected"),
]


@pytest.mark.parametrize(("wind", "correction"), CASES)
def test_tighter_tolerance_changes_range_by_less_than_a_decimetre(wind, correction):
    base = FlightConfig(wind_mps=wind, reference_wind_mps=10.0, correction=correction)
    default = simulate(base).range_m
    tight = simulate(base.model_copy(update={"tolerance": Tolerance(rtol=1e-11)})).range_m
    assert abs(default - tight) < 0.1


@pytest.mark.parametrize(("wind", "correction"), CASES)
def test_halving_the_maximum_step_changes_range_by_less_than_a_decimetre(wind, correction):
    base = FlightConfig(wind_mps=wind, reference_wind_mps=10.0, correction=correction)
    steps = [Tolerance(max_step_s=h) for h in (0.2, 0.1)]
    coarse, fine = (simulate(base.model_copy(update={"tolerance": t})) for t in steps)
    assert fine.steps > coarse.steps  # the halving did bite
    assert abs(coarse.range_m - fine.range_m) < 0.1


def test_default_tolerance_has_converged_to_a_millimetre_on_the_calibration_point():
    base = FlightConfig()
    tight = simulate(base.model_copy(update={"tolerance": Tolerance(rtol=1e-12)})).range_m
    assert abs(simulate(base).range_m - tight) < 1e-3
