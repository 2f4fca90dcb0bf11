"""Thrust and drag curves in every integrator, against the independent
model reading the same files with its own parser, and against hand-computed
values. The example vehicle's files (app/examples/) are the shaped cases."""

from __future__ import annotations

import math

import numpy as np
import pytest

from app.curve_files import parse_drag_csv, parse_eng
from app.resources import EXAMPLES_DIR as EXAMPLES
from sim import FlightConfig, Vehicle, calibrate_drag, flight, simulate
from sim import _dynamics as dyn
from sim.atmosphere import speed_of_sound, speed_of_sound_array
from sim.motor import Table

from . import independent_model
from .test_discrete import fly as fly_sampled

SHAPED_ENG = (EXAMPLES / "m122-shaped.eng").read_text()
MACH_CSV = (EXAMPLES / "cd-122mm.csv").read_text()
# The study's motor and Cx written as files: a constant pair.
CONSTANT_ENG = "CONST 122 1800 P 20.5 32 OCS\n0 23600\n1.67 23600\n"
CONSTANT_CSV = "mach,cd\n0.5,0.9901874\n"


def vehicle_from(eng: str | None, csv: str | None, **fields) -> Vehicle:
    if eng is not None:
        fields.update(thrust_curve=parse_eng(eng, "t.eng").curve)
    if csv is not None:
        fields.update(drag_curve=parse_drag_csv(csv, "d.csv"))
    return Vehicle(**fields)


CASES = {
    "constant pair": (CONSTANT_ENG, CONSTANT_CSV, {}),
    "shaped thrust": (SHAPED_ENG, None, {}),
    "Mach drag": (None, MACH_CSV, {"drag_form_factor": 2.4242008}),
    "both, warm charge": (
        SHAPED_ENG,
        MACH_CSV,
        {"drag_form_factor": 2.4242008, "charge_temperature_coefficient_per_k": 0.003},
    ),
}


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("model", ["study", "relative"])
@pytest.mark.parametrize("correction", [False, True])
def test_curves_match_an_independent_solver_reading_the_same_files(case, model, correction):
    eng, csv, fields = CASES[case]
    config = FlightConfig(
        vehicle=vehicle_from(eng, csv, **fields),
        wind_mps=16.0,
        reference_wind_mps=10.0,
        wind_model=model,
        correction=correction,
        charge_temperature_c=35.0 if "warm" in case else None,
    )
    expected_range, expected_time = independent_model.fly(config, eng=eng, drag_csv=csv)
    result = simulate(config)
    assert result.range_m == pytest.approx(expected_range, abs=0.05)
    assert result.flight_time_s == pytest.approx(expected_time, abs=1e-3)


def test_a_constant_curve_pair_is_the_default_vehicle():
    curves = simulate(FlightConfig(vehicle=vehicle_from(CONSTANT_ENG, CONSTANT_CSV)))
    assert curves.range_m == pytest.approx(simulate(FlightConfig()).range_m, abs=1.0)


def test_each_curve_changes_the_flight():
    default = simulate(FlightConfig()).range_m
    shaped = simulate(FlightConfig(vehicle=vehicle_from(SHAPED_ENG, None))).range_m
    assert abs(shaped - default) > 5.0  # the impulse is the same within 0.1 %: the shape
    cal = calibrate_drag(vehicle_from(None, MACH_CSV))
    assert cal.parameter == "drag_form_factor" and cal.drag_coefficient is None
    mach = vehicle_from(None, MACH_CSV, drag_form_factor=cal.value)
    assert simulate(FlightConfig(vehicle=mach)).range_m == pytest.approx(11_740.0, abs=1e-3)
    # The same calibration point, another drag law: a flatter launch (faster through the
    # transonic peak, more time in dense air) flies 335 m shorter than with a constant Cx.
    flat = [simulate(FlightConfig(vehicle=v, pitch_rad=0.3)).range_m for v in (mach, Vehicle())]
    assert flat[1] - flat[0] > 200.0


