"""Hardware in the loop: the rocket steps on the host, the RM's f_m comes from the
device's sample stream, and the host closes the loop (sim.discrete.SampledLoop).

Lockstep: the device streams as fast as the link allows and sample n drives step
n, whatever the timing, so a run is deterministic. Every flight of a batch
shares the reference (same vehicle, pitch and reference wind), so one stream
drives them all: a Table 2 sweep is one START.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from dataclasses import dataclass, field

import numpy as np

from sim import FlightConfig, TimeSeries
from sim.bounds import Bound
from sim.discrete import DEFAULT_PERIOD_S, SampledLoop
from sim.sensor_errors import SensorErrors

from .analog import AnalogLink
from .client import DeviceClient, DeviceError
from .params import parameters_for
from .spec import StartMode
from .stream import ReferenceStream, Sample, StreamEnd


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
    series: dict[str, list[float]] | None = None  # the first flight, when recorded
    # The unit's RM's own landing range (lockstep: always; real time: when the RM
    # landed first). It is the run's reference range, as a simulated run's is the
    # RM's: at the rocket's landing the RM may still be in the air, metres short.
    reference_range_m: float | None = None


class _Recorder:
    """The first flight of a batch, sample by sample, in sim.TimeSeries' columns."""

    COLUMNS = TimeSeries.COLUMNS

    def __init__(self, every: int) -> None:
        self.every, self.n = every, 0
        self.columns: dict[str, list[float]] = {c: [] for c in self.COLUMNS}
        self._reference = (0.0, 0.0)

    def before(self, state) -> tuple | None:
        """The first flight's state before a step, when this step is one to keep."""
        if self.n % self.every != 0 or state.landed[0]:
            return None
        return (state.t, state.x[0], state.y[0], state.v[0], state.gamma[0], state.alpha[0])

    def record(self, kept: tuple | None, sensed_f: float, f_m: float, sample) -> None:
        """After the step: the distance the unit sensed at its start (f_rocket, as in
        sim's series) and the f_m it was compared with."""
        if sample is not None:
            self._reference = (sample.x_m, sample.y_m)
        if kept is not None:
            row = (*kept, *self._reference, sensed_f, f_m, sensed_f - f_m)
            for name, value in zip(self.COLUMNS, row, strict=True):
                self.columns[name].append(float(value))
        self.n += 1


def fly_lockstep(
    client: DeviceClient,
    config: FlightConfig,
    winds_mps,
    period_s: float = DEFAULT_PERIOD_S,
    sensors: SensorErrors | None = None,
    record_every: int | None = None,
    block: dict[str, float] | None = None,
    link: AnalogLink | None = None,
) -> HilResult:
    """Fly `config` (its loop engaged) in each of `winds_mps` (None: one flight in the
    config's own wind, its profile when it has one), f_m from the device.
    `record_every`: keep the first flight's series, every that many samples.
    `block`: the parameter block to push (by default the one `config` gives, with
    no target); it must be `config`'s reference flight at `period_s`. `link`: f_m
    reaches the loop through the study's analog path instead of digitally: the
    unit's own DAC code of each sample (pushed with the link's offset and span),
    the I/O board's ADC, a sample late."""
    if not config.correction:
        raise ValueError("correction: a hardware-in-the-loop flight needs the loop engaged")
    if block is not None and block["sample_period_s"] != period_s:
        raise ValueError(f"block: sample_period_s {block['sample_period_s']} is not {period_s}")
    if block is None:
        scale = {"analog_offset_m": link.offset_m, "analog_span_m": link.span_m} if link else {}
        block = parameters_for(config, sample_period_s=period_s, **scale)
    elif link is not None and (block["analog_offset_m"], block["analog_span_m"]) != (
        link.offset_m,
        link.span_m,
    ):
        raise ValueError("block: its analog offset and span are not the link's")
    client.push(block)
    loop = SampledLoop(config, None if winds_mps is None else list(winds_mps), period_s, sensors)
    timing = Timing("lockstep")
    recorder = _Recorder(record_every) if record_every else None
    start = time.perf_counter()
    stream = client.stream_reference()
    f_m, code = 0.0, 0
    samples = iter(stream)
    read = link.code_channel() if link is not None else None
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
                f_m, code = sample.f_m, sample.dac_code
                timing.samples += 1
            # What the loop is given; on the analog path the DAC holds its last code.
            seen = read(code) if read is not None else f_m
            kept = recorder.before(loop.state) if recorder is not None else None
            t0 = time.perf_counter()
            loop.step(seen)
            timing.step_ms.append(1e3 * (time.perf_counter() - t0))
            if recorder is not None:
                recorder.record(kept, float(loop.sensed_f[0]), seen, sample)
        landed = time.perf_counter()  # (the loop's time: the RM's tail below is not it)
        end = _fly_out(stream, samples, timing.samples)
    finally:
        if stream.end is None:
            client.stop()  # the run failed before the RM landed: end the stream
    timing.wall_s = landed - start
    st = loop.state
    return HilResult(
        winds_mps=tuple(float(w) for w in loop.wind),
        range_m=tuple(float(r) for r in st.range_m),
        landing_time_s=tuple(float(t) for t in st.landing_time_s),
        timing=timing.report(),
        series=_with_impact(recorder, st) if recorder else None,
        reference_range_m=end.landing_range_m,
    )


