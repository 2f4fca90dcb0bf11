"""Hardware in the loop: the device's RM closes the loop flown on the host."""

import pytest

from device.client import DeviceClient, DeviceError
from device.emulator import start_emulator
from device.hil import fly_lockstep, fly_realtime, uncorrected
from device.params import parameters_for
from device.verification import TOLERANCE_M
from sim import PAPER_TABLE2, FlightConfig, fly_reference, table2
from sim.discrete import SampledLoop
from tests.reference_samples import rm_samples

SWEEP = FlightConfig(wind_mps=10.0, reference_wind_mps=10.0, correction=True)
WINDS = [10.0 + row[0] for row in PAPER_TABLE2]


@pytest.fixture(scope="module")
def pure_table2():
    return table2()


@pytest.mark.parametrize("target", ["host", "qemu"])
def test_table2_sweep_with_the_device_in_the_loop_matches_the_simulation(target, pure_table2):
    """Acceptance: corrected ranges within 10 m of the pure simulation at every point."""
    with start_emulator(target, "tcp") as emu, DeviceClient(emu.url, timeout_s=1.0) as dev:
        result = fly_lockstep(dev, SWEEP, WINDS)
        assert dev.set("pitch_rad", 0.7) == 0.7  # the stream is over: the device is not busy
    for flown, row in zip(result.range_m, pure_table2):
        assert abs(flown - row.corrected_m) <= 10.0, (row.wind_deviation_mps, flown)
    timing = result.timing
    assert timing["mode"] == "lockstep" and timing["samples"] == rm_samples()
    assert timing["held_samples"] > 0  # the +12 m/s rocket lands after the RM


def test_uncorrected_sweep_matches_the_simulation(pure_table2):
    for flown, row in zip(uncorrected(SWEEP, WINDS), pure_table2):
        assert flown == pytest.approx(row.uncorrected_m, abs=0.05)


def test_a_rocket_landing_before_the_reference_waits_for_the_units_landing():
    """The run's reference range is the unit's RM's own landing, as a simulated run's
    is the RM's: not where the RM was when the rocket landed, metres short of it."""
    config = SWEEP.model_copy(update={"wind_mps": -2.0})
    with start_emulator("host", "tcp") as emu, DeviceClient(emu.url) as dev:
        result = fly_lockstep(dev, config, [-2.0], record_every=10)
        assert result.timing["samples"] < rm_samples() and result.timing["held_samples"] == 0
        assert dev.set("pitch_rad", 0.7) == 0.7  # a streaming device would answer busy
    rm = fly_reference(config).range_m
    at_landing = result.series["f_reference"][-1]
    assert rm - at_landing > 1.0  # the RM was still in the air, short of its landing
    assert result.reference_range_m == pytest.approx(rm, abs=TOLERANCE_M)


def test_a_unit_whose_reference_flies_on_past_twice_the_flight_is_refused():
    """A block of another, far longer flight than the rocket's: the host waits for
    its landing only so long, then stops the stream and says why."""
    short = SWEEP.model_copy(update={"pitch_rad": 0.12})
    long_block = parameters_for(SWEEP.model_copy(update={"pitch_rad": 1.2}))
    with start_emulator("host", "tcp") as emu, DeviceClient(emu.url) as dev:
        with pytest.raises(DeviceError, match=r"not landed after \d+ samples, twice"):
            fly_lockstep(dev, short, [10.0], block=long_block)
        assert dev.set("pitch_rad", 0.7) == 0.7  # stopped: not busy


def test_the_loop_must_be_engaged():
    with pytest.raises(ValueError, match="correction"):
        fly_lockstep(None, SWEEP.model_copy(update={"correction": False}), [10.0])