def test_the_mass_follows_the_impulse_exactly():
    vehicle = vehicle_from(SHAPED_ENG, None)
    motor, curve = vehicle.motor(), vehicle.thrust_curve
    t, f = np.array(curve.times_s), np.array(curve.thrusts_n)
    for k in range(1, len(t)):
        impulse = np.trapezoid(f[: k + 1], t[: k + 1])
        expected = 66.0 - 20.5 * impulse / curve.impulse_ns
        assert motor.mass_at(t[k] - 1e-12) == pytest.approx(expected, abs=1e-9)
        assert motor.mass_at(t[k]) == pytest.approx(expected, abs=1e-9)  # continuous
    # Inside a segment, the quadratic: half-way through 0.05-0.20 s, by hand.
    f0, f1, dt = 27_753.0, 26_211.0, 0.15
    before = np.trapezoid(f[:3], t[:3])
    half = before + dt / 2 * (f0 + (f0 + f1) / 2) / 2
    assert motor.mass_at(0.125) == pytest.approx(66.0 - 20.5 * half / curve.impulse_ns, abs=1e-9)
    assert motor.mass_at(5.0) == 45.5 and motor.thrust_at(5.0) == 0.0
    assert motor.thrust_at(0.125) == pytest.approx((f0 + f1) / 2)


def test_a_warm_charge_burns_faster_with_the_same_impulse():
    # c = 0.003/K, 35 °C against 15 °C: s = 1.06, by hand.
    vehicle = vehicle_from(SHAPED_ENG, None, charge_temperature_coefficient_per_k=0.003)
    cold, warm = vehicle.motor(), vehicle.motor(35.0)
    s = 1.06
    assert warm.burnout_s == pytest.approx(1.75 / s)
    assert warm.thrust_at(0.6 / s) == pytest.approx(s * 24_669.0)
    assert warm.thrust_at(0.4 / s) == pytest.approx(s * cold.thrust_at(0.4))
    times = np.linspace(0, 2, 20_001)
    impulse = [np.trapezoid([m.thrust_at(x) for x in times], times) for m in (cold, warm)]
    assert impulse[1] == pytest.approx(impulse[0], rel=1e-4)
    assert warm.mass_at(warm.burnout_s) == pytest.approx(45.5)
    # The constant motor too: thrust s T0 for t_b / s.
    constant = Vehicle(charge_temperature_coefficient_per_k=0.003).motor(-5.0)  # s = 0.94
    assert constant.burnout_s == pytest.approx(1.67 / 0.94)
    assert constant.thrust_at(1.0) == pytest.approx(0.94 * 23_600.0)
    # Warm flies farther against a headwind (more of the impulse at low drag speeds? no:
    # the same impulse sooner, less gravity loss); and no temperature means the reference.
    base = FlightConfig(vehicle=vehicle)
    assert simulate(base.model_copy(update={"charge_temperature_c": 15.0})).range_m == (
        simulate(base).range_m
    )
    assert simulate(base.model_copy(update={"charge_temperature_c": 35.0})).range_m != (
        simulate(base).range_m
    )


def test_a_charge_temperature_beyond_the_motor_is_refused():
    vehicle = Vehicle(charge_temperature_coefficient_per_k=0.01)
    with pytest.raises(ValueError, match=r"charge_temperature_c: 80 °C makes the motor burn 1\.65"):
        FlightConfig(vehicle=vehicle, charge_temperature_c=80.0)
    # A cold charge stretches a 100 s burn past the 120 s a motor (and the unit) may have.
    long_burn = Vehicle(
        mass_kg=2_000.0,
        fuel_mass_kg=1_000.0,
        thrust_n=1e4,
        burn_time_s=100.0,
        charge_temperature_coefficient_per_k=0.005,
    )
    with pytest.raises(ValueError, match=r"charge_temperature_c: at -60 °C the motor burns 160 s"):
        FlightConfig(vehicle=long_burn, charge_temperature_c=-60.0)
    FlightConfig(vehicle=long_burn, charge_temperature_c=0.0)  # 108 s: a motor


