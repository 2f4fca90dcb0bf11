"""Hardware in the loop: the rocket steps on the host, the RM's f_m comes from the
device's sample stream, and the host closes the loop (sim.discrete.SampledLoop).

Lockstep: the device streams as fast as the link allows and sample n drives step
n, whatever the timing, so a run is deterministic. Every flight of a batch
shares the reference (same vehicle, pitch and reference wind), so one stream
drives them all: a Table 2 sweep is one START.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from sim import FlightConfig
from sim.discrete import DEFAULT_PERIOD_S, SampledLoop

from .client import DeviceClient, DeviceError


@dataclass
class Timing:
    mode: str
    samples: int = 0  # samples the device sent and the loop used
    held_samples: int = 0  # steps after the device's END: f_m held at its landing value
    wall_s: float = 0.0
    step_ms: list[float] = field(default_factory=list)

    def report(self) -> dict:
        steps = np.asarray(self.step_ms) if self.step_ms else np.zeros(1)
        return {
            "mode": self.mode,
            "samples": self.samples,
            "held_samples": self.held_samples,
            "wall_s": self.wall_s,
            "host_step_ms": {
                "p50": float(np.percentile(steps, 50)),
                "p99": float(np.percentile(steps, 99)),
                "max": float(steps.max()),
            },
        }


@dataclass(frozen=True)
class HilResult:
    winds_mps: tuple[float, ...]
    range_m: tuple[float, ...]
    landing_time_s: tuple[float, ...]
    timing: dict


def fly_lockstep(
    client: DeviceClient, config: FlightConfig, winds_mps, period_s: float = DEFAULT_PERIOD_S
) -> HilResult:
    """Fly `config` (its loop engaged) in each of `winds_mps`, f_m from the device."""
    if not config.correction:
        raise ValueError("correction: a hardware-in-the-loop flight needs the loop engaged")
    client.push(config, sample_period_s=period_s)
    loop = SampledLoop(config, list(winds_mps), period_s)
    timing = Timing("lockstep")
    start = time.perf_counter()
    stream = client.stream_reference()
    f_m = 0.0
    samples = iter(stream)
    try:
        while not loop.done:
            sample = next(samples, None)
            if sample is None:  # the RM has landed: its f_m holds
                f_m = stream.end.landing_range_m if stream.end else f_m
                timing.held_samples += 1
            else:
                if abs(sample.t_s - loop.state.t) > 1e-9:
                    raise DeviceError(
                        f"sample {sample.seq} at t = {sample.t_s} s, loop at {loop.state.t} s"
                    )
                f_m = sample.f_m
                timing.samples += 1
            t0 = time.perf_counter()
            loop.step(f_m)
            timing.step_ms.append(1e3 * (time.perf_counter() - t0))
    finally:
        if stream.end is None:
            client.stop()  # the rockets landed before the RM: end the stream
    timing.wall_s = time.perf_counter() - start
    st = loop.state
    return HilResult(
        winds_mps=tuple(float(w) for w in loop.wind),
        range_m=tuple(float(r) for r in st.range_m),
        landing_time_s=tuple(float(t) for t in st.landing_time_s),
        timing=timing.report(),
    )


def uncorrected(config: FlightConfig, winds_mps, period_s: float = DEFAULT_PERIOD_S):
    """The same flights without the loop (no device needed), on the same clock."""
    loop = SampledLoop(config.model_copy(update={"correction": False}), list(winds_mps), period_s)
    while not loop.done:
        loop.step(0.0)
    return tuple(float(r) for r in loop.state.range_m)
