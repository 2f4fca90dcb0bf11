import gc
import statistics
import time

import psutil
import pytest
from fastapi.testclient import TestClient

from app.main import create_app
from app.settings import Settings
from app.studies import MIN_CHUNK_FLIGHTS

from .conftest import wait_until_done

LAUNCH = {"pitch_rad": 0.785, "reference_wind_mps": 10.0}
# (the coarsest loop period: a chunk's cost is its steps, whatever its cases)
SMALL_DISPERSION = {
    "dispersion": {"flights": 800, "seed": 2, "chunk_flights": 200, "period_s": 0.1}
}
SMALL = {**LAUNCH, **SMALL_DISPERSION}


def wait_for_study(client, study_id):
    return wait_until_done(client, f"/api/v1/montecarlo/{study_id}")


@pytest.mark.slow
def test_a_study_runs_in_the_background_and_stores_its_statistics(client):
    r = client.post("/api/v1/montecarlo", json=SMALL)
    assert r.status_code == 202 and r.json()["pitch_rad"] == 0.785
    study = wait_for_study(client, r.json()["id"])
    assert study["status"] == "finished" and study["progress"] == 1.0
    assert study["pitch_rad"] == 0.785 and study["reference_wind_mps"] == 10.0
    result = study["result"]
    assert result["flights"] == 800
    assert result["corrected"]["std_m"] < 0.2 * result["uncorrected"]["std_m"]
    assert [s["id"] for s in client.get("/api/v1/montecarlo").json()] == [study["id"]]


def test_a_study_can_be_cancelled(client):
    big = {**LAUNCH, "dispersion": {"flights": 20_000, "seed": 1, "chunk_flights": 500}}
    study_id = client.post("/api/v1/montecarlo", json=big).json()["id"]
    time.sleep(0.5)
    assert client.delete(f"/api/v1/montecarlo/{study_id}").status_code == 202
    study = wait_for_study(client, study_id)
    assert study["status"] == "cancelled" and study["progress"] < 1.0


def test_bad_dispersion_is_422(client):
    r = client.post("/api/v1/montecarlo", json={**LAUNCH, "dispersion": {"wind_sigma_mps": 40}})
    assert r.status_code == 422
    assert r.json()["detail"].startswith("dispersion.wind_sigma_mps: must be in [0, 15] m/s (got")


@pytest.mark.slow
def test_studies_survive_a_restart_and_an_interrupted_one_is_aborted(settings):
    with TestClient(create_app(settings)) as c:
        done = wait_for_study(c, c.post("/api/v1/montecarlo", json=SMALL).json()["id"])
        request = {**LAUNCH, "config_id": None, "range_m": None, "dispersion": SMALL["dispersion"]}
        c.app.state.db.create_study("montecarlo", request)  # as a killed server leaves it
    with TestClient(create_app(settings)) as c:
        studies = {s["id"]: s for s in c.get("/api/v1/montecarlo").json()}
        assert studies[done["id"]] == done
        assert [s["status"] for s in studies.values() if s["id"] != done["id"]] == ["aborted"]


def test_the_server_caps_the_size_of_a_study(tmp_path):
    from app.settings import Settings

    settings = Settings(database_url=f"sqlite:///{tmp_path}/db", max_study_flights=1000)
    with TestClient(create_app(settings)) as c:
        r = c.post("/api/v1/montecarlo", json={**LAUNCH, "dispersion": {"flights": 5000}})
    assert r.status_code == 422
    assert r.json()["detail"].startswith("dispersion.flights: at most 1,000 on this server")


@pytest.mark.slow
def test_stopping_the_server_kills_a_big_study_and_leaves_it_for_abort(settings):
    big = {**LAUNCH, "dispersion": {"flights": 500_000, "seed": 1, "chunk_flights": 50_000}}
    start = time.monotonic()
    with TestClient(create_app(settings)) as c:
        study_id = c.post("/api/v1/montecarlo", json=big).json()["id"]
        time.sleep(1.0)
    assert time.monotonic() - start < 15  # did not wait for the chunks in flight
    with TestClient(create_app(settings)) as c:
        assert c.get(f"/api/v1/montecarlo/{study_id}").json()["status"] == "aborted"


