import math

import pytest

from sim import FlightConfig, Vehicle, simulate, solve_pitch

from .problems import assert_at_fields


def test_vehicle_is_the_default(client):
    assert Vehicle.model_validate(client.get("/api/v1/vehicle").json()) == Vehicle()


def test_simulate_has_the_cli_fields_and_a_decimated_trajectory(client):
    body = {"pitch_rad": 0.785, "wind_mps": 22.0, "reference_wind_mps": 10.0, "correction": True}
    data = client.post("/api/v1/simulate", json=body).json()
    expected = simulate(FlightConfig(**body)).summary()
    for key in (
        "range_m",
        "flight_time_s",
        "apogee_m",
        "max_speed_mps",
        "pitch_rad",
        "wind_mps",
        "reference_wind_mps",
        "correction",
        "drag_coefficient",
    ):
        assert data[key] == pytest.approx(expected[key]), key
    trajectory = data["trajectory"]
    assert set(trajectory) >= {
        "t",
        "x",
        "y",
        "x_reference",
        "y_reference",
        "f_rocket",
        "f_reference",
        "delta",
        "alpha",
    }
    assert 100 < len(trajectory["t"]) <= 600
    assert trajectory["x"][-1] == pytest.approx(data["range_m"])


def test_simulate_from_a_target_range_solves_the_pitch_in_the_reference_wind(client):
    body = {"range_m": 11_000.0, "wind_mps": 16.0, "reference_wind_mps": 10.0}
    data = client.post("/api/v1/simulate", json=body).json()
    assert data["pitch_rad"] == pytest.approx(solve_pitch(11_000.0, 10.0).pitch_rad)
    assert data["target_range_m"] == 11_000.0
    assert data["range_error_m"] == pytest.approx(data["range_m"] - 11_000.0)


def test_pitch_is_the_cli_answer(client):
    data = client.post("/api/v1/pitch", json={"range_m": 11_000.0, "wind_mps": 10.0}).json()
    assert data["range_m"] == pytest.approx(11_000.0, abs=1.0)
    assert data["pitch_deg"] == pytest.approx(math.degrees(data["pitch_rad"]))


@pytest.mark.parametrize(
    ("path", "body", "fields", "message"),
    [
        ("/api/v1/simulate", {"wind_mps": 45}, ["wind_mps"], "must be in [-30, 30] m/s (got 45)"),
        (
            "/api/v1/simulate",
            {"pitch_rad": 2.0},
            ["pitch_rad"],
            "must be in [0.017453292519943295, 1.4835298641951802] rad (got 2.0)",
        ),
        (
            "/api/v1/simulate",
            {"pitch_rad": 0.5, "range_m": 9000},
            ["pitch_rad", "range_m"],
            "give one of them, not both",
        ),
        (
            "/api/v1/simulate",
            {"wind_mps": "strong"},
            ["wind_mps"],
            "input should be a valid number",
        ),
        ("/api/v1/simulate", {"gust": 3}, ["gust"], "unknown field"),
        (
            "/api/v1/pitch",
            {"range_m": -5, "wind_mps": 0},
            ["range_m"],
            "must be in [100, 100 000] m (got -5)",
        ),
        ("/api/v1/pitch", {"range_m": 9000}, ["wind_mps"], "required"),
    ],
)
def test_bad_bodies_are_422_naming_the_field(client, path, body, fields, message):
    """The one line names each field; `errors` puts the message at each field, without
    its name (the page writes it under the field, in its own words)."""
    r = client.post(path, json=body)
    assert r.status_code == 422
    assert f"{', '.join(fields)}: {message}" in r.json()["detail"]
    errors = r.json()["errors"]
    assert [e["field"] for e in errors] == fields
    assert all(e["message"].startswith(message) for e in errors), errors


def test_unreachable_range_is_422_with_the_maximum(client):
    r = client.post("/api/v1/pitch", json={"range_m": 40_000.0, "wind_mps": 10.0})
    assert r.status_code == 422
    assert "beyond reach" in r.json()["detail"] and "11746 m at 0.7642 rad" in r.json()["detail"]
    assert_at_fields(r, "range_m: 40000 m is beyond reach in a 10 m/s wind")


@pytest.mark.parametrize(
    ("body", "message"),
    [
        ({"range_m": 40_000.0, "wind_mps": 10.0}, "range_m: 40000 m is beyond reach"),
        # gamma0 is solved in the reference model's wind: that is the field at fault
        (
            {
                "range_m": 9_000.0,
                "wind_mps": 5.0,
                "reference_wind_mps": -30.0,
                "wind_model": "relative",
            },
            "reference_wind_mps: no launch angle flies downrange",
        ),
        (
            {"range_m": 9_000.0, "wind_mps": -30.0, "wind_model": "relative"},
            "wind_mps: no launch angle flies downrange",
        ),
    ],
)
def test_a_configuration_out_of_reach_is_refused_at_the_field_at_fault(client, body, message):
    r = client.post("/api/v1/configs", json={"name": "out of reach", **body})
    assert r.status_code == 422, r.text
    assert r.json()["detail"].startswith(message)
    assert_at_fields(r, message)


