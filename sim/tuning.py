"""Tuning the correction loop: k and T that minimise a statistic of the corrected range
error over a Monte Carlo dispersion.

Every candidate flies the same seeded cases (common random numbers: `draw_chunk` does
not depend on the loop), so two candidates differ by their gains only, not by luck,
and `montecarlo` with the tuned gains and the same seed finds the same objective. The
alpha limit is the fin's travel: fixed, not tuned.

The search: a k x T grid (k on a log scale) — the objective map, flown in parallel
with the baseline (the starting loop) — then scipy's bounded Nelder-Mead from the
grid's best point, on the unit square the box maps to, and with budget left scipy's
bounded Powell from the best loop flown. The result is never worse than the baseline,
since the best candidate flown is returned and the baseline is one. A hard budget of
candidates bounds the time: the optimiser is stopped when it is spent.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Callable, Iterator, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, model_validator
from pydantic.fields import FieldInfo
from scipy.optimize import minimize

from ._arrays import FloatArray
from ._types import Real, Whole
from .bounds import GAIN_RAD_PER_M, TIME_CONSTANT_S, Bound
from .config import FlightConfig
from .correction import CorrectionLoop
from .flight import fly_reference
from .montecarlo import OBJECTIVES, Dispersion, chunks, draw_chunk, fly_pass

DEFAULT_FLIGHTS = 2_000  # a default tuning's cases: about a minute on two cores


class TuningDispersion(Dispersion):
    """A tuning's cases: a Monte Carlo's dispersion, DEFAULT_FLIGHTS of them unless given."""

    # (a FieldInfo is what a field's default takes: pydantic's Field() is typed Any for
    # that, merge_field_infos is not)
    flights: Whole = FieldInfo.merge_field_infos(  # type: ignore[assignment]
        Dispersion.model_fields["flights"], default=DEFAULT_FLIGHTS
    )


# A candidate's name in a tuning: its point on the unit square, rounded (or "k=0")
CandidateKey = tuple[float, float] | str
# A point on the unit square (log k, T)
UnitPoint = Sequence[float] | FloatArray

GAIN_DIGITS = 4  # significant figures of the tuned k and T, as reported and written


# k is searched on a log scale: above 0, up to the loop's largest gain.
_SEARCHED_GAIN = Bound(0, GAIN_RAD_PER_M.high, "rad/m", low_open=True)
_MAP_POINTS = Bound(2, 25, integer=True)


class SearchSpace(BaseModel):
    """The box searched and how: k on a log scale, T linear; the grid of the map; the
    budget of candidates (the baseline and the grid included)."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    gain_min_rad_per_m: Real = _SEARCHED_GAIN.field(1e-6)
    gain_max_rad_per_m: Real = _SEARCHED_GAIN.field(1e-2)
    time_constant_min_s: Real = TIME_CONSTANT_S.field(0.05)
    time_constant_max_s: Real = TIME_CONSTANT_S.field(2.0)
    gain_points: Whole = _MAP_POINTS.field(9, description="the map's k values")
    time_constant_points: Whole = _MAP_POINTS.field(4, description="the map's T values")
    candidates: Whole = Bound(2, 1_000, integer=True).field(60, description="loops flown, at most")

    @model_validator(mode="after")
    def _ordered(self) -> SearchSpace:
        if self.gain_max_rad_per_m <= self.gain_min_rad_per_m:
            raise ValueError("gain_max_rad_per_m: must be above gain_min_rad_per_m")
        if self.time_constant_max_s <= self.time_constant_min_s:
            raise ValueError("time_constant_max_s: must be above time_constant_min_s")
        least = 1 + self.gain_points * self.time_constant_points
        if self.candidates < least:
            raise ValueError(
                f"candidates: must be at least {least} (the starting loop and the "
                f"{self.gain_points} x {self.time_constant_points} map), got {self.candidates}"
            )
        return self

    def most_flights(self, flights: int) -> int:
        """The flights a tuning of `flights` cases can fly: the uncorrected pass and
        every candidate of the budget."""
        return flights * (self.candidates + 1)

    def to_unit(self, gain: float, time_constant: float) -> FloatArray:
        lo, hi = math.log(self.gain_min_rad_per_m), math.log(self.gain_max_rad_per_m)
        t_lo, t_hi = self.time_constant_min_s, self.time_constant_max_s
        return np.array([(math.log(gain) - lo) / (hi - lo), (time_constant - t_lo) / (t_hi - t_lo)])

    def from_unit(self, u: UnitPoint) -> tuple[float, float]:
        lo, hi = math.log(self.gain_min_rad_per_m), math.log(self.gain_max_rad_per_m)
        u0, u1 = (min(max(float(v), 0.0), 1.0) for v in u)
        t_lo, t_hi = self.time_constant_min_s, self.time_constant_max_s
        k = min(
            max(math.exp(lo + u0 * (hi - lo)), self.gain_min_rad_per_m), self.gain_max_rad_per_m
        )  # (exp(log(x)) can be x plus a bit)
        return k, min(t_lo + u1 * (t_hi - t_lo), t_hi)


