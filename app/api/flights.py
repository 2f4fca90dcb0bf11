"""One-off flights: /vehicle, /simulate, /pitch."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter
from fastapi.concurrency import run_in_threadpool

from sim import solve_pitch

from ..flights import simulate_request
from ..schemas import FlightRequest, PitchRequest
from .deps import VehicleDep

router = APIRouter(tags=["flights"])


@router.get("/vehicle")
def vehicle(vehicle: VehicleDep) -> dict[str, Any]:
    return vehicle.model_dump(mode="json")


@router.post("/simulate")
async def simulate(body: FlightRequest, vehicle: VehicleDep) -> dict[str, Any]:
    """Fly once; the fields of `ocsbench simulate --json` plus a decimated trajectory."""
    return await run_in_threadpool(simulate_request, body, vehicle)


@router.post("/pitch")
async def pitch(body: PitchRequest, vehicle: VehicleDep) -> dict[str, Any]:
    """gamma0 on the low branch for a range, as `ocsbench pitch --json`."""
    s = await run_in_threadpool(solve_pitch, body.range_m, body.wind_mps, vehicle)
    return {
        "pitch_rad": s.pitch_rad,
        "pitch_deg": s.pitch_deg,
        "range_m": s.range_m,
        "target_range_m": s.target_range_m,
        "max_range_m": s.max_range_m,
        "max_range_pitch_rad": s.max_range_pitch_rad,
        "wind_mps": s.wind_mps,
    }
