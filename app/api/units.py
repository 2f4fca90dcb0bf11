"""Which correction unit the server uses: the units it can find, and switching
to another without a restart (the held set's verification does not carry over)."""

from __future__ import annotations

from fastapi import APIRouter
from fastapi.concurrency import run_in_threadpool

from device.discovery import find_units

from ..db import Database
from ..responses import DeviceStatus, UnitCandidate, UnitsOut
from ..schemas import UnitChoiceIn
from ..unit import UnitTracker
from ..unit_link import UnitLink
from .deps import DatabaseDep, LinkDep, SettingsDep, UnitDep
from .unit import device_status

router = APIRouter(prefix="/device", tags=["device"])


def _find(link: UnitLink, mdns_s: float) -> UnitsOut:
    """Serial ports by USB IDs (not opened: the Due's programming port resets the
    board), units advertised by mDNS (asked with HELLO, which stops nothing)."""
    notes = []
    found = [
        UnitCandidate(
            url=None,
            kind="emulator",
            answered=False,
            board=None,
            error=None,
            description="the embedded emulator: the firmware's host build on this "
            "machine (keeps nothing across restarts)",
        )
    ]
    candidates, why_not_mdns = find_units(mdns_s)
    if why_not_mdns or mdns_s <= 0:
        notes.append(why_not_mdns or "mDNS not searched (OCS_MDNS_S is 0)")
    for c in candidates:
        found.append(
            UnitCandidate(
                url=c.url,
                kind=c.kind,
                description=c.description,
                answered=c.answered,
                board=c.board,
                error=c.error,
            )
        )
    if not link.emulated and link.url not in {c.url for c in found}:
        found.append(
            UnitCandidate(
                url=link.url,
                kind="current",
                answered=False,
                board=None,
                error=None,
                description="the unit in use now",
            )
        )
    return UnitsOut(current=link.url, emulated=link.emulated, units=found, notes=notes)


@router.get("/units")
async def units(link: LinkDep, settings: SettingsDep) -> UnitsOut:
    """The units the server can find now (listening for mDNS takes OCS_MDNS_S)."""
    return await run_in_threadpool(_find, link, settings.mdns_s)


def _switch(unit: UnitTracker, db: Database, url: str | None) -> DeviceStatus:
    unit.switch(url)
    return device_status(unit, db)


@router.put("/unit")
async def switch(body: UnitChoiceIn, unit: UnitDep, db: DatabaseDep) -> DeviceStatus:
    """Use another unit from now on, once it answers HELLO (else 409 with the reason,
    and the server keeps the unit it had; 409 too while a HIL run or self-test runs).
    What the server knew of the old unit is void: push and verify on the new one. Not
    kept across a server restart (OCS_DEVICE_URL)."""
    return await unit.run(_switch, unit, db, body.url)
