"""Request and response bodies of the REST API."""

from __future__ import annotations

import math
from typing import Annotated, Any

from pydantic import BaseModel, ConfigDict, Field, model_validator

from sim.config import DEFAULT_PITCH_RAD, MAX_WIND_MPS

Wind = Annotated[float, Field(ge=-MAX_WIND_MPS, le=MAX_WIND_MPS, description="m/s, > 0 headwind")]
MAX_RANGE_M = 100_000.0


class FlightRequest(BaseModel):
    """A flight: the launch angle directly, or a target range to solve it from."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)

    pitch_rad: float | None = Field(None, gt=0, lt=math.pi / 2, description="gamma0, rad")
    range_m: float | None = Field(
        None, gt=0, le=MAX_RANGE_M, description="target range, m: gamma0 is solved from it"
    )
    target_range_m: float | None = Field(
        None, gt=0, le=MAX_RANGE_M, description="with pitch_rad: the range aimed at, m"
    )
    wind_mps: Wind = 10.0
    reference_wind_mps: Wind | None = Field(None, description="the RM's wind; default: wind_mps")
    correction: bool = False

    @model_validator(mode="after")
    def _one_way_to_the_angle(self) -> FlightRequest:
        if self.pitch_rad is not None and self.range_m is not None:
            raise ValueError("give pitch_rad or range_m, not both")
        return self

    @property
    def target(self) -> float | None:
        """The range aimed at: the one gamma0 was solved from, or the one stated."""
        return self.range_m if self.range_m is not None else self.target_range_m

    @property
    def effective_reference_wind_mps(self) -> float:
        return self.wind_mps if self.reference_wind_mps is None else self.reference_wind_mps


class PitchRequest(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)

    range_m: float = Field(gt=0, le=MAX_RANGE_M, description="target range, m")
    wind_mps: Wind


class ConfigIn(FlightRequest):
    name: str = Field(min_length=1, max_length=100)
    notes: str = Field("", max_length=2_000)


class ConfigOut(ConfigIn):
    id: int
    created_at: str
    updated_at: str


class RunIn(FlightRequest):
    config_id: int | None = Field(None, ge=1, le=2**63 - 1, description="a saved configuration")
    hil: bool = Field(False, description="the device's reference model in the loop (lockstep)")

    @model_validator(mode="after")
    def _hil_needs_the_loop(self) -> RunIn:
        if self.hil and not self.correction and self.config_id is None:
            raise ValueError("hil: a hardware-in-the-loop run needs correction on")
        return self


class RunStarted(BaseModel):
    id: int
    status: str
    url: str


class Run(BaseModel):
    id: int
    status: str = Field(description="running, finished, failed or aborted")
    request: dict[str, Any]
    summary: dict[str, Any] | None
    error: str | None
    created_at: str
    finished_at: str | None
    series: dict[str, list[float]] | None = None


class DevicePushIn(FlightRequest):
    sample_period_s: float = Field(0.01, ge=0.001, le=0.1)


def default_pitch() -> float:
    return DEFAULT_PITCH_RAD


class ValidationProblem(BaseModel):
    loc: list[str | int]
    msg: str
    type: str


class ErrorBody(BaseModel):
    """Every error answer: one line naming the field or the reason."""

    detail: str
    errors: list[ValidationProblem] | None = Field(None, description="422 only: every problem")


ERROR_RESPONSES: dict[int | str, dict[str, Any]] = {
    code: {"model": ErrorBody, "description": text}
    for code, text in (
        (401, "token required (the server is bound to the network)"),
        (404, "no such configuration or run"),
        (409, "conflict: a duplicate name, or the device refused"),
        (422, "invalid input: the message names the field and what is allowed"),
        (503, "the device is absent or the link failed"),
        (504, "the device did not answer in time"),
    )
}