@dataclass(frozen=True)
class CandidateChunk:
    index: int
    corrected_m: FloatArray
    saturated_samples: int
    samples: int


def fly_candidate(
    config: FlightConfig,
    dispersion: Dispersion,
    index: int,
    flights: int,
    progress: Callable[[float], None] | None = None,
) -> CandidateChunk:
    """Chunk `index` flown by `config` (its loop, corrected or not): the same cases as
    `fly_chunk`'s (draw_chunk), one pass."""
    draws = draw_chunk(config, dispersion, index, flights)
    flown = fly_pass(config, draws, dispersion.period_s, progress)
    if progress is not None:
        progress(1.0)
    return CandidateChunk(index, flown.range_m, flown.saturated_samples, flown.samples)


@dataclass(frozen=True)
class Candidate:
    gain_rad_per_m: float
    time_constant_s: float
    objective_m: float
    saturated_share: float  # of the flights' time, the fin command at its limit
    phase: str  # "baseline", "map" or "search"


@dataclass(frozen=True)
class TuningResult:
    objective: str
    flights: int
    target_range_m: float
    alpha_limit_rad: float
    uncorrected_objective_m: float  # the same statistic with no correction at all
    baseline: Candidate  # the starting loop
    best: Candidate
    map_gains_rad_per_m: tuple[float, ...]
    map_time_constants_s: tuple[float, ...]
    map_objective_m: tuple[tuple[float, ...], ...]  # [gain index][time-constant index]
    candidates: tuple[Candidate, ...]  # in the order flown

    @property
    def baseline_objective_m(self) -> float:
        return self.baseline.objective_m

    @property
    def objective_m(self) -> float:
        return self.best.objective_m

    def document(self) -> dict[str, Any]:
        """As JSON (`ocsbench tune --json` and the server's stored study)."""
        return {
            **asdict(self),
            "baseline_objective_m": self.baseline_objective_m,
            "objective_m": self.objective_m,
            "tuned_loop": self.loop().model_dump(),
        }

    def loop(self) -> CorrectionLoop:
        return CorrectionLoop(
            gain_rad_per_m=self.best.gain_rad_per_m,
            time_constant_s=self.best.time_constant_s,
            alpha_limit_rad=self.alpha_limit_rad,
        )


def _best_pair(flown: list[Candidate]) -> tuple[float, float]:
    """k and T of the best loop flown with k > 0 (a point on the log scale)."""
    best = min((c for c in flown if c.gain_rad_per_m > 0.0), key=lambda c: c.objective_m)
    return best.gain_rad_per_m, best.time_constant_s


class _Spent(Exception):
    """The budget of candidates is flown: the search stops with the best so far."""


