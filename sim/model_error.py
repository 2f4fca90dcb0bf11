"""What a wrong wind model costs the correction: the question the study could not ask.

The RM is computed before launch with one model; the real rocket flies physics the
RM may not have. Each case flies the Table 2 sweep (reference wind 10 m/s, gamma0
0.785 rad) with the rocket under one wind model and the RM under another, each
with a drag coefficient: the shipped one (calibrated under the study's model) or
the one that puts the study's calibration flight at 11,740 m under that case's
own model. The loop aims at the RM's range, so every error here is measured from
it (the range the launcher was set for).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ._arrays import FloatArray
from ._equations import WIND_MODELS, WindModel
from .calibration import calibrate_drag, drag_parameter
from .config import FlightConfig
from .correction import CorrectionLoop
from .table2 import PAPER_TABLE2, TABLE2_PITCH_RAD, TABLE2_REFERENCE_WIND_MPS, SweepRow, wind_sweep
from .vehicle import Vehicle

SWEEP_DEVIATIONS_MPS = tuple(row[0] for row in PAPER_TABLE2)


@dataclass(frozen=True)
class Case:
    label: str
    rocket_model: WindModel
    reference_model: WindModel
    recalibrated: bool  # each side's Cx calibrated under its own model (else the shipped Cx)

    def config(self, vehicle: Vehicle, cx: dict[WindModel, float]) -> FlightConfig:
        """The sweep's base flight: the rocket and the RM, each with its Cx (or its
        drag curve's form factor: `drag_parameter`)."""
        parameter = drag_parameter(vehicle)

        def flown(model: WindModel) -> Vehicle:
            value = cx[model] if self.recalibrated else getattr(vehicle, parameter)
            return vehicle.model_copy(update={parameter: value})

        return FlightConfig(
            vehicle=flown(self.rocket_model),
            reference_vehicle=flown(self.reference_model),
            pitch_rad=TABLE2_PITCH_RAD,
            wind_mps=TABLE2_REFERENCE_WIND_MPS,
            reference_wind_mps=TABLE2_REFERENCE_WIND_MPS,
            wind_model=self.rocket_model,
            reference_wind_model=self.reference_model,
        )


CASES = (
    Case("the study's bench: both fly the study's model", "study", "study", False),
    Case("both air-relative, the shipped Cx", "relative", "relative", False),
    Case("both air-relative, Cx recalibrated", "relative", "relative", True),
    Case("rocket air-relative, RM the study's; shipped Cx", "relative", "study", False),
    Case("rocket air-relative, RM the study's; each Cx calibrated", "relative", "study", True),
    Case("rocket the study's, RM air-relative; each Cx calibrated", "study", "relative", True),
)


@dataclass(frozen=True)
class CaseResult:
    case: Case
    rocket_cx: float  # the rocket's drag_parameter (Cx, or a drag curve's form factor)
    reference_cx: float
    reference_range_m: float  # the RM's range: what the launcher was set for
    rows: tuple[SweepRow, ...]
    drag_parameter: str = "drag_coefficient"

    def _errors(self, corrected: bool) -> FloatArray:
        key = "corrected_m" if corrected else "uncorrected_m"
        ranges = np.array([getattr(r, key) for r in self.rows], dtype=np.float64)
        return ranges - self.reference_range_m

    def rms_m(self, corrected: bool) -> float:
        """RMS over the sweep of (range - the RM's range)."""
        return float(np.sqrt(np.mean(self._errors(corrected) ** 2)))

    def worst_m(self, corrected: bool) -> float:
        return float(np.max(np.abs(self._errors(corrected))))

    @property
    def removed(self) -> float:
        """The share of the sweep's RMS range error the loop removes."""
        return 1.0 - self.rms_m(True) / self.rms_m(False)

    def summary(self) -> dict[str, Any]:
        return {
            "label": self.case.label,
            "rocket_wind_model": self.case.rocket_model,
            "reference_wind_model": self.case.reference_model,
            f"rocket_{self.drag_parameter}": self.rocket_cx,
            f"reference_{self.drag_parameter}": self.reference_cx,
            "reference_range_m": self.reference_range_m,
            "uncorrected_rms_m": self.rms_m(False),
            "corrected_rms_m": self.rms_m(True),
            "uncorrected_worst_m": self.worst_m(False),
            "corrected_worst_m": self.worst_m(True),
            "removed": self.removed,
            "rows": [
                {
                    "wind_deviation_mps": r.wind_deviation_mps,
                    "uncorrected_m": r.uncorrected_m,
                    "corrected_m": r.corrected_m,
                }
                for r in self.rows
            ],
        }


def calibrated_drag(vehicle: Vehicle) -> dict[WindModel, float]:
    """The Cx (or form factor) that flies the study's calibration flight to 11,740 m,
    under each model."""
    return {model: calibrate_drag(vehicle, wind_model=model).value for model in WIND_MODELS}


def fly_case(
    case: Case, vehicle: Vehicle, cx: dict[WindModel, float], loop: CorrectionLoop | None = None
) -> CaseResult:
    from .flight import fly_reference  # (sim.flight imports this package's config)

    base = case.config(vehicle, cx).model_copy(update={"loop": loop or CorrectionLoop()})
    rows = wind_sweep(base, SWEEP_DEVIATIONS_MPS)
    parameter = drag_parameter(vehicle)
    return CaseResult(
        case=case,
        rocket_cx=getattr(base.vehicle, parameter),
        reference_cx=getattr(base.reference().vehicle, parameter),
        reference_range_m=fly_reference(base).range_m,
        rows=tuple(rows),
        drag_parameter=parameter,
    )


def model_error(
    vehicle: Vehicle | None = None,
    cases: Sequence[Case] = CASES,
    loop: CorrectionLoop | None = None,
) -> list[CaseResult]:
    """Every case's sweep with `loop` (None: the default loop)."""
    vehicle = vehicle or Vehicle()
    cx = calibrated_drag(vehicle)
    return [fly_case(case, vehicle, cx, loop) for case in cases]


def markdown_table(results: list[CaseResult]) -> str:
    """The manual's table (Wind models): one row a case."""
    what = (
        "Cx"
        if not results or results[0].drag_parameter == "drag_coefficient"
        else ("drag form factor")
    )
    lines = [
        f"| case | {what} rocket / RM | RM range, m | RMS error without / with correction, m "
        "| worst with correction, m | error removed |",
        "|---|---|---|---|---|---|",
    ]
    for r in results:
        lines.append(
            f"| {r.case.label} | {r.rocket_cx:.4f} / {r.reference_cx:.4f} "
            f"| {r.reference_range_m:,.0f} | {r.rms_m(False):,.0f} / {r.rms_m(True):,.0f} "
            f"| {r.worst_m(True):,.0f} | {100 * r.removed:.0f} % |"
        )
    return "\n".join(lines)
