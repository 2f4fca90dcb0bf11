"""The device's reference signal against the Python model, sample by sample.

The study compared an oscilloscope on the Due's DAC with the Simulink scope by
eye; this replaces that.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from sim import FlightConfig, fly_reference

from .client import DeviceClient

TOLERANCE_M = 0.1


def self_test(client: DeviceClient, config: FlightConfig) -> dict[str, Any]:
    """Push `config` (the calibration point, say), stream the whole reference flight
    and compare it with sim's RM. This writes to the unit."""
    client.hello()
    client.push(config)
    return compare_stream(client, config)


def compare_active(client: DeviceClient, config: FlightConfig, expected_crc32: int) -> dict:
    """Stream the set the unit holds, without writing to it, and compare it with
    `config`'s reference flight; not ok when the streamed set is not `expected_crc32`."""
    return compare_stream(client, config, expected_crc32)


def compare_stream(
    client: DeviceClient, config: FlightConfig, expected_crc32: int | None = None
) -> dict[str, Any]:
    """Stream the active set, compare x_m, y_m, f_m and the landing point with
    sim's RM; the largest difference decides."""
    stream = client.stream_reference()
    samples = list(stream)
    end = stream.end
    assert end is not None  # (iterated to its END)
    reference = fly_reference(config)
    t = np.array([s.t_s for s in samples])
    x_m, y_m = reference.positions(t)
    deviation = max(
        float(np.max(np.abs(np.array([s.f_m for s in samples]) - reference.f_m_series(t)))),
        float(np.max(np.abs(np.array([s.x_m for s in samples]) - x_m))),
        float(np.max(np.abs(np.array([s.y_m for s in samples]) - y_m))),
        abs(end.landing_range_m - reference.range_m),
    )
    streamed = stream.active_crc32
    same_set = expected_crc32 is None or streamed == expected_crc32
    return {
        "samples": len(samples),
        "max_deviation_m": deviation,
        "landing_range_m": end.landing_range_m,
        "model_range_m": reference.range_m,
        **config.wind_models(),
        "tolerance_m": TOLERANCE_M,
        "streamed_crc32": f"0x{streamed:08X}",
        "ok": deviation <= TOLERANCE_M and same_set,
    }
