"""Answers of the REST API: a pydantic model at every depth, so the OpenAPI
documents each field and schemathesis checks it (tests/app/api/test_response_types.py
fails on any free-form object)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Literal

from pydantic import BaseModel, Field, create_model

from sim import CorrectionLoop, Vehicle, WindModel
from sim.montecarlo import OBJECTIVES, Dispersion, MonteCarloResult
from sim.tuning import Candidate, SearchSpace

if TYPE_CHECKING:  # (a Literal made at run time is no type to a checker)
    Objective = Literal["p95_abs", "sigma", "max_abs"]
else:
    Objective = Literal[tuple(OBJECTIVES)]  # sim.montecarlo.OBJECTIVES' names

Crc32 = str  # "0x%08X"
ConfigState = Literal["draft", "pushed", "verified", "void"]


def _vehicle_out() -> type[BaseModel]:
    """sim.Vehicle as answered: its fields, each with its description."""
    fields: dict[str, Any] = {}
    for name, field in Vehicle.model_fields.items():
        fields[name] = (field.annotation, Field(description=field.description))
    return create_model("VehicleOut", __doc__=Vehicle.__doc__, **fields)


if TYPE_CHECKING:  # (a model made at run time is no type to a checker: sim.Vehicle's fields)

    class VehicleOut(BaseModel): ...

else:
    VehicleOut = _vehicle_out()


class Health(BaseModel):
    status: str


# -- flights -------------------------------------------------------------------


class Series(BaseModel):
    """A flight's time series, one list per column (sim.TimeSeries' columns)."""

    t: list[float] = Field(description="s")
    x: list[float] = Field(description="m, downrange")
    y: list[float] = Field(description="m, up")
    v: list[float] = Field(description="m/s")
    gamma: list[float] = Field(description="rad, path angle")
    alpha: list[float] = Field(description="rad, angle of attack")
    x_reference: list[float] = Field(description="m, the reference model's x (the study's x_m)")
    y_reference: list[float] = Field(description="m, the reference model's y (the study's y_m)")
    f_rocket: list[float] = Field(description="m, the rocket's distance from the launcher (f)")
    f_reference: list[float] = Field(description="m, the reference model's distance (f_m)")
    delta: list[float] = Field(description="m, f_rocket - f_reference")


class Percentiles(BaseModel):
    p50: float
    p99: float
    max: float


class HilTiming(BaseModel):
    """The lockstep timing report of a hardware-in-the-loop run."""

    mode: str
    samples: int
    held_samples: int
    wall_s: float
    host_step_ms: Percentiles


class FlightSummary(BaseModel):
    range_m: float
    flight_time_s: float
    apogee_m: float
    max_speed_mps: float
    impact_speed_mps: float
    reference_range_m: float
    pitch_rad: float
    pitch_deg: float
    wind_mps: float | None = Field(description="null: a wind profile flew")
    reference_wind_mps: float | None = Field(description="null: the RM flew a profile")
    wind_profile: list[list[float]] | None = Field(
        None, description="the rocket's wind by height, [heights m, winds m/s]; null: wind_mps"
    )
    reference_wind_profile: list[list[float]] | None = Field(
        None, description="the RM's wind by height, [heights m, winds m/s]; null: constant"
    )
    site_altitude_m: float = Field(
        0.0,
        description="the site's air flown (stored before: the standard atmosphere at sea level)",
    )
    ground_temperature_c: float = 15.0
    ground_pressure_hpa: float = 1013.25
    wind_model: WindModel = Field("study", description="the rocket's (runs stored before: study)")
    reference_wind_model: WindModel = Field("study", description="the reference model's")
    correction: bool
    charge_temperature_c: float | None = Field(
        None, description="the charge temperature flown (null: the vehicle's reference)"
    )
    drag_coefficient: float | None = Field(description="Cx; null with a drag curve")
    drag_curve: bool = Field(False, description="the vehicle flew a Cd(Mach) curve")
    drag_form_factor: float = Field(1.0, description="the drag curve's scale")
    thrust_curve: bool = Field(False, description="the vehicle flew a thrust curve")
    burnout_s: float | None = Field(
        None, description="the motor's burnout (runs stored before: null)"
    )
    lift_slope_per_rad: float
    loop: CorrectionLoop
    steps: int | None = Field(None, description="integrator steps (simulated runs)")
    target_range_m: float | None
    range_error_m: float | None
    hil: bool = False
    timing: HilTiming | None = None


class SimulateOut(FlightSummary):
    trajectory: Series = Field(description="decimated to about 500 points")


class PitchOut(BaseModel):
    pitch_rad: float
    pitch_deg: float
    range_m: float
    target_range_m: float
    max_range_m: float
    max_range_pitch_rad: float
    wind_mps: float | None = Field(description="null: solved in the reference wind profile")
    site_altitude_m: float
    ground_temperature_c: float
    ground_pressure_hpa: float
    wind_model: WindModel = Field(description="the rocket's")
    reference_wind_model: WindModel = Field(description="the RM's: gamma0 is solved under it")
    charge_temperature_c: float | None = Field(
        None, description="the charge temperature solved at (null: the vehicle's reference)"
    )


class Table2Row(BaseModel):
    wind_deviation_mps: float
    uncorrected_m: float
    corrected_m: float
    paper_uncorrected_m: float
    paper_corrected_m: float


class Table2Out(BaseModel):
    loop: CorrectionLoop = Field(description="the correction loop the sweep flew")
    reference_wind_mps: float | None = Field(description="null: the sweep was around a profile")
    reference_wind_profile: list[list[float]] | None = None
    site_altitude_m: float
    ground_temperature_c: float
    ground_pressure_hpa: float
    pitch_rad: float
    wind_model: WindModel
    reference_wind_model: WindModel
    drag_coefficient: float | None = Field(description="Cx; null with a drag curve")
    rows: list[Table2Row]


# -- configurations ------------------------------------------------------------


TABLE_FIELD = Field(
    None,
    description="the table (thrust_curve, drag_curve, "
    "reference_wind_profile) the parameter is a count or an entry of; null "
    "for the others",
)


class ParameterValue(BaseModel):
    name: str
    value: float
    unit: str
    description: str
    table: str | None = TABLE_FIELD


class Derived(BaseModel):
    """What follows from the inputs; computed once, when the configuration is saved."""

    pitch_rad: float = Field(description="gamma0 flown and pushed, rad")
    pitch_deg: float
    pitch_solved: bool = Field(description="solved from range_m on the low branch")
    target_range_m: float | None
    reference_wind_mps: float | None = Field(
        description="the wind the RM flies (the measured one when none was given); null: "
        "a profile (its table in parameters)"
    )
    wind_profile: list[list[float]] | None = Field(
        None, description="the rocket's wind by height as read, [heights m, winds m/s]"
    )
    reference_wind_profile: list[list[float]] | None = Field(
        None, description="the RM's wind by height as read (null: a constant)"
    )
    site_altitude_m: float = Field(0.0, description="the site's air (saved before: standard)")
    ground_temperature_c: float = 15.0
    ground_pressure_hpa: float = 1013.25
    loop: CorrectionLoop = Field(
        default_factory=CorrectionLoop, description="the loop flown (saved before: the default)"
    )
    wind_model: WindModel = "study"
    reference_wind_model: WindModel = Field("study", description="the wind model the RM flies")
    charge_temperature_c: float | None = Field(
        None, description="the charge temperature flown (null: the vehicle's reference)"
    )
    vehicle: VehicleOut
    parameters: list[ParameterValue] = Field(description="the unit's block, in table order")
    crc32: Crc32


class CurveFileOut(BaseModel):
    filename: str
    text: str = Field(description="as uploaded")


class ConfigOut(BaseModel):
    """A stored configuration: its inputs as saved, its derived block, its state."""

    pitch_rad: float | None = Field(description="gamma0 as entered, rad (null: range_m given)")
    range_m: float | None = Field(description="target range gamma0 is solved from, m")
    target_range_m: float | None = Field(description="with pitch_rad: the range aimed at, m")
    wind_mps: float | None = Field(description="measured wind, m/s")
    reference_wind_mps: float | None = Field(description="null: the measured wind")
    wind_model: WindModel = Field("study", description="the rocket's")
    reference_wind_model: WindModel | None = Field(None, description="null: wind_model")
    charge_temperature_c: float | None = Field(None, description="null: the vehicle's reference")
    thrust_curve_file: CurveFileOut | None = Field(None, description="null: the server's motor")
    drag_curve_file: CurveFileOut | None = Field(None, description="null: the server's drag")
    drag_form_factor: float | None = Field(None, description="with drag_curve_file; null: 1")
    site_altitude_m: float | None = Field(None, description="null: 0 (sea level)")
    ground_temperature_c: float | None = Field(None, description="null: the standard's")
    ground_pressure_hpa: float | None = Field(None, description="null: the standard's")
    wind_profile_file: CurveFileOut | None = Field(None, description="null: wind_mps")
    reference_wind_profile_file: CurveFileOut | None = Field(
        None, description="null: reference_wind_mps, else the rocket's wind"
    )
    gain_rad_per_m: float | None = Field(None, description="null: the default k")
    time_constant_s: float | None = Field(None, description="null: the default T")
    alpha_limit_rad: float | None = Field(None, description="null: the default fin travel")
    correction: bool
    sample_period_s: float | None
    id: int
    name: str
    notes: str
    revision: int = Field(description="raised by every edit of the inputs")
    etag: str = Field(description="this version of it: send it as based_on with an edit (PUT)")
    state: ConfigState = Field(
        description="draft: not pushed since its last edit; pushed: the unit holds it; "
        "verified: the unit holds it and streamed it back matching its model since; "
        "void: it was pushed, but the unit no longer holds it (void_reason says why)"
    )
    void_reason: str | None
    push_id: int | None
    pushed_at: str | None
    verified_at: str | None
    derived: Derived | None = Field(
        description="null only for a configuration saved by an earlier version whose inputs "
        "are incomplete: edit and save it"
    )
    created_at: str
    updated_at: str


# -- runs ----------------------------------------------------------------------


class RunRequest(BaseModel):
    """What a run flew: the configuration it came from (if any) and its inputs."""

    config_id: int | None = None
    hil: bool = False
    pitch_rad: float | None = None
    range_m: float | None = None
    target_range_m: float | None = None
    wind_mps: float | None = None
    reference_wind_mps: float | None = None
    wind_model: WindModel | None = None
    reference_wind_model: WindModel | None = None
    charge_temperature_c: float | None = None
    site_altitude_m: float | None = None
    ground_temperature_c: float | None = None
    ground_pressure_hpa: float | None = None
    wind_profile_file: CurveFileOut | None = Field(
        None, description="as uploaded (runs stored before: null)"
    )
    reference_wind_profile_file: CurveFileOut | None = None
    gain_rad_per_m: float | None = None
    time_constant_s: float | None = None
    alpha_limit_rad: float | None = None
    correction: bool | None = None
    sample_period_s: float | None = None


class RunStarted(BaseModel):
    id: int
    status: str
    url: str


class Run(BaseModel):
    id: int
    status: str = Field(description="running, finished, failed or aborted")
    request: RunRequest
    summary: FlightSummary | None
    error: str | None
    created_at: str
    finished_at: str | None
    label: str = Field(description="the operator's short name for the run (may be empty)")
    notes: str = Field(description="the operator's notes on the run (may be empty)")
    series: Series | None = None


class SceneRun(BaseModel):
    id: int
    range_m: float = Field(description="the rocket's impact range, m")
    visible: bool = Field(description="whether the live scene draws it")


class SceneRunShown(BaseModel):
    id: int
    visible: bool


# -- Monte Carlo ---------------------------------------------------------------


class StudyRequest(BaseModel):
    config_id: int | None = None
    pitch_rad: float | None = None
    range_m: float | None = None
    reference_wind_mps: float | None = Field(description="null: a reference wind profile")
    reference_wind_profile: list[list[float]] | None = Field(
        None, description="the RM's wind by height the winds are dispersed around"
    )
    site_altitude_m: float = Field(
        0.0,
        description="the air flown (studies stored before: the standard atmosphere at sea level)",
    )
    ground_temperature_c: float = 15.0
    ground_pressure_hpa: float = 1013.25
    loop: CorrectionLoop = Field(
        default_factory=CorrectionLoop, description="the loop flown (stored before: the default)"
    )
    wind_model: WindModel = Field(
        "study", description="the rockets' (studies stored before: study)"
    )
    reference_wind_model: WindModel = "study"
    dispersion: Dispersion


class _StudyRow(BaseModel):
    id: int
    kind: str
    status: str = Field(description="running, finished, failed, aborted or cancelled")
    pitch_rad: float | None = Field(description="gamma0 the study flew, rad")
    pitch_deg: float | None
    range_m: float | None = Field(description="the target range gamma0 was solved from")
    reference_wind_mps: float | None = Field(
        description="the centre of the dispersed winds (null: a profile, in request)"
    )
    config_id: int | None
    progress: float = Field(description="the share of the flights flown, 0 to 1")
    eta_s: float | None = Field(
        description="seconds left at the pace so far (running, once 2 % is flown); else null"
    )
    error: str | None
    created_at: str
    finished_at: str | None


class Study(_StudyRow):
    """A Monte Carlo study."""

    request: StudyRequest
    result: MonteCarloResult | None


class TuningRequest(StudyRequest):
    objective: Objective
    search: SearchSpace
    config_revision: int | None = Field(
        None, description="the configuration's revision tuned (an edit since: stale)"
    )


class TuningResultOut(BaseModel):
    """sim.tuning.TuningResult.document(): the search, the map and the tuned loop."""

    objective: Objective
    flights: int
    target_range_m: float
    alpha_limit_rad: float = Field(description="the fin travel: fixed, not tuned")
    uncorrected_objective_m: float = Field(description="the objective with no correction")
    baseline: Candidate = Field(description="the starting loop (the request's)")
    best: Candidate = Field(description="the best loop flown (the baseline on a tie)")
    baseline_objective_m: float
    objective_m: float
    tuned_loop: CorrectionLoop = Field(description="k and T of `best`, the fin travel kept")
    map_gains_rad_per_m: list[float]
    map_time_constants_s: list[float]
    map_objective_m: list[list[float]] = Field(description="[k index][T index], m")
    candidates: list[Candidate] = Field(description="every loop flown, in order")


class TuningStudy(_StudyRow):
    """A tuning of the loop (progress: of the budget of candidates; a search that ends
    sooner jumps to done; eta_s null: the map flies candidates in parallel, the search
    one at a time, so no pace so far says the time left)."""

    request: TuningRequest
    result: TuningResultOut | None


class StudyStarted(BaseModel):
    id: int
    status: str
    url: str
    pitch_rad: float
    pitch_deg: float


# -- the correction unit -------------------------------------------------------


class DeviceInfoOut(BaseModel):
    protocol_version: int
    firmware_version: str
    board: str
    param_count: int
    table_crc32: Crc32
    max_body: int
    configured: bool
    active_crc32: Crc32


class Holds(BaseModel):
    """The set the unit holds, as this server pushed it."""

    push_id: int
    source: str = Field(description="push, self-test, or restored after a HIL run")
    config_id: int | None
    config_name: str | None
    config_revision: int | None = Field(description="the configuration's revision it is")
    pushed_revision: int | None = Field(
        description="the revision it was pushed from: earlier when the edits since left the "
        "unit's block as it was (the same CRC32: the measured wind, say)"
    )
    pitch_rad: float
    pitch_deg: float
    reference_wind_mps: float | None = Field(description="null: the unit's RM flies a profile")
    reference_wind_model: WindModel = Field(description="the wind model the unit's RM flies")
    target_range_m: float | None = Field(description="null when none was set (never 0)")
    sample_period_s: float
    crc32: Crc32
    parameters: list[ParameterValue]
    pushed_at: str
    verified_at: str | None


class LostVerification(BaseModel):
    """A verification that stopped being true: which set, when, and why."""

    push_id: int
    config_id: int | None
    config_name: str | None
    config_revision: int | None
    crc32: Crc32
    verified_at: str
    voided_at: str
    void_reason: str


class DeviceStatus(BaseModel):
    url: str | None
    emulated: bool
    connected: bool
    error: str | None = Field(description="why the unit does not answer")
    info: DeviceInfoOut | None
    active_crc32: Crc32 | None = Field(description="null when nothing is active or no unit")
    verified: bool = Field(
        description="the unit answers, holds exactly the verified set, "
        "and nothing changed since its verification"
    )
    holds: Holds | None
    void_reason: str | None = Field(description="why the held set is not (or no longer) valid")
    lost_verification: LostVerification | None = Field(
        description="the last verification that stopped being true (null while the set the "
        "server records as held is verified, even if the unit is busy or silent for a "
        "moment): a page opened later still says what was verified, and why it no longer holds"
    )
    seen_at: str | None = Field(description="the last HELLO answer, ISO-8601 UTC")


class UnitCandidate(BaseModel):
    url: str | None = Field(description="null: the embedded emulator")
    kind: Literal["emulator", "serial", "mdns", "current"]
    description: str
    answered: bool = Field(description="it answered HELLO (a listed serial port is not asked)")
    board: str | None
    error: str | None


class UnitsOut(BaseModel):
    current: str | None = Field(description="the URL the server uses now")
    emulated: bool
    units: list[UnitCandidate]
    notes: list[str] = Field(description="what was not searched, and why")


class PhoneLinkOut(BaseModel):
    address: str
    url: str = Field(description="the dashboard at this address (with the generated token)")
    token_included: bool


class ConnectOut(BaseModel):
    links: list[PhoneLinkOut] = Field(description="empty when bound to loopback")
    note: str


class ReadbackRow(BaseModel):
    name: str
    meaning: str = Field(description="what the parameter is, in words (device.spec)")
    table: str | None = TABLE_FIELD
    unit: str
    sent: float
    read: float
    exact: bool


class TableReadback(BaseModel):
    """A curve as the unit read it back: its points, the CRC32 of its parameters' bytes
    (count and columns, in the block's order), whether all of them read back exact."""

    name: str = Field(description="thrust_curve or drag_curve")
    points: int
    crc32: Crc32
    exact: bool


class PushOut(BaseModel):
    committed: bool = Field(description="every read-back exact and the CRC32 active")
    active_crc32: Crc32
    push_id: int
    config_id: int | None
    config_state: ConfigState | None
    pitch_rad: float
    pitch_deg: float
    readback: list[ReadbackRow] = Field(description="every parameter, the curves' entries too")
    tables: list[TableReadback] = Field(description="each curve's read-back, in one line")


class DiffRow(BaseModel):
    name: str
    meaning: str = Field(description="what the parameter is, in words (device.spec)")
    table: str | None = TABLE_FIELD
    unit: str
    holds: float | None = Field(description="null when the unit's set is unknown")
    write: float
    changed: bool


class PushPreview(BaseModel):
    """What a push would change on the unit, before anything is written."""

    active_crc32: Crc32 | None
    holds: Holds | None
    holds_known: bool
    holds_reason: str | None
    crc32: Crc32 = Field(description="the block that would be written")
    pitch_rad: float
    pitch_deg: float
    changes: int
    parameters: list[DiffRow]


class Comparison(BaseModel):
    """The unit's stream of its active set against the model, sample by sample."""

    ok: bool
    max_deviation_m: float
    samples: int
    landing_range_m: float
    model_range_m: float
    wind_model: WindModel = Field(description="the rocket's, of the configuration compared")
    reference_wind_model: WindModel = Field(description="the wind model both RMs flew")
    tolerance_m: float
    streamed_crc32: Crc32


class VerifyOut(Comparison):
    active_crc32: Crc32
    push_id: int | None = None
    config_id: int | None = None
    verified_at: str | None = None
    void_reason: str | None = Field(None, description="why it is not verified despite a match")


class SelfTestOut(VerifyOut):
    # (a model's field, widened: pydantic answers it as declared here; to mypy an
    # attribute a subclass may not widen)
    active_crc32: Crc32 | None = Field(  # type: ignore[assignment]
        description="null when the unit's set is unknown"
    )
    restored: bool = Field(description="the set held before is back on the unit")


# -- the launch record ---------------------------------------------------------


class Verification(Comparison):
    restored: str | None = Field(None, description="set when restored after a HIL run")


class UnitIdentity(BaseModel):
    board: str
    firmware_version: str
    protocol_version: int
    table_crc32: Crc32
    configured: bool
    active_crc32: Crc32 | None
    activations: int | None = Field(
        None, description="the unit's count of sets made active, after this push"
    )


class RecordTable(BaseModel):
    """A curve of the pushed block in one line: its points and the CRC32 of its
    parameters' bytes (count and columns, in the block's order, the unused entries
    too), and the values of its points only (not the table's padding)."""

    name: str = Field(description="thrust_curve, drag_curve or reference_wind_profile")
    points: int
    crc32: Crc32
    columns: dict[str, list[float]] = Field(description="each column's values, its points")


class LaunchRecord(BaseModel):
    """One document for the launch log: a verified configuration and its unit."""

    generated_at: str
    server_version: str
    config: ConfigOut
    pitch_rad: float
    pitch_deg: float
    parameters: list[ParameterValue]
    tables: list[RecordTable] = Field(description="each curve of `parameters`, in one line")
    crc32: Crc32
    unit: UnitIdentity
    device_url: str | None
    verification: Verification
    pushed_at: str
    pushed_revision: int = Field(
        description="the revision pushed and verified: before config.revision when the edits "
        "since left the unit's block as it was (the same CRC32)"
    )
    verified_at: str
