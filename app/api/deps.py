"""Dependencies of the routes, as Annotated aliases."""

from __future__ import annotations

from typing import Annotated

from fastapi import Depends, Path, Query, Request

from sim import CorrectionLoop, Vehicle

from ..db import Database
from ..device_link import DeviceLink
from ..runs import RunManager
from ..schemas import MAX_ROW_ID
from ..settings import Settings
from ..studies import StudyManager
from ..unit import UnitTracker


def _settings(request: Request) -> Settings:
    return request.app.state.settings


def _db(request: Request) -> Database:
    return request.app.state.db


def _device(request: Request) -> DeviceLink:
    return request.app.state.device


def _runs(request: Request) -> RunManager:
    return request.app.state.runs


def _unit(request: Request) -> UnitTracker:
    return request.app.state.unit


def _vehicle(request: Request) -> Vehicle:
    return request.app.state.vehicle


def _loop(request: Request) -> CorrectionLoop:
    """The server's loop: what a request's empty loop fields fly (its vehicle file's
    `[loop]`, else sim.CorrectionLoop's defaults)."""
    return request.app.state.loop


def _studies(request: Request) -> StudyManager:
    return request.app.state.studies


SettingsDep = Annotated[Settings, Depends(_settings)]
DatabaseDep = Annotated[Database, Depends(_db)]
DeviceDep = Annotated[DeviceLink, Depends(_device)]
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
