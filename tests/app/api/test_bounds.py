"""The API refuses what no launch can have, with sim.bounds' limits, and takes no
bool for a number: one 422 naming the field, nothing stored or started."""

import math

import pytest

from sim import bounds

LAUNCH = {"name": "A", "pitch_rad": 0.785, "wind_mps": 10.0}

# (field, value, what the one-line message must hold)
IMPLAUSIBLE = [
    (
        "pitch_rad",
        1e-300,
        "pitch_rad: must be in [0.017453292519943295, 1.4835298641951802] rad (got",
    ),
    (
        "pitch_rad",
        math.radians(86),
        "pitch_rad: must be in [0.017453292519943295, 1.4835298641951802] rad (got",
    ),
    ("range_m", 99.0, "range_m: must be in [100, 100 000] m (got 99.0)"),
    ("range_m", 100_001.0, "range_m: must be in [100, 100 000] m (got 100001.0)"),
    ("wind_mps", -30.5, "wind_mps: must be in [-30, 30] m/s (got -30.5)"),
    ("reference_wind_mps", 31.0, "reference_wind_mps: must be in [-30, 30] m/s (got 31.0)"),
    ("sample_period_s", 0.0005, "sample_period_s: must be in [0.001, 0.1] s (got 0.0005)"),
    ("sample_period_s", 0.2, "sample_period_s: must be in [0.001, 0.1] s (got 0.2)"),
]
NOT_A_NUMBER = [
    ("pitch_rad", True, "pitch_rad: input should be a valid number"),
    ("wind_mps", False, "wind_mps: input should be a valid number"),
    ("wind_mps", "10", "wind_mps: input should be a valid number"),
    ("sample_period_s", True, "sample_period_s: input should be a valid number"),
    ("correction", 1, "correction: input should be a valid boolean"),
    ("correction", "true", "correction: input should be a valid boolean"),
]


def _body(field, value):
    body = {**LAUNCH, field: value}
    if field == "range_m":
        del body["pitch_rad"]
    return body


@pytest.mark.parametrize(("field", "value", "message"), IMPLAUSIBLE + NOT_A_NUMBER)
def test_a_configuration_outside_the_bounds_is_refused_and_not_stored(
    client, field, value, message
):
    r = client.post("/api/v1/configs", json=_body(field, value))
    assert r.status_code == 422, r.text
    assert r.json()["detail"].startswith(message), r.json()["detail"]
    assert client.get("/api/v1/configs").json() == []


@pytest.mark.parametrize(("field", "value", "message"), IMPLAUSIBLE[:2] + NOT_A_NUMBER[:2])
def test_every_flying_route_shares_the_bounds(client, field, value, message):
    launch = {k: v for k, v in _body(field, value).items() if k != "name"}
    study = {"pitch_rad": 0.785, "reference_wind_mps": 10.0}
    study["pitch_rad" if field == "pitch_rad" else "reference_wind_mps"] = value
    for path, body in (
        ("/api/v1/simulate", launch),
        ("/api/v1/runs", launch),
        ("/api/v1/device/push/preview", launch),
        ("/api/v1/montecarlo", study),
    ):
        r = client.post(path, json=body)
        assert r.status_code == 422, (path, r.text)
        named = field if path != "/api/v1/montecarlo" or field == "pitch_rad" else "reference_"
        assert r.json()["detail"].startswith(named), (path, r.text)
    assert client.get("/api/v1/runs").json() == []
    assert client.get("/api/v1/montecarlo").json() == []


def test_the_bounds_ends_are_accepted(client):
    low, high = bounds.PITCH_RAD.low, bounds.PITCH_RAD.high
    for i, pitch in enumerate((low, high)):
        r = client.post("/api/v1/configs", json={**LAUNCH, "name": f"edge {i}", "pitch_rad": pitch})
        assert r.status_code == 201, r.text
    r = client.post("/api/v1/pitch", json={"range_m": 100.0, "wind_mps": 0.0})
    assert r.status_code == 200 and r.json()["pitch_rad"] > low


def test_a_study_takes_no_bool_for_a_count(client):
    body = {"pitch_rad": 0.785, "reference_wind_mps": 10.0, "dispersion": {"flights": True}}
    r = client.post("/api/v1/montecarlo", json=body)
    assert r.status_code == 422
    assert r.json()["detail"].startswith("dispersion.flights: input should be a valid integer")


def test_a_printed_bound_is_accepted_as_printed(client):
    """The limit an error prints is the one the check uses: the value typed from it
    is accepted (85 degrees printed 1.48353 was refused as beyond 1.48353)."""
    high = client.post("/api/v1/simulate", json={"pitch_rad": 2.0, "wind_mps": 5.0})
    assert high.status_code == 422
    printed = high.json()["detail"].split(", ")[1].split("]")[0]  # [low, high] rad
    again = client.post("/api/v1/simulate", json={"pitch_rad": float(printed), "wind_mps": 5.0})
    assert again.status_code == 200, again.json()
