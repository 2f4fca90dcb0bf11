"""Monte Carlo dispersion: N flights with seeded random conditions, each flown
without and with correction, reduced to range-error statistics.

The batch is cut into chunks, each an independent pure function of (config,
dispersion, chunk index), so any executor — `map`, a process pool, a Dask
cluster — gives the same numbers for the same seed. Each chunk flies its flights
together (sim.discrete.SampledLoop, vectorised) against one reference model;
only per-flight ranges are kept, never time series, so memory grows with N by
16 bytes a flight.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from ._arrays import FloatArray
from ._types import Real, Whole
from .bounds import PROFILE_CORRELATION_M, PROFILE_SIGMA_MPS, SAMPLE_PERIOD_S, Bound
from .config import FlightConfig
from .discrete import SampledLoop
from .flight import fly_reference
from .reference import ReferenceTrajectory
from .sensor_errors import SensorErrors
from .weather import ProfileDispersion

# The Gauss-Markov grid reaches this far above the reference's apogee: a dispersed
# flight climbing higher meets the last level's value (held).
PROFILE_HEADROOM = 2.0


class Dispersion(BaseModel):
    """What varies from flight to flight (1-sigma, normal), and how many flights."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    flights: Whole = Bound(1, 1_000_000, integer=True).field(1_000)
    seed: Whole = Bound(0, math.inf, integer=True).field(0)
    wind_sigma_mps: Real = Bound(0, 15, "m/s").field(
        4.0, description="actual wind around the reference: the same at every height"
    )
    profile_sigma_mps: Real = PROFILE_SIGMA_MPS.field(
        0.0, description="the part varying along height (Gauss-Markov, sim.weather)"
    )
    profile_correlation_m: Real = PROFILE_CORRELATION_M.field(
        1_000.0, description="its correlation height: exp(-|dh| / L)"
    )
    thrust_sigma: Real = Bound(0, 0.2).field(0.0, description="fraction of the thrust")
    launch_speed_sigma_mps: Real = Bound(0, 10, "m/s").field(0.0)
    pitch_sigma_rad: Real = Bound(0, 0.05, "rad").field(0.0, description="launcher pointing")
    sensors: SensorErrors | None = Field(None, description="sensor errors (noise drawn per flight)")
    period_s: Real = SAMPLE_PERIOD_S.field(0.05, description="the loop's sample period, s")
    chunk_flights: Whole = Bound(1, 100_000, integer=True).field(2_500)


@dataclass(frozen=True)
class ChunkResult:
    index: int
    winds_mps: FloatArray
    uncorrected_m: FloatArray
    corrected_m: FloatArray


