from concurrent.futures import ProcessPoolExecutor

import pytest
from pydantic import ValidationError

from sim import FlightConfig, table2
from sim.montecarlo import Dispersion, chunks, run_montecarlo

CONFIG = FlightConfig(wind_mps=10.0, reference_wind_mps=10.0, correction=True)
SMALL = Dispersion(flights=600, seed=2, chunk_flights=250, wind_sigma_mps=4.0)


@pytest.fixture(scope="module")
def result():
    return run_montecarlo(CONFIG, SMALL)


def test_the_correction_narrows_the_dispersion_as_table2_does(result):
    rows = table2()
    slope = (rows[0].uncorrected_m - rows[-1].uncorrected_m) / 24.0  # m per m/s of wind
    assert result.uncorrected.std_m == pytest.approx(4.0 * slope, rel=0.15)
    assert result.corrected.std_m < 0.15 * result.uncorrected.std_m
    assert sum(result.corrected_counts) == sum(result.uncorrected_counts) == 600


def test_same_seed_same_numbers_whatever_the_executor(result):
    with ProcessPoolExecutor(2) as pool:
        parallel = run_montecarlo(CONFIG, SMALL, pool.map)
    assert parallel == result
    assert run_montecarlo(CONFIG, SMALL.model_copy(update={"seed": 3})) != result


def test_chunks_cover_the_batch():
    assert chunks(SMALL) == [(0, 250), (1, 250), (2, 100)]


def test_progress_is_reported_per_chunk():
    seen = []
    run_montecarlo(CONFIG, SMALL, progress=lambda done, total: seen.append((done, total)))
    assert seen == [(250, 600), (500, 600), (600, 600)]


def test_launch_dispersion_widens_the_spread(result):
    wider = run_montecarlo(
        CONFIG, SMALL.model_copy(update={"thrust_sigma": 0.02, "pitch_sigma_rad": 0.005})
    )
    assert wider.corrected.std_m > result.corrected.std_m


@pytest.mark.parametrize(("field", "value"), [("flights", 0), ("wind_sigma_mps", -1.0),
                                               ("period_s", 0.5)])  # fmt: skip
def test_bounds(field, value):
    with pytest.raises(ValidationError, match=field):
        Dispersion(**{field: value})
