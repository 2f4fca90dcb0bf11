"""Hardware in the loop: the device's RM closes the loop flown on the host."""

import pytest

from device.client import DeviceClient
from device.emulator import start_emulator
from device.hil import fly_lockstep, uncorrected
from sim import PAPER_TABLE2, FlightConfig, table2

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
    assert timing["mode"] == "lockstep" and timing["samples"] == 5923
    assert timing["held_samples"] > 0  # the +12 m/s rocket lands after the RM


def test_uncorrected_sweep_matches_the_simulation(pure_table2):
    for flown, row in zip(uncorrected(SWEEP, WINDS), pure_table2):
        assert flown == pytest.approx(row.uncorrected_m, abs=0.05)


def test_a_rocket_landing_before_the_reference_stops_the_stream():
    config = SWEEP.model_copy(update={"wind_mps": -2.0})
    with start_emulator("host", "tcp") as emu, DeviceClient(emu.url) as dev:
        result = fly_lockstep(dev, config, [-2.0])
        assert result.timing["samples"] < 5923 and result.timing["held_samples"] == 0
        assert dev.set("pitch_rad", 0.7) == 0.7  # a streaming device would answer busy


def test_the_loop_must_be_engaged():
    with pytest.raises(ValueError, match="correction"):
        fly_lockstep(None, SWEEP.model_copy(update={"correction": False}), [10.0])
