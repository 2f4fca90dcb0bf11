"""The loop tuner: common random numbers, never worse than where it starts,
the same seed the same result, a hard budget, and `montecarlo` re-finds its objective."""

from __future__ import annotations

import math
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest
from pydantic import ValidationError

from sim import CorrectionLoop, FlightConfig
from sim.montecarlo import OBJECTIVES, Dispersion, fly_chunk, run_montecarlo
from sim.tuning import GAIN_DIGITS, SearchSpace, fly_candidate, tune

CONFIG = FlightConfig(wind_mps=10.0, reference_wind_mps=10.0, correction=True)
# The mechanism on a small search and a coarse loop (a candidate's cost is its steps,
# whatever the cases: the coarsest period, 0.1 s, flies one in ~0.15 s); the README's full-size
# figures are re-found by tests/test_readme.py (slow).
PERIOD_S = 0.1
CASES = Dispersion(flights=100, seed=4, period_s=PERIOD_S)  # one chunk
SPACE = SearchSpace(gain_points=3, time_constant_points=2, candidates=12)
TWO_CHUNKS = Dispersion(flights=120, seed=4, chunk_flights=60, period_s=PERIOD_S)


@pytest.fixture(scope="module")
def tuned():
    return tune(CONFIG, CASES, "p95_abs", SPACE)


def test_every_candidate_meets_the_same_cases_as_montecarlo():
    loop = CorrectionLoop(gain_rad_per_m=2e-4, time_constant_s=0.5)
    config = CONFIG.model_copy(update={"loop": loop})
    both = fly_chunk(config, TWO_CHUNKS, 1, 60)
    alone = fly_candidate(config, TWO_CHUNKS, 1, 60)
    np.testing.assert_array_equal(alone.corrected_m, both.corrected_m)
    # another loop, the same cases: its uncorrected flights are the same
    other = fly_chunk(CONFIG, TWO_CHUNKS, 1, 60)
    np.testing.assert_array_equal(other.uncorrected_m, both.uncorrected_m)
    assert not np.array_equal(other.corrected_m, both.corrected_m)


@pytest.mark.slow
def test_it_never_returns_worse_than_its_start_and_improves_a_poor_one(tuned):
    assert tuned.objective_m <= tuned.baseline_objective_m
    assert tuned.baseline.gain_rad_per_m == CONFIG.loop.gain_rad_per_m
    poor = CONFIG.model_copy(update={"loop": CorrectionLoop(gain_rad_per_m=1e-5)})
    better = tune(poor, CASES, "p95_abs", SPACE)
    assert better.objective_m < 0.5 * better.baseline_objective_m
    assert better.best.phase in ("map", "search")


@pytest.mark.slow
def test_a_box_with_nothing_better_keeps_the_starting_loop():
    # High gains only: every one of them overshoots, so the default stays.
    box = SearchSpace(
        gain_min_rad_per_m=2e-3,
        gain_max_rad_per_m=1e-2,
        gain_points=2,
        time_constant_points=2,
        candidates=8,
    )
    result = tune(CONFIG, CASES, "p95_abs", box)
    assert result.best is result.baseline
    assert all(c.objective_m >= result.baseline_objective_m for c in result.candidates)
    assert result.loop() == CONFIG.loop


@pytest.mark.slow
def test_the_same_seed_gives_the_same_result_whatever_the_executor(tuned):
    assert tune(CONFIG, CASES, "p95_abs", SPACE) == tuned
    small = SPACE.model_copy(update={"candidates": 8})
    with ProcessPoolExecutor(2) as pool:  # two chunks a candidate, on two processes
        here = tune(CONFIG, TWO_CHUNKS, "p95_abs", small)
        assert tune(CONFIG, TWO_CHUNKS, "p95_abs", small, pool.map) == here
    other = tune(CONFIG, CASES.model_copy(update={"seed": 5}), "p95_abs", SPACE)
    assert other.baseline_objective_m != tuned.baseline_objective_m


@pytest.mark.parametrize("objective", list(OBJECTIVES))
@pytest.mark.slow
def test_montecarlo_with_the_tuned_gains_finds_the_objective(objective):
    result = tune(CONFIG, CASES, objective, SPACE.model_copy(update={"candidates": 9}))
    check = run_montecarlo(CONFIG.model_copy(update={"loop": result.loop()}), CASES)
    assert getattr(check.corrected, f"{objective}_m") == result.objective_m
    start = run_montecarlo(CONFIG, CASES)
    assert getattr(start.corrected, f"{objective}_m") == result.baseline_objective_m
    assert getattr(start.uncorrected, f"{objective}_m") == result.uncorrected_objective_m


def test_the_tuned_gains_have_4_figures_and_their_objective_is_theirs(tuned):
    best = tuned.best
    assert best is not tuned.baseline  # (this search finds better gains)
    for value in (best.gain_rad_per_m, best.time_constant_s):
        assert float(f"{value:.{GAIN_DIGITS}g}") == value
    check = run_montecarlo(CONFIG.model_copy(update={"loop": tuned.loop()}), CASES)
    assert check.corrected.p95_abs_m == tuned.objective_m  # those digits fly it, exactly
    assert tuned.objective_m <= tuned.baseline_objective_m


