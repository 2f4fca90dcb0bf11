"""One launch configuration, whole: its inputs, what is derived from them (gamma0
on the low branch, the unit's parameter block and its CRC32), and the flight
every consumer takes from it — runs, HIL, Monte Carlo, push, verify, the record.

Derivation happens once, when a configuration is saved (or a one-off request
arrives), so an unreachable range is refused there with its reason, and every
consumer flies the same gamma0 and pushes the same block.
"""

from __future__ import annotations

import math
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

from pydantic import ValidationError

from device.params import crc_of, parameters_for
from device.spec import PARAMETERS, TABLE_OF
from sim import (
    CorrectionLoop,
    DragCurve,
    FlightConfig,
    Site,
    ThrustCurve,
    UnreachableRangeError,
    Vehicle,
    WindProfile,
    solve_pitch,
)
from sim.config import DEFAULT_WIND_MPS

from .curve_files import CurveFileError, motor_curve, parse_drag_csv, parse_wind_csv
from .db import Conflict
from .errors import InvalidFields, StoredFields
from .schemas import LAUNCH_FIELDS, CurveFileIn, LaunchInputs, _Targeted


@dataclass(frozen=True)
class Launch:
    inputs: LaunchInputs
    vehicle: Vehicle
    pitch_rad: float
    values: dict[str, float]  # the unit's parameter block, by name, in table order
    loop: CorrectionLoop  # the loop flown: the inputs' fields over the server's loop

    @property
    def crc32(self) -> int:
        return crc_of(self.values)

    @property
    def target_range_m(self) -> float | None:
        return self.inputs.target

    def flight(self) -> FlightConfig:
        """The flight this launch is: measured wind, reference wind, the site's air,
        loop on or off."""
        return flight_of(
            self.inputs, self.vehicle, self.pitch_rad, self.loop, correction=self.inputs.correction
        )

    def derived(self) -> dict[str, Any]:
        """What is stored beside the inputs (and answered as `derived`)."""
        flight = self.flight()
        return {
            "pitch_rad": self.pitch_rad,
            "pitch_deg": math.degrees(self.pitch_rad),
            "pitch_solved": self.inputs.range_m is not None,
            "target_range_m": self.target_range_m,
            **{k: v for k, v in flight.winds().items() if k != "wind_mps"},
            "wind_model": self.inputs.wind_model,
            "reference_wind_model": self.inputs.effective_reference_wind_model,
            "charge_temperature_c": self.inputs.charge_temperature_c,
            **flight.site.summary(),
            "loop": flight.loop.model_dump(),
            "vehicle": self.vehicle.model_dump(mode="json"),
            "parameters": parameter_rows(self.values),
            "crc32": hex32(self.crc32),
        }


def hex32(value: int) -> str:
    return f"0x{value:08X}"


def parameter_rows(values: dict[str, float]) -> list[dict[str, Any]]:
    """The block's rows in its own order (the table's; an earlier table's for a push
    stored before a firmware update, whose names this table may not have)."""
    known = {p.name: p for p in PARAMETERS}
    return [
        {
            "name": name,
            "value": value,
            "unit": known[name].unit if name in known else "",
            "description": known[name].description if name in known else "(an earlier table's)",
            "table": TABLE_OF.get(name),
        }
        for name, value in values.items()
    ]


def of_this_table(derived: dict[str, Any]) -> bool:
    """Whether a stored block has this parameter table's names (else it was derived
    for an earlier firmware's table)."""
    return [row["name"] for row in derived["parameters"]] == [p.name for p in PARAMETERS]


def derive(inputs: LaunchInputs, vehicle: Vehicle, loop: CorrectionLoop) -> Launch:
    """Solve gamma0 (if a range was given: in the reference wind, under the reference
    model's wind model) and build the unit's block; the loop flown is the inputs' loop
    fields over `loop` (the server's).
    InvalidFields when the range is out of reach (at the range, or at the wind)."""
    vehicle = launch_vehicle(inputs, vehicle)
    checked_charge(inputs.charge_temperature_c, vehicle)
    flown = loop_of(inputs, loop)
    # (the inputs give one of them: LaunchInputs' rule)
    pitch = solved_pitch(inputs, vehicle) if inputs.pitch_rad is None else inputs.pitch_rad
    config = flight_of(inputs, vehicle, pitch, flown)
    values = parameters_for(
        config, target_range_m=inputs.target or 0.0, sample_period_s=inputs.sample_period_s
    )
    return Launch(inputs, vehicle, pitch, values, flown)


def loop_of(inputs, loop: CorrectionLoop) -> CorrectionLoop:
    """The loop a request or configuration flies: its loop fields given, over `loop`
    (the server's: its vehicle file's `[loop]`, else the defaults)."""
    try:
        return CorrectionLoop(**{**loop.model_dump(), **_Targeted.loop_fields(inputs)})
    except ValidationError as exc:
        raise InvalidFields.of(exc) from None


