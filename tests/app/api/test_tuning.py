"""/api/v1/tuning: a tuning as a background study like Monte Carlo — its
result and map, the same numbers as the sim's tuner, progress, cancel, bounds, kept
apart from the Monte Carlo studies, aborted on a restart — and its gains applied to a
configuration (a verified one becomes a draft)."""

from __future__ import annotations

import time

import pytest
from fastapi.testclient import TestClient

from app.main import create_app
from sim import FlightConfig
from sim.montecarlo import Dispersion
from sim.tuning import SearchSpace, tune

from .conftest import edit, wait_until_done

LAUNCH = {"pitch_rad": 0.785, "reference_wind_mps": 10.0}
SEARCH = {"gain_points": 3, "time_constant_points": 2, "candidates": 8}
# (the coarsest loop period: a candidate's cost is its steps, whatever the cases)
SMALL = {**LAUNCH, "dispersion": {"flights": 200, "seed": 5, "period_s": 0.1}, "search": SEARCH}


def wait_for(client, study_id):
    return wait_until_done(client, f"/api/v1/tuning/{study_id}")


@pytest.mark.slow
def test_a_tuning_runs_in_the_background_with_the_tuners_numbers(client):
    r = client.post("/api/v1/tuning", json=SMALL)
    assert r.status_code == 202, r.text
    assert r.json()["url"].endswith(f"/api/v1/tuning/{r.json()['id']}")
    study = wait_for(client, r.json()["id"])
    assert study["status"] == "finished" and study["progress"] == 1.0, study
    assert study["kind"] == "tuning" and study["request"]["objective"] == "p95_abs"
    assert study["request"]["search"]["candidates"] == 8
    result = study["result"]
    config = FlightConfig(pitch_rad=0.785, wind_mps=10.0, reference_wind_mps=10.0, correction=True)
    here = tune(config, Dispersion(**SMALL["dispersion"]), "p95_abs", SearchSpace(**SEARCH))
    assert result["objective_m"] == here.objective_m
    assert result["baseline_objective_m"] == here.baseline_objective_m
    assert result["tuned_loop"] == here.loop().model_dump()
    assert len(result["map_objective_m"]) == 3 and len(result["candidates"]) <= 8
    # kept apart from the Monte Carlo studies
    assert [s["id"] for s in client.get("/api/v1/tuning").json()] == [study["id"]]
    assert client.get("/api/v1/montecarlo").json() == []
    assert client.get(f"/api/v1/montecarlo/{study['id']}").status_code == 404
    assert client.delete(f"/api/v1/montecarlo/{study['id']}").status_code == 404


@pytest.mark.slow
def test_a_monte_carlo_of_the_tuned_loop_re_finds_its_objective(client):
    study = wait_for(client, client.post("/api/v1/tuning", json=SMALL).json()["id"])
    loop = study["result"]["tuned_loop"]
    check = client.post(
        "/api/v1/montecarlo", json={**LAUNCH, **loop, "dispersion": SMALL["dispersion"]}
    )
    mc = wait_until_done(client, f"/api/v1/montecarlo/{check.json()['id']}")
    assert mc["result"]["corrected"]["p95_abs_m"] == study["result"]["objective_m"]
    assert mc["request"]["loop"] == loop


def test_a_tuning_can_be_cancelled_and_shows_its_progress(client):
    big = {**LAUNCH, "dispersion": {"flights": 5_000, "seed": 1}}
    study_id = client.post("/api/v1/tuning", json=big).json()["id"]
    seen = 0.0
    deadline = time.monotonic() + 60
    while seen == 0.0 and time.monotonic() < deadline:
        time.sleep(0.2)
        seen = client.get(f"/api/v1/tuning/{study_id}").json()["progress"]
    assert 0.0 < seen < 1.0
    assert client.delete(f"/api/v1/tuning/{study_id}").status_code == 202
    study = wait_for(client, study_id)
    assert study["status"] == "cancelled" and study["result"] is None


def test_bad_searches_are_one_line_422s(client):
    cases = [
        ({"search": {"candidates": 5}}, "search: candidates: must be at least 37 (the"),
        (
            {"search": {"gain_min_rad_per_m": 0}},
            "search.gain_min_rad_per_m: must be in (0, 1] rad/m (got 0)",
        ),
        ({"objective": "mean"}, "objective: input should be"),
        (
            {
                "search": {
                    "gain_points": 3,
                    "time_constant_points": 2,
                    "candidates": 7,
                    "gain_max_rad_per_m": 1e-7,
                }
            },
            "search: gain_max_rad_per_m: must be above",
        ),
    ]
    for extra, message in cases:
        r = client.post("/api/v1/tuning", json={**SMALL, **extra})
        assert r.status_code == 422, r.text
        assert message.lower() in r.json()["detail"].lower() and "\n" not in r.json()["detail"]
    assert client.get("/api/v1/tuning").json() == []  # nothing started


