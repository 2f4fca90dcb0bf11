"""Dependencies of the routes, as Annotated aliases."""

from __future__ import annotations

from typing import Annotated

from fastapi import Depends, Path, Query, Request

from sim import CorrectionLoop, Vehicle

from ..db import Database
from ..runs import RunManager
from ..schemas import MAX_ROW_ID
from ..settings import Settings
from ..studies import StudyManager
from ..unit import UnitTracker
from ..unit_link import UnitLink


def _settings(request: Request) -> Settings:
    settings: Settings = request.app.state.settings  # (State: untyped)
    return settings


def _db(request: Request) -> Database:
    db: Database = request.app.state.db  # (State: untyped)
    return db


def _link(request: Request) -> UnitLink:
    link: UnitLink = request.app.state.unit_link  # (State: untyped)
    return link


def _runs(request: Request) -> RunManager:
    runs: RunManager = request.app.state.runs  # (State: untyped)
    return runs


def _unit(request: Request) -> UnitTracker:
    unit: UnitTracker = request.app.state.unit  # (State: untyped)
    return unit


def _vehicle(request: Request) -> Vehicle:
    vehicle: Vehicle = request.app.state.vehicle  # (State: untyped)
    return vehicle


def _loop(request: Request) -> CorrectionLoop:
    """The server's loop: what a request's empty loop fields fly (its vehicle file's
    `[loop]`, else sim.CorrectionLoop's defaults)."""
    loop: CorrectionLoop = request.app.state.loop  # (State: untyped)
    return loop


def _studies(request: Request) -> StudyManager:
    studies: StudyManager = request.app.state.studies  # (State: untyped)
    return studies


SettingsDep = Annotated[Settings, Depends(_settings)]
DatabaseDep = Annotated[Database, Depends(_db)]
LinkDep = Annotated[UnitLink, Depends(_link)]
RunsDep = Annotated[RunManager, Depends(_runs)]
VehicleDep = Annotated[Vehicle, Depends(_vehicle)]
LoopDep = Annotated[CorrectionLoop, Depends(_loop)]
StudiesDep = Annotated[StudyManager, Depends(_studies)]
UnitDep = Annotated[UnitTracker, Depends(_unit)]

# A row id: SQLite integers are 64-bit; anything larger is a 422, not a crash.
RowId = Annotated[int, Path(ge=1, le=MAX_ROW_ID, description="row id")]
# Pages of a list, newest first: `?limit=` (at most 200) and `?before_id=` (the next page).
PageLimit = Annotated[int, Query(ge=1, le=200, description="rows in the page, at most 200")]
BeforeId = Annotated[
    int | None, Query(ge=1, le=MAX_ROW_ID, description="only rows older than this id")
]
