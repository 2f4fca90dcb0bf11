import itertools
from concurrent.futures import ProcessPoolExecutor

import pytest
from pydantic import ValidationError

from sim import FlightConfig, WindProfile, table2
from sim.montecarlo import Dispersion, chunks, run_montecarlo

CONFIG = FlightConfig(wind_mps=10.0, reference_wind_mps=10.0, correction=True)
SMALL = Dispersion(flights=600, seed=2, chunk_flights=250, wind_sigma_mps=4.0)


@pytest.fixture(scope="module")
def result():
    return run_montecarlo(CONFIG, SMALL)


@pytest.mark.slow
def test_the_correction_narrows_the_dispersion_as_table2_does(result):
    rows = table2()
    slope = (rows[0].uncorrected_m - rows[-1].uncorrected_m) / 24.0  # m per m/s of wind
    assert result.uncorrected.std_m == pytest.approx(4.0 * slope, rel=0.15)
    assert result.corrected.std_m < 0.15 * result.uncorrected.std_m
    assert sum(result.corrected_counts) == sum(result.uncorrected_counts) == 600


@pytest.mark.slow
def test_same_seed_same_numbers_whatever_the_executor(result):
    with ProcessPoolExecutor(2) as pool:
        parallel = run_montecarlo(CONFIG, SMALL, pool.map)
    assert parallel == result
    assert run_montecarlo(CONFIG, SMALL.model_copy(update={"seed": 3})) != result


def test_chunks_cover_the_batch():
    assert chunks(SMALL) == [(0, 250), (1, 250), (2, 100)]


@pytest.mark.slow
def test_progress_is_reported_per_chunk():
    seen = []
    run_montecarlo(CONFIG, SMALL, progress=lambda done, total: seen.append((done, total)))
    assert seen == [(250, 600), (500, 600), (600, 600)]


@pytest.mark.slow
def test_launch_dispersion_widens_the_spread(result):
    wider = run_montecarlo(
        CONFIG, SMALL.model_copy(update={"thrust_sigma": 0.02, "pitch_sigma_rad": 0.005})
    )
    assert wider.corrected.std_m > result.corrected.std_m


@pytest.mark.parametrize(
    ("field", "value"), [("flights", 0), ("wind_sigma_mps", -1.0), ("period_s", 0.5)]
)
def test_bounds(field, value):
    with pytest.raises(ValidationError, match=field):
        Dispersion(**{field: value})


def test_histogram_bins_resolve_the_narrower_spread():
    """Freedman-Diaconis on the corrected errors: σ 15 m against a ±500 m uncorrected
    spread gets several bars (it had two with 40 fixed bins), within the bin bounds."""
    import numpy as np

    from sim.montecarlo import MAX_BINS, MIN_BINS, histogram_edges

    rng = np.random.default_rng(1)
    corrected, uncorrected = rng.normal(0, 15, 10_000), rng.normal(0, 130, 10_000)  # ±500 m
    edges = histogram_edges(corrected, np.concatenate([corrected, uncorrected]))
    width = edges[1] - edges[0]
    assert MIN_BINS <= len(edges) - 1 <= MAX_BINS
    assert 4 * 15 / width >= 8  # ±2σ of the corrected errors spans at least 8 bars
    assert edges[0] <= min(corrected.min(), uncorrected.min())
    assert edges[-1] >= max(corrected.max(), uncorrected.max())
    same = histogram_edges(np.full(50, 3.0), np.full(50, 3.0) + np.arange(50))
    assert len(same) - 1 == MAX_BINS  # no spread to size by: the most bins


def test_a_chunk_reports_its_progress_as_its_time_steps_advance_and_only_observes():
    from sim.montecarlo import PROGRESS_REPORTS, fly_chunk

    seen = []
    watched = fly_chunk(CONFIG, SMALL, 0, 250, progress=seen.append)
    assert seen[-1] == 1.0 and seen == sorted(seen) and 0 < seen[0] < 0.05
    assert 1.5 * PROGRESS_REPORTS < len(set(seen)) < 2.5 * PROGRESS_REPORTS  # both passes
    assert max(b - a for a, b in itertools.pairwise(seen)) < 0.05  # steady, no jumps
    plain = fly_chunk(CONFIG, SMALL, 0, 250)
    assert (watched.corrected_m == plain.corrected_m).all()
    assert (watched.uncorrected_m == plain.uncorrected_m).all()


def test_the_tuners_objectives_are_reported_as_defined():
    """p95_abs, sigma and max_abs of the range error: one definition
    (sim.montecarlo.OBJECTIVES), each reported by every study's statistics."""
    import numpy as np

    from sim import FlightConfig
    from sim.montecarlo import OBJECTIVES, Dispersion, ErrorStats, run_montecarlo

    errors = np.array([-30.0, -1.0, 2.0, 5.0, 40.0])
    stats = ErrorStats.of(errors)
    assert stats.max_abs_m == 40.0 and stats.std_m == float(np.std(errors))
    assert stats.sigma_m == float(np.sqrt(np.mean(errors**2))) > stats.std_m  # a bias counts
    assert stats.p95_abs_m == float(np.percentile([30.0, 1.0, 2.0, 5.0, 40.0], 95))
    assert set(OBJECTIVES) == {"p95_abs", "sigma", "max_abs"}
    result = run_montecarlo(FlightConfig(correction=True), Dispersion(flights=200, seed=4))
    for s in (result.uncorrected, result.corrected):
        assert s.std_m <= s.sigma_m <= s.p95_abs_m <= s.max_abs_m
        assert s.max_abs_m == max(abs(s.min_m), abs(s.max_m))


# A chunk of one flight under winds that vary with height flew its one flight on
# floats while its wind came as an array of one: every such study failed at the end.
ONE_FLIGHT_UNDER_A_PROFILE = [
    pytest.param(CONFIG, {"flights": 1, "profile_sigma_mps": 1.0}, id="1 flight, profile sigma"),
    pytest.param(
        CONFIG, {"flights": 3, "chunk_flights": 2, "profile_sigma_mps": 1.0}, id="a last chunk of 1"
    ),
    pytest.param(
        CONFIG.model_copy(
            update={
                "reference_wind_profile": WindProfile(
                    altitudes_m=(0.0, 1000.0), winds_mps=(5.0, 6.0)
                )
            }
        ),
        {"flights": 1},
        id="an RM profile",
    ),
]


@pytest.mark.parametrize(("config", "dispersion"), ONE_FLIGHT_UNDER_A_PROFILE)
def test_a_chunk_of_one_flight_under_a_profile_is_flown(config, dispersion):
    d = Dispersion(period_s=0.1, **dispersion)
    result = run_montecarlo(config, d)
    assert sum(result.corrected_counts) == d.flights
    assert abs(result.corrected.mean_m) < 50.0  # (a finite range, near the target)
