"""The curve files rocket engineers already have: a motor's thrust curve
as a RASP `.eng` file and a drag curve as Mach,Cd CSV rows; and a wind forecast by
height as altitude_m,wind_mps CSV rows. Parsers only: `sim`
stays free of file formats and receives the numbers.

Every problem is a `CurveFileError` of one line naming the file, the line and what
is wrong; nothing is half-loaded (a parser returns whole or raises).
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any, TypeVar

from pydantic import BaseModel, ValidationError

from sim import DragCurve, ThrustCurve, WindProfile
from sim import bounds as b
from sim.bounds import MAX_CURVE_POINTS

from .errors import describe_validation_error

_Model = TypeVar("_Model", bound=BaseModel)

MAX_FILE_BYTES = 64 * 1024  # a 60-point curve with comments is a few KB
PROPELLANT_AGREEMENT = 0.005  # the .eng's propellant mass against the vehicle's fuel_mass_kg


class CurveFileError(ValueError):
    """A curve file that cannot be used: one line, with the file and the line."""


@dataclass(frozen=True)
class EngMotor:
    """A RASP file: its header and the curve (from t = 0; the last time the burnout)."""

    name: str
    diameter_mm: float  # informational, as the header's other sizes
    length_mm: float
    delays: str
    propellant_mass_kg: float
    total_mass_kg: float
    maker: str
    curve: ThrustCurve


def _validated(model: type[_Model], filename: str, **fields: Any) -> _Model:
    """sim's own checks of a curve (its bounds), as the file's one-line error."""
    try:
        return model(**fields)
    except ValidationError as exc:
        raise CurveFileError(describe_validation_error(exc, prefix=filename)) from None


def _number(text: str) -> float | None:
    try:
        value = float(text)
    except ValueError:
        return None
    return value if math.isfinite(value) else None


def _numeric(text: str) -> bool:
    """Whether `text` reads as a number at all (inf and nan included)."""
    try:
        float(text)
    except ValueError:
        return False
    return True


def _pair(values: list[float | None]) -> tuple[float, float] | None:
    """A row's two numbers; None when it is not two numbers."""
    if len(values) != 2:
        return None
    first, second = values
    return None if first is None or second is None else (first, second)


def _lines(text: str, filename: str, comment: str) -> Iterator[tuple[int, str]]:
    """(line number, the line without its comment and spaces) of the lines with content."""
    if len(text.encode("utf-8")) > MAX_FILE_BYTES:
        raise CurveFileError(f"{filename}: larger than {MAX_FILE_BYTES // 1024} KB")
    text = text.removeprefix("\ufeff")  # a byte-order mark (a spreadsheet's export)
    for number, line in enumerate(text.splitlines(), start=1):
        content = line.split(comment, 1)[0].strip()
        if content:
            yield number, content


def parse_eng(text: str, filename: str) -> EngMotor:
    """A RASP .eng motor: `;` comments, one header of seven fields, then time/thrust
    pairs (times strictly increasing, thrust >= 0; (0, 0) prepended when the first time
    is after 0)."""
    # (name, diameter mm, length mm, delays, propellant kg, total kg, maker)
    header: tuple[str, float, float, str, float, float, str] | None = None
    points: list[tuple[float, float]] = []
    for number, content in _lines(text, filename, ";"):
        where = f"{filename}: line {number}"
        fields = content.split()
        if not _numeric(fields[0]):  # a header: its name is not a number ("nan" is one)
            if header is not None:
                raise CurveFileError(f"{where}: a second motor's header (one motor a file)")
            if len(fields) != 7:
                raise CurveFileError(
                    f"{where}: the header needs 7 fields (name, diameter mm, "
                    f"length mm, delays, propellant kg, total kg, maker), "
                    f"got {len(fields)}"
                )
            sizes = [_number(fields[i]) for i in (1, 2, 4, 5)]
            positive = [v for v in sizes if v is not None and v > 0]
            if len(positive) != len(sizes):
                raise CurveFileError(
                    f"{where}: diameter, length and the two masses must be numbers > 0"
                )
            diameter, length, propellant, total = positive
            header = (fields[0], diameter, length, fields[3], propellant, total, fields[6])
            continue
        if header is None:
            raise CurveFileError(f"{where}: a data point before the motor's header")
        values = [_number(f) for f in fields]
        pair = _pair(values)
        if len(values) == 2 and pair is None and all(map(_numeric, fields)):
            raise CurveFileError(
                f"{where}: time and thrust must be finite numbers, got {content[:60]!r}"
            )
        if pair is None:
            raise CurveFileError(f"{where}: expected a time and a thrust, got {content!r}")
        t, thrust = pair
        if t < 0 or thrust < 0:
            raise CurveFileError(
                f"{where}: time and thrust must be >= 0, got {t:g} s, {thrust:g} N"
            )
        if t > b.BURN_TIME_S.high or thrust > b.CURVE_THRUST.high:
            raise CurveFileError(
                f"{where}: {t:g} s, {thrust:g} N is beyond a motor: time at "
                f"most {b.BURN_TIME_S.high:g} s, thrust at most "
                f"{b.CURVE_THRUST.high:g} N"
            )
        if points and t <= points[-1][0]:
            raise CurveFileError(f"{where}: time {t:g} s is not after {points[-1][0]:g} s")
        points.append((t, thrust))
    if header is None:
        raise CurveFileError(
            f"{filename}: no motor header (name diameter length delays "
            "propellant-kg total-kg maker)"
        )
    if not points:
        raise CurveFileError(f"{filename}: the curve is empty (no time/thrust points)")
    if points[0][0] > 0.0:
        points.insert(0, (0.0, 0.0))
    if len(points) > MAX_CURVE_POINTS:
        raise CurveFileError(
            f"{filename}: {len(points)} points, more than the {MAX_CURVE_POINTS} a unit holds"
        )
    if len(points) < 2 or all(thrust == 0.0 for _, thrust in points):
        raise CurveFileError(f"{filename}: the curve gives no impulse")
    name, diameter, length, delays, propellant, total, maker = header
    if propellant >= total:
        raise CurveFileError(
            f"{filename}: the propellant ({propellant:g} kg) must be less "
            f"than the motor's total mass ({total:g} kg)"
        )
    times, thrusts = zip(*points, strict=True)
    curve = _validated(ThrustCurve, filename, times_s=times, thrusts_n=thrusts)
    return EngMotor(name, diameter, length, delays, propellant, total, maker, curve)


