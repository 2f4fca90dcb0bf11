"""Request bodies of the REST API, and the error answer every route shares.

Two kinds of flight input:
- `FlightRequest` (POST /simulate, the scripting endpoint) keeps the CLI's
  documented paper defaults: gamma0 0.785 rad and a 10 m/s wind when omitted.
- `LaunchInputs` (configurations, runs, device push, Monte Carlo) is launch
  preparation: gamma0 or the target range, and the measured wind, are required;
  nothing is filled in by a consumer.
"""

from __future__ import annotations

import ipaddress
import unicodedata
from typing import Annotated, Any

from pydantic import (
    AfterValidator,
    BaseModel,
    ConfigDict,
    Field,
    field_validator,
    model_validator,
)
from pydantic.config import JsonDict

from sim import WindModel, bounds
from sim.bounds import MAX_CURVE_POINTS, Flag, Real, Whole
from sim.config import DEFAULT_PITCH_RAD, DEFAULT_WIND_MPS
from sim.discrete import DEFAULT_PERIOD_S

from .curve_files import MAX_FILE_BYTES

# The launch fields' types: strict numbers within the one definition's bounds.
Wind = Annotated[Real, bounds.WIND_MPS.field(description="m/s, > 0 headwind")]
# Row ids a JSON number holds exactly (2**53 - 1: JavaScript's and a float's largest
# exact integer; SQLite's go to 2**63 - 1, which a float schema rounds up to 2**63).
MAX_ROW_ID = 2**53 - 1
RowIdField = Annotated[Whole, bounds.Bound(1, MAX_ROW_ID, integer=True).field()]
Pitch = Annotated[Real, bounds.PITCH_RAD.field(description="gamma0, rad")]
Range = Annotated[Real, bounds.RANGE_M.field(description="m")]
SamplePeriod = Annotated[Real, bounds.SAMPLE_PERIOD_S.field(description="the unit's RM step, s")]
ChargeTemperature = Annotated[Real, bounds.CHARGE_TEMPERATURE_C.field()]
SiteAltitude = Annotated[Real, bounds.SITE_ALTITUDE_M.field()]
GroundTemperature = Annotated[Real, bounds.GROUND_TEMPERATURE_C.field()]
GroundPressure = Annotated[Real, bounds.GROUND_PRESSURE_HPA.field()]
Gain = Annotated[Real, bounds.GAIN_RAD_PER_M.field()]
TimeConstant = Annotated[Real, bounds.TIME_CONSTANT_S.field()]
AlphaLimit = Annotated[Real, bounds.ALPHA_LIMIT_RAD.field()]
LOOP_DOC = (
    "the correction loop's {}; omitted or null: the default (the manual, 'The loop's parameters')"
)
FormFactor = Annotated[Real, bounds.DRAG_FORM_FACTOR.field()]
THRUST_FILE_DOC = (
    "the motor as a RASP .eng file: replaces the server vehicle's constant thrust; its "
    f"propellant mass must agree with the vehicle's within 0.5 %; at most {MAX_CURVE_POINTS} "
    "points; omitted or null: the server vehicle's motor"
)
DRAG_FILE_DOC = (
    f"the drag as Mach,Cd CSV rows (at most {MAX_CURVE_POINTS}): replaces the server "
    "vehicle's drag; omitted or null: the server vehicle's"
)
FORM_FACTOR_DOC = "scales drag_curve_file's Cd (only with it); omitted or null: 1"
SITE_DOC = "the launcher's altitude above sea level, m; omitted or null: 0 (sea level)"
GROUND_TEMPERATURE_DOC = (
    "the air's temperature at the launcher, °C; omitted or null: the standard "
    "atmosphere's at the site's altitude"
)
GROUND_PRESSURE_DOC = (
    f"the station pressure at the launcher, hPa ({bounds.GROUND_PRESSURE_RATIO.low:g}-"
    f"{bounds.GROUND_PRESSURE_RATIO.high:g} of the standard atmosphere's at the site's "
    "altitude); omitted or null: the standard atmosphere's there"
)
WIND_PROFILE_DOC = (
    "the rocket's wind by height as altitude_m,wind_mps CSV (header required, height above "
    f"the launcher, > 0 headwind, at most {MAX_CURVE_POINTS} rows): in place of wind_mps"
)
REFERENCE_PROFILE_DOC = (
    "the forecast the reference model (the unit) flies, as altitude_m,wind_mps CSV: in place "
    "of reference_wind_mps; omitted or null: reference_wind_mps, else the rocket's wind"
)
ROCKET_MODEL_DOC = (
    "the rocket's wind model: 'study' (the study's equations) or 'relative' (the body "
    "follows the air-relative wind; the manual, 'Wind models')"
)
REFERENCE_MODEL_DOC = "the reference model's wind model; omitted or null: wind_model"
CHARGE_DOC = (
    "the propellant's temperature at launch, °C: a warm motor burns faster (the vehicle's "
    "charge_temperature_coefficient_per_k); the RM flies it too; omitted or null: the "
    "vehicle's charge_reference_temperature_c"
)