@pytest.mark.slow
def test_a_study_of_a_stored_configuration_flies_its_gamma0(client):
    body = {"name": "c", "range_m": 11_000.0, "wind_mps": 16.0, "reference_wind_mps": 10.0}
    config = client.post("/api/v1/configs", json=body).json()
    r = client.post("/api/v1/montecarlo", json={"config_id": config["id"], **SMALL_DISPERSION})
    assert r.status_code == 202
    study = wait_for_study(client, r.json()["id"])
    assert study["pitch_rad"] == config["derived"]["pitch_rad"] != 0.785
    assert study["range_m"] == 11_000.0 and study["reference_wind_mps"] == 10.0
    assert study["config_id"] == config["id"] and study["status"] == "finished"
    # the reference model aims at the configuration's range (within the solve's tolerance)
    assert abs(study["result"]["target_range_m"] - 11_000.0) < 1.0


def test_a_study_of_a_range_solves_gamma0_in_the_reference_wind(client):
    body = {"range_m": 11_000.0, "reference_wind_mps": 10.0, **SMALL_DISPERSION}
    started = client.post("/api/v1/montecarlo", json=body).json()
    from sim import solve_pitch

    assert started["pitch_rad"] == pytest.approx(solve_pitch(11_000.0, 10.0).pitch_rad, abs=1e-9)


def test_a_study_needs_the_launch_and_the_reference_wind(client):
    r = client.post("/api/v1/montecarlo", json={"reference_wind_mps": 10.0})
    assert r.status_code == 422 and "pitch_rad" in r.json()["detail"]
    r = client.post("/api/v1/montecarlo", json={"pitch_rad": 0.7})
    assert r.status_code == 422 and r.json()["detail"].startswith("reference_wind_mps:")
    r = client.post("/api/v1/montecarlo", json={"config_id": 1, "pitch_rad": 0.7})
    assert r.status_code == 422 and r.json()["detail"].startswith("config_id:")
    assert client.get("/api/v1/montecarlo").json() == []


@pytest.mark.slow
def test_a_study_of_a_million_one_flight_chunks_is_bounded_and_cancels_fast(client):
    body = {**LAUNCH, "dispersion": {"flights": 1_000_000, "chunk_flights": 1}}
    study_id = client.post("/api/v1/montecarlo", json=body).json()["id"]
    deadline = time.monotonic() + 60
    while client.get(f"/api/v1/montecarlo/{study_id}").json()["progress"] == 0:  # it flies
        assert time.monotonic() < deadline
        time.sleep(0.1)
    asked = time.monotonic()
    client.delete(f"/api/v1/montecarlo/{study_id}")
    study = wait_for_study(client, study_id)
    assert study["status"] == "cancelled" and time.monotonic() - asked < 5
    # the server flies chunks of MIN_CHUNK_FLIGHTS at least: the stored request says so
    assert study["request"]["dispersion"]["chunk_flights"] == MIN_CHUNK_FLIGHTS


PROFILE_FILE = {"filename": "r.csv", "text": "altitude_m,wind_mps\n0,5\n1000,6\n"}


@pytest.mark.slow
@pytest.mark.parametrize(
    "body",
    [
        pytest.param(
            {
                "pitch_rad": 0.3,
                "reference_wind_profile_file": PROFILE_FILE,
                "dispersion": {"flights": 2501},
            },
            id="2,501 flights: a last chunk of 1",
        ),
        pytest.param(
            {**LAUNCH, "dispersion": {"flights": 1, "profile_sigma_mps": 1.0, "period_s": 0.1}},
            id="1 flight, profile sigma",
        ),
        pytest.param(
            {
                **LAUNCH,
                "dispersion": {
                    "flights": 3,
                    "chunk_flights": 2,
                    "profile_sigma_mps": 1.0,
                    "period_s": 0.1,
                },
            },
            id="3 flights, chunks of 2",
        ),
    ],
)
def test_a_study_with_a_chunk_of_one_under_a_profile_finishes(client, body):
    study = wait_for_study(client, client.post("/api/v1/montecarlo", json=body).json()["id"])
    assert study["status"] == "finished", study["error"]
    assert study["result"]["flights"] == body["dispersion"]["flights"]


