"""Tuning the correction loop as a background study: start (returns at
once), progress and result (the map, the tuned loop), cancel. Applying the gains to a
configuration is the configuration's PUT (a pushed or verified one is a draft
again)."""

from __future__ import annotations

from fastapi import APIRouter, Request, status
from pydantic import ConfigDict, Field

from sim.tuning import SearchSpace, TuningDispersion

from ..errors import InvalidFields
from ..responses import Objective, StudyStarted, TuningStudy
from .deps import (
    BeforeId,
    DatabaseDep,
    LoopDep,
    PageLimit,
    RowId,
    SettingsDep,
    StudiesDep,
    VehicleDep,
)
from .montecarlo import CHUNKS_DOC, MonteCarloIn, limit_flights, started, study_flight, study_out

router = APIRouter(prefix="/tuning", tags=["tuning"])
KIND = "tuning"


class TuningIn(MonteCarloIn):
    """A Monte Carlo's inputs (a stored configuration, or gamma0 or a range with the
    reference wind; the dispersion) and the search: the loop given (or the
    configuration's) is where it starts, its alpha limit is kept."""

    model_config = ConfigDict(
        json_schema_extra={
            "examples": [
                {
                    "range_m": 11_000.0,
                    "reference_wind_mps": 10.0,
                    "dispersion": {"flights": 20, "period_s": 0.1},
                    "search": {"gain_points": 2, "time_constant_points": 2, "candidates": 6},
                }
            ]
        }
    )

    dispersion: TuningDispersion = Field(default_factory=TuningDispersion, description=CHUNKS_DOC)
    objective: Objective = Field(
        "p95_abs", description="of the corrected range error: p95_abs, sigma (RMS) or max_abs"
    )
    search: SearchSpace = Field(default_factory=SearchSpace)


@router.post("", status_code=status.HTTP_202_ACCEPTED)
async def start(
    body: TuningIn,
    request: Request,
    db: DatabaseDep,
    vehicle: VehicleDep,
    loop: LoopDep,
    settings: SettingsDep,
) -> StudyStarted:
    limit_flights(body.dispersion.flights, settings)
    flights, candidates = body.dispersion.flights, body.search.candidates
    limit = settings.max_tuning_flights
    if body.search.most_flights(1) > limit:  # (not even one case each)
        raise InvalidFields.at(
            "search.candidates",
            f"at most {limit - 1:,} on this server "
            f"(OCS_MAX_TUNING_FLIGHTS {limit:,}), got {candidates:,}",
        )
    if body.search.most_flights(flights) > limit:
        raise InvalidFields.at(
            "dispersion.flights",
            f"at most {limit // (candidates + 1):,} for {candidates} "
            f"candidates on this server (OCS_MAX_TUNING_FLIGHTS: cases x (candidates + 1) at "
            f"most {limit:,}), got {flights:,}",
        )
    launch, flight, record, config = await study_flight(body, db, vehicle, loop)
    # The configuration's revision tuned: an edit since makes the result stale.
    record |= {
        "objective": body.objective,
        "search": body.search.model_dump(),
        "config_revision": config["revision"] if config else None,
    }
    study_id = request.app.state.studies.start_tuning(
        flight, body.dispersion, body.objective, body.search, record
    )
    return started(study_id, launch, request, "read_tuning")


@router.get("")
def list_all(
    db: DatabaseDep, studies: StudiesDep, limit: PageLimit = 50, before_id: BeforeId = None
) -> list[TuningStudy]:
    """The newest tunings first, a page at a time."""
    rows = db.list_studies(limit, before_id, kind=KIND)
    return [study_out(row, studies, TuningStudy, with_eta=False) for row in rows]


@router.get("/{study_id}", name="read_tuning")
def read(study_id: RowId, db: DatabaseDep, studies: StudiesDep) -> TuningStudy:
    return study_out(db.get_study(study_id, kind=KIND), studies, TuningStudy, with_eta=False)


@router.delete("/{study_id}", status_code=status.HTTP_202_ACCEPTED)
def cancel(study_id: RowId, db: DatabaseDep, studies: StudiesDep) -> TuningStudy:
    """Cancel a running tuning (it stops after the chunks in flight); a no-op otherwise."""
    db.get_study(study_id, kind=KIND)
    studies.cancel(study_id)
    return study_out(db.get_study(study_id, kind=KIND), studies, TuningStudy, with_eta=False)