# The requests' examples in the API description (Swagger UI shows them; the contract
# test sends each): an 11 km launch in an 8 m/s wind, the RM's 10 m/s.
PITCH_EXAMPLE: JsonDict = {"range_m": 11_000.0, "wind_mps": 8.0}
LAUNCH_EXAMPLE: JsonDict = {
    "range_m": 11_000.0,
    "wind_mps": 8.0,
    "reference_wind_mps": 10.0,
    "correction": True,
}


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


class CurveFileIn(_Strict):
    """A curve file as the operator has it: its name (for the messages and the record)
    and its text (a RASP .eng motor, or Mach,Cd CSV rows)."""

    filename: Annotated[
        str, Field(min_length=1, max_length=100), AfterValidator(lambda n: _a_name(n))
    ]
    text: str = Field(max_length=MAX_FILE_BYTES, description="the file's text, UTF-8")


class _Flown(_Strict):
    """What every flight request shares: the wind models, the charge, the vehicle's
    curves, the site's air and the reference model's wind profile, and their rule."""

    wind_model: WindModel = Field("study", description=ROCKET_MODEL_DOC)
    reference_wind_model: WindModel | None = Field(None, description=REFERENCE_MODEL_DOC)
    charge_temperature_c: ChargeTemperature | None = Field(None, description=CHARGE_DOC)
    thrust_curve_file: CurveFileIn | None = Field(None, description=THRUST_FILE_DOC)
    drag_curve_file: CurveFileIn | None = Field(None, description=DRAG_FILE_DOC)
    drag_form_factor: FormFactor | None = Field(None, description=FORM_FACTOR_DOC)
    site_altitude_m: SiteAltitude | None = Field(None, description=SITE_DOC)
    ground_temperature_c: GroundTemperature | None = Field(None, description=GROUND_TEMPERATURE_DOC)
    ground_pressure_hpa: GroundPressure | None = Field(None, description=GROUND_PRESSURE_DOC)
    reference_wind_profile_file: CurveFileIn | None = Field(None, description=REFERENCE_PROFILE_DOC)

    def _a_form_factor_with_its_curve(self) -> None:
        """The rule every request's own validator applies (where it did: the order of
        the rules is which one a request that breaks two is told)."""
        if self.drag_form_factor is not None and self.drag_curve_file is None:
            raise ValueError("drag_form_factor: only with drag_curve_file (it scales the curve)")

    @property
    def effective_reference_wind_model(self) -> WindModel:
        return self.reference_wind_model or self.wind_model


class _Targeted(_Flown):
    """A flight with its loop: the launch angle or the range aimed at, the measured wind
    and the reference model's (constants or profiles), the loop's parameters."""

    pitch_rad: Pitch | None = None
    range_m: Range | None = None
    target_range_m: Range | None = None
    wind_mps: Wind | None = None
    reference_wind_mps: Wind | None = None
    wind_profile_file: CurveFileIn | None = Field(None, description=WIND_PROFILE_DOC)
    # The correction loop's parameters.
    gain_rad_per_m: Gain | None = Field(None, description=LOOP_DOC.format("k, rad/m"))
    time_constant_s: TimeConstant | None = Field(None, description=LOOP_DOC.format("T, s"))
    alpha_limit_rad: AlphaLimit | None = Field(None, description=LOOP_DOC.format("fin travel"))

    def loop_fields(self) -> dict[str, float]:
        """The loop's parameters given (sim.CorrectionLoop's defaults for the others)."""
        names = ("gain_rad_per_m", "time_constant_s", "alpha_limit_rad")
        return {n: getattr(self, n) for n in names if getattr(self, n, None) is not None}

    def _one_wind_each(self, wind_given: bool) -> None:
        """A wind is a constant or a profile, not both (a profile needs no constant)."""
        if wind_given and self.wind_profile_file is not None:
            raise ValueError("wind_mps, wind_profile_file: give one of them, not both")
        if self.reference_wind_mps is not None and self.reference_wind_profile_file is not None:
            raise ValueError(
                "reference_wind_mps, reference_wind_profile_file: give one of them, not both"
            )

    @property
    def target(self) -> float | None:
        """The range aimed at: the one gamma0 was solved from, or the one stated."""
        return self.range_m if self.range_m is not None else self.target_range_m

    @property
    def effective_reference_wind_mps(self) -> float | None:
        return self.wind_mps if self.reference_wind_mps is None else self.reference_wind_mps


