"""The weather through the API: the site's air and the wind profiles on
/simulate, /pitch, configurations, runs, pushes, verify and Monte Carlo studies; the
files as JSON text fields; every bad input a 422 naming the field, file and line."""

from __future__ import annotations

import pytest

from app.resources import EXAMPLES_DIR as EXAMPLES
from sim import FlightConfig, Site, WindProfile, simulate, solve_pitch

from .conftest import wait_for_run, wait_until_done
from .problems import assert_at_fields

FORECAST = {"filename": "wind-forecast.csv", "text": (EXAMPLES / "wind-forecast.csv").read_text()}
MEASURED = {
    "filename": "measured.csv",
    "text": "altitude_m,wind_mps\n0,9\n800,14\n2500,17\n4000,15\n",
}
SITE = {"site_altitude_m": 2_500.0, "ground_temperature_c": 35.0, "ground_pressure_hpa": 765.0}
FORECAST_PROFILE = WindProfile(
    altitudes_m=(0, 300, 1000, 2000, 3000, 4500), winds_mps=(6, 8, 11, 13, 14, 12)
)


def test_simulate_flies_the_site_and_both_profiles(client):
    body = {
        **SITE,
        "wind_profile_file": MEASURED,
        "reference_wind_profile_file": FORECAST,
        "correction": True,
    }
    r = client.post("/api/v1/simulate", json=body)
    assert r.status_code == 200, r.text
    out = r.json()
    assert (out["site_altitude_m"], out["ground_temperature_c"], out["ground_pressure_hpa"]) == (
        2500.0,
        35.0,
        765.0,
    )
    assert out["wind_mps"] is None and out["wind_profile"][1] == [9.0, 14.0, 17.0, 15.0]
    assert out["reference_wind_profile"][1] == list(FORECAST_PROFILE.winds_mps)
    measured = WindProfile(altitudes_m=(0, 800, 2500, 4000), winds_mps=(9, 14, 17, 15))
    expected = simulate(
        FlightConfig(
            site=Site(**SITE),
            wind_profile=measured,
            reference_wind_profile=FORECAST_PROFILE,
            correction=True,
        )
    )
    assert out["range_m"] == expected.range_m
    standard = client.post("/api/v1/simulate", json={}).json()
    assert standard["site_altitude_m"] == 0.0 and standard["ground_pressure_hpa"] == 1013.25


def test_pitch_is_solved_in_the_forecast_and_the_sites_air(client):
    r = client.post(
        "/api/v1/pitch", json={"range_m": 11_000.0, **SITE, "reference_wind_profile_file": FORECAST}
    )
    assert r.status_code == 200, r.text
    expected = solve_pitch(11_000.0, None, site=Site(**SITE), wind_profile=FORECAST_PROFILE)
    assert r.json()["pitch_rad"] == pytest.approx(expected.pitch_rad, abs=1e-12)
    assert r.json()["wind_mps"] is None and r.json()["site_altitude_m"] == 2500.0


@pytest.mark.slow
def test_a_configuration_keeps_its_weather_and_the_unit_flies_it(client):
    body = {
        "name": "hot high site",
        "range_m": 11_000.0,
        "wind_mps": 8.0,
        "reference_wind_profile_file": FORECAST,
        **SITE,
        "correction": True,
    }
    r = client.post("/api/v1/configs", json=body)
    assert r.status_code == 201, r.text
    config = r.json()
    assert config["reference_wind_profile_file"] == FORECAST and config["site_altitude_m"] == 2500
    derived = config["derived"]
    assert derived["reference_wind_mps"] is None and derived["ground_pressure_hpa"] == 765.0
    rows = {p["name"]: p for p in derived["parameters"]}
    assert rows["wind_points"]["value"] == 6.0 and rows["wind_mps[2]"]["value"] == 11.0
    assert rows["wind_mps[2]"]["table"] == "reference_wind_profile"
    assert rows["site_altitude_m"]["value"] == 2500.0
    pushed = client.post("/api/v1/device/push", json={"config_id": config["id"]}).json()
    assert pushed["committed"] is True
    tables = {t["name"]: t for t in pushed["tables"]}
    assert tables["reference_wind_profile"]["points"] == 6
    assert tables["reference_wind_profile"]["exact"]
    verified = client.post("/api/v1/device/verify", json={}).json()
    assert verified["ok"] is True and verified["max_deviation_m"] <= 0.1
    holds = client.get("/api/v1/device").json()["holds"]
    assert holds["reference_wind_mps"] is None
    run = client.post("/api/v1/runs", json={"config_id": config["id"]}).json()
    done = wait_for_run(client, run["id"])
    assert done["status"] == "finished", done
    assert done["summary"]["reference_wind_profile"][1] == list(FORECAST_PROFILE.winds_mps)
    assert done["summary"]["wind_mps"] == 8.0 and done["summary"]["site_altitude_m"] == 2500
    study = client.post(
        "/api/v1/montecarlo",
        json={
            "config_id": config["id"],
            "dispersion": {"flights": 100, "wind_sigma_mps": 1.0, "profile_sigma_mps": 2.0},
        },
    )
    assert study.status_code == 202, study.text
    finished = wait_until_done(client, f"/api/v1/montecarlo/{study.json()['id']}", 120)
    assert finished["status"] == "finished", finished
    assert finished["reference_wind_mps"] is None
    assert finished["request"]["reference_wind_profile"][1] == list(FORECAST_PROFILE.winds_mps)
    assert finished["request"]["dispersion"]["profile_sigma_mps"] == 2.0