def weather(inputs) -> dict[str, Any]:
    """The FlightConfig fields of a request's weather: the site's air (`Site`) and the
    wind profiles its files give; every problem a 422 naming the field (and the file
    and line)."""
    try:
        site = Site(
            site_altitude_m=inputs.site_altitude_m or 0.0,
            ground_temperature_c=inputs.ground_temperature_c,
            ground_pressure_hpa=inputs.ground_pressure_hpa,
        )
    except ValidationError as exc:
        raise InvalidFields.of(exc) from None
    out: dict[str, Any] = {"site": site}
    for name in ("wind_profile", "reference_wind_profile"):
        file = getattr(inputs, f"{name}_file", None)
        out[name] = None if file is None else wind_profile(file, f"{name}_file")
    return out


def wind_profile(file: CurveFileIn, field: str) -> WindProfile:
    with _as_a_422(field):
        return parse_wind_csv(file.text, file.filename)


def flight_of(
    inputs, vehicle: Vehicle, pitch_rad: float, loop: CorrectionLoop, correction: bool = False
):
    """The flight of a request's or a configuration's inputs at gamma0 `pitch_rad`, by
    `loop` (loop_of: the loop it flies)."""
    # A profile given is the rocket's wind (a request's default wind_mps is not flown).
    wind = None if getattr(inputs, "wind_profile_file", None) is not None else inputs.wind_mps
    try:
        return FlightConfig(
            vehicle=vehicle,
            pitch_rad=pitch_rad,
            wind_mps=DEFAULT_WIND_MPS if wind is None else wind,  # (not flown: a profile is)
            reference_wind_mps=inputs.reference_wind_mps
            if wind is None
            else inputs.effective_reference_wind_mps,
            wind_model=inputs.wind_model,
            reference_wind_model=inputs.effective_reference_wind_model,
            charge_temperature_c=inputs.charge_temperature_c,
            correction=correction,
            loop=loop,
            **weather(inputs),
        )
    except ValidationError as exc:
        raise InvalidFields.of(exc, renamed=PROFILE_FIELDS) from None


def solved_pitch(inputs, vehicle: Vehicle) -> float:
    """gamma0 on the low branch for the inputs' range, in the reference model's wind
    (its constant or its profile), wind model, charge and site."""
    config = flight_of(inputs, vehicle, 0.785, CorrectionLoop())  # (uncorrected: no loop)
    profile = config.effective_reference_wind_profile
    try:
        return solve_pitch(
            inputs.range_m,
            None if profile is not None else config.effective_reference_wind_mps,
            vehicle,
            wind_model=config.effective_reference_wind_model,
            charge_temperature_c=inputs.charge_temperature_c,
            site=config.site,
            wind_profile=profile,
        ).pitch_rad
    except UnreachableRangeError as exc:
        raise unreachable(exc, reference_wind_field(inputs)) from None


def unreachable(exc: UnreachableRangeError, wind_field: str) -> InvalidFields:
    """An unreachable range as the problem of the input at fault: the range, or the
    wind the reference model flies (the request's `wind_field`) when no angle flies
    downrange in it."""
    return InvalidFields.at("range_m" if exc.field == "range_m" else wind_field, exc.reason)


def reference_wind_field(inputs) -> str:
    """The input the reference model's wind comes from: its own constant or profile,
    else the measured one's."""
    for name in ("reference_wind_mps", "reference_wind_profile_file", "wind_profile_file"):
        if getattr(inputs, name, None) is not None:
            return name
    return "wind_mps"


# The sim models' names of the curves and profiles -> the request fields that carry them.
CURVE_FIELDS = {"thrust_curve": "thrust_curve_file", "drag_curve": "drag_curve_file"}
PROFILE_FIELDS = {
    "wind_profile": "wind_profile_file",
    "reference_wind_profile": "reference_wind_profile_file",
}


@contextmanager
def _as_a_422(field: str):
    """A curve file's one-line problem as the problem of the field that carried it."""
    try:
        yield
    except CurveFileError as exc:
        raise InvalidFields.at(field, str(exc)) from None


def launch_vehicle(inputs, vehicle: Vehicle) -> Vehicle:
    """The server's vehicle with the curves a request gives (`thrust_curve_file`,
    `drag_curve_file`, `drag_form_factor`) in place of its own motor or drag; every
    problem a 422 naming the field, the file and the line."""
    thrust_file, drag_file = inputs.thrust_curve_file, inputs.drag_curve_file
    if thrust_file is None and drag_file is None:
        return vehicle
    fields = vehicle.model_dump()
    if thrust_file is not None:
        with _as_a_422("thrust_curve_file"):
            motor = motor_curve(thrust_file.text, thrust_file.filename, vehicle.fuel_mass_kg)
        fields.update(thrust_curve=motor.model_dump(), thrust_n=None, burn_time_s=None)
    if drag_file is not None:
        with _as_a_422("drag_curve_file"):
            drag = parse_drag_csv(drag_file.text, drag_file.filename)
        factor = 1.0 if inputs.drag_form_factor is None else inputs.drag_form_factor
        fields.update(drag_curve=drag.model_dump(), drag_coefficient=None, drag_form_factor=factor)
    try:
        return Vehicle.model_validate(fields)
    except ValidationError as exc:
        raise InvalidFields.of(exc, renamed=CURVE_FIELDS) from None