@pytest.mark.timing
def test_realtime_flies_the_lockstep_result_and_reports_its_timing():
    config = SWEEP.model_copy(update={"wind_mps": 22.0})
    with start_emulator("host", "tcp") as emu, DeviceClient(emu.url, timeout_s=1.0) as dev:
        lock = fly_lockstep(dev, config, [22.0])
        fast = fly_realtime(dev, config, [22.0], speed=25.0)
    timing = fast.timing
    assert timing["mode"] == "realtime" and timing["speed"] == 25.0
    assert set(timing["period_error_ms"]) == {"p50", "p99", "max"}
    if timing["late_samples"] == 0:  # on a loaded machine a sample can miss its tick
        assert fast.range_m == lock.range_m
    assert timing["ticks"] == round(lock.landing_time_s[0] / 0.01 + 0.5)


@pytest.mark.slow
@pytest.mark.timing
def test_lost_samples_are_held_and_counted_not_fatal():
    from device.faults import Faults, FaultyLink

    config = SWEEP.model_copy(update={"wind_mps": 16.0})
    with (
        start_emulator("host", "tcp") as emu,
        FaultyLink(emu.url, Faults(drop=0.02), seed=5) as link,
        DeviceClient(link.url, timeout_s=0.3, retries=8) as dev,
    ):
        # Speed 10: the fault proxy is Python threads in this process, and needs the time.
        result = fly_realtime(dev, config, [16.0], speed=10.0)
    assert result.timing["late_samples"] > 20  # ~2 % of ~6,000 samples lost
    assert abs(result.range_m[0] - table2_point(16.0)) < 10.0


def table2_point(wind: float) -> float:
    from sim import simulate

    return simulate(SWEEP.model_copy(update={"wind_mps": wind})).range_m


def test_the_recorded_f_rocket_is_the_distance_the_unit_sensed():
    """As in sim's series: f_rocket is what the loop compared (a speed-sensor bias
    integrated to x shows in it), not the true distance."""
    import numpy as np

    from sim.sensor_errors import SensorErrors, SpeedSensorErrors

    biased = SensorErrors(speed=SpeedSensorErrors(bias_mps=2.0))
    with start_emulator("host", "tcp") as emu, DeviceClient(emu.url) as dev:
        ideal = fly_lockstep(dev, SWEEP, [12.0], record_every=10).series
        sensed = fly_lockstep(dev, SWEEP, [12.0], sensors=biased, record_every=10).series
    true_f = np.hypot(ideal["x"], ideal["y"])
    assert np.allclose(ideal["f_rocket"], true_f, atol=1e-9)
    t, f, x, y = (np.array(sensed[k][:-1]) for k in ("t", "f_rocket", "x", "y"))  # (no impact)
    gap = f - np.hypot(x + 2.0 * np.round(t / 0.01) * 0.01, y)  # x as the unit integrated it
    assert np.max(np.abs(gap)) < 0.05, np.max(np.abs(gap))
    assert np.max(f - np.hypot(x, y)) > 50.0  # the bias shows: 2 m/s over the flight
    assert np.allclose(sensed["delta"], np.array(sensed["f_rocket"]) - sensed["f_reference"])


@pytest.mark.parametrize(("rocket", "reference"), [("relative", None), ("relative", "study")])
@pytest.mark.slow
def test_the_unit_in_the_loop_flies_either_wind_model(rocket, reference):
    """The unit's RM under its wind model drives the loop as sim's RM does: within the
    verify tolerance of the RM, so within centimetres of the pure sampled loop."""
    config = SWEEP.model_copy(update={"wind_model": rocket, "reference_wind_model": reference})
    winds = [4.0, 16.0]
    with start_emulator("host", "tcp") as emu, DeviceClient(emu.url, timeout_s=1.0) as dev:
        result = fly_lockstep(dev, config, winds)
    ref = fly_reference(config)
    loop = SampledLoop(config, winds, 0.01)
    while not loop.done:
        loop.step(ref.f_m(loop.state.t))
    assert result.range_m == pytest.approx(tuple(loop.state.range_m), abs=0.5)
    # (the stream stops when the rockets are down, before the RM when they land first)
    assert 0 < result.timing["samples"] <= rm_samples(config)
