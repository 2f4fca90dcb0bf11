"""Monte Carlo studies: start (returns at once), progress and results, cancel."""

from __future__ import annotations

import math
from typing import Any, TypeVar

from fastapi import APIRouter, Request, status
from fastapi.concurrency import run_in_threadpool
from pydantic import BaseModel, ConfigDict, Field

from sim import CorrectionLoop, FlightConfig, Vehicle, WindModel
from sim.montecarlo import Dispersion

from ..db import Database, StudyRow
from ..errors import InvalidFields, Problem
from ..launch import Launch, derive, launch_inputs, resolve
from ..responses import Study, StudyStarted, _StudyRow
from ..schemas import (
    GROUND_PRESSURE_DOC,
    GROUND_TEMPERATURE_DOC,
    LOOP_DOC,
    SITE_DOC,
    AlphaLimit,
    CurveFileIn,
    Gain,
    GroundPressure,
    GroundTemperature,
    Pitch,
    Range,
    RowIdField,
    SiteAltitude,
    TimeConstant,
    Wind,
)
from ..settings import Settings
from ..studies import MAX_CHUNK_FLIGHTS, MIN_CHUNK_FLIGHTS, StudyManager, server_chunks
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

router = APIRouter(prefix="/montecarlo", tags=["montecarlo"])
KIND = "montecarlo"


CHUNKS_DOC = (
    f"the server flies chunks of {MIN_CHUNK_FLIGHTS:,} to {MAX_CHUNK_FLIGHTS:,} flights: "
    "a chunk_flights outside is brought to the nearer end (the study's stored request "
    "says what was flown)"
)


class MonteCarloIn(BaseModel):
    """A stored configuration (`config_id`), or gamma0 or a target range with the
    reference wind. A range is solved on the low branch in the reference wind; the
    actual winds are dispersed around the reference wind; the loop runs at
    `dispersion.period_s` (50 ms by default)."""

    model_config = ConfigDict(
        extra="forbid",
        allow_inf_nan=False,
        json_schema_extra={
            "examples": [
                {
                    "range_m": 11_000.0,
                    "reference_wind_mps": 10.0,
                    "dispersion": {"flights": 200, "period_s": 0.1},
                }
            ]
        },
    )

    config_id: RowIdField | None = Field(None, description="a stored configuration")
    pitch_rad: Pitch | None = Field(None, description="gamma0, rad (or range_m)")
    range_m: Range | None = Field(None, description="target range, m (or pitch_rad)")
    reference_wind_mps: Wind | None = Field(
        None, description="required without config_id (or reference_wind_profile_file)"
    )
    reference_wind_profile_file: CurveFileIn | None = Field(
        None,
        description="the forecast by height the winds are dispersed around (altitude_m,"
        "wind_mps CSV), in place of reference_wind_mps",
    )
    site_altitude_m: SiteAltitude | None = Field(None, description=SITE_DOC)
    ground_temperature_c: GroundTemperature | None = Field(None, description=GROUND_TEMPERATURE_DOC)
    ground_pressure_hpa: GroundPressure | None = Field(None, description=GROUND_PRESSURE_DOC)
    gain_rad_per_m: Gain | None = Field(None, description=LOOP_DOC.format("k, rad/m"))
    time_constant_s: TimeConstant | None = Field(None, description=LOOP_DOC.format("T, s"))
    alpha_limit_rad: AlphaLimit | None = Field(None, description=LOOP_DOC.format("fin travel"))
    wind_model: WindModel | None = Field(None, description="the rockets'; default 'study'")
    reference_wind_model: WindModel | None = Field(
        None, description="the RM's; default: wind_model"
    )
    dispersion: Dispersion = Field(default_factory=Dispersion, description=CHUNKS_DOC)

    def launch_fields(self) -> dict[str, Any]:
        fields = {
            "pitch_rad": self.pitch_rad,
            "range_m": self.range_m,
            "reference_wind_mps": self.reference_wind_mps,
            "reference_wind_profile_file": self.reference_wind_profile_file,
            "site_altitude_m": self.site_altitude_m,
            "ground_temperature_c": self.ground_temperature_c,
            "ground_pressure_hpa": self.ground_pressure_hpa,
            "gain_rad_per_m": self.gain_rad_per_m,
            "time_constant_s": self.time_constant_s,
            "alpha_limit_rad": self.alpha_limit_rad,
            "wind_model": self.wind_model,
            "reference_wind_model": self.reference_wind_model,
        }
        return {k: v for k, v in fields.items() if v is not None}


# A study without config_id flies its reference wind as the rocket's nominal wind: a
# problem with that wind is the request's reference field's.
_REFERENCE_FIELDS = {
    "wind_mps": "reference_wind_mps",
    "wind_profile_file": "reference_wind_profile_file",
}


