"""Vehicle files: TOML with the fields of `sim.Vehicle` at the top level.

`thrust_curve` and `drag_curve` name curve files (a RASP .eng motor, Mach,Cd CSV)
by a path relative to the TOML file, or hold the numbers as an inline table (what
`ocsbench vehicle` writes). The .eng file's propellant mass must agree with the
vehicle's `fuel_mass_kg` within 0.5 %.
"""

from __future__ import annotations

import json
import tomllib
from pathlib import Path

from pydantic import ValidationError

from sim import Vehicle

from .curve_files import MAX_FILE_BYTES, CurveFileError, motor_curve, parse_drag_csv
from .errors import InputError, describe_validation_error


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
    for field, read in (("thrust_curve", lambda text, name: motor_curve(text, name, fuel)),
                        ("drag_curve", parse_drag_csv)):  # fmt: skip
        name = data.get(field)
        if not isinstance(name, str):
            continue  # absent, or an inline table sim validates
        path = base / name
        try:
            data[field] = read(read_text(path, f"{toml}: {field}"), str(path))
        except CurveFileError as exc:
            raise InputError(str(exc)) from None
    return data


def load_vehicle(path: str | Path) -> Vehicle:
    """Read and validate a vehicle file; every problem is an InputError naming the field."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InputError(f"--vehicle: no such file: {path}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"--vehicle: cannot read {path}: {exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"--vehicle: {path} is not valid TOML: {exc}") from None
    data = _curves_from_files(data, path.parent, path)
    try:
        return Vehicle.model_validate(data)
    except ValidationError as exc:
        raise InputError(describe_validation_error(exc, prefix=f"{path}: vehicle")) from None


def vehicle_toml(vehicle: Vehicle) -> str:
    """The vehicle as a TOML file that `load_vehicle` reads back unchanged."""
    lines = ["# OCS Bench vehicle: edit and pass with --vehicle FILE.toml"]
    for name, field in Vehicle.model_fields.items():
        if field.description:
            lines.append(f"# {name}: {field.description}")
        value = getattr(vehicle, name)
        if value is None:
            continue  # a constant a curve replaces (TOML has no null)
        if hasattr(value, "model_dump"):  # a curve, as an inline table of its numbers
            parts = [f"{key} = [{', '.join(repr(float(v)) for v in values)}]"
                     for key, values in value.model_dump().items()]  # fmt: skip
            lines.append(f"{name} = {{ {', '.join(parts)} }}")
            continue
        if isinstance(value, tuple):
            text = "[" + ", ".join(repr(float(v)) for v in value) + "]"
        elif isinstance(value, str):
            text = json.dumps(value)  # a JSON string is a valid TOML basic string
        else:
            text = repr(float(value))
        lines.append(f"{name} = {text}")
    return "\n".join(lines) + "\n"
