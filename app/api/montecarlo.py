"""Monte Carlo studies: start (returns at once), progress and results, cancel."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter, HTTPException, Request, status
from pydantic import BaseModel, ConfigDict, Field

from sim import FlightConfig
from sim.montecarlo import Dispersion

from ..schemas import Wind
from .deps import DatabaseDep, RowId, SettingsDep, VehicleDep

router = APIRouter(prefix="/montecarlo", tags=["montecarlo"])


class MonteCarloIn(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)

    pitch_rad: float = Field(0.785, gt=0, lt=1.5707963267948966, description="nominal gamma0")
    reference_wind_mps: Wind = 10.0
    dispersion: Dispersion = Field(default_factory=Dispersion)


class Study(BaseModel):
    id: int
    kind: str
    status: str = Field(description="running, finished, failed, aborted or cancelled")
    request: dict[str, Any]
    progress: float
    result: dict[str, Any] | None
    error: str | None
    created_at: str
    finished_at: str | None


@router.post("", status_code=status.HTTP_202_ACCEPTED)
def start(
    body: MonteCarloIn, request: Request, vehicle: VehicleDep, settings: SettingsDep
) -> dict[str, Any]:
    limit = settings.max_study_flights
    if body.dispersion.flights > limit:
        raise HTTPException(
            status.HTTP_422_UNPROCESSABLE_CONTENT,
            detail=f"dispersion.flights: at most {limit:,} on this server "
            f"(OCS_MAX_STUDY_FLIGHTS), got {body.dispersion.flights:,}",
        )
    config = FlightConfig(vehicle=vehicle, pitch_rad=body.pitch_rad,
                          wind_mps=body.reference_wind_mps,
                          reference_wind_mps=body.reference_wind_mps, correction=True)  # fmt: skip
    study_id = request.app.state.studies.start(config, body.dispersion, body.model_dump())
    return {"id": study_id, "status": "running",
            "url": str(request.url_for("read_study", study_id=study_id))}  # fmt: skip


@router.get("")
def list_all(db: DatabaseDep) -> list[Study]:
    return [Study(**row) for row in db.list_studies()]


@router.get("/{study_id}", name="read_study")
def read(study_id: RowId, db: DatabaseDep) -> Study:
    return Study(**db.get_study(study_id))


@router.delete("/{study_id}", status_code=status.HTTP_202_ACCEPTED)
def cancel(study_id: RowId, request: Request, db: DatabaseDep) -> Study:
    """Cancel a running study (it stops after the chunks in flight); a no-op otherwise."""
    request.app.state.studies.cancel(study_id)
    return Study(**db.get_study(study_id))