def test_a_stated_target_gives_the_error_when_the_pitch_is_given(client):
    body = {"pitch_rad": 0.6, "target_range_m": 10_000.0, "wind_mps": 10.0}
    data = client.post("/api/v1/simulate", json=body).json()
    assert data["target_range_m"] == 10_000.0
    assert data["range_error_m"] == pytest.approx(data["range_m"] - 10_000.0)


def test_table2_is_the_cli_document(client):
    data = client.get("/api/v1/table2").json()
    assert (data["reference_wind_mps"], data["pitch_rad"]) == (10.0, 0.785)
    assert [r["wind_deviation_mps"] for r in data["rows"]] == [-12, -9, -6, -3, 0, 3, 6, 9, 12]
    assert all(abs(r["corrected_m"] - r["paper_corrected_m"]) <= 50 for r in data["rows"])


def test_either_wind_model_is_flown_and_said(client):
    body = {
        "pitch_rad": 0.785,
        "wind_mps": 22.0,
        "reference_wind_mps": 10.0,
        "correction": True,
        "wind_model": "relative",
        "reference_wind_model": "study",
    }
    data = client.post("/api/v1/simulate", json=body).json()
    expected = simulate(FlightConfig(**body))
    assert data["range_m"] == pytest.approx(expected.range_m)
    assert data["reference_range_m"] == pytest.approx(expected.reference_range_m)
    assert (data["wind_model"], data["reference_wind_model"]) == ("relative", "study")
    # The reference model's wind model defaults to the rocket's.
    data = client.post("/api/v1/simulate", json={"wind_model": "relative"}).json()
    assert (data["wind_model"], data["reference_wind_model"]) == ("relative", "relative")
    pitch = client.post(
        "/api/v1/pitch", json={"range_m": 11_000.0, "wind_mps": 10.0, "wind_model": "relative"}
    ).json()
    assert (pitch["wind_model"], pitch["reference_wind_model"]) == ("relative", "relative")
    assert pitch["pitch_rad"] == pytest.approx(
        solve_pitch(11_000.0, 10.0, wind_model="relative").pitch_rad
    )
    # gamma0 is the reference model's: solved under its wind model, both said.
    body = {
        "range_m": 11_000.0,
        "wind_mps": 10.0,
        "wind_model": "relative",
        "reference_wind_model": "study",
    }
    mixed = client.post("/api/v1/pitch", json=body).json()
    assert (mixed["wind_model"], mixed["reference_wind_model"]) == ("relative", "study")
    assert mixed["pitch_rad"] == pytest.approx(solve_pitch(11_000.0, 10.0).pitch_rad)


@pytest.mark.parametrize(
    ("path", "field"),
    [
        ("/api/v1/simulate", "wind_model"),
        ("/api/v1/simulate", "reference_wind_model"),
        ("/api/v1/pitch", "wind_model"),
    ],
)
def test_an_unknown_wind_model_is_422_naming_the_field(client, path, field):
    body = {"range_m": 11_000.0, "wind_mps": 10.0, field: "weathercock"}
    r = client.post(path, json=body)
    assert r.status_code == 422
    assert (
        r.json()["detail"].startswith(f"{field}: ")
        and "'study' or 'relative'" in r.json()["detail"]
    )


def test_a_charge_temperature_the_motor_cannot_burn_at_is_a_422_naming_it(tmp_path):
    from fastapi.testclient import TestClient

    from app.main import create_app
    from app.settings import Settings

    (tmp_path / "hot.toml").write_text("charge_temperature_coefficient_per_k = 0.01\n")
    settings = Settings(
        database_url=f"sqlite:///{tmp_path}/ocs.sqlite3",
        device_url=None,
        vehicle_file=tmp_path / "hot.toml",
    )
    with TestClient(create_app(settings)) as c:
        launch = {"range_m": 9e3, "wind_mps": 5.0}
        for path, body in (
            ("/api/v1/simulate", {}),
            ("/api/v1/pitch", launch),
            ("/api/v1/configs", {"name": "hot", **launch}),
        ):
            r = c.post(path, json={**body, "charge_temperature_c": 80.0})
            assert r.status_code == 422, (path, r.text)
            assert r.json()["detail"].startswith(
                "charge_temperature_c: 80 °C makes the motor burn 1.65 times as fast"
            )
