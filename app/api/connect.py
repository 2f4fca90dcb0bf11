"""Connecting a phone or tablet on the same network: the dashboard's links, and a
QR code of each. Behind the token like every route (the links carry it)."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Path, Request, Response

from ..connect import PhoneLink, phone_links, qr_svg
from ..db import NotFound
from ..responses import ConnectOut, PhoneLinkOut
from ..settings import Settings
from .deps import SettingsDep

LinkIndex = Annotated[int, Path(ge=0, le=63, description="the link's place in GET /connect")]

router = APIRouter(prefix="/connect", tags=["connect"])


def _links(request: Request, settings: Settings) -> list[PhoneLink]:
    state = request.app.state
    return phone_links(settings, state.token, state.token_generated)


@router.get("")
def links(request: Request, settings: SettingsDep, response: Response) -> ConnectOut:
    response.headers["Cache-Control"] = "no-store"  # the links carry the token
    found = _links(request, settings)
    if not found and settings.host in ("0.0.0.0", "::"):
        note = "this machine has no network address a phone could reach: join the WiFi first"
    elif not found:
        note = (
            f"the server listens on {settings.host} only: start it with "
            "`ocsbench serve --host 0.0.0.0` (a token is then required) to reach it "
            "from a phone"
        )
    elif not found[0].token_included:
        note = "the token you set in OCS_TOKEN is not shown: add ?token=… to the link"
    else:
        note = "scan with the phone's camera: the page opens with the token, then forgets it"
    return ConnectOut(
        links=[
            PhoneLinkOut(address=p.address, url=p.url, token_included=p.token_included)
            for p in found
        ],
        note=note,
    )


@router.get(
    "/{index}/qr.svg",
    response_class=Response,
    responses={200: {"content": {"image/svg+xml": {}}, "description": "a QR code of link #index"}},
)
def qr(index: LinkIndex, request: Request, settings: SettingsDep) -> Response:
    found = _links(request, settings)
    if index >= len(found):
        raise NotFound(f"link {index}: there are {len(found)} (GET /connect)")
    return Response(
        qr_svg(found[index].url), media_type="image/svg+xml", headers={"Cache-Control": "no-store"}
    )
