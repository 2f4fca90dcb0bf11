"""One-off flights: /vehicle, /loop, /simulate, /pitch, /table2."""

from __future__ import annotations

from fastapi import APIRouter
from fastapi.concurrency import run_in_threadpool

from sim import CorrectionLoop, FlightConfig, PitchSolution, UnreachableRangeError, solve_pitch

from ..flights import pitch_document, simulate_request, table2_document
from ..launch import checked_charge, launch_vehicle, unreachable, weather
from ..responses import PitchOut, SimulateOut, Table2Out, VehicleOut
from ..schemas import FlightRequest, PitchRequest
from .deps import LoopDep, VehicleDep

router = APIRouter(tags=["flights"])


@router.get("/loop")
def loop(loop: LoopDep) -> CorrectionLoop:
    """The server's loop: what a request's or configuration's empty loop fields fly
    (its vehicle file's `[loop]`, else the defaults)."""
    return loop


@router.get("/vehicle")
def vehicle(vehicle: VehicleDep) -> VehicleOut:
    return VehicleOut(**vehicle.model_dump())


@router.post("/simulate")
async def simulate(body: FlightRequest, vehicle: VehicleDep, loop: LoopDep) -> SimulateOut:
    """Fly once; the fields of `ocsbench simulate --json` plus a decimated trajectory."""
    # (a dict, read into the answer's model: what FastAPI does with a dict)
    return SimulateOut.model_validate(
        await run_in_threadpool(simulate_request, body, vehicle, loop)
    )


@router.post("/pitch")
async def pitch(body: PitchRequest, vehicle: VehicleDep) -> PitchOut:
    """gamma0 on the low branch for a range, as `ocsbench pitch --json`."""
    model = body.effective_reference_wind_model
    vehicle = launch_vehicle(body, vehicle)
    charge = checked_charge(body.charge_temperature_c, vehicle)
    air = weather(body)
    wind_field = "wind_mps" if body.wind_mps is not None else "reference_wind_profile_file"

    def solved() -> PitchSolution:
        try:
            return solve_pitch(
                body.range_m,
                body.wind_mps,
                vehicle,
                wind_model=model,
                charge_temperature_c=charge,
                site=air["site"],
                wind_profile=air["reference_wind_profile"],
            )
        except UnreachableRangeError as exc:
            raise unreachable(exc, wind_field) from None

    solution = await run_in_threadpool(solved)
    return PitchOut.model_validate(pitch_document(solution, body.wind_model, charge, air["site"]))


@router.get("/table2")
async def table2_sweep(vehicle: VehicleDep, loop: LoopDep) -> Table2Out:
    """The study's Table 2 beside this model, as `ocsbench table2 --json`: always the
    paper's sweep (gamma0 0.785 rad, reference wind 10 m/s), not a configuration; by
    the server's vehicle and loop (`loop` in the answer)."""
    base = FlightConfig(vehicle=vehicle, loop=loop)
    return Table2Out.model_validate(await run_in_threadpool(table2_document, vehicle, None, base))