def test_a_hil_run_flies_the_rockets_profile(client):
    body = {
        "name": "profile hil",
        "pitch_rad": 0.785,
        "wind_profile_file": MEASURED,
        "correction": True,
        "reference_wind_profile_file": FORECAST,
    }
    r = client.post("/api/v1/configs", json=body)
    assert r.status_code == 201, r.text
    config = r.json()
    r = client.post("/api/v1/runs", json={"config_id": config["id"], "hil": True})
    assert r.status_code == 202, r.text
    run = r.json()
    done = wait_for_run(client, run["id"])
    assert done["status"] == "finished", done
    simulated = wait_for_run(
        client, client.post("/api/v1/runs", json={"config_id": config["id"]}).json()["id"]
    )
    # the sampled loop at 10 ms against the adaptive integrator: within a few metres
    assert done["summary"]["range_m"] == pytest.approx(simulated["summary"]["range_m"], abs=5)


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        (
            {"wind_profile_file": {**MEASURED, "text": "altitude_m,wind_mps\n0,9\n0,10\n"}},
            "wind_profile_file: measured.csv: line 3: altitude 0 m is not above 0 m",
        ),
        (
            {"reference_wind_profile_file": {**FORECAST, "text": "height,wind\n0,9\n"}},
            "reference_wind_profile_file: wind-forecast.csv: line 1: the header must be "
            "altitude_m,wind_mps",
        ),
        (
            {"wind_profile_file": MEASURED, "wind_mps": 10.0},
            "wind_mps, wind_profile_file: give one of them, not both",
        ),
        (
            {"reference_wind_mps": 8.0, "reference_wind_profile_file": FORECAST},
            "reference_wind_mps, reference_wind_profile_file: give one of them, not both",
        ),
        (
            {"site_altitude_m": 3_000.0, "ground_pressure_hpa": 1013.25},
            "ground_pressure_hpa: 1013.25 hPa is not a pressure at 3000 m",
        ),
        ({"site_altitude_m": 9_000.0}, "site_altitude_m: must be in [-500, 5000] m (got 9000.0)"),
        ({"ground_temperature_c": "hot"}, "ground_temperature_c: input should be a valid number"),
    ],
)
def test_bad_weather_is_a_422_naming_the_field(client, changes, message):
    body = {"name": "bad weather", "range_m": 11_000.0, "wind_mps": 10.0, **changes}
    if "wind_profile_file" in changes and "wind_mps" not in changes:
        del body["wind_mps"]
    r = client.post("/api/v1/configs", json=body)
    assert r.status_code == 422 and message in r.json()["detail"], r.text
    assert_at_fields(r, message)
    assert all(c["name"] != "bad weather" for c in client.get("/api/v1/configs").json())
    one_off = {k: v for k, v in body.items() if k != "name"}
    r = client.post("/api/v1/simulate", json=one_off)
    assert r.status_code == 422 and message in r.json()["detail"], r.text


def test_the_rockets_profile_alone_is_the_reference_models_too(client):
    out = client.post("/api/v1/simulate", json={"wind_profile_file": MEASURED}).json()
    assert out["wind_mps"] is None and out["reference_wind_mps"] is None
    assert out["reference_wind_profile"] == out["wind_profile"]
    solved = client.post(
        "/api/v1/simulate", json={"wind_profile_file": MEASURED, "range_m": 9_000.0}
    ).json()
    measured = WindProfile(altitudes_m=(0, 800, 2500, 4000), winds_mps=(9, 14, 17, 15))
    assert solved["pitch_rad"] == pytest.approx(
        solve_pitch(9_000.0, None, wind_profile=measured).pitch_rad, abs=1e-12
    )


