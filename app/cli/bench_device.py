"""The device's share of `ocsbench bench`: the lockstep HIL sweep and the
real-time loop's period error at 100 Hz and 1 kHz, against the host emulator."""

from __future__ import annotations

import time

from device.client import DeviceClient
from device.emulator import start_emulator
from device.hil import fly_lockstep, fly_realtime
from sim import PAPER_TABLE2, FlightConfig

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
    return out
