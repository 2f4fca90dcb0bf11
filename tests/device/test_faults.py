"""The client and firmware over a link that loses, corrupts, delays and duplicates frames."""

import time

import pytest

from device.client import DeviceClient, DeviceError, SequenceGap
from device.emulator import start_emulator
from device.faults import Faults, FaultyLink
from device.params import crc_of, parameters_for
from sim import FlightConfig

OLD = parameters_for(FlightConfig(pitch_rad=0.6, wind_mps=4.0))
NEW = parameters_for(FlightConfig(pitch_rad=0.785, wind_mps=10.0))


@pytest.fixture(scope="module", params=[("host", "tcp"), ("qemu", "tcp")], ids=["host", "qemu"])
def device_url(request):
    with start_emulator(*request.param) as emu:
        with DeviceClient(emu.url, timeout_s=1.0) as dev:
            dev.push(OLD)
        yield emu.url


def active_crc(url: str) -> int:
    with DeviceClient(url, timeout_s=1.0) as dev:
        return dev.hello().active_crc32


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.slow
@pytest.mark.timing
def test_push_at_5_percent_loss_completes_or_fails_cleanly(device_url, seed):
    faults = Faults(drop=0.05, corrupt=0.02, duplicate=0.02, delay=0.02)
    target = NEW if seed % 2 == 0 else OLD
    before = active_crc(device_url)
    timeout_s = 0.1
    start = time.monotonic()
    with FaultyLink(device_url, faults, seed=seed) as link:
        try:
            with DeviceClient(link.url, timeout_s=timeout_s, retries=5) as dev:
                result = dev.push(target)
            assert result.committed
            outcome = "pushed"
        except DeviceError:
            outcome = "failed"
        injected = link.counts
    elapsed = time.monotonic() - start
    # Bounded by the faults, not by luck: a frame lost or corrupted costs its request
    # one timeout (then a retry), a delayed one at most its delay; the ~570 clean
    # round trips take ~0.06 s here, and the margin is for a busy machine.
    lost = injected.dropped + injected.corrupted
    assert elapsed < lost * timeout_s + injected.delayed * faults.delay_s + 10.0, injected
    after = active_crc(device_url)
    assert after in (before, crc_of(target)), "the active set is a mix of old and new"
    if outcome == "pushed":
        assert after == crc_of(target)
    assert injected.frames > 20


def test_heavy_loss_fails_with_a_clear_error_and_keeps_the_active_set(device_url):
    before = active_crc(device_url)
    with (
        FaultyLink(device_url, Faults(drop=0.9), seed=3) as link,
        pytest.raises(DeviceError, match=r"no answer|refused|differs"),
        DeviceClient(link.url, timeout_s=0.05, retries=2) as dev,
    ):
        dev.push(NEW if before == crc_of(OLD) else OLD)
    assert active_crc(device_url) == before


def test_lost_samples_are_a_sequence_gap_not_a_silent_hole(device_url):
    with DeviceClient(device_url, timeout_s=1.0) as dev:
        dev.push(NEW)
    with (
        FaultyLink(device_url, Faults(drop=0.01), seed=7) as link,
        DeviceClient(link.url, timeout_s=0.3, retries=8) as dev,
        pytest.raises(SequenceGap, match="arrived where"),
    ):
        for _ in dev.stream_reference(sample_timeout_s=2.0):
            pass


def test_fault_rates_are_validated():
    with pytest.raises(ValueError, match="drop: a probability"):
        Faults(drop=1.5)