def _launch(
    body: MonteCarloIn, db: Database, vehicle: Vehicle, loop: CorrectionLoop
) -> tuple[Launch, dict[str, Any] | None]:
    profile = body.reference_wind_profile_file
    if body.config_id is None and body.reference_wind_mps is None and profile is None:
        raise InvalidFields.at(
            "reference_wind_mps",
            "required without config_id (the wind the reference model "
            "flies, m/s; the actual winds are dispersed around it), or reference_wind_profile_file",
        )
    if body.config_id is None:  # the study's winds are centred on the reference
        fields = body.launch_fields()
        if profile is None:
            fields["wind_mps"] = body.reference_wind_mps
        else:  # (the rocket's nominal wind is the forecast too)
            fields["wind_profile_file"] = profile
        try:
            return derive(launch_inputs(fields), vehicle, loop), None
        except InvalidFields as exc:  # the study's request names the wind the reference's
            raise InvalidFields(
                [Problem(_REFERENCE_FIELDS.get(p.field, p.field), p.message) for p in exc.problems]
            ) from None
    return resolve(body, db, vehicle, loop)


def limit_flights(flights: int, settings: Settings) -> None:
    limit = settings.max_study_flights
    if flights > limit:
        raise InvalidFields.at(
            "dispersion.flights",
            f"at most {limit:,} on this server (OCS_MAX_STUDY_FLIGHTS), got {flights:,}",
        )


async def study_flight(
    body: MonteCarloIn, db: Database, vehicle: Vehicle, loop: CorrectionLoop
) -> tuple[Launch, FlightConfig, dict[str, Any], dict[str, Any] | None]:
    """The launch a study flies, its nominal flight (the dispersed winds centred on the
    RM's: its constant or its profile), the record stored with the study and the stored
    configuration flown (None for a one-off launch)."""
    launch, config = await run_in_threadpool(_launch, body, db, vehicle, loop)
    flight = launch.flight()
    centre = (
        {}
        if flight.effective_reference_wind_profile
        else {"wind_mps": flight.effective_reference_wind_mps}
    )
    flight = flight.model_copy(update={**centre, "correction": True})
    winds = flight.winds()
    record = {
        "config_id": config["id"] if config else None,
        "pitch_rad": launch.pitch_rad,
        "range_m": launch.target_range_m,
        "reference_wind_mps": winds["reference_wind_mps"],
        "reference_wind_profile": winds["reference_wind_profile"],
        **flight.site.summary(),
        "loop": flight.loop.model_dump(),
        **flight.wind_models(),
        # the chunks the server flies (the random draws are a chunk's): a re-check with
        # `montecarlo --chunk-flights` and the same seed flies the same cases
        "dispersion": server_chunks(body.dispersion).model_dump(),
    }
    return launch, flight, record, config


def started(study_id: int, launch: Launch, request: Request, route: str) -> StudyStarted:
    return StudyStarted(
        id=study_id,
        status="running",
        pitch_rad=launch.pitch_rad,
        pitch_deg=math.degrees(launch.pitch_rad),
        url=str(request.url_for(route, study_id=study_id)),
    )


@router.post("", status_code=status.HTTP_202_ACCEPTED)
async def start(
    body: MonteCarloIn,
    request: Request,
    db: DatabaseDep,
    vehicle: VehicleDep,
    loop: LoopDep,
    settings: SettingsDep,
) -> StudyStarted:
    limit_flights(body.dispersion.flights, settings)
    launch, flight, record, _ = await study_flight(body, db, vehicle, loop)
    study_id = request.app.state.studies.start(flight, body.dispersion, record)
    return started(study_id, launch, request, "read_study")


StudyT = TypeVar("StudyT", bound=_StudyRow)


def study_out(
    row: StudyRow, studies: StudyManager, model: type[StudyT], with_eta: bool = True
) -> StudyT:
    req = row["request"]
    pitch = req["pitch_rad"]
    running = row["status"] == "running"
    # (the row's request is not a field: the answer names what it needs of it)
    return model.model_validate(
        {
            **row,
            "eta_s": studies.eta_s(row["id"], row["progress"]) if running and with_eta else None,
            "pitch_rad": pitch,
            "pitch_deg": math.degrees(pitch),
            "range_m": req.get("range_m"),
            "reference_wind_mps": req["reference_wind_mps"],
            "config_id": req.get("config_id"),
        }
    )


@router.get("")
def list_all(
    db: DatabaseDep, studies: StudiesDep, limit: PageLimit = 50, before_id: BeforeId = None
) -> list[Study]:
    """The newest studies first, a page at a time."""
    return [study_out(row, studies, Study) for row in db.list_studies(limit, before_id, kind=KIND)]


@router.get("/{study_id}", name="read_study")
def read(study_id: RowId, db: DatabaseDep, studies: StudiesDep) -> Study:
    return study_out(db.get_study(study_id, kind=KIND), studies, Study)


@router.delete("/{study_id}", status_code=status.HTTP_202_ACCEPTED)
def cancel(study_id: RowId, db: DatabaseDep, studies: StudiesDep) -> Study:
    """Cancel a running study (it stops after the chunks in flight); a no-op otherwise."""
    db.get_study(study_id, kind=KIND)  # (a 404 for another kind's id: it is not cancelled)
    studies.cancel(study_id)
    return study_out(db.get_study(study_id, kind=KIND), studies, Study)