def test_the_budget_is_a_hard_bound_and_progress_counts_it(tuned):
    assert len(tuned.candidates) <= SPACE.candidates
    phases = [c.phase for c in tuned.candidates]
    assert phases[0] == "baseline" and phases[1:7] == ["map"] * 6
    seen = []
    just = SearchSpace(gain_points=3, time_constant_points=2, candidates=7)
    result = tune(CONFIG, CASES, "p95_abs", just, progress=lambda d, t: seen.append((d, t)))
    assert len(result.candidates) == 7 and seen == [(i, 7) for i in range(1, 8)]
    # each loop is flown once: no two candidates are the same loop, even to 1e-9
    pairs = [
        (round(math.log(c.gain_rad_per_m), 9), round(c.time_constant_s, 9))
        for c in tuned.candidates
    ]
    assert len(set(pairs)) == len(pairs)


@pytest.mark.slow
def test_a_best_map_point_in_a_corner_is_searched_from_there():
    # k in [1e-4, 1e-3]: the map's best is its corner (1e-4, 0.05 s), the optimum a bit
    # above 1e-4 inside; a bounded simplex clipped into the corner stopped after one
    # loop, so Powell's line searches go on with the budget left.
    box = SearchSpace(gain_min_rad_per_m=1e-4, gain_max_rad_per_m=1e-3)
    result = tune(CONFIG, Dispersion(flights=100, seed=0, period_s=PERIOD_S), "p95_abs", box)
    corner = result.map_objective_m[0][0]
    assert min(min(row) for row in result.map_objective_m) == corner
    assert result.objective_m < 0.6 * corner
    assert len(result.candidates) > 40


@pytest.mark.slow
def test_the_search_never_flies_a_map_cell_again():
    # The default space: its simplex starts on map points (float round trips and all).
    result = tune(
        CONFIG, Dispersion(flights=20, seed=1, period_s=PERIOD_S), "p95_abs", SearchSpace()
    )
    seen = [
        (round(math.log(c.gain_rad_per_m), 9), round(c.time_constant_s, 9))
        for c in result.candidates
    ]
    assert len(set(seen)) == len(seen) == len(result.candidates)


def test_the_map_is_the_grid_flown(tuned):
    assert len(tuned.map_gains_rad_per_m) == 3 and len(tuned.map_time_constants_s) == 2
    assert tuned.map_gains_rad_per_m[0] == pytest.approx(SPACE.gain_min_rad_per_m)
    assert tuned.map_gains_rad_per_m[1] == pytest.approx(1e-4)  # geometric: the log scale
    grid = {
        (c.gain_rad_per_m, c.time_constant_s): c.objective_m
        for c in tuned.candidates
        if c.phase == "map"
    }
    for i, k in enumerate(tuned.map_gains_rad_per_m):
        for j, t in enumerate(tuned.map_time_constants_s):
            assert tuned.map_objective_m[i][j] == grid[(k, t)]
    assert all(
        SPACE.gain_min_rad_per_m <= c.gain_rad_per_m <= SPACE.gain_max_rad_per_m
        and SPACE.time_constant_min_s <= c.time_constant_s <= SPACE.time_constant_max_s
        for c in tuned.candidates[1:]
    )


def test_the_share_of_time_at_the_fin_limit():
    config = CONFIG.model_copy(update={"loop": CorrectionLoop(gain_rad_per_m=1e-2)})
    bang = fly_candidate(config, CASES, 0, 100)
    gentle = fly_candidate(
        CONFIG.model_copy(update={"loop": CorrectionLoop(gain_rad_per_m=1e-6)}), CASES, 0, 100
    )
    assert bang.saturated_samples / bang.samples > 0.3
    assert gentle.saturated_samples == 0 and gentle.samples > 0
    uncorrected = fly_candidate(CONFIG.model_copy(update={"correction": False}), CASES, 0, 100)
    assert uncorrected.saturated_samples == 0


def test_bad_searches_are_refused_in_one_line():
    with pytest.raises(ValidationError, match="gain_max_rad_per_m: must be above"):
        SearchSpace(gain_min_rad_per_m=1e-2, gain_max_rad_per_m=1e-3)
    with pytest.raises(ValidationError, match="candidates: must be at least 37"):
        SearchSpace(candidates=36)
    with pytest.raises(ValidationError, match="gain_min_rad_per_m"):
        SearchSpace(gain_min_rad_per_m=0.0)
    with pytest.raises(ValueError, match="objective: one of p95_abs, sigma, max_abs"):
        tune(CONFIG, CASES, "mean", SPACE)


def test_a_tuning_over_one_flight_under_a_profile_ends():
    """A chunk of one flight under winds along height (it failed every such tuning)."""
    one = Dispersion(flights=1, seed=4, period_s=PERIOD_S, profile_sigma_mps=1.0)
    space = SearchSpace(gain_points=2, time_constant_points=2, candidates=6)
    result = tune(CONFIG, one, "max_abs", space)
    assert result.flights == 1 and math.isfinite(result.objective_m)
    assert result.objective_m <= result.baseline_objective_m
