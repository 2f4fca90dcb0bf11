"""sim.bounds is the one definition of what a launch can have: every model takes its
limits from it, ends included as stated, and numbers arrive as numbers."""

import math

import pytest
from pydantic import ValidationError

from sim import CorrectionLoop, FlightConfig, Vehicle, bounds, solve_pitch
from sim.montecarlo import Dispersion
from sim.weather import Site, WindProfile

# Where each bound is applied in sim (the API's and the device's are tested beside them).
MODELS = {
    "pitch_rad": FlightConfig,
    "wind_mps": FlightConfig,
    "charge_temperature_c": FlightConfig,
    "site_altitude_m": Site,
    "ground_temperature_c": Site,
    "ground_pressure_hpa": Site,
    "profile_sigma_mps": Dispersion,
    "profile_correlation_m": Dispersion,
    "gain_rad_per_m": CorrectionLoop,
    "time_constant_s": CorrectionLoop,
    "alpha_limit_rad": CorrectionLoop,
    **{name: Vehicle for name in Vehicle.model_fields if name in bounds.BOUNDS},
}


def test_every_vehicle_launch_and_loop_bound_is_applied_by_a_model():
    # the app's and the device's
    assert set(bounds.BOUNDS) - set(MODELS) == {
        "range_m",
        "sample_period_s",
        "analog_offset_m",
        "analog_span_m",
        "profile_altitude_m",  # a profile's rows (test_a_profile_row_is_bounded)
    }


def test_a_profile_row_is_bounded():
    bound = bounds.PROFILE_ALTITUDE_M
    WindProfile(altitudes_m=(bound.low, bound.high), winds_mps=(1.0, 2.0))
    for wrong in (bound.low - 1e-6, bound.high + 1e-3):
        with pytest.raises(ValidationError, match="altitudes_m: point 1"):
            WindProfile(altitudes_m=(wrong,), winds_mps=(1.0,))
    with pytest.raises(ValidationError, match="winds_mps: point 2 is 31"):
        WindProfile(altitudes_m=(0.0, 100.0), winds_mps=(1.0, 31.0))


def _valid(model, name, value):
    if model is Vehicle and name == "mass_kg":  # keep the propellant lighter than it
        return Vehicle(mass_kg=value, fuel_mass_kg=0.0, thrust_n=1e-3)
    if model is Vehicle and name in ("fuel_mass_kg", "thrust_n", "burn_time_s"):
        return Vehicle(**{name: value}, mass_kg=2_000.0)
    if model is Vehicle and name == "drag_form_factor":  # it scales a curve only
        return Vehicle(
            drag_form_factor=value, drag_curve={"mach": [0.5], "drag_coefficients": [0.4]}
        )
    if name == "ground_pressure_hpa":  # a pressure that a site of some altitude has
        return Site(ground_pressure_hpa=value, site_altitude_m=5_000.0 if value < 800 else -500.0)
    return model(**{name: value})


@pytest.mark.parametrize("name", MODELS)
def test_each_end_is_in_or_out_as_stated_and_just_beyond_is_refused(name):
    bound, model = bounds.BOUNDS[name], MODELS[name]
    step = max(abs(bound.low), abs(bound.high)) * 1e-9
    for end, is_open, beyond in (
        (bound.low, bound.low_open, bound.low - step),
        (bound.high, bound.high_open, bound.high + step),
    ):
        with pytest.raises(ValidationError) as info:
            _valid(model, name, beyond)
        assert info.value.errors()[0]["loc"] == (name,)
        if is_open:
            with pytest.raises(ValidationError):
                _valid(model, name, end)
        elif name not in ("fuel_mass_kg", "thrust_n", "burn_time_s") or end == bound.low:
            _valid(model, name, end)  # the cross-field rules refuse the top of these


def test_the_issues_meaningless_flight_is_refused():
    with pytest.raises(ValidationError, match="pitch_rad"):
        FlightConfig(pitch_rad=1e-300)  # a 7.8e-12 m "flight"
    with pytest.raises(ValidationError, match="launch_speed_mps"):
        Vehicle(launch_speed_mps=5e-324)  # the reference flight that never ended


@pytest.mark.parametrize(
    ("model", "field", "value"),
    [
        (Vehicle, "mass_kg", True),
        (Vehicle, "thrust_n", "23600"),
        (FlightConfig, "wind_mps", False),
        (FlightConfig, "correction", 1),
        (FlightConfig, "correction", "yes"),
        (Dispersion, "flights", True),
        (Dispersion, "flights", 10.0),
        (Dispersion, "period_s", True),
    ],
)
def test_no_bool_for_a_number_and_no_number_for_a_flag(model, field, value):
    with pytest.raises(ValidationError) as info:
        model(**{field: value})
    assert info.value.errors()[0]["loc"] == (field,)


def test_an_integer_is_a_number():
    assert Vehicle(mass_kg=66).mass_kg == 66.0


def test_the_vehicle_rules():
    v = Vehicle()
    assert bounds.vehicle_problem(v.mass_kg, v.fuel_mass_kg, v.impulse_ns) is None
    # The study's rocket: 715 m/s ideal (v_e 1,923 m/s, mass ratio 1.45).
    assert bounds.ideal_delta_v_mps(66.0, 20.5, 23_600.0 * 1.67) == pytest.approx(715.1, abs=0.1)
    # No propellant: the impulse over the mass, the limit of the rocket equation.
    assert bounds.ideal_delta_v_mps(10.0, 0.0, 200.0) == 20.0
    assert bounds.ideal_delta_v_mps(10.0, 1e-9, 200.0) == pytest.approx(20.0)
    with pytest.raises(ValidationError, match="fuel_mass_kg: at most 90% of mass_kg"):
        Vehicle(mass_kg=100.0, fuel_mass_kg=91.0)
    with pytest.raises(ValidationError, match=r"thrust_n: .* 2,773 m/s; at most 2,000"):
        Vehicle(mass_kg=100.0, fuel_mass_kg=50.0, thrust_n=1e5, burn_time_s=2.0)


def test_the_range_search_stays_within_the_launchers_angles():
    assert solve_pitch(100.0, 10.0).pitch_rad > bounds.PITCH_RAD.low  # 2.8 deg
    solution = solve_pitch(11_000.0, -30.0)  # the low branch's angle, below the top
    assert bounds.PITCH_RAD.low < solution.max_range_pitch_rad < bounds.PITCH_RAD.high


def test_the_table_writes_degrees_for_the_launch_angle():
    table = bounds.markdown_table()
    assert "| `pitch_rad` | [0.017453292519943295, 1.4835298641951802] rad ([1, 85] deg) |" in table
    assert "| `range_m` | [100, 100 000] m |" in table
    assert math.isclose(bounds.PITCH_RAD.high, math.radians(85))