def chunks(dispersion: Dispersion) -> list[tuple[int, int]]:
    """(index, flights) of every chunk."""
    n, size = dispersion.flights, dispersion.chunk_flights
    return [(i, min(size, n - i * size)) for i in range((n + size - 1) // size)]


PROGRESS_REPORTS = 50  # per pass of a chunk: a steady counter at no visible cost


@dataclass(frozen=True)
class ChunkDraws:
    """A chunk's random conditions: what its flights meet, whatever loop flies them."""

    winds: FloatArray | ProfileDispersion  # N constants, or a dispersion of the heights
    # per-flight pitch_rad, launch_speed_mps, thrust_factor (arrays of N)
    launch: dict[str, FloatArray]
    sensors: SensorErrors | None  # with the chunk's own noise seed
    reference: ReferenceTrajectory  # the reference model's flight (fly_reference)


def draw_chunk(
    config: FlightConfig, dispersion: Dispersion, index: int, flights: int
) -> ChunkDraws:
    """Chunk `index`'s conditions from its own random stream (spawned from the seed).
    They do not depend on the loop's k, T or limit: every candidate a tuner flies meets
    the same cases (common random numbers)."""
    rng = np.random.default_rng(np.random.SeedSequence(dispersion.seed).spawn(index + 1)[index])
    d = dispersion
    reference_profile = config.effective_reference_wind_profile
    reference_wind = config.effective_reference_wind_mps if reference_profile is None else 0.0
    offsets = d.wind_sigma_mps * rng.standard_normal(flights)
    winds: FloatArray | ProfileDispersion = np.clip(reference_wind + offsets, -30, 30)
    launch = {
        "pitch_rad": config.pitch_rad + d.pitch_sigma_rad * rng.standard_normal(flights),
        "launch_speed_mps": config.vehicle.launch_speed_mps
        + d.launch_speed_sigma_mps * rng.standard_normal(flights),
        "thrust_factor": 1.0 + d.thrust_sigma * rng.standard_normal(flights),
    }
    sensors = d.sensors
    if sensors is not None:  # each chunk draws its own sensor noise
        sensors = sensors.model_copy(update={"seed": int(rng.integers(2**63))})
    reference = fly_reference(config)
    if reference_profile is not None or d.profile_sigma_mps > 0.0:
        # Winds along height: the RM's law + each flight's offset + its varying part
        # (drawn after everything above, so the other draws are today's).
        winds = ProfileDispersion(
            config.reference_wind(),
            offsets,
            d.profile_sigma_mps,
            d.profile_correlation_m,
            PROFILE_HEADROOM * reference.apogee_m + 1_000.0,
            rng,
        )
    return ChunkDraws(winds, launch, sensors, reference)


@dataclass(frozen=True)
class PassResult:
    range_m: FloatArray
    saturated_samples: int  # samples, over the flights, with the fin command at its limit
    samples: int  # samples flown, over the flights


def fly_pass(
    config: FlightConfig,
    draws: ChunkDraws,
    period_s: float,
    progress: Callable[[float], None] | None = None,
) -> PassResult:
    """A chunk's flights under `config` (corrected or not, its loop), together.
    `progress(fraction flown)` about PROGRESS_REPORTS times (the flights land about when
    the reference does, so time is the measure); it only observes."""
    reference = draws.reference
    sensors = draws.sensors if config.correction else None
    loop = SampledLoop(config, draws.winds, period_s, sensors, **draws.launch)
    limit = config.loop.alpha_limit_rad
    every = max(1, round(reference.landing_time_s / period_s / PROGRESS_REPORTS))
    steps = saturated = samples = 0
    while not loop.done:
        flying = ~loop.state.landed
        loop.step(reference.f_m(loop.state.t))
        if config.correction:  # the command the step held: at the fin's travel or not
            saturated += int(np.count_nonzero(flying & (np.abs(loop.last_command) >= limit)))
        samples += int(np.count_nonzero(flying))
        steps += 1
        if progress is not None and steps % every == 0:
            progress(min(loop.state.t / reference.landing_time_s, 0.99))
    return PassResult(loop.state.range_m.copy(), saturated, samples)


def fly_chunk(
    config: FlightConfig,
    dispersion: Dispersion,
    index: int,
    flights: int,
    progress: Callable[[float], None] | None = None,
) -> ChunkResult:
    """One chunk: its conditions (draw_chunk), flown without and then with correction.
    `progress(fraction of the chunk done)` as the passes advance; it only observes."""
    draws = draw_chunk(config, dispersion, index, flights)
    ranges: dict[bool, FloatArray] = {}
    for passed, correction in enumerate((False, True)):
        cfg = config.model_copy(update={"correction": correction})
        report = None if progress is None else lambda f, p=passed: progress((p + f) / 2)
        ranges[correction] = fly_pass(cfg, draws, dispersion.period_s, report).range_m
    if progress is not None:
        progress(1.0)
    winds = draws.winds
    ground = winds if isinstance(winds, np.ndarray) else winds(np.zeros(flights))
    return ChunkResult(index, ground, ranges[False], ranges[True])


# What each objective is, in words (the command line's and the record's).
OBJECTIVE_WORDS = {"p95_abs": "p95 |error|", "sigma": "RMS error", "max_abs": "max |error|"}

# The statistics of the range error a tuner minimises, one definition:
# `montecarlo --json` reports each, so a tuned result can be re-checked with it.
OBJECTIVES: dict[str, Callable[[FloatArray], float]] = {
    "p95_abs": lambda e: float(np.percentile(np.abs(e), 95)),  # 95 % land within it
    # the RMS of |error| about the target (a bias counts, unlike std_m about the mean)
    "sigma": lambda e: float(np.sqrt(np.mean(np.square(e)))),
    "max_abs": lambda e: float(np.max(np.abs(e))),  # the worst case
}


@dataclass(frozen=True)
class ErrorStats:
    mean_m: float
    std_m: float
    p5_m: float
    p50_m: float
    p95_m: float
    min_m: float
    max_m: float
    # The tuner's objectives (OBJECTIVES; sigma_m is the RMS of the error about the
    # target, std_m its spread about the mean).
    # None in studies stored before they were reported.
    p95_abs_m: float | None = None
    sigma_m: float | None = None
    max_abs_m: float | None = None

    @classmethod
    def of(cls, errors: FloatArray) -> ErrorStats:
        p5, p50, p95 = np.percentile(errors, [5, 50, 95])
        objectives = (OBJECTIVES[name](errors) for name in ("p95_abs", "sigma", "max_abs"))
        return cls(
            float(errors.mean()),
            float(errors.std()),
            float(p5),
            float(p50),
            float(p95),
            float(errors.min()),
            float(errors.max()),
            *objectives,
        )


@dataclass(frozen=True)
class MonteCarloResult:
    flights: int
    target_range_m: float  # the reference model's range: what every flight aims at
    uncorrected: ErrorStats
    corrected: ErrorStats
    histogram_edges_m: tuple[float, ...]
    uncorrected_counts: tuple[int, ...]
    corrected_counts: tuple[int, ...]


MIN_BINS, MAX_BINS = 10, 200


def histogram_edges(narrow: FloatArray, both: FloatArray) -> FloatArray:
    """Bins over both distributions, as wide as the Freedman-Diaconis rule gives for
    the narrower one (2 IQR / n^(1/3)): the corrected spread is drawn in many bars, not
    two, however wide the uncorrected one is; between MIN_BINS and MAX_BINS bins."""
    low, high = float(both.min()), float(both.max())
    q1, q3 = np.percentile(narrow, [25, 75])
    width = 2.0 * (q3 - q1) / len(narrow) ** (1 / 3)
    span = high - low
    count = MAX_BINS if width <= 0 else int(np.ceil(span / width))
    return np.linspace(low, high, min(max(count, MIN_BINS), MAX_BINS) + 1)


def summarize(config: FlightConfig, results: Iterable[ChunkResult]) -> MonteCarloResult:
    ordered = sorted(results, key=lambda r: r.index)
    target = fly_reference(config).range_m
    unc = np.concatenate([r.uncorrected_m for r in ordered]) - target
    cor = np.concatenate([r.corrected_m for r in ordered]) - target
    narrow = cor if np.std(cor) <= np.std(unc) else unc
    edges = histogram_edges(narrow, np.concatenate([unc, cor]))
    return MonteCarloResult(
        flights=len(unc),
        target_range_m=target,
        uncorrected=ErrorStats.of(unc),
        corrected=ErrorStats.of(cor),
        histogram_edges_m=tuple(float(e) for e in edges),
        uncorrected_counts=tuple(int(c) for c in np.histogram(unc, edges)[0]),
        corrected_counts=tuple(int(c) for c in np.histogram(cor, edges)[0]),
    )


def run_montecarlo(
    config: FlightConfig,
    dispersion: Dispersion,
    map_chunks: Callable[..., Iterable[ChunkResult]] | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> MonteCarloResult:
    """All chunks through `map_chunks(fn, configs, dispersions, indices, sizes)`
    (default: the builtin map, here); `progress(flights_done, flights)` after each."""
    plan = chunks(dispersion)
    mapper = map_chunks or map
    results, done = [], 0
    calls = mapper(
        fly_chunk,
        [config] * len(plan),
        [dispersion] * len(plan),
        [i for i, _ in plan],
        [n for _, n in plan],
    )
    for result in calls:
        results.append(result)
        done += len(result.corrected_m)
        if progress is not None:
            progress(done, dispersion.flights)
    return summarize(config, results)
