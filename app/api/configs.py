"""Launch configurations: stored whole (inputs, derived gamma0 and block, state
with the unit), and the launch record of a verified one."""

from __future__ import annotations

from datetime import UTC, datetime
from typing import Any

from fastapi import APIRouter, status
from fastapi.concurrency import run_in_threadpool

from device.client import DeviceError
from device.params import table_readback
from sim import CorrectionLoop, Vehicle

from ..db import ConfigRow, Conflict
from ..launch import derive, hex32
from ..responses import ConfigOut, LaunchRecord, RecordTable
from ..schemas import LAUNCH_FIELDS, ConfigIn, ConfigUpdateIn
from ..unit import UnitTracker
from .deps import DatabaseDep, LoopDep, RowId, UnitDep, VehicleDep

router = APIRouter(prefix="/configs", tags=["configs"])


def config_out(row: ConfigRow, unit: UnitTracker) -> ConfigOut:
    state, reason, push = unit.config_state(row)
    inputs = row["inputs"]
    return ConfigOut(
        **{
            name: inputs.get(name)
            for name in LAUNCH_FIELDS
            if name not in ("correction", "wind_model")
        },
        correction=bool(inputs.get("correction", False)),
        wind_model=inputs.get("wind_model", "study"),  # (saved before there was a choice)
        id=row["id"],
        name=row["name"],
        notes=row["notes"],
        revision=row["revision"],
        etag=row["etag"],
        state=state,
        void_reason=reason,
        push_id=push["id"] if push else None,
        pushed_at=push["pushed_at"] if push else None,
        verified_at=push["verified_at"] if push and state == "verified" else None,
        derived=row["derived"],
        created_at=row["created_at"],
        updated_at=row["updated_at"],
    )


def _split(
    config: ConfigIn, vehicle: Vehicle, loop: CorrectionLoop
) -> tuple[dict[str, Any], dict[str, Any]]:
    """(inputs as stored, derived): gamma0 solved once, here."""
    inputs = config.model_dump(include=set(LAUNCH_FIELDS))
    launch = derive(config, vehicle, loop)
    return {**inputs, "notes": config.notes}, launch.derived()


@router.post("", status_code=status.HTTP_201_CREATED)
async def create(
    config: ConfigIn, db: DatabaseDep, unit: UnitDep, vehicle: VehicleDep, loop: LoopDep
) -> ConfigOut:
    body, derived = await run_in_threadpool(_split, config, vehicle, loop)
    return config_out(db.create_config(config.name, body, derived), unit)


@router.get("")
def list_all(db: DatabaseDep, unit: UnitDep) -> list[ConfigOut]:
    return [config_out(row, unit) for row in db.list_configs()]


@router.get("/{config_id}")
def read(config_id: RowId, db: DatabaseDep, unit: UnitDep) -> ConfigOut:
    return config_out(db.get_config(config_id), unit)


@router.put("/{config_id}")
async def update(
    config_id: RowId,
    config: ConfigUpdateIn,
    db: DatabaseDep,
    unit: UnitDep,
    vehicle: VehicleDep,
    loop: LoopDep,
) -> ConfigOut:
    """Replace the configuration. A change of its inputs makes it a new revision, a
    draft again: a set pushed from it no longer describes it (its verification is void).
    `based_on` is the etag of the version edited: if it changed since (another editor),
    409 with the configuration as it is now (`current`), and nothing is written."""
    before = db.get_config(config_id)  # 404 before the work
    body, derived = await run_in_threadpool(_split, config, vehicle, loop)
    row, changed = db.update_config(config_id, config.name, body, derived, config.based_on)
    if changed:
        unit.config_edited(before, row)
    return config_out(row, unit)


@router.delete("/{config_id}", status_code=status.HTTP_204_NO_CONTENT)
def delete(config_id: RowId, db: DatabaseDep, unit: UnitDep) -> None:
    row = db.get_config(config_id)
    db.delete_config(config_id)
    unit.void_config(config_id, f"configuration {config_id} ({row['name']}) was deleted")


@router.get("/{config_id}/record")
async def record(config_id: RowId, request_db: DatabaseDep, unit: UnitDep) -> LaunchRecord:
    """The launch log's document for a verified configuration. The unit is asked
    first (HELLO): the record is only given while the unit holds the verified set."""
    row = request_db.get_config(config_id)
    try:
        await unit.run(unit.hello)
    except DeviceError as exc:
        raise Conflict(f"the unit does not answer ({exc}); a launch record needs it") from None
    row = request_db.get_config(config_id)
    out = config_out(row, unit)
    if out.state != "verified":
        why = f": {out.void_reason}" if out.void_reason else ""
        raise Conflict(f"configuration {config_id} is {out.state}, not verified{why}")
    push_id = out.push_id
    assert push_id is not None  # (verified: a push holds it)
    push = request_db.known_push(push_id)
    pushed = push["launch"]["derived"]  # the block as it went to the unit
    return LaunchRecord(
        generated_at=datetime.now(UTC).isoformat(timespec="milliseconds"),
        server_version=_version(),
        config=out,
        pitch_rad=pushed["pitch_rad"],
        pitch_deg=pushed["pitch_deg"],
        parameters=pushed["parameters"],
        tables=[
            RecordTable(name=name, points=t.pop("points"), crc32=hex32(t.pop("crc32")), columns=t)
            for name, t in table_readback(
                {p["name"]: p["value"] for p in pushed["parameters"]}
            ).items()
        ],
        crc32=pushed["crc32"],
        unit=push["unit"],
        device_url=unit.link.url,
        verification=push["verification"],
        pushed_at=push["pushed_at"],
        pushed_revision=push["pushed_revision"],
        verified_at=push["verified_at"],
    )


def _version() -> str:
    from importlib.metadata import version

    return version("ocs-bench")