def tune(
    config: FlightConfig,
    dispersion: Dispersion,
    objective: str = "p95_abs",
    space: SearchSpace | None = None,
    map_chunks: Callable[..., Iterator[CandidateChunk]] | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> TuningResult:
    """Tune `config.loop`'s k and T (its alpha limit kept) for `dispersion`'s cases.
    `map_chunks(fn, configs, dispersions, indices, sizes)` flies chunks (default: the
    builtin map, here) and yields their results in order; `progress(candidates flown,
    candidates at most)` after each candidate."""
    if objective not in OBJECTIVES:
        raise ValueError(f"objective: one of {', '.join(OBJECTIVES)}, got {objective!r}")
    space = space or SearchSpace()
    statistic = OBJECTIVES[objective]
    mapper: Callable[..., Iterator[CandidateChunk]] = map_chunks or map
    plan = chunks(dispersion)
    start = config.loop
    target = fly_reference(config).range_m  # what every flight aims at
    flown: list[Candidate] = []
    cache: dict[CandidateKey, Candidate] = {}

    def fly(
        loops: list[CorrectionLoop | None],
    ) -> Iterator[tuple[CorrectionLoop | None, float, float]]:
        """(loop, objective, saturated share) of each loop (None: uncorrected), all
        their chunks through one map call (in parallel on a pool)."""
        cfgs = [
            config.model_copy(update={"correction": loop is not None, "loop": loop or start})
            for loop in loops
        ]
        columns = [(c, dispersion, i, n) for c in cfgs for i, n in plan]
        if not columns:
            return
        results = mapper(fly_candidate, *(list(col) for col in zip(*columns, strict=True)))
        for loop in loops:
            parts = [next(results) for _ in plan]
            errors = np.concatenate([p.corrected_m for p in parts]) - target
            samples = sum(p.samples for p in parts)
            share = sum(p.saturated_samples for p in parts) / samples if samples else 0.0
            yield loop, statistic(errors), share

    # A loop is keyed by its point on the unit square, rounded: the map's points and
    # the simplex's vertices built on them name the same loop whatever the last bits.
    def key(u: UnitPoint) -> tuple[float, float]:
        return round(float(u[0]), 9), round(float(u[1]), 9)

    def at(u: UnitPoint) -> CorrectionLoop:
        k, t = space.from_unit(u)
        return start.model_copy(update={"gain_rad_per_m": k, "time_constant_s": t})

    uncorrected: list[float] = []

    def evaluate(
        entries: list[tuple[CandidateKey, CorrectionLoop, str]], with_uncorrected: bool = False
    ) -> list[Candidate]:
        """The candidates of (key, loop, phase) entries: those not flown yet, flown
        together (with the uncorrected pass first, once) within the budget."""
        new = list({k: (k, loop, phase) for k, loop, phase in entries if k not in cache}.values())
        room = space.candidates - len(flown)
        loops: list[CorrectionLoop | None] = [None] * with_uncorrected
        loops += [loop for _, loop, _ in new[:room]]
        results = fly(loops)
        if with_uncorrected:
            uncorrected.append(next(results)[1])
        # (each entry's loop: the one `fly` yields with its value)
        for (k, loop, phase), (_, value, share) in zip(new[:room], results, strict=True):
            candidate = Candidate(loop.gain_rad_per_m, loop.time_constant_s, value, share, phase)
            cache[k] = candidate
            flown.append(candidate)
            if progress is not None:
                progress(len(flown), space.candidates)
        if len(new) > room:
            raise _Spent
        return [cache[k] for k, _, _ in entries]

    # The starting loop, the map and the uncorrected pass: one batch, in parallel.
    inside = start.gain_rad_per_m > 0.0  # (k = 0 has no point on the log scale)
    start_key = key(space.to_unit(start.gain_rad_per_m, start.time_constant_s)) if inside else "k=0"
    gains_u = np.linspace(0.0, 1.0, space.gain_points)
    taus_u = np.linspace(0.0, 1.0, space.time_constant_points)
    points = [(gu, tu) for gu in gains_u for tu in taus_u]
    first = evaluate(
        [(start_key, start, "baseline")] + [(key(u), at(u), "map") for u in points],
        with_uncorrected=True,
    )
    baseline, grid = first[0], first[1:]
    n_t = len(taus_u)
    table = tuple(
        tuple(grid[i * n_t + j].objective_m for j in range(n_t)) for i in range(len(gains_u))
    )
    best_point = points[min(range(len(grid)), key=lambda i: grid[i].objective_m)]

    def scaled(u: UnitPoint) -> float:
        return evaluate([(key(u), at(u), "search")])[0].objective_m

    # One grid cell a side for the first simplex: the search starts where the map is
    # best and looks no further than its neighbours at first.
    x0 = np.array(best_point)
    cell = np.array([1.0 / (len(gains_u) - 1), 1.0 / (n_t - 1)])
    step = np.where(x0 + cell <= 1.0, cell, -cell)  # (inward at the box's far edge)
    simplex = np.array([x0, x0 + np.array([step[0], 0.0]), x0 + np.array([0.0, step[1]])])
    with contextlib.suppress(_Spent):
        minimize(
            scaled,
            x0,
            method="Nelder-Mead",
            bounds=[(0.0, 1.0), (0.0, 1.0)],
            options={
                "initial_simplex": simplex,
                "xatol": 5e-3,
                "fatol": 1e-2,
                "maxfev": space.candidates,
            },
        )
        # Budget left: Nelder-Mead converged, or collapsed on the box's edge (a bounded
        # simplex clipped onto a side shrinks there: a map's best point in a corner
        # stopped it after one loop). Powell's line searches, bounded, go on from the
        # best loop flown with what is left.
        best_u = np.clip(space.to_unit(*_best_pair(flown)), 0.0, 1.0)
        minimize(
            scaled,
            best_u,
            method="Powell",
            bounds=[(0.0, 1.0), (0.0, 1.0)],
            options={
                "direc": np.diag(cell),
                "xtol": 5e-3,
                "ftol": 1e-3,
                "maxfev": space.candidates,
            },
        )
    # The first of the equal best: the baseline wins a tie, so tuning never moves the
    # loop for nothing.
    best = min(flown, key=lambda c: c.objective_m)
    # Reported, written and pushed at GAIN_DIGITS significant figures: the objective
    # is the one those digits fly (so `montecarlo` re-finds it exactly), and never
    # worse than the starting loop's (which keeps its own digits).
    k, t = (float(f"{v:.{GAIN_DIGITS}g}") for v in (best.gain_rad_per_m, best.time_constant_s))
    if best is not baseline and (k, t) != (best.gain_rad_per_m, best.time_constant_s):
        rounded = start.model_copy(update={"gain_rad_per_m": k, "time_constant_s": t})
        _, value, share = next(fly([rounded]))
        kept = value <= baseline.objective_m
        best = Candidate(k, t, value, share, best.phase) if kept else baseline
    return TuningResult(
        objective=objective,
        flights=dispersion.flights,
        target_range_m=target,
        alpha_limit_rad=start.alpha_limit_rad,
        uncorrected_objective_m=uncorrected[0],
        baseline=baseline,
        best=best,
        map_gains_rad_per_m=tuple(space.from_unit((u, 0.0))[0] for u in gains_u),
        map_time_constants_s=tuple(space.from_unit((0.0, u))[1] for u in taus_u),
        map_objective_m=table,
        candidates=tuple(flown),
    )