class FlightRequest(_Targeted):
    """A flight for scripts: the launch angle directly, or a target range to solve it
    from; omitted, gamma0 is 0.785 rad and the wind 10 m/s (the CLI's defaults)."""

    model_config = ConfigDict(json_schema_extra={"examples": [LAUNCH_EXAMPLE]})

    pitch_rad: Pitch | None = Field(None, description=f"gamma0, rad; default {DEFAULT_PITCH_RAD}")
    range_m: Range | None = Field(None, description="target range, m: gamma0 is solved from it")
    target_range_m: Range | None = Field(None, description="with pitch_rad: the range aimed at")
    wind_mps: Wind = DEFAULT_WIND_MPS
    reference_wind_mps: Wind | None = Field(None, description="the RM's wind; default: wind_mps")
    correction: Flag = False

    @model_validator(mode="after")
    def _one_way_to_the_angle(self) -> FlightRequest:
        if self.pitch_rad is not None and self.range_m is not None:
            raise ValueError("pitch_rad, range_m: give one of them, not both")
        self._one_wind_each("wind_mps" in self.model_fields_set)
        self._a_form_factor_with_its_curve()
        return self


class LaunchInputs(_Targeted):
    """What the operator sets for one launch. gamma0 (`pitch_rad`) or the target
    range (`range_m`) and the measured wind are required; the reference wind, when
    omitted or null, is the measured wind."""

    pitch_rad: Pitch | None = Field(None, description="gamma0, rad (or give range_m)")
    range_m: Range | None = Field(
        None,
        description="target range, m: gamma0 is solved on the low branch in the "
        "reference wind (or give pitch_rad)",
    )
    target_range_m: Range | None = Field(
        None, description="with pitch_rad only: the range aimed at, m (for the error)"
    )
    wind_mps: Wind | None = Field(
        None,
        description="measured range wind, m/s, > 0 headwind (required, unless "
        "wind_profile_file gives the wind by height)",
    )
    reference_wind_mps: Wind | None = Field(
        None,
        description="the forecast wind the reference model flies, m/s; "
        "omitted or null: the measured wind_mps",
    )
    correction: Flag = Field(False, description="the correction loop engaged in runs")
    sample_period_s: SamplePeriod = DEFAULT_PERIOD_S

    @model_validator(mode="after")
    def _one_way_to_the_angle(self) -> LaunchInputs:
        if self.pitch_rad is not None and self.range_m is not None:
            raise ValueError("pitch_rad, range_m: give one of them, not both")
        if self.pitch_rad is None and self.range_m is None:
            raise ValueError(
                "pitch_rad or range_m: required (gamma0 in rad, or the target range in m)"
            )
        if self.range_m is not None and self.target_range_m is not None:
            raise ValueError("target_range_m: only with pitch_rad (range_m is the target)")
        self._a_form_factor_with_its_curve()
        self._one_wind_each(self.wind_mps is not None)
        if self.wind_mps is None and self.wind_profile_file is None:
            raise ValueError("wind_mps: required (the measured wind, m/s), or wind_profile_file")
        return self


LAUNCH_FIELDS = tuple(LaunchInputs.model_fields)


class PitchRequest(_Flown):
    model_config = ConfigDict(json_schema_extra={"examples": [PITCH_EXAMPLE]})

    range_m: Range = Field(description="target range, m")
    wind_mps: Wind | None = Field(
        None, description="the reference model's wind, m/s (or reference_wind_profile_file)"
    )
    reference_wind_model: WindModel | None = Field(
        None, description="the reference model's, which gamma0 is solved under; null: wind_model"
    )

    @model_validator(mode="after")
    def _one_reference_wind(self) -> PitchRequest:
        self._a_form_factor_with_its_curve()
        if self.wind_mps is None and self.reference_wind_profile_file is None:
            raise ValueError(
                "wind_mps: required (the reference model's wind, m/s), or "
                "reference_wind_profile_file"
            )
        if self.wind_mps is not None and self.reference_wind_profile_file is not None:
            raise ValueError("wind_mps, reference_wind_profile_file: give one of them, not both")
        return self


