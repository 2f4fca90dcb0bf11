"""Runs: start (returns at once), list, read, label and notes, trajectory CSV, live stream."""

from __future__ import annotations

import asyncio
import csv
import io

from fastapi import (
    APIRouter,
    Query,
    Request,
    WebSocket,
    WebSocketDisconnect,
    status,
)
from fastapi.concurrency import run_in_threadpool
from fastapi.responses import Response

from sim import TimeSeries

from ..connections import address_of
from ..db import NotFound
from ..errors import InvalidFields
from ..launch import resolve
from ..responses import Run, RunStarted
from ..schemas import RunIn, RunNotesIn
from ..security import token_ok
from ..streams import Busy
from .deps import BeforeId, DatabaseDep, LoopDep, PageLimit, RowId, RunsDep, UnitDep, VehicleDep

router = APIRouter(prefix="/runs", tags=["runs"])
ws_router = APIRouter(prefix="/runs", tags=["runs"])

MIN_SPEED = 0.1  # slowest paced replay: a 60 s flight in 10 minutes


@router.post("", status_code=status.HTTP_202_ACCEPTED)
async def start(
    body: RunIn,
    request: Request,
    db: DatabaseDep,
    runs: RunsDep,
    vehicle: VehicleDep,
    loop: LoopDep,
    unit: UnitDep,
) -> RunStarted:
    """Fly a stored configuration (`config_id`) or the launch fields given, whole;
    gamma0 is solved before the run starts (an unreachable range is a 422 here)."""
    launch, config = await run_in_threadpool(resolve, body, db, vehicle, loop)
    if body.hil and not launch.inputs.correction:
        raise InvalidFields.at(
            "correction", "a hardware-in-the-loop run needs the correction loop on"
        )
    run_id = runs.start(launch, config["id"] if config else None, unit if body.hil else None)
    return RunStarted(
        id=run_id, status="running", url=str(request.url_for("read_run", run_id=run_id))
    )


@router.get("")
def list_all(db: DatabaseDep, limit: PageLimit = 50, before_id: BeforeId = None) -> list[Run]:
    """The newest runs first, a page at a time (without their series)."""
    return [Run(**row) for row in db.list_runs(limit, before_id)]


@router.get("/{run_id}", name="read_run")
def read(run_id: RowId, db: DatabaseDep) -> Run:
    return Run(**db.get_run(run_id))


@router.patch("/{run_id}")
def annotate(run_id: RowId, body: RunNotesIn, db: DatabaseDep) -> Run:
    """Set the run's `label` and/or `notes` (the fields given; an empty text clears
    one). Nothing else of a run changes: its request, results and series are as
    flown. Answers the run without its series."""
    return Run(**db.annotate_run(run_id, body.changes()))


@router.get("/{run_id}/trajectory.csv", response_class=Response)
def trajectory_csv(run_id: RowId, db: DatabaseDep) -> Response:
    run = db.get_run(run_id)
    if run["series"] is None:
        raise NotFound(f"run {run_id} has no trajectory ({run['status']})")
    series = run["series"]
    out = io.StringIO()
    writer = csv.writer(out)
    names = list(series)
    units = dict(zip(TimeSeries.COLUMNS, TimeSeries.UNITS))
    writer.writerow([f"{n}_{units[n].replace('/', 'p')}" for n in names])
    for row in zip(*(series[n] for n in names)):
        writer.writerow([f"{v:.9g}" for v in row])
    return Response(
        out.getvalue(),
        media_type="text/csv",
        headers={"Content-Disposition": f'attachment; filename="run-{run_id}.csv"'},
    )


@ws_router.websocket("/{run_id}/stream")
async def stream(
    websocket: WebSocket, run_id: RowId, speed: float = Query(10.0, ge=0, le=1000)
) -> None:
    """The run's samples in flight order, paced at `speed` x real time (0: at once).
    Messages: {"type": "samples", columns...}, then {"type": "end", "summary"} or
    {"type": "error", "detail"}."""
    if not token_ok(websocket):
        await websocket.accept()  # then closed with 4401: the page can tell why
        await websocket.close(code=4401, reason="token required")
        return
    await websocket.accept()
    if 0 < speed < MIN_SPEED:  # a crawl would hold the socket (and its memory) for days
        await websocket.send_json(
            {
                "type": "error",
                "detail": f"speed: 0 (at once) or within [{MIN_SPEED:g}, 1000], got {speed:g}",
            }
        )
        await websocket.close(code=1008)
        return
    app = websocket.app
    try:
        await app.state.runs.wait(run_id)
        run = await run_in_threadpool(app.state.db.get_run, run_id, False)
    except NotFound as exc:
        await websocket.send_json({"type": "error", "detail": str(exc)})
        await websocket.close()
        return
    if run["status"] != "finished":  # and why, as GET /runs/{id} says
        why = f": {run['error']}" if run.get("error") else ""
        await websocket.send_json({"type": "error", "detail": f"run {run_id} {run['status']}{why}"})
        await websocket.close()
        return
    replays = app.state.replays
    address = address_of(websocket.client)
    try:
        replays.acquire(address)
    except Busy as exc:
        await websocket.close(code=1013, reason=str(exc)[:120])  # "try again later"
        return
    # The client sends nothing: anything it does send, or its leaving, ends the replay
    # at once, not at the next paced send (up to 5 s later at speed 0.1).
    gone = asyncio.ensure_future(websocket.receive())
    try:
        replay = await replays.replay(run)
        for i, (duration_s, message) in enumerate(replay.chunks):
            await websocket.send_text(message)
            if speed > 0 and i + 1 < len(replay.chunks):
                await asyncio.wait({gone}, timeout=duration_s / speed)
            if gone.done():
                return
        await websocket.send_text(replay.end)
        await websocket.close()
    except WebSocketDisconnect:
        pass
    finally:
        if gone.done() and not gone.cancelled():
            gone.exception()  # retrieved: a receive that failed is the client gone
        gone.cancel()
        replays.release(address)
