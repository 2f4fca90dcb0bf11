"""The correction unit: its state as the server knows it, the handshake, push
(preview, then set → read back → commit → confirm), verify (read only) and the
self-test."""

from __future__ import annotations

import math
from typing import Any

from fastapi import APIRouter
from fastapi.concurrency import run_in_threadpool

from device.client import DeviceBusy, DeviceClient, DeviceError, PushFailed, PushResult
from device.spec import PARAMETERS, TABLE_OF
from device.verification import self_test as run_self_test
from sim import WIND_MODELS, CorrectionLoop, Vehicle, WindModel
from sim.config import DEFAULT_PITCH_RAD, DEFAULT_WIND_MPS

from ..db import ConfigRow, Conflict, Database, PushRow
from ..launch import Launch, derive, hex32, resolve, stored_launch
from ..responses import (
    DeviceInfoOut,
    DeviceStatus,
    DiffRow,
    Holds,
    LostVerification,
    PushOut,
    PushPreview,
    ReadbackRow,
    SelfTestOut,
    TableReadback,
    VerifyOut,
)
from ..schemas import DevicePushIn, LaunchInputs, SelfTestIn, VerifyIn
from ..unit import UnitTracker
from .deps import DatabaseDep, LoopDep, UnitDep, VehicleDep

router = APIRouter(prefix="/device", tags=["device"])
UNITS = {p.name: p.unit for p in PARAMETERS}
MEANINGS = {p.name: p.description for p in PARAMETERS}
STATUS_WAIT_S = 1.0  # GET /device waits this long for a link in use, then answers "busy"


def held_reference_wind(values: dict[str, float]) -> float | None:
    """The constant wind a block's RM flies; None for a profile (version 3's tables
    had the scalar)."""
    if "reference_wind_mps" in values:
        return values["reference_wind_mps"]
    return values["wind_mps[0]"] if values["wind_points"] == 1 else None


def holds_of(push: PushRow | None, db: Database) -> Holds | None:
    if push is None:
        return None
    launch = stored_launch(**push["launch"])
    config = db.get_config_or_none(push["config_id"]) if push["config_id"] else None
    target = launch.values["target_range_m"]
    return Holds(
        push_id=push["id"],
        source=push["source"],
        config_id=push["config_id"],
        config_name=config["name"] if config else None,
        config_revision=push["config_revision"],
        pushed_revision=push["pushed_revision"] if push["config_id"] else None,
        pitch_rad=launch.pitch_rad,
        pitch_deg=math.degrees(launch.pitch_rad),
        reference_wind_mps=held_reference_wind(launch.values),
        # (a push stored before the table had the code flew the study's model)
        reference_wind_model=WIND_MODELS[int(launch.values.get("reference_wind_model", 0))],
        target_range_m=target if target > 0 else None,
        sample_period_s=launch.values["sample_period_s"],
        crc32=hex32(push["crc32"]),
        parameters=launch.derived()["parameters"],
        pushed_at=push["pushed_at"],
        verified_at=None if push["void_reason"] else push["verified_at"],
    )


def device_status(unit: UnitTracker, db: Database) -> DeviceStatus:
    link = unit.link
    busy = unit.busy
    info, error = None, None
    if busy is None:  # (a HELLO now would wait for the HIL run or self-test to end)
        try:
            info = unit.hello(wait_s=STATUS_WAIT_S, session=False)
        except DeviceBusy as exc:
            busy = f"the link is busy ({exc})"
        except DeviceError as exc:
            error = str(exc)
    state = db.unit_state()
    push = unit.held_push()
    reason = push["void_reason"] if push else state["reason"]
    if busy is not None:
        reason = f"{busy}; the set held before is pushed back when it ends"
    elif info is None:
        reason = f"the unit does not answer ({error})" + (f"; {reason}" if reason else "")
    held_verified = bool(push and push["verified_at"] and not push["void_reason"])
    verified = bool(info and held_verified)
    return DeviceStatus(
        url=link.url,
        emulated=link.emulated,
        connected=info is not None or busy is not None,
        error=error,
        info=info.as_dict() if info else None,
        active_crc32=hex32(info.active_crc32) if info and info.configured else None,
        verified=verified,
        holds=holds_of(push, db),
        void_reason=reason,
        # (from what the server recorded, not whether the unit answers now: a busy or
        # silent unit does not make a verification lost)
        lost_verification=None if held_verified else lost_verification(db),
        seen_at=state["seen_at"],
    )


