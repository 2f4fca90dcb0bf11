import math

import pytest
from pydantic import ValidationError

from sim import FlightConfig, Vehicle


def test_default_vehicle_is_table_1():
    v = Vehicle()
    assert (v.mass_kg, v.fuel_mass_kg, v.burn_time_s, v.thrust_n) == (66.0, 20.5, 1.67, 23_600.0)
    assert (v.caliber_m, v.launch_speed_mps) == (0.122, 26.7)
    assert v.reference_area_m2 == pytest.approx(math.pi * 0.122**2 / 4)


def test_mass_and_thrust_laws():
    v = Vehicle()
    motor = v.motor()
    assert motor.mass_at(0.0) == 66.0
    assert motor.mass_at(v.burn_time_s / 2) == pytest.approx(66.0 - 20.5 / 2)
    assert motor.mass_at(10.0) == pytest.approx(45.5)
    assert motor.thrust_at(1.0) == 23_600.0
    assert motor.thrust_at(v.burn_time_s) == 0.0  # T = T0 while t < burn time


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("mass_kg", -1.0, "must be in [0.1, 2000] kg"),
        ("burn_time_s", 0.0, "must be in [0.01, 120] s"),
        ("drag_coefficient", math.inf, "finite"),
        ("thrust_n", "lots", "valid number"),
    ],
)
def test_bad_fields_name_themselves(field, value, message):
    with pytest.raises(ValidationError) as info:
        Vehicle(**{field: value})
    err = info.value.errors()[0]
    assert err["loc"] == (field,)
    assert message in err["msg"]


def test_fuel_heavier_than_the_rocket_is_refused():
    with pytest.raises(ValidationError, match="fuel_mass_kg: must be less than mass_kg"):
        Vehicle(fuel_mass_kg=70.0)


def test_unknown_fields_are_refused():
    with pytest.raises(ValidationError, match="Extra inputs"):
        Vehicle(wingspan_m=1.0)


@pytest.mark.parametrize("pitch", [0.0, -0.1, math.pi / 2, 2.0])
def test_pitch_outside_the_open_quarter_circle_is_refused(pitch):
    with pytest.raises(ValidationError, match="pitch_rad"):
        FlightConfig(pitch_rad=pitch)
