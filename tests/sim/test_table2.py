"""Acceptance: the study's Table 2, within the issue's targets."""

import pytest

from sim import PAPER_TABLE2, table2


@pytest.fixture(scope="module")
def rows():
    return table2()


# The study's Table 2 as model.md publishes it, typed in again here: the rows the
# sweep compares with must be these, not a copy of a copy.
PUBLISHED = {
    -12: (12_260, 11_780),
    -9: (12_100, 11_775),
    -6: (11_950, 11_768),
    -3: (11_840, 11_750),
    0: (11_740, 11_740),
    3: (11_700, 11_735),
    6: (11_654, 11_710),
    9: (11_540, 11_690),
    12: (11_400, 11_675),
}


def test_sweep_covers_the_papers_points(rows):
    assert [r.wind_deviation_mps for r in rows] == sorted(PUBLISHED)
    for r in rows:
        assert (r.paper_uncorrected_m, r.paper_corrected_m) == PUBLISHED[r.wind_deviation_mps]
    assert len(PAPER_TABLE2) == len(PUBLISHED)


def test_uncorrected_within_two_percent_of_the_paper(rows):
    for r in rows:
        assert abs(r.uncorrected_diff_m) <= 0.02 * r.paper_uncorrected_m, r


def test_corrected_within_fifty_metres_of_the_paper(rows):
    for r in rows:
        assert abs(r.corrected_diff_m) <= 50.0, r


def test_corrected_spread_no_wider_than_the_papers(rows):
    corrected = [r.corrected_m for r in rows]
    assert max(corrected) - min(corrected) <= 105.0


def test_correction_narrows_the_spread_as_in_the_paper(rows):
    uncorrected = [r.uncorrected_m for r in rows]
    corrected = [r.corrected_m for r in rows]
    # The study: 860 m -> 105 m. The loop must do comparable work, not merely stay small.
    assert max(uncorrected) - min(uncorrected) > 700.0
    assert (max(corrected) - min(corrected)) < 0.15 * (max(uncorrected) - min(uncorrected))


def test_ranges_fall_as_the_headwind_grows(rows):
    uncorrected = [r.uncorrected_m for r in rows]
    assert uncorrected == sorted(uncorrected, reverse=True)


def test_a_sweep_beyond_the_wind_bounds_is_refused():
    from pydantic import ValidationError

    from sim import FlightConfig, wind_sweep

    with pytest.raises(ValidationError, match="wind_mps"):
        wind_sweep(FlightConfig(wind_mps=25.0), [3.0, 10.0])