def lost_verification(db: Database) -> LostVerification | None:
    push = db.last_lost_verification()
    if push is None:
        return None
    config = db.get_config_or_none(push["config_id"]) if push["config_id"] else None
    return LostVerification(
        push_id=push["id"],
        config_id=push["config_id"],
        config_name=config["name"] if config else None,
        config_revision=push["config_revision"],
        crc32=hex32(push["crc32"]),
        verified_at=push["verified_at"],
        voided_at=push["voided_at"],
        void_reason=push["void_reason"],
    )


@router.get("")
async def status(unit: UnitDep, db: DatabaseDep) -> DeviceStatus:
    """What the unit holds, checked now (HELLO); never an error status."""
    return await unit.run(device_status, unit, db)


@router.get("/info")
async def info(unit: UnitDep) -> DeviceInfoOut:
    return DeviceInfoOut(**(await unit.run(unit.hello)).as_dict())


@router.post("/push/preview")
async def preview(
    body: DevicePushIn, unit: UnitDep, db: DatabaseDep, vehicle: VehicleDep, loop: LoopDep
) -> PushPreview:
    """What a push of this configuration would change on the unit, parameter by
    parameter; nothing is written."""
    launch, _ = await run_in_threadpool(resolve, body, db, vehicle, loop)
    info = await unit.run(unit.hello)
    push = unit.held_push()
    # (The HELLO has just matched the held push against the unit's count of
    # activations: a push still held is what the unit flies, whatever its CRC32.)
    known = info.configured and push is not None
    held = stored_launch(**push["launch"]).values if push is not None and known else None
    state = db.unit_state()
    why: str | None
    if not info.configured:
        why = "the unit holds no active set"
    elif not known:
        why = state["reason"] or "the unit's set is not one this server pushed"
    elif push is not None:  # (known: a push is held)
        why = push["void_reason"]
    rows = [
        DiffRow(
            name=name,
            meaning=MEANINGS[name],
            table=TABLE_OF[name],
            unit=UNITS[name],
            holds=held.get(name) if held else None,  # (an earlier table's block: not there)
            write=value,
            changed=held is None or held.get(name) != value,
        )
        for name, value in launch.values.items()
    ]
    return PushPreview(
        active_crc32=hex32(info.active_crc32) if info.configured else None,
        holds=holds_of(push, db) if known else None,
        holds_known=bool(known),
        holds_reason=why,
        crc32=hex32(launch.crc32),
        pitch_rad=launch.pitch_rad,
        pitch_deg=math.degrees(launch.pitch_rad),
        changes=sum(r.changed for r in rows),
        parameters=rows,
    )


def _push(unit: UnitTracker, launch: Launch, config: ConfigRow | None) -> tuple[PushResult, int]:
    def work(client: DeviceClient) -> tuple[PushResult, int]:
        try:
            result = client.push(launch.values)
        except DeviceError as exc:
            # What the unit holds now (a refused push leaves the active set as it was;
            # one cut off after COMMIT may have changed it: unknown until it answers).
            try:
                unit.observed(client)
            except DeviceError:
                unit.void(f"a push was cut off ({exc}): what the unit holds is unknown")
            raise
        if not result.committed:
            info, _ = unit.observed(client)
            raise PushFailed(
                f"the unit reports active CRC32 {hex32(info.active_crc32)} after the commit, "
                f"not the block's {hex32(launch.crc32)}: not committed"
            )
        info = client.hello()
        source = f"push of configuration {config['id']}" if config else "push"
        return result, unit.pushed(
            launch, info, source=source, activations=result.activations, config=config
        )

    return unit.call(work)