def _fly_out(stream: ReferenceStream, samples: Iterator[Sample], flown: int) -> StreamEnd:
    """The RM's samples after the rockets landed, to its END: its landing range, and
    the END's signature over every sample. A unit whose RM flies on past twice the
    rockets' flight is not flying their flight: refused (and the stream stopped)."""
    left = flown
    while stream.end is None and next(samples, None) is not None:
        left -= 1
        if left < 0:
            raise DeviceError(
                f"reference stream: the unit's RM had not landed after {2 * flown} samples, "
                "twice the rocket's flight"
            )
    assert stream.end is not None  # (the iteration ends only at END, or raises)
    return stream.end


def _with_impact(recorder: _Recorder, state) -> dict[str, list[float]]:
    """The recorded series closed with the located impact, as sim's series are."""
    cols = recorder.columns
    last = {name: values[-1] for name, values in cols.items()}
    impact = {**last, "t": float(state.landing_time_s[0]), "x": float(state.range_m[0]), "y": 0.0}
    impact["f_rocket"] = impact["x"]
    impact["delta"] = impact["f_rocket"] - impact["f_reference"]
    for name in cols:
        cols[name].append(impact[name])
    return cols


def _percentiles(values_ms: list[float]) -> dict[str, float]:
    v = np.asarray(values_ms) if values_ms else np.zeros(1)
    return {
        "p50": float(np.percentile(v, 50)),
        "p99": float(np.percentile(v, 99)),
        "max": float(v.max()),
    }


def _wait_until(deadline: float) -> None:
    """Sleep most of the way, then spin the last 0.3 ms: time.sleep alone overshoots
    by ~0.1 ms. (The spin holds the GIL: keep other Python threads off this process.)"""
    while (remaining := deadline - time.perf_counter()) > 0.0005:
        time.sleep(remaining - 0.0003)
    while time.perf_counter() < deadline:
        pass


# How much faster than real time a paced run may go (and how much slower).
REALTIME_SPEED = Bound(0.1, 100.0, "", "x real time")


def fly_realtime(
    client: DeviceClient,
    config: FlightConfig,
    winds_mps,
    period_s: float = DEFAULT_PERIOD_S,
    speed: float = 1.0,
    max_flight_s: float | None = None,
    sensors: SensorErrors | None = None,
) -> HilResult:
    """Wall-clock paced: tick k at start + (k + 1/2) * period / speed uses sample k.

    At speed 1 the device paces its samples by its own clock (as a board does)
    and each has half a period to arrive; one that has not is late: the loop
    holds the last f_m and counts it. At other speeds the device streams as fast
    as it can and the host alone paces. The report: period error of the ticks,
    deadline misses (a step that ends after the next tick), sample age at pick-up
    (at speed 1), late samples. `max_flight_s`
    ends the run early (the benchmark's short runs); the ranges are then NaN.
    """
    if not config.correction:
        raise ValueError("correction: a hardware-in-the-loop flight needs the loop engaged")
    if not REALTIME_SPEED.accepts(speed):
        raise ValueError(f"speed: {REALTIME_SPEED.refusal(f'{speed:g}')}")
    client.push(config, sample_period_s=period_s)
    loop = SampledLoop(config, list(winds_mps), period_s, sensors)
    paced = speed == 1.0
    stream = client.stream_reference(StartMode.PACED if paced else StartMode.FAST)
    start = time.perf_counter()
    tick_s = period_s / speed
    arrived: dict[int, tuple[float, float]] = {}  # seq -> (f_m, arrival)
    period_error, age, steps = [], [], []
    late = held = misses = 0
    f_m, k = 0.0, 0
    last_tick = None if max_flight_s is None else int(max_flight_s / period_s)
    try:
        while not loop.done and (last_tick is None or k < last_tick):
            deadline = start + (k + 0.5) * tick_s
            _wait_until(deadline)
            tick = time.perf_counter()
            period_error.append(1e3 * (tick - deadline))
            for sample in stream.poll(limit=4):
                arrived[sample.seq] = (sample.f_m, time.perf_counter())
                if paced:
                    age.append(1e3 * (arrived[sample.seq][1] - start - sample.seq * tick_s))
            if k in arrived:
                f_m = arrived.pop(k)[0]
            elif stream.end is not None and k >= stream.end.samples:
                f_m = stream.end.landing_range_m  # the RM has landed: its f_m holds
                held += 1
            else:
                late += 1  # not there in time: hold the last value
            loop.step(f_m)
            done = time.perf_counter()
            steps.append(1e3 * (done - tick))
            if done > deadline + tick_s:
                misses += 1
            k += 1
    finally:
        if stream.end is None:
            client.stop()
    st = loop.state
    timing = {
        "mode": "realtime",
        "speed": speed,
        "period_ms": 1e3 * period_s,
        "ticks": k,
        "period_error_ms": _percentiles(period_error),
        "deadline_misses": misses,
        "late_samples": late,
        "held_samples": held,
        # From a sample's due instant on the device clock to its pick-up by the loop,
        # which polls at its ticks: half a period by design, plus the link's latency.
        "sample_age_ms": _percentiles(age) if paced else None,
        "host_step_ms": _percentiles(steps),
        "wall_s": time.perf_counter() - start,
    }
    return HilResult(
        winds_mps=tuple(float(w) for w in loop.wind),
        range_m=tuple(float(r) for r in st.range_m),
        landing_time_s=tuple(float(t) for t in st.landing_time_s),
        timing=timing,
        reference_range_m=stream.end.landing_range_m if stream.end else None,
    )


def uncorrected(config: FlightConfig, winds_mps, period_s: float = DEFAULT_PERIOD_S):
    """The same flights without the loop (no device needed), on the same clock."""
    loop = SampledLoop(config.model_copy(update={"correction": False}), list(winds_mps), period_s)
    while not loop.done:
        loop.step(0.0)
    return tuple(float(r) for r in loop.state.range_m)