def _unreadable(c: str) -> bool:
    """Control and formatting characters (Cc, Cf: text-direction overrides can make one
    name look like another), lone surrogates (Cs) and the noncharacters (U+FDD0-FDEF and
    the last two of each plane), which XML — an SVG export, the record — cannot hold."""
    code = ord(c)
    return (
        unicodedata.category(c) in ("Cc", "Cf", "Cs")
        or 0xFDD0 <= code <= 0xFDEF
        or code & 0xFFFE == 0xFFFE
    )


def _readable(text: str, line_breaks: bool = False) -> str:
    """Text shown on screens, in exported charts and printed in the launch record."""
    allowed = "\n\r\t" if line_breaks else ""
    bad = [c for c in text if _unreadable(c) and c not in allowed]
    if bad:
        raise ValueError(
            f"must not hold control, formatting or non-characters (got U+{ord(bad[0]):04X})"
        )
    return text


def _a_name(name: str) -> str:
    if not name.strip():
        raise ValueError("must not be only spaces")
    return _readable(name)


def _a_label(label: str) -> str:
    if label and not label.strip():
        raise ValueError('must not be only spaces (send "" to clear it)')
    return _readable(label)


Notes = Annotated[
    str, Field(max_length=2_000), AfterValidator(lambda t: _readable(t, line_breaks=True))
]


class ConfigIn(LaunchInputs):
    model_config = ConfigDict(
        json_schema_extra={"examples": [{"name": "battery A, 11 km", **LAUNCH_EXAMPLE}]}
    )

    name: Annotated[str, Field(min_length=1, max_length=100), AfterValidator(_a_name)]
    notes: Notes = ""


class ConfigUpdateIn(ConfigIn):
    # (no example: the version it is based on is the one read)
    model_config = ConfigDict(json_schema_extra={"examples": []})

    based_on: str = Field(
        min_length=1,
        max_length=64,
        description="the etag of the configuration as you read it (GET or the last PUT): "
        "an edit of a version changed since is refused (409, with the current one)",
    )


class SceneRunIn(_Strict):
    visible: Flag = Field(description="whether the run is drawn in the live scene")


class RunNotesIn(_Strict):
    """What an operator writes beside a run (the run itself stays as flown). Fields
    left out keep their value; an empty label or notes clears it."""

    # (not Optional: null is refused, as the schema says; left out, a field is None)
    label: Annotated[str, Field(max_length=80), AfterValidator(_a_label)] = None  # type: ignore[assignment]
    notes: Notes = None  # type: ignore[assignment]

    @model_validator(mode="after")
    def _something(self) -> RunNotesIn:
        if not self.model_fields_set:
            raise ValueError("label or notes: give at least one (text, may be empty)")
        return self

    def changes(self) -> dict[str, str]:
        return {name: getattr(self, name) for name in self.model_fields_set}


class _ConfigOrLaunch(_Strict):
    """A stored configuration (`config_id`), or the launch fields given here; not both."""

    config_id: RowIdField | None = Field(None, description="a stored configuration")
    pitch_rad: Pitch | None = None
    range_m: Range | None = None
    target_range_m: Range | None = None
    wind_mps: Wind | None = Field(None, description="required without config_id")
    reference_wind_mps: Wind | None = None
    wind_model: WindModel | None = Field(None, description="default 'study'")
    reference_wind_model: WindModel | None = None
    charge_temperature_c: ChargeTemperature | None = None
    thrust_curve_file: CurveFileIn | None = None
    drag_curve_file: CurveFileIn | None = None
    drag_form_factor: FormFactor | None = None
    site_altitude_m: SiteAltitude | None = None
    ground_temperature_c: GroundTemperature | None = None
    ground_pressure_hpa: GroundPressure | None = None
    wind_profile_file: CurveFileIn | None = None
    reference_wind_profile_file: CurveFileIn | None = None
    gain_rad_per_m: Gain | None = None
    time_constant_s: TimeConstant | None = None
    alpha_limit_rad: AlphaLimit | None = None
    correction: Flag | None = Field(None, description="default off")
    sample_period_s: SamplePeriod | None = None

    def launch_fields(self) -> dict[str, Any]:
        """The launch fields that were given (for LaunchInputs to check whole)."""
        return {
            name: getattr(self, name) for name in LAUNCH_FIELDS if getattr(self, name) is not None
        }


