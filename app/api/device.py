"""The correction unit: status, handshake, push, verify."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter
from fastapi.concurrency import run_in_threadpool

from device.client import DeviceError
from device.params import parameters_for
from device.verification import verify_against_model
from sim import FlightConfig

from ..flights import flight_config
from ..schemas import DevicePushIn
from .deps import DeviceDep, VehicleDep

router = APIRouter(prefix="/device", tags=["device"])


@router.get("")
async def status(device: DeviceDep) -> dict[str, Any]:
    """Whether the device answers; never an error status (that is what it reports)."""
    try:
        info = await run_in_threadpool(device.call, lambda c: c.hello())
        return {"url": device.url, "emulated": device.emulated, "connected": True,
                "info": info.as_dict(), "error": None}  # fmt: skip
    except DeviceError as exc:
        return {"url": device.url, "emulated": device.emulated, "connected": False,
                "info": None, "error": str(exc)}  # fmt: skip


@router.get("/info")
async def info(device: DeviceDep) -> dict[str, Any]:
    return (await run_in_threadpool(device.call, lambda c: c.hello())).as_dict()


@router.post("/push")
async def push(body: DevicePushIn, device: DeviceDep, vehicle: VehicleDep) -> dict[str, Any]:
    """Set, read back, commit and confirm the configuration's reference flight."""
    config = await run_in_threadpool(flight_config, body, vehicle)
    values = parameters_for(
        config, target_range_m=body.target or 0.0, sample_period_s=body.sample_period_s
    )

    def work(client):
        client.hello()
        return client.push(values)

    result = await run_in_threadpool(device.call, work)
    return {
        "verified": result.verified,
        "active_crc32": f"0x{result.active_crc32:08X}",
        "pitch_rad": config.pitch_rad,
        "readback": [
            {"name": rb.name, "sent": rb.sent, "read": rb.read, "exact": rb.exact}
            for rb in result.readback
        ],
    }


@router.post("/verify")
async def verify(device: DeviceDep, vehicle: VehicleDep) -> dict[str, Any]:
    """Push the calibration point, stream it, compare with the Python model."""
    config = FlightConfig(vehicle=vehicle)
    return await run_in_threadpool(device.call, lambda c: verify_against_model(c, config))
