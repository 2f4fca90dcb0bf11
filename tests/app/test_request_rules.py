"""A request that breaks two of its rules is told the one it was told before the shared
fields moved into one model: each request applies the form-factor rule where it did."""

import pytest
from pydantic import ValidationError

from app.errors import describe_validation_error
from app.schemas import FlightRequest, LaunchInputs, PitchRequest


@pytest.mark.parametrize(
    ("model", "body", "first"),
    [
        (LaunchInputs, {"wind_mps": 5.0, "drag_form_factor": 2.0}, "pitch_rad or range_m"),
        (
            LaunchInputs,
            {"range_m": 9000.0, "target_range_m": 9000.0, "drag_form_factor": 2.0},
            "target_range_m: only with pitch_rad",
        ),
        (LaunchInputs, {"pitch_rad": 0.7, "drag_form_factor": 2.0}, "drag_form_factor: only"),
        (
            FlightRequest,
            {"pitch_rad": 0.7, "range_m": 9000.0, "drag_form_factor": 2.0},
            "pitch_rad, range_m: give one",
        ),
        (FlightRequest, {"drag_form_factor": 2.0}, "drag_form_factor: only"),
        (PitchRequest, {"range_m": 9000.0, "drag_form_factor": 2.0}, "drag_form_factor: only"),
        (PitchRequest, {"range_m": 9000.0}, "wind_mps: required"),
    ],
)
def test_the_first_rule_broken_is_the_one_named(model, body, first):
    with pytest.raises(ValidationError) as refused:
        model(**body)
    assert describe_validation_error(refused.value).startswith(first)