def test_a_study_beyond_the_running_limit_is_429_with_when_to_retry(tmp_path):
    settings = Settings(database_url=f"sqlite:///{tmp_path}/db", max_running_studies=1)
    big = {**LAUNCH, "dispersion": {"flights": 200_000, "seed": 1}}
    with TestClient(create_app(settings)) as c:
        first = c.post("/api/v1/montecarlo", json=big).json()["id"]
        refused = c.post("/api/v1/montecarlo", json=SMALL)
        tuning = c.post("/api/v1/tuning", json={**LAUNCH, "dispersion": {"flights": 10}})
        c.delete(f"/api/v1/montecarlo/{first}")
        assert wait_for_study(c, first)["status"] == "cancelled"
        after = c.post("/api/v1/montecarlo", json=SMALL)
        listed = [s["id"] for s in c.get("/api/v1/montecarlo").json()]
    assert refused.status_code == 429 and tuning.status_code == 429
    assert refused.json()["detail"].startswith("studies: 1 are running, the most this server")
    assert "OCS_MAX_RUNNING_STUDIES" in refused.json()["detail"]
    assert int(refused.headers["Retry-After"]) >= 1
    assert refused.headers["X-Content-Type-Options"] == "nosniff"
    assert after.status_code == 202
    assert sorted(listed) == sorted([first, after.json()["id"]])  # the refused left nothing


@pytest.mark.slow
@pytest.mark.timing
def test_a_small_study_is_not_starved_by_a_big_one(client):
    big = {**LAUNCH, "dispersion": {"flights": 200_000, "seed": 3}}
    big_id = client.post("/api/v1/montecarlo", json=big).json()["id"]
    time.sleep(0.5)
    small_id = client.post("/api/v1/montecarlo", json={**LAUNCH, "dispersion": {"flights": 50}})
    small = wait_for_study(client, small_id.json()["id"])
    assert small["status"] == "finished"
    assert client.get(f"/api/v1/montecarlo/{big_id}").json()["status"] == "running"
    client.delete(f"/api/v1/montecarlo/{big_id}")
    wait_for_study(client, big_id)


def test_a_sample_period_below_a_millisecond_is_refused(client):
    r = client.post("/api/v1/montecarlo", json={**LAUNCH, "dispersion": {"period_s": 1e-4}})
    assert r.status_code == 422 and r.json()["detail"].startswith("dispersion.period_s:")


@pytest.mark.slow
def test_progress_moves_inside_the_chunks_with_a_time_left(client):
    """One 2,500-flight chunk a worker: before, the progress stood at 0 until a whole
    chunk returned. Now it moves as each chunk's time steps advance, with an ETA."""
    big = {**LAUNCH, "dispersion": {"flights": 5_000, "seed": 4, "period_s": 0.02}}
    study_id = client.post("/api/v1/montecarlo", json=big).json()["id"]
    seen = []  # (time, progress, eta_s)
    deadline = time.monotonic() + 120
    while (study := client.get(f"/api/v1/montecarlo/{study_id}").json())["status"] == "running":
        assert time.monotonic() < deadline, "the study did not finish"
        seen.append((time.monotonic(), study["progress"], study["eta_s"]))
        time.sleep(0.05)
    end = time.monotonic()
    assert study["status"] == "finished" and study["eta_s"] is None
    values = [p for _, p, _ in seen]
    assert values == sorted(values)
    assert len({v for v in values if 0 < v < 1}) >= 10, sorted(set(values))
    # The two chunks run side by side: none returns before half of it has been flown.
    assert min(v for v in values if v > 0) < 0.25
    assert all(e is None for _, p, e in seen if p < 0.02)
    # The time left is the time it then took, within a factor of 2 (the pool's start-up,
    # about as long as a chunk here, is not counted as pace).
    ratios = [e / (end - t) for t, p, e in seen if 0.1 < p < 0.8 and e is not None]
    assert ratios, seen
    assert 0.5 < statistics.median(ratios) < 2.0, ratios


