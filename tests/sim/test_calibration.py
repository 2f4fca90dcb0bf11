import pytest

from sim import CALIBRATED_DRAG_COEFFICIENT, FlightConfig, Vehicle, calibrate_drag, simulate


def test_calibration_point_is_flown_to_11740_m():
    """Acceptance: gamma0 = 0.785 rad, 10 m/s headwind, no correction -> 11,740 m +- 1 m."""
    result = simulate(FlightConfig(pitch_rad=0.785, wind_mps=10.0))
    assert result.range_m == pytest.approx(11_740.0, abs=1.0)


def test_shipped_coefficient_is_what_calibration_finds():
    cal = calibrate_drag()
    assert cal.range_m == pytest.approx(11_740.0, abs=1e-3)
    # The shipped value is rounded to 7 digits; a drift of the model would show here.
    assert cal.drag_coefficient == pytest.approx(CALIBRATED_DRAG_COEFFICIENT, rel=1e-6)


def test_calibration_follows_the_vehicle():
    heavier = Vehicle(mass_kg=70.0)
    cal = calibrate_drag(heavier)
    assert cal.drag_coefficient > CALIBRATED_DRAG_COEFFICIENT  # more momentum needs more drag
    flown = simulate(
        FlightConfig(vehicle=heavier.model_copy(update={"drag_coefficient": cal.drag_coefficient}))
    )
    assert flown.range_m == pytest.approx(11_740.0, abs=1e-3)


def test_unreachable_calibration_target_is_a_clear_error():
    with pytest.raises(ValueError, match="target_range_m: 90000 m is not reachable"):
        calibrate_drag(target_range_m=90_000.0)
