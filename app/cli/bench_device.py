"""The device's share of `ocsbench bench`: each link's round trip, push (with
the unit's flight check) and fast-mode flight on the host and QEMU builds; the
lockstep HIL sweep and the real-time loop's period error at 100 Hz and 1 kHz,
against the host emulator."""

from __future__ import annotations

import itertools
import time

from device.client import DeviceClient
from device.emulator import start_emulator
from device.hil import fly_lockstep, fly_realtime
from device.params import parameters_for
from device.spec import StartMode
from sim import PAPER_TABLE2, FlightConfig

from .timing import median_ms

LINKS = (("host", "pty"), ("host", "tcp"), ("qemu", "tcp"))


def measure_links() -> dict[str, object]:
    """Medians per link: HELLO round trip, push (11 sets, COMMIT with its flight
    check, confirming HELLO), the whole study flight in FAST mode."""
    values = parameters_for(FlightConfig())
    out: dict[str, object] = {}
    for target, transport in LINKS:
        key = f"{target}_{transport}"
        with start_emulator(target, transport) as emu, DeviceClient(emu.url, timeout_s=1.0) as d:
            d.push(values)
            out[f"{key}_round_trip_ms"] = median_ms(d.hello, 51)
            # A push of the set already active would commit at once: alternate two.
            other = dict(values, pitch_rad=0.7)
            sets = itertools.cycle([other, values])
            out[f"{key}_push_ms"] = median_ms(lambda: d.push(next(sets)), 10)  # noqa: B023
            d.push(values)  # the study's flight for the stream
            start = time.perf_counter()
            samples = sum(1 for _ in d.stream_reference(StartMode.FAST, sample_timeout_s=5.0))
            out[f"{key}_fast_flight_s"] = time.perf_counter() - start
            out[f"{key}_fast_flight_samples"] = samples
    return out


SWEEP = FlightConfig(wind_mps=10.0, reference_wind_mps=10.0, correction=True)


def measure_device(realtime_s: float) -> dict[str, object]:
    winds = [10.0 + row[0] for row in PAPER_TABLE2]
    with start_emulator("host", "tcp") as emu, DeviceClient(emu.url, timeout_s=1.0) as dev:
        start = time.perf_counter()
        fly_lockstep(dev, SWEEP, winds)
        out: dict[str, object] = {"hil_sweep_s": time.perf_counter() - start}
        config = SWEEP.model_copy(update={"wind_mps": 22.0})
        for key, period in (("realtime_100hz", 0.01), ("realtime_1khz", 0.001)):
            timing = fly_realtime(dev, config, [22.0], period, max_flight_s=realtime_s).timing
            out[f"{key}_p99_ms"] = timing["period_error_ms"]["p99"]
            out[f"{key}_missed_deadlines"] = timing["deadline_misses"]
            out[f"{key}_late_samples"] = timing["late_samples"]
        out["realtime_flight_s"] = realtime_s
    out.update(measure_links())
    return out
