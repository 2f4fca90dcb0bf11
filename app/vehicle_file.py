"""Vehicle files: TOML with the fields of `sim.Vehicle` at the top level."""

from __future__ import annotations

import json
import tomllib
from pathlib import Path

from pydantic import ValidationError

from sim import Vehicle

from .errors import InputError, describe_validation_error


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
        if isinstance(value, tuple):
            text = "[" + ", ".join(repr(float(v)) for v in value) + "]"
        elif isinstance(value, str):
            text = json.dumps(value)  # a JSON string is a valid TOML basic string
        else:
            text = repr(float(value))
        lines.append(f"{name} = {text}")
    return "\n".join(lines) + "\n"
