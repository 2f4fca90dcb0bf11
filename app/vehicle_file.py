"""Vehicle files: TOML with the fields of `sim.Vehicle` at the top level.

`thrust_curve` and `drag_curve` name curve files (a RASP .eng motor, Mach,Cd CSV)
by a path relative to the TOML file, or hold the numbers as an inline table (what
`ocsbench vehicle` writes). The .eng file's propellant mass must agree with the
vehicle's `fuel_mass_kg` within 0.5 %. An optional `[loop]` table holds the correction
loop tuned for the rocket (`sim.CorrectionLoop`'s fields; defaults for those left out).
"""

from __future__ import annotations

import json
import logging
import tomllib
from dataclasses import dataclass
from pathlib import Path

from pydantic import ValidationError

from sim import CorrectionLoop, Vehicle
from sim.vehicle import RETIRED_FIELDS

from .curve_files import MAX_FILE_BYTES, CurveFileError, motor_curve, parse_drag_csv
from .errors import InputError, describe_validation_error

_log = logging.getLogger(__name__)


def read_text(path: Path, what: str) -> str:
    """A user's text file, at most MAX_FILE_BYTES; every failure one InputError."""
    try:
        with path.open("rb") as f:
            data = f.read(MAX_FILE_BYTES + 1)
    except FileNotFoundError:
        raise InputError(f"{what}: no such file: {path}") from None
    except OSError as exc:
        raise InputError(f"{what}: cannot read {path}: {exc.strerror or exc}") from None
    if len(data) > MAX_FILE_BYTES:
        raise InputError(f"{what}: {path} is larger than {MAX_FILE_BYTES // 1024} KB")
    try:
        return data.decode("utf-8-sig")  # (a byte-order mark is not part of the text)
    except UnicodeDecodeError:
        raise InputError(f"{what}: {path} is not UTF-8 text") from None


def _curves_from_files(data: dict, base: Path, toml: Path) -> dict:
    """The curve fields that name files, replaced by the curves those files hold."""
    data = dict(data)
    fuel = data.get("fuel_mass_kg", Vehicle.model_fields["fuel_mass_kg"].default)
    fuel = fuel if isinstance(fuel, int | float) else None  # (a bad one: sim refuses it)
    for field, read in (
        ("thrust_curve", lambda text, name: motor_curve(text, name, fuel)),
        ("drag_curve", parse_drag_csv),
    ):
        name = data.get(field)
        if not isinstance(name, str):
            continue  # absent, or an inline table sim validates
        path = base / name
        try:
            data[field] = read(read_text(path, f"{toml}: {field}"), str(path))
        except CurveFileError as exc:
            raise InputError(str(exc)) from None
    return data


@dataclass(frozen=True)
class VehicleFile:
    """A vehicle file: the rocket, and the correction loop tuned for it (its `[loop]`
    table; the defaults without one)."""

    vehicle: Vehicle
    loop: CorrectionLoop
    has_loop: bool  # the file has a [loop] table


def load_vehicle(path: str | Path) -> Vehicle:
    """A vehicle file's rocket alone (its `[loop]`, if any: `read_vehicle_file`); every
    problem is an InputError naming the field."""
    return read_vehicle_file(path).vehicle


def read_vehicle_file(path: str | Path) -> VehicleFile:
    """Read and validate a vehicle file and its `[loop]`; every problem is an InputError
    naming the field."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InputError(f"--vehicle: no such file: {path}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"--vehicle: cannot read {path}: {exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"--vehicle: {path} is not valid TOML: {exc}") from None
    loop = data.pop("loop", None)
    if loop is not None and not isinstance(loop, dict):
        raise InputError(
            f"{path}: loop: a table ([loop] with gain_rad_per_m, time_constant_s, alpha_limit_rad)"
        )
    data = _curves_from_files(data, path.parent, path)
    _warn_of_retired_fields(path, data)
    try:
        vehicle = Vehicle.model_validate(data)
    except ValidationError as exc:
        raise InputError(describe_validation_error(exc, prefix=f"{path}: vehicle")) from None
    try:
        tuned = CorrectionLoop.model_validate(loop or {})
    except ValidationError as exc:
        raise InputError(describe_validation_error(exc, prefix=f"{path}: loop")) from None
    return VehicleFile(vehicle, tuned, loop is not None)


_warned: set[Path] = set()  # (once per file and process: a command reads it several times)


def _warn_of_retired_fields(path: Path, data: dict) -> None:
    """One warning line (stderr for a command, the log for the server) for the fields an
    earlier version wrote that the file still names; the vehicle is read without them."""
    retired = [name for name in RETIRED_FIELDS if name in data]
    if retired and path.resolve() not in _warned:
        _warned.add(path.resolve())
        _log.warning(
            "%s: warning: %s: no longer read (rigid-body data the point-mass model "
            "never used); delete %s",
            path,
            ", ".join(retired),
            "them" if len(retired) > 1 else "it",
        )


def vehicle_toml(
    vehicle: Vehicle, loop: CorrectionLoop | None = None, loop_note: str | None = None
) -> str:
    """The vehicle (and with `loop` its `[loop]` table, `loop_note` a comment above it)
    as a TOML file that `read_vehicle_file` reads back unchanged."""
    lines = ["# OCS Bench vehicle: edit and pass with --vehicle FILE.toml"]
    for name, field in Vehicle.model_fields.items():
        if field.description:
            lines.append(f"# {name}: {field.description}")
        value = getattr(vehicle, name)
        if value is None:
            continue  # a constant a curve replaces (TOML has no null)
        if hasattr(value, "model_dump"):  # a curve, as an inline table of its numbers
            parts = [
                f"{key} = [{', '.join(repr(float(v)) for v in values)}]"
                for key, values in value.model_dump().items()
            ]
            lines.append(f"{name} = {{ {', '.join(parts)} }}")
            continue
        # (a JSON string is a valid TOML basic string)
        text = json.dumps(value) if isinstance(value, str) else repr(float(value))
        lines.append(f"{name} = {text}")
    if loop is not None:  # (a TOML table: after every key of the top level)
        lines += ["", "# The correction loop flown with this rocket: k, T and the fin travel."]
        lines += [f"# {line}" for line in (loop_note or "").splitlines()]
        lines.append("[loop]")
        for name, field in CorrectionLoop.model_fields.items():
            lines.append(f"# {name}: {field.description}")
            lines.append(f"{name} = {float(getattr(loop, name))!r}")
    return "\n".join(lines) + "\n"