@router.post("/push")
async def push(
    body: DevicePushIn, unit: UnitDep, db: DatabaseDep, vehicle: VehicleDep, loop: LoopDep
) -> PushOut:
    """Set every parameter, read each back, commit with the block's CRC32 and
    confirm the unit reports it active. `committed` is that result; verification
    is a separate step (POST /device/verify)."""
    launch, config = await run_in_threadpool(resolve, body, db, vehicle, loop)
    if body.expected_crc32 is not None and body.expected_crc32 != hex32(launch.crc32):
        raise Conflict(
            f"expected_crc32: the configuration's block is now {hex32(launch.crc32)}, not the "
            f"previewed {body.expected_crc32} (it changed since): preview it again; nothing "
            "was written"
        )
    result, push_id = await unit.run(_push, unit, launch, config)
    current = db.get_config_or_none(config["id"]) if config else None
    state = unit.config_state(current)[0] if current else None
    return PushOut(
        committed=result.committed,
        active_crc32=hex32(result.active_crc32),
        push_id=push_id,
        config_id=config["id"] if config else None,
        config_state=state,
        pitch_rad=launch.pitch_rad,
        pitch_deg=math.degrees(launch.pitch_rad),
        tables=[
            TableReadback(name=name, points=t["points"], crc32=hex32(t["crc32"]), exact=t["exact"])
            for name, t in result.tables().items()
        ],
        readback=[
            ReadbackRow(
                name=rb.name,
                meaning=MEANINGS[rb.name],
                table=TABLE_OF[rb.name],
                unit=UNITS[rb.name],
                sent=rb.sent,
                read=rb.read,
                exact=rb.exact,
            )
            for rb in result.readback
        ],
    )


@router.post("/verify")
async def verify(unit: UnitDep, body: VerifyIn | None = None) -> VerifyOut:
    """Stream the set the unit holds and compare it with the model of the
    configuration it was pushed from (known by its CRC32). Writes nothing: the
    unit's active CRC32 is the same after the call as before. 409 when the unit
    holds a set this server cannot account for."""
    return VerifyOut(**await unit.run(unit.verify))


def _self_test(
    unit: UnitTracker, vehicle: Vehicle, loop: CorrectionLoop, wind_model: WindModel
) -> dict[str, Any]:
    calibration = derive(
        LaunchInputs(pitch_rad=DEFAULT_PITCH_RAD, wind_mps=DEFAULT_WIND_MPS, wind_model=wind_model),
        vehicle,
        loop,
    )
    held = unit.held_push()
    result = unit.changing(
        lambda client: run_self_test(client, calibration.flight()),
        "the device self-test pushed the calibration point",
    )
    after = unit.held_push()
    restored = held is not None and after is not None and after["crc32"] == held["crc32"]
    state = unit.db.unit_state()
    result["active_crc32"] = (state["unit"] or {}).get("active_crc32")
    return {**result, "restored": restored, "void_reason": None if restored else state["reason"]}


@router.post("/self-test")
async def self_test(
    unit: UnitDep, vehicle: VehicleDep, loop: LoopDep, body: SelfTestIn | None = None
) -> SelfTestOut:
    """The firmware against the model: push the calibration point (gamma0 0.785 rad,
    10 m/s, under `wind_model`: the study's when no body is sent), stream it, compare.
    This writes to the unit; the set held before is pushed back afterwards (and stays
    verified only if the unit then reports its CRC32)."""
    model = (body or SelfTestIn()).wind_model
    return SelfTestOut(**await unit.run(_self_test, unit, vehicle, loop, model))
