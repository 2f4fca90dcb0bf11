"""The study's Table 2 and its reproduction: a wind sweep around the reference.

Reference wind 10 m/s headwind, gamma0 = 0.785 rad; the actual wind is the
reference plus Delta Vw, flown without and with correction.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from .config import FlightConfig
from .flight import fly_reference, simulate

TABLE2_REFERENCE_WIND_MPS = 10.0
TABLE2_PITCH_RAD = 0.785
# (Delta Vw m/s, range without correction m, range with correction m), read off Simulink.
PAPER_TABLE2: tuple[tuple[float, float, float], ...] = (
    (-12.0, 12_260.0, 11_780.0),
    (-9.0, 12_100.0, 11_775.0),
    (-6.0, 11_950.0, 11_768.0),
    (-3.0, 11_840.0, 11_750.0),
    (0.0, 11_740.0, 11_740.0),
    (3.0, 11_700.0, 11_735.0),
    (6.0, 11_654.0, 11_710.0),
    (9.0, 11_540.0, 11_690.0),
    (12.0, 11_400.0, 11_675.0),
)


@dataclass(frozen=True)
class SweepRow:
    wind_deviation_mps: float
    uncorrected_m: float
    corrected_m: float


@dataclass(frozen=True)
class Table2Row(SweepRow):
    paper_uncorrected_m: float
    paper_corrected_m: float

    @property
    def uncorrected_diff_m(self) -> float:
        return self.uncorrected_m - self.paper_uncorrected_m

    @property
    def corrected_diff_m(self) -> float:
        return self.corrected_m - self.paper_corrected_m


def wind_sweep(base: FlightConfig, deviations: Sequence[float]) -> list[SweepRow]:
    """Fly each actual wind = reference + deviation (at every level of a profile),
    without and with correction.

    The reference model depends only on the reference wind, so it is flown once.
    """
    reference = fly_reference(base.with_wind_deviation(0.0))
    rows = []
    for deviation in deviations:
        # Validated, not copied: a swept wind must still be within bounds.
        config = base.with_wind_deviation(deviation)
        uncorrected = simulate(config.model_copy(update={"correction": False}))
        corrected = simulate(config.model_copy(update={"correction": True}), reference=reference)
        rows.append(SweepRow(deviation, uncorrected.range_m, corrected.range_m))
    return rows


def table2(base: FlightConfig | None = None) -> list[Table2Row]:
    """The study's sweep with this model beside the published figures.

    `base` supplies the vehicle, loop and tolerance; its winds and pitch are
    replaced by the study's (10 m/s reference, 0.785 rad).
    """
    base = (base or FlightConfig()).model_copy(
        update={
            "pitch_rad": TABLE2_PITCH_RAD,
            "wind_mps": TABLE2_REFERENCE_WIND_MPS,
            "reference_wind_mps": TABLE2_REFERENCE_WIND_MPS,
        }
    )
    rows = wind_sweep(base, [row[0] for row in PAPER_TABLE2])
    return [
        Table2Row(r.wind_deviation_mps, r.uncorrected_m, r.corrected_m, paper[1], paper[2])
        for r, paper in zip(rows, PAPER_TABLE2)
    ]