def test_the_time_left_is_counted_from_the_first_progress_seen():
    from app.studies import eta_from

    assert eta_from((10.0, 0.01), 12.0, 0.01) is None  # no pace yet
    assert eta_from((10.0, 0.005), 11.0, 0.015) is None  # below 2 %: too few steps to time
    assert eta_from((10.0, 0.1), 12.0, 0.3) == pytest.approx(2.0 * 0.7 / 0.2)
    assert eta_from((10.0, 0.1), 12.0, 1.0) is None


@pytest.mark.slow
def test_a_worker_killed_mid_study_fails_that_study_and_the_next_gets_a_new_pool(client):
    """A pool worker dying (the OOM killer, a crash) breaks the process pool: the study
    says so, and the next study runs on a new pool, with its own progress slots."""
    import os
    import signal

    import psutil

    big = {**LAUNCH, "dispersion": {"flights": 200_000, "seed": 5}}
    study_id = client.post("/api/v1/montecarlo", json=big).json()["id"]
    deadline = time.monotonic() + 60
    while client.get(f"/api/v1/montecarlo/{study_id}").json()["progress"] == 0:
        assert time.monotonic() < deadline, "the study did not start"
        time.sleep(0.05)
    # The pool's workers are the forkserver's children (it forks each one).
    forkserver = next(
        p
        for p in psutil.Process().children()
        if "multiprocessing.forkserver" in " ".join(p.cmdline())
    )
    workers = forkserver.children()
    assert workers
    os.kill(workers[0].pid, signal.SIGKILL)
    study = wait_for_study(client, study_id)
    assert study["status"] == "failed"
    assert "ended abruptly (killed, or out of memory)" in study["error"]
    assert "BrokenProcessPool" not in study["error"]  # in words, not an exception's name
    again = wait_for_study(client, client.post("/api/v1/montecarlo", json=SMALL).json()["id"])
    assert again["status"] == "finished" and again["result"]["flights"] == 800


@pytest.mark.slow
def test_cancelled_studies_give_their_memory_back(client):
    """Four studies of 1,000,000 flights asked in chunks of 1 (the most at once), flying,
    then cancelled: the server's memory is within 10 MB of before (psutil's RSS; the
    pool and its imports are warmed first)."""
    wait_for_study(client, client.post("/api/v1/montecarlo", json=SMALL).json()["id"])
    server = psutil.Process()  # (the TestClient's app runs in this process)
    gc.collect()
    before = server.memory_info().rss
    body = {**LAUNCH, "dispersion": {"flights": 1_000_000, "chunk_flights": 1}}
    ids = [client.post("/api/v1/montecarlo", json=body).json()["id"] for _ in range(4)]
    deadline = time.monotonic() + 60
    while min(client.get(f"/api/v1/montecarlo/{i}").json()["progress"] for i in ids) == 0:
        assert time.monotonic() < deadline  # each one flies
        time.sleep(0.1)
    flying = server.memory_info().rss
    for study_id in ids:
        client.delete(f"/api/v1/montecarlo/{study_id}")
    assert {wait_for_study(client, i)["status"] for i in ids} == {"cancelled"}
    gc.collect()
    after = server.memory_info().rss
    assert flying - before < 10e6, f"flying took {(flying - before) / 1e6:.1f} MB"
    assert after - before < 10e6, f"{(after - before) / 1e6:.1f} MB kept after the cancel"


def test_a_one_off_studys_bad_forecast_is_named_as_its_request_names_it(client):
    """Without config_id the reference wind is flown as the rocket's too: a bad profile
    is the request's reference_wind_profile_file, not a field it does not have."""
    bad = {"filename": "f.csv", "text": "altitude_m,wind_mps\n0,45\n"}
    r = client.post(
        "/api/v1/montecarlo",
        json={"pitch_rad": 0.7, "dispersion": {"flights": 10}, "reference_wind_profile_file": bad},
    )
    assert r.status_code == 422, r.text
    assert [e["field"] for e in r.json()["errors"]] == ["reference_wind_profile_file"]
    assert r.json()["detail"].startswith("reference_wind_profile_file: f.csv: line 2")