class RunIn(_ConfigOrLaunch):
    model_config = ConfigDict(json_schema_extra={"examples": [LAUNCH_EXAMPLE]})

    hil: Flag = Field(False, description="the device's reference model in the loop (lockstep)")


class DevicePushIn(_ConfigOrLaunch):
    expected_crc32: str | None = Field(
        None,
        pattern=r"^0x[0-9A-F]{8}$",
        description="the block's CRC32 as previewed: 409 (nothing written) if it differs",
    )


# What a unit's URL may be: a TCP unit (the ESP32), a serial device by the names
# serial ports have (Linux: ttyACM, ttyUSB, ttyS, ttyAMA, a pty, /dev/serial/by-*;
# macOS: cu.* and tty.*), a COM port (Windows). Nothing else: the server opens it,
# and opening some device files does something (/dev/watchdog reboots the machine).
UNIT_URL_PATTERN = (
    r"^(socket://([A-Za-z0-9][A-Za-z0-9.-]{0,252}|\[[0-9A-Fa-f:.]{2,45}\]):[0-9]{1,5}"
    r"|/dev/(tty(ACM|USB|S|AMA)[0-9]{1,3}|pts/[0-9]{1,5}|serial/by-(id|path)/[A-Za-z0-9._:+-]+"
    r"|(cu|tty)\.[A-Za-z0-9._-]+)"
    r"|COM[0-9]{1,3})$"
)


class UnitChoiceIn(_Strict):
    """The unit the server uses from now on; null: a new embedded emulator."""

    url: str | None = Field(
        max_length=300,
        pattern=UNIT_URL_PATTERN,
        description="socket://HOST:PORT, /dev/ttyACM0, COM3; null for the embedded emulator",
    )

    @field_validator("url")
    @classmethod
    def _port_and_path(cls, url: str | None) -> str | None:
        if url is None:
            return None
        if url.startswith("socket://"):
            host, port = url.removeprefix("socket://").rsplit(":", 1)
            if not 1 <= int(port) <= 65535:
                raise ValueError("the port must be in 1..65535")
            if host.startswith("["):
                try:
                    ipaddress.IPv6Address(host[1:-1])
                except ValueError:
                    raise ValueError(f"{host} is not an IPv6 address") from None
            elif any(not label or len(label) > 63 for label in host.split(".")):
                # (schemathesis found "0..06": the resolver's IDNA codec raised a 500)
                raise ValueError(f"{host!r} is not a host name (an empty or too long label)")
        if ".." in url.removeprefix("socket://").split(":")[0].split("/"):
            raise ValueError("a device path without '..'")
        return url


class VerifyIn(_Strict):
    """Empty: verify checks the set the unit holds; it takes no configuration."""


class SelfTestIn(_Strict):
    """The self-test flies the study's calibration point; under which wind model."""

    wind_model: WindModel = Field("study", description="the calibration point's, RM included")


class FieldProblem(BaseModel):
    """One problem at one field of the request (app.errors.Problem)."""

    field: str = Field(
        description='the field\'s path in the request ("wind_mps", '
        '"dispersion.flights"); "" for the request as a whole'
    )
    message: str = Field(description="what is wrong and what is allowed, without the field's name")


class ErrorBody(BaseModel):
    """Every error answer: one line naming the field or the reason."""

    detail: str
    errors: list[FieldProblem] | None = Field(
        None,
        description="invalid input (422) and a stored configuration's values refused "
        "(409): every problem at its field, for a form to mark the field",
    )


ERROR_RESPONSES: dict[int | str, dict[str, Any]] = {
    code: {"model": ErrorBody, "description": text}
    for code, text in (
        (400, "a Host that is not this server's"),
        (401, "token required (the server is bound to the network)"),
        (403, "a cross-site request (an Origin that is not this server's)"),
        (404, "no such configuration, run or study"),
        (409, "conflict: a duplicate name, a state that forbids it, or the device refused"),
        (413, "the request body is larger than OCS_MAX_BODY_BYTES"),
        (415, "a request body that is not application/json"),
        (422, "invalid input: the message names the field and what is allowed"),
        (429, "all study slots are taken (OCS_MAX_RUNNING_STUDIES): retry after Retry-After s"),
        (503, "the device is absent or the link failed"),
        (504, "the device did not answer in time"),
    )
}
