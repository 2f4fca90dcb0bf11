"""/scene/: the viser scene relayed through the app, behind the app's token check.

viser itself listens on loopback only (app/scene.py); this relays its page (HTTP)
and its WebSocket, so a LAN client reaches the scene only with the token.
"""

from __future__ import annotations

import asyncio
import re

import httpx
import websockets
from fastapi import APIRouter, HTTPException, Request, WebSocket
from fastapi.responses import Response
from starlette.requests import HTTPConnection
from starlette.websockets import WebSocketDisconnect

from ..connections import address_of
from ..responses import SceneRun, SceneRunShown
from ..schemas import SceneRunIn
from ..security import require_token, token_ok
from ..streams import Busy
from .deps import RowId

router = APIRouter(tags=["scene"], include_in_schema=False)
api_router = APIRouter(prefix="/scene", tags=["scene"])


@api_router.delete("/runs", status_code=204)
def clear_runs(request: Request) -> None:
    """Remove the earlier runs' paths from the live scene."""
    scene = request.app.state.scene
    if scene is not None and scene.server is not None:
        scene.clear()


@api_router.get("/runs")
def list_runs(request: Request) -> list[SceneRun]:
    """The runs the live scene holds (the newest KEEP_RUNS), oldest first: `id`,
    `range_m` (the rocket's impact) and `visible`; 503 when the scene is not running."""
    scene = request.app.state.scene
    if scene is None or scene.server is None:
        raise HTTPException(503, detail="the live scene is not running")
    return [SceneRun(**run) for run in scene.runs()]


@api_router.put("/runs/{run_id}")
def show_run(run_id: RowId, body: SceneRunIn, request: Request) -> SceneRunShown:
    """Show or hide one run in the live scene, for every viewer."""
    scene = request.app.state.scene
    if scene is None or scene.server is None or not scene.show(run_id, body.visible):
        raise HTTPException(404, detail=f"run {run_id} is not in the live scene")
    return SceneRunShown(id=run_id, visible=body.visible)


def _upstream(request_or_ws: HTTPConnection) -> int | None:
    scene = request_or_ws.app.state.scene
    return None if scene is None or scene.server is None else scene.server.get_port()


_ASSET = re.compile(r"[A-Za-z0-9._~/-]*")  # the paths of viser's page and its assets


@router.get("/scene/{path:path}")
async def page(path: str, request: Request) -> Response:
    await require_token(request)
    if not _ASSET.fullmatch(path) or ".." in path.split("/"):  # (viser's files only)
        raise HTTPException(404, detail=f"scene: no such file {path[:80]!r}")
    port = _upstream(request)
    if port is None:
        return Response("the live scene is not running", status_code=503)
    try:
        async with httpx.AsyncClient() as client:
            upstream = await client.get(f"http://127.0.0.1:{port}/{path}")
    except httpx.HTTPError as exc:
        raise HTTPException(502, detail=f"the live scene did not answer: {exc}") from None
    return Response(
        upstream.content,
        status_code=upstream.status_code,
        media_type=upstream.headers.get("content-type"),
        headers={"Cache-Control": "no-store"},
    )


@router.websocket("/scene")
async def relay(websocket: WebSocket) -> None:
    if not token_ok(websocket):
        await websocket.accept()  # then closed with 4401: the page can tell why
        await websocket.close(code=4401, reason="token required")
        return
    port = _upstream(websocket)
    if port is None:
        await websocket.close(code=1013, reason="the live scene is not running")
        return
    slots, address = websocket.app.state.scene_sockets, address_of(websocket.client)
    try:
        slots.acquire(address)
    except Busy as exc:
        await websocket.close(code=1013, reason=str(exc)[:120])  # "try again later"
        return
    try:
        await _relay(websocket, port)
    finally:
        slots.release(address)


async def _relay(websocket: WebSocket, port: int) -> None:
    protocols = websocket.scope.get("subprotocols") or []
    async with websockets.connect(
        f"ws://127.0.0.1:{port}", subprotocols=protocols or None, max_size=None
    ) as upstream:
        await websocket.accept(subprotocol=upstream.subprotocol)

        async def to_viser() -> None:
            while True:
                message = await websocket.receive()
                if message["type"] == "websocket.disconnect":
                    return
                data = message.get("bytes")
                await upstream.send(data if data is not None else message.get("text", ""))

        async def to_browser() -> None:
            async for data in upstream:
                if isinstance(data, bytes):
                    await websocket.send_bytes(data)
                else:
                    await websocket.send_text(data)

        tasks = [asyncio.create_task(to_viser()), asyncio.create_task(to_browser())]
        try:
            await asyncio.wait(tasks, return_when=asyncio.FIRST_COMPLETED)
        except WebSocketDisconnect:
            pass
        finally:
            for task in tasks:
                task.cancel()