@pytest.mark.slow
def test_the_server_caps_the_work_of_a_tuning(tmp_path):
    from app.settings import Settings

    settings = Settings(database_url=f"sqlite:///{tmp_path}/db", max_tuning_flights=10_000)
    with TestClient(create_app(settings)) as c:
        r = c.post("/api/v1/tuning", json={**LAUNCH, "dispersion": {"flights": 200}})
        assert r.status_code == 422
        assert r.json()["detail"] == (
            "dispersion.flights: at most 163 for 60 candidates on this server "
            "(OCS_MAX_TUNING_FLIGHTS: cases x (candidates + 1) at most 10,000), got 200"
        )
        ok = c.post("/api/v1/tuning", json=SMALL)  # 200 x (8 + 1): within
        assert ok.status_code == 202
        wait_for(c, ok.json()["id"])
    tiny = Settings(database_url=f"sqlite:///{tmp_path}/db2", max_tuning_flights=500)
    with TestClient(create_app(tiny)) as c:  # not even one case each for 600 candidates
        r = c.post("/api/v1/tuning", json={**LAUNCH, "search": {"candidates": 600}})
        assert r.status_code == 422
        assert r.json()["detail"] == (
            "search.candidates: at most 499 on this server (OCS_MAX_TUNING_FLIGHTS 500), got 600"
        )


def test_a_dispersion_given_in_part_keeps_the_tunings_default_cases(client):
    r = client.post(
        "/api/v1/tuning",
        json={**LAUNCH, "dispersion": {"seed": 3}, "search": {**SEARCH, "candidates": 7}},
    )
    study = client.get(f"/api/v1/tuning/{r.json()['id']}").json()
    assert study["request"]["dispersion"]["flights"] == 2_000  # sim.tuning.DEFAULT_FLIGHTS
    client.delete(f"/api/v1/tuning/{study['id']}")


@pytest.mark.slow
def test_the_record_keeps_the_chunks_the_server_flew(client):
    body = {**SMALL, "dispersion": {**SMALL["dispersion"], "chunk_flights": 50_000}}
    study = wait_for(client, client.post("/api/v1/tuning", json=body).json()["id"])
    assert study["request"]["dispersion"]["chunk_flights"] == 2_500  # what the draws used
    assert (
        study["result"]["objective_m"]
        == wait_for(client, client.post("/api/v1/tuning", json=SMALL).json()["id"])["result"][
            "objective_m"
        ]
    )  # 200 cases: one chunk either way


def test_an_interrupted_tuning_is_aborted_on_restart(settings):
    with TestClient(create_app(settings)) as c:
        request = {
            **LAUNCH,
            "config_id": None,
            "range_m": None,
            "dispersion": {"flights": 200},
            "objective": "p95_abs",
            "search": SearchSpace().model_dump(),
        }
        c.app.state.db.create_study("tuning", request)  # as a killed server leaves it
    with TestClient(create_app(settings)) as c:
        assert [s["status"] for s in c.get("/api/v1/tuning").json()] == ["aborted"]


@pytest.mark.slow
def test_the_tuned_gains_applied_to_a_configuration_make_it_a_draft(client):
    body = {"name": "tuned", "range_m": 11_000.0, "wind_mps": 12.0, "reference_wind_mps": 10.0}
    config = client.post("/api/v1/configs", json=body).json()
    body_tuning = {"config_id": config["id"], "dispersion": SMALL["dispersion"], "search": SEARCH}
    study = wait_for(client, client.post("/api/v1/tuning", json=body_tuning).json()["id"])
    assert study["config_id"] == config["id"] and study["status"] == "finished"
    loop = study["result"]["tuned_loop"]
    updated = edit(client, config["id"], {**body, **loop})
    assert updated.status_code == 200, updated.text
    assert updated.json()["derived"]["loop"] == loop and updated.json()["state"] == "draft"


def test_the_apis_objectives_are_the_tuners():
    from typing import get_args

    from app.responses import Objective
    from sim.montecarlo import OBJECTIVES

    assert list(get_args(Objective)) == list(OBJECTIVES)
