import pytest
from pydantic import ValidationError

from sim import CorrectionLoop, FlightConfig, Vehicle, fly_reference
from sim import _dynamics as dyn
from sim.sensors import IdealAltitudeSensor, IdealSpeedSensor


def test_behind_the_reference_commands_positive_alpha():
    loop = CorrectionLoop()
    assert loop.commanded_alpha(-100.0) == pytest.approx(100.0 * loop.gain_rad_per_m)
    assert loop.commanded_alpha(+100.0) == pytest.approx(-100.0 * loop.gain_rad_per_m)
    assert loop.commanded_alpha(0.0) == 0.0


def test_command_is_limited_by_the_fin_travel():
    loop = CorrectionLoop(alpha_limit_rad=0.05)
    assert loop.commanded_alpha(-1e6) == 0.05
    assert loop.commanded_alpha(+1e6) == -0.05


def test_lag_moves_alpha_toward_the_command_at_rate_one_over_t():
    loop = CorrectionLoop(time_constant_s=0.5)
    cmd = loop.commanded_alpha(-50.0)
    assert loop.alpha_rate(0.0, -50.0) == pytest.approx(cmd / 0.5)
    assert loop.alpha_rate(cmd, -50.0) == 0.0


@pytest.mark.parametrize("delta_shift", [-400.0, -30.0, 0.0, 30.0, 2_000.0])
def test_the_flight_model_applies_the_loop_law(delta_shift):
    """The dynamics feed the loop law the sensed Delta and the state's alpha."""
    config = FlightConfig(wind_mps=22.0, reference_wind_mps=10.0, correction=True)
    reference = fly_reference(config)
    loop = CorrectionLoop(alpha_limit_rad=0.1)
    rates = dyn.closed_loop_rates(
        Vehicle(), 22.0, loop, True, reference.f_m,
        IdealSpeedSensor(), IdealAltitudeSensor(), Vehicle().motor().pieces[-1],
    )  # fmt: skip
    t = 20.0
    x, y = 6_000.0, 3_000.0
    f_m = reference.f_m(t)
    scale = (f_m + delta_shift) / (x**2 + y**2) ** 0.5
    state = [300.0, 0.2, x * scale, y * scale, x * scale, 0.01]
    delta = (state[dyn.X_SENSED] ** 2 + state[dyn.Y] ** 2) ** 0.5 - f_m
    assert rates(t, state)[dyn.ALPHA] == pytest.approx(loop.alpha_rate(0.01, delta), rel=1e-12)


def test_disengaged_loop_keeps_alpha_still():
    config = FlightConfig(wind_mps=22.0, reference_wind_mps=10.0)
    reference = fly_reference(config)
    rates = dyn.closed_loop_rates(
        Vehicle(), 22.0, CorrectionLoop(), False, reference.f_m,
        IdealSpeedSensor(), IdealAltitudeSensor(), Vehicle().motor().pieces[-1],
    )  # fmt: skip
    assert rates(20.0, [300.0, 0.2, 6_000.0, 3_000.0, 6_000.0, 0.0])[dyn.ALPHA] == 0.0


@pytest.mark.parametrize(
    ("field", "value"),
    [("gain_rad_per_m", -1e-4), ("time_constant_s", 0.0), ("alpha_limit_rad", 1.0)],
)
def test_loop_parameters_are_bounded(field, value):
    with pytest.raises(ValidationError, match=field):
        CorrectionLoop(**{field: value})