@pytest.mark.slow
def test_a_one_off_study_takes_the_site_and_the_forecast(client):
    study = client.post(
        "/api/v1/montecarlo",
        json={
            "pitch_rad": 0.6,
            "reference_wind_profile_file": FORECAST,
            **SITE,
            "dispersion": {"flights": 50, "profile_sigma_mps": 2.0},
        },
    )
    assert study.status_code == 202, study.text
    done = wait_until_done(client, f"/api/v1/montecarlo/{study.json()['id']}", 120)
    assert done["status"] == "finished", done
    request = done["request"]
    assert request["reference_wind_profile"][1] == list(FORECAST_PROFILE.winds_mps)
    assert (request["site_altitude_m"], request["ground_pressure_hpa"]) == (2500.0, 765.0)
    both = client.post(
        "/api/v1/montecarlo",
        json={"pitch_rad": 0.6, "reference_wind_mps": 8.0, "reference_wind_profile_file": FORECAST},
    )
    assert both.status_code == 422 and "not both" in both.json()["detail"]


def test_a_stored_configuration_whose_site_today_refuses_is_a_409(client):
    config = client.post(
        "/api/v1/configs", json={"name": "old site", "pitch_rad": 0.7, "wind_mps": 10.0}
    ).json()
    db = client.app.state.db
    db.set_config_inputs(
        config["id"],
        {
            **db.get_config(config["id"])["inputs"],
            "site_altitude_m": 3_000.0,
            "ground_pressure_hpa": 1013.25,
        },
    )
    r = client.post("/api/v1/runs", json={"config_id": config["id"]})
    assert r.status_code == 409, r.text
    assert (
        "outside today's bounds (ground_pressure_hpa: 1013.25 hPa is not a pressure"
        in (r.json()["detail"])
    )
    assert_at_fields(r, "ground_pressure_hpa: 1013.25 hPa is not a pressure")


def test_a_configurations_loop_is_flown_kept_and_recorded(client):
    """The loop's parameters as fields of a configuration."""
    body = {
        "name": "own loop",
        "pitch_rad": 0.785,
        "wind_mps": 22.0,
        "reference_wind_mps": 10.0,
        "correction": True,
        "gain_rad_per_m": 3e-4,
        "time_constant_s": 0.3,
    }
    config = client.post("/api/v1/configs", json=body).json()
    assert config["gain_rad_per_m"] == 3e-4 and config["alpha_limit_rad"] is None
    assert config["derived"]["loop"] == {
        "gain_rad_per_m": 3e-4,
        "time_constant_s": 0.3,
        "alpha_limit_rad": 0.0873,
    }
    run = wait_for_run(
        client, client.post("/api/v1/runs", json={"config_id": config["id"]}).json()["id"]
    )
    assert run["summary"]["loop"]["gain_rad_per_m"] == 3e-4
    plain = {
        k: v for k, v in body.items() if k not in ("name", "gain_rad_per_m", "time_constant_s")
    }
    default = client.post("/api/v1/simulate", json=plain).json()
    assert abs(run["summary"]["range_m"] - default["range_m"]) > 10.0
    r = client.post("/api/v1/simulate", json={"correction": True, "alpha_limit_rad": 0.5})
    assert (
        r.status_code == 422
        and "alpha_limit_rad: must be in (0, 0.35] rad (got" in r.json()["detail"]
    )


@pytest.mark.slow
def test_a_one_off_study_flies_and_records_the_loop_it_is_given(client):
    study = client.post(
        "/api/v1/montecarlo",
        json={
            "pitch_rad": 0.785,
            "reference_wind_mps": 10.0,
            "gain_rad_per_m": 3e-4,
            "dispersion": {"flights": 50},
        },
    )
    assert study.status_code == 202, study.text
    done = wait_until_done(client, f"/api/v1/montecarlo/{study.json()['id']}", 120)
    assert done["status"] == "finished", done
    assert done["request"]["loop"]["gain_rad_per_m"] == 3e-4
    assert done["result"]["corrected"]["sigma_m"] >= done["result"]["corrected"]["std_m"]
