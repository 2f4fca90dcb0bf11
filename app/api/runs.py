"""Runs: start (returns at once), list, read, trajectory CSV, live stream."""

from __future__ import annotations

import asyncio
import csv
import io

from fastapi import (
    APIRouter,
    HTTPException,
    Query,
    Request,
    WebSocket,
    WebSocketDisconnect,
    status,
)
from fastapi.concurrency import run_in_threadpool
from fastapi.responses import Response

from sim import TimeSeries

from ..db import NotFound
from ..launch import resolve
from ..responses import Run, RunStarted
from ..schemas import RunIn
from ..security import token_ok
from .deps import BeforeId, DatabaseDep, PageLimit, RowId, RunsDep, UnitDep, VehicleDep

router = APIRouter(prefix="/runs", tags=["runs"])
ws_router = APIRouter(prefix="/runs", tags=["runs"])

CHUNK_SAMPLES = 10  # 0.5 s of flight per WebSocket message
MIN_SPEED = 0.1  # slowest paced replay: a 60 s flight in 10 minutes


@router.post("", status_code=status.HTTP_202_ACCEPTED)
async def start(
    body: RunIn,
    request: Request,
    db: DatabaseDep,
    runs: RunsDep,
    vehicle: VehicleDep,
    unit: UnitDep,
) -> RunStarted:
    """Fly a stored configuration (`config_id`) or the launch fields given, whole;
    gamma0 is solved before the run starts (an unreachable range is a 422 here)."""
    launch, config = await run_in_threadpool(resolve, body, db, vehicle)
    if body.hil and not launch.inputs.correction:
        raise HTTPException(
            status.HTTP_422_UNPROCESSABLE_CONTENT,
            detail="correction: a hardware-in-the-loop run needs the correction loop on",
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
async def stream(websocket: WebSocket, run_id: RowId, speed: float = Query(10.0, ge=0, le=1000)):
    """The run's samples in flight order, paced at `speed` x real time (0: at once).
    Messages: {"type": "samples", columns...}, then {"type": "end", "summary"} or
    {"type": "error", "detail"}."""
    if not token_ok(websocket):
        await websocket.accept()  # then closed with 4401: the page can tell why
        await websocket.close(code=4401, reason="token required")
        return
    await websocket.accept()
    if 0 < speed < MIN_SPEED:  # a crawl would hold the socket (and its memory) for days
        await websocket.send_json({"type": "error", "detail": f"speed: 0 (at once) or within "
                                   f"[{MIN_SPEED:g}, 1000], got {speed:g}"})  # fmt: skip
        await websocket.close(code=1008)
        return
    app = websocket.app
    try:
        await app.state.runs.wait(run_id)
        run = app.state.db.get_run(run_id)
    except NotFound as exc:
        await websocket.send_json({"type": "error", "detail": str(exc)})
        await websocket.close()
        return
    if run["status"] != "finished":
        await websocket.send_json({"type": "error", "detail": f"run {run_id} {run['status']}"})
        await websocket.close()
        return
    series = run["series"]
    n = len(series["t"])
    try:
        for start in range(0, n, CHUNK_SAMPLES):
            chunk = {k: v[start : start + CHUNK_SAMPLES] for k, v in series.items()}
            await websocket.send_json({"type": "samples", **chunk})
            if speed > 0 and start + CHUNK_SAMPLES < n:
                dt = series["t"][min(start + CHUNK_SAMPLES, n - 1)] - series["t"][start]
                await asyncio.sleep(dt / speed)
        await websocket.send_json({"type": "end", "summary": run["summary"]})
        await websocket.close()
    except WebSocketDisconnect:
        pass
