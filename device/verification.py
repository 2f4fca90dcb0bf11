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


def verify_against_model(client: DeviceClient, config: FlightConfig) -> dict[str, Any]:
    """Push `config`, stream the whole reference flight, compare x_m, y_m, f_m and
    the landing point with sim's RM; the largest difference decides."""
    client.hello()
    client.push(config)
    stream = client.stream_reference()
    samples = list(stream)
    reference = fly_reference(config)
    t = np.array([s.t_s for s in samples])
    x_m, y_m = reference.positions(t)
    deviation = max(
        float(np.max(np.abs(np.array([s.f_m for s in samples]) - reference.f_m_series(t)))),
        float(np.max(np.abs(np.array([s.x_m for s in samples]) - x_m))),
        float(np.max(np.abs(np.array([s.y_m for s in samples]) - y_m))),
        abs(stream.end.landing_range_m - reference.range_m),
    )
    return {
        "samples": len(samples),
        "max_deviation_m": deviation,
        "landing_range_m": stream.end.landing_range_m,
        "model_range_m": reference.range_m,
        "tolerance_m": TOLERANCE_M,
        "ok": deviation <= TOLERANCE_M,
    }