def motor_curve(text: str, filename: str, fuel_mass_kg: float | None) -> ThrustCurve:
    """The thrust curve of a RASP file for a vehicle burning `fuel_mass_kg` of
    propellant: the file's propellant mass must agree within 0.5 % (one line naming
    both; None: not checked)."""
    motor = parse_eng(text, filename)
    if fuel_mass_kg is not None and not (
        abs(motor.propellant_mass_kg - fuel_mass_kg) <= PROPELLANT_AGREEMENT * fuel_mass_kg
    ):
        raise CurveFileError(
            f"{filename}: the propellant mass {motor.propellant_mass_kg:g} kg disagrees with "
            f"the vehicle's fuel_mass_kg {fuel_mass_kg:g} kg (more than "
            f"{PROPELLANT_AGREEMENT:.1%} apart)"
        )
    return motor.curve


def parse_drag_csv(text: str, filename: str) -> DragCurve:
    """Mach,Cd rows: `#` comments, a header when no field of the first line is a
    number (so `0.0,0.30,` is an error, not a header), Mach strictly increasing,
    Cd >= 0."""
    rows: list[tuple[float, float]] = []
    for index, (number, content) in enumerate(_lines(text, filename, "#")):
        where = f"{filename}: line {number}"
        fields = [f.strip() for f in content.split(",")]
        values = [_number(f) for f in fields]
        pair = _pair(values)
        if pair is None:
            if index == 0 and all(v is None for v in values):
                continue  # the header: no field of it is a number
            raise CurveFileError(f"{where}: expected Mach,Cd, got {content!r}")
        mach, cd = pair
        if mach < 0 or cd < 0:
            raise CurveFileError(f"{where}: Mach and Cd must be >= 0, got {mach:g}, {cd:g}")
        if not (b.CURVE_MACH.accepts(mach) and b.CURVE_CD.accepts(cd)):
            allowed = f"Mach {b.CURVE_MACH.allowed()}, Cd {b.CURVE_CD.allowed()}"
            raise CurveFileError(f"{where}: Mach {mach:g}, Cd {cd:g}: allowed {allowed}")
        if rows and mach <= rows[-1][0]:
            raise CurveFileError(f"{where}: Mach {mach:g} is not above {rows[-1][0]:g}")
        rows.append((mach, cd))
    if not rows:
        raise CurveFileError(f"{filename}: the curve is empty (no Mach,Cd rows)")
    if len(rows) > MAX_CURVE_POINTS:
        raise CurveFileError(
            f"{filename}: {len(rows)} rows, more than the {MAX_CURVE_POINTS} a unit holds"
        )
    machs, cds = zip(*rows, strict=True)
    return _validated(DragCurve, filename, mach=machs, drag_coefficients=cds)


WIND_PROFILE_HEADER = ("altitude_m", "wind_mps")


def parse_wind_csv(text: str, filename: str) -> WindProfile:
    """A wind profile: `#` comments, the header `altitude_m,wind_mps`
    required (so the columns cannot be swapped unseen), then rows of height above the
    launcher and range wind (> 0 a headwind), heights strictly increasing."""
    rows: list[tuple[float, float]] = []
    header = False
    for number, content in _lines(text, filename, "#"):
        where = f"{filename}: line {number}"
        fields = [f.strip() for f in content.split(",")]
        if not header:
            if tuple(f.lower() for f in fields) != WIND_PROFILE_HEADER:
                wanted = ",".join(WIND_PROFILE_HEADER)
                raise CurveFileError(f"{where}: the header must be {wanted}, got {content!r}")
            header = True
            continue
        pair = _pair([_number(f) for f in fields])
        if pair is None:
            raise CurveFileError(f"{where}: expected altitude_m,wind_mps, got {content!r}")
        height, wind = pair
        if not b.PROFILE_ALTITUDE_M.accepts(height):
            allowed = b.PROFILE_ALTITUDE_M.allowed()
            raise CurveFileError(
                f"{where}: altitude {height:g} m: allowed {allowed} above the launcher"
            )
        if not b.WIND_MPS.accepts(wind):
            raise CurveFileError(
                f"{where}: wind {wind:g} m/s: allowed {b.WIND_MPS.allowed()} (> 0 headwind)"
            )
        if rows and height <= rows[-1][0]:
            raise CurveFileError(f"{where}: altitude {height:g} m is not above {rows[-1][0]:g} m")
        rows.append((height, wind))
    if not header:
        raise CurveFileError(
            f"{filename}: empty (the header {','.join(WIND_PROFILE_HEADER)}, then a row per height)"
        )
    if not rows:
        raise CurveFileError(f"{filename}: the profile is empty (no altitude_m,wind_mps rows)")
    if len(rows) > MAX_CURVE_POINTS:
        raise CurveFileError(
            f"{filename}: {len(rows)} rows, more than the {MAX_CURVE_POINTS} a unit holds"
        )
    heights, winds = zip(*rows, strict=True)
    return _validated(WindProfile, filename, altitudes_m=heights, winds_mps=winds)