def checked_charge(charge_temperature_c: float | None, vehicle: Vehicle) -> float | None:
    """A charge temperature the vehicle's motor can burn at (its factor s and the
    scaled motor's bounds: sim.config's rule), else a 422 naming the field."""
    try:
        FlightConfig(vehicle=vehicle, charge_temperature_c=charge_temperature_c)
    except ValidationError as exc:
        raise InvalidFields.of(exc) from None
    return charge_temperature_c


def stored_launch(inputs: dict[str, Any], derived: dict[str, Any]) -> Launch:
    """A configuration as it was saved: its own vehicle, gamma0 and block. Not checked
    again: a push is history, read as it was even if today's bounds would refuse it
    (`resolve` checks a configuration before it is used again)."""
    fields = {k: v for k, v in inputs.items() if k in LaunchInputs.model_fields}
    for name in (
        "thrust_curve_file",
        "drag_curve_file",
        "wind_profile_file",
        "reference_wind_profile_file",
    ):  # (as stored: dicts)
        if isinstance(fields.get(name), dict):
            fields[name] = CurveFileIn.model_construct(**fields[name])
    launch_inputs = LaunchInputs.model_construct(**fields)
    values = {row["name"]: float(row["value"]) for row in derived["parameters"]}
    # The loop it was derived with (stored before the loop was: its fields over the
    # defaults, as it flew then).
    flown = derived.get("loop")
    loop = (
        CorrectionLoop.model_construct(**flown)
        if flown
        else CorrectionLoop(**_Targeted.loop_fields(launch_inputs))
    )
    return Launch(
        launch_inputs, stored_vehicle(derived["vehicle"]), derived["pitch_rad"], values, loop
    )


def stored_vehicle(data: dict[str, Any]) -> Vehicle:
    """A vehicle as it was saved, not checked again. (JSON has no tuples: the vectors
    and the curves' columns come back as lists, the curves as dicts.)"""

    def tuples(fields: dict[str, Any]) -> dict[str, Any]:
        return {k: tuple(v) if isinstance(v, list) else v for k, v in fields.items()}

    fields = tuples(data)
    for name, model in (("thrust_curve", ThrustCurve), ("drag_curve", DragCurve)):
        if isinstance(fields.get(name), dict):
            fields[name] = model.model_construct(**tuples(fields[name]))
    return Vehicle.model_construct(**fields)


def launch_inputs(fields: dict[str, Any]) -> LaunchInputs:
    """Launch inputs from a body's loose fields, checked whole: a 422 naming the field."""
    try:
        return LaunchInputs(**fields)
    except ValidationError as exc:
        raise InvalidFields.of(exc) from None


def resolve(
    body, db, vehicle: Vehicle, loop: CorrectionLoop
) -> tuple[Launch, dict[str, Any] | None]:
    """The launch a request names: a stored configuration (`config_id`, taken as
    saved) or the launch fields it gives, checked whole; never both."""
    given = body.launch_fields()
    if body.config_id is None and not given:
        raise InvalidFields.at(
            "config_id",
            "required, or the launch fields (a stored "
            "configuration, or pitch_rad or range_m with wind_mps)",
        )
    if body.config_id is None:
        return derive(launch_inputs(given), vehicle, loop), None
    if given:
        raise InvalidFields.at(
            "config_id",
            "give a stored configuration or the launch "
            f"fields, not both (got config_id and {', '.join(given)})",
        )
    row = db.get_config(body.config_id)
    if row["derived"] is None:
        raise Conflict(
            f"configuration {row['id']} was saved by an earlier version and is "
            "incomplete: edit and save it"
        )
    try:  # saved under older bounds, it is not flown or pushed under today's
        inputs = LaunchInputs(**{k: v for k, v in row["inputs"].items() if k in LAUNCH_FIELDS})
        Vehicle(**row["derived"]["vehicle"])
        weather(inputs)
    except InvalidFields as exc:  # (its site or a profile file)
        raise StoredFields(row["id"], exc) from None
    except ValidationError as exc:  # (its vehicle's curves: named as the request names them)
        raise StoredFields(row["id"], InvalidFields.of(exc, renamed=CURVE_FIELDS)) from None
    return stored_launch(row["inputs"], row["derived"]), row