def test_every_knot_of_the_curve_is_a_step_of_the_integration():
    vehicle = vehicle_from(SHAPED_ENG, None)
    config = FlightConfig(vehicle=vehicle)
    segments = flight._fly(  # the adaptive integrator's pieces, as simulate flies them
        config, lambda piece: dyn.ballistic_rates(vehicle, 10.0, piece), [26.7, 0.785, 0, 0]
    )
    ends = [segment.ts[-1] for segment in segments[:-1]]
    assert ends == list(vehicle.thrust_curve.times_s[1:])  # every knot, exactly
    assert all(len(segment.ts) >= 2 for segment in segments)


@pytest.mark.parametrize("model", ["study", "relative"])
@pytest.mark.slow
def test_the_sampled_loop_splits_its_steps_on_the_knots(model):
    # Knots at 0.02 and 0.05 s, inside one 0.03 s period: both splits in one step.
    config = FlightConfig(
        vehicle=vehicle_from(SHAPED_ENG, MACH_CSV, drag_form_factor=2.4242008),
        wind_mps=22.0,
        reference_wind_mps=10.0,
        correction=True,
        wind_model=model,
    )
    exact = simulate(config)
    for period, tolerance in ((0.01, 0.2), (0.03, 1.0)):
        state = fly_sampled(config, [22.0], period)
        assert state.range_m[0] == pytest.approx(exact.range_m, abs=tolerance)
    winds = [-2.0, 10.0, 22.0]
    batch = fly_sampled(config, winds)
    singles = [fly_sampled(config, [w]).range_m[0] for w in winds]
    assert np.array_equal(batch.range_m, singles)  # floats and arrays: the same bits


def test_the_drag_table_is_linear_and_held_beyond_its_ends():
    table = Table((0.5, 1.0, 2.0), (0.3, 0.5, 0.4), scale=2.0)
    points = [0.0, 0.5, 0.75, 1.0, 1.5, 2.0, 7.0]
    expected = [0.6, 0.6, 0.8, 1.0, 0.9, 0.8, 0.8]
    assert [table(x) for x in points] == pytest.approx(expected)
    assert table(np.array(points)).tolist() == [table(x) for x in points]
    assert Table((0.5,), (0.9,))(np.array([0.1, 3.0])).tolist() == [0.9, 0.9]
    # The Mach number's speed of sound: 340.29 m/s at sea level, 295.07 m/s at 11 km.
    assert speed_of_sound(0.0) == pytest.approx(340.294, abs=1e-3)
    assert speed_of_sound(11_000.0) == pytest.approx(295.070, abs=1e-3)
    heights = np.array([0.0, 5_000.0, 11_000.0, 15_000.0, 25_000.0])
    assert speed_of_sound_array(heights).tolist() == [speed_of_sound(h) for h in heights]


def test_a_curve_replaces_its_constants():
    curve = parse_eng(SHAPED_ENG, "t.eng").curve
    with pytest.raises(ValueError, match="thrust_n, burn_time_s: must be absent with a thrust_"):
        Vehicle(thrust_curve=curve, thrust_n=23_600.0, burn_time_s=1.67)
    vehicle = Vehicle(thrust_curve=curve)
    assert vehicle.thrust_n is None and vehicle.burn_time_s is None
    assert Vehicle.model_validate(vehicle.model_dump()) == vehicle  # stored and read back
    with pytest.raises(ValueError, match="drag_coefficient: must be absent with a drag_curve"):
        Vehicle(drag_curve=parse_drag_csv(MACH_CSV, "d.csv"), drag_coefficient=0.5)
    with pytest.raises(ValueError, match="thrust_n: required without a thrust_curve"):
        Vehicle(thrust_n=None)
    assert math.isclose(vehicle.impulse_ns, curve.impulse_ns)
