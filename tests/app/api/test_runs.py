import csv
import io
import sqlite3
import time

import pytest
from fastapi.testclient import TestClient

from app.main import create_app
from device.verification import TOLERANCE_M

from .conftest import wait_for_run

FLIGHT = {"pitch_rad": 0.785, "wind_mps": 22.0, "reference_wind_mps": 10.0, "correction": True}


def test_start_returns_at_once_and_the_run_finishes(client):
    r = client.post("/api/v1/runs", json=FLIGHT)
    assert r.status_code == 202
    started = r.json()
    assert started["status"] == "running" and started["url"].endswith(f"/runs/{started['id']}")
    run = wait_for_run(client, started["id"])
    assert run["status"] == "finished"
    assert 11_600 < run["summary"]["range_m"] < 11_800
    assert run["series"]["t"][-1] == run["summary"]["flight_time_s"]
    assert [r["id"] for r in client.get("/api/v1/runs").json()] == [started["id"]]


def test_run_from_a_saved_configuration(client):
    config = client.post("/api/v1/configs", json={"name": "c", **FLIGHT}).json()
    run_id = client.post("/api/v1/runs", json={"config_id": config["id"]}).json()["id"]
    run = wait_for_run(client, run_id)
    assert run["request"]["wind_mps"] == 22.0 and run["status"] == "finished"


def test_trajectory_csv(client):
    run_id = client.post("/api/v1/runs", json=FLIGHT).json()["id"]
    run = wait_for_run(client, run_id)
    r = client.get(f"/api/v1/runs/{run_id}/trajectory.csv")
    assert r.headers["content-type"].startswith("text/csv")
    rows = list(csv.DictReader(io.StringIO(r.text)))
    assert len(rows) == len(run["series"]["t"])
    assert (
        float(rows[-1]["x_m"]) == round(run["summary"]["range_m"], 4)
        or abs(float(rows[-1]["x_m"]) - run["summary"]["range_m"]) < 1e-3
    )


def test_websocket_streams_the_whole_flight_in_order(client):
    run_id = client.post("/api/v1/runs", json=FLIGHT).json()["id"]
    times = []
    with client.websocket_connect(f"/api/v1/runs/{run_id}/stream?speed=0") as ws:
        while (msg := ws.receive_json())["type"] == "samples":
            times += msg["t"]
            assert set(msg) >= {"x", "y", "f_rocket", "f_reference", "delta", "alpha"}
    assert msg["type"] == "end"
    assert times == sorted(times) and times[-1] == msg["summary"]["flight_time_s"]


def test_stream_of_a_missing_run_says_so(client):
    with client.websocket_connect("/api/v1/runs/404/stream") as ws:
        msg = ws.receive_json()
    assert msg == {"type": "error", "detail": "run 404 does not exist"}


def test_runs_survive_a_restart(settings):
    with TestClient(create_app(settings)) as c:
        run_id = c.post("/api/v1/runs", json=FLIGHT).json()["id"]
        before = wait_for_run(c, run_id)
        c.post("/api/v1/configs", json={"name": "kept", **FLIGHT})
    with TestClient(create_app(settings)) as c:
        assert c.get(f"/api/v1/runs/{run_id}").json() == before
        assert [x["name"] for x in c.get("/api/v1/configs").json()] == ["kept"]


def test_a_run_cut_off_by_a_stop_is_marked_aborted_on_the_next_start(settings):
    with TestClient(create_app(settings)) as c:
        finished = wait_for_run(c, c.post("/api/v1/runs", json=FLIGHT).json()["id"])
    # What a killed server leaves behind: a row still 'running'.
    db = sqlite3.connect(settings.database_path)
    db.execute(
        "INSERT INTO runs (status, request, created_at) VALUES ('running', '{}', '2026-12-13')"
    )
    db.commit()
    cut_off = db.execute("SELECT max(id) FROM runs").fetchone()[0]
    db.close()
    with TestClient(create_app(settings)) as c:
        run = c.get(f"/api/v1/runs/{cut_off}").json()
        assert run["status"] == "aborted" and "stopped" in run["error"]
        assert c.get(f"/api/v1/runs/{finished['id']}").json() == finished  # never lost
        with c.websocket_connect(f"/api/v1/runs/{cut_off}/stream") as ws:  # and it says why
            assert ws.receive_json() == {
                "type": "error",
                "detail": f"run {cut_off} aborted: {run['error']}",
            }


def test_a_hardware_in_the_loop_run_is_stored_with_its_timing(client):
    flight = {**FLIGHT, "wind_mps": 2.0}  # a wind below the RM's: the rocket lands first
    started = client.post("/api/v1/runs", json={**flight, "hil": True}).json()
    run = wait_for_run(client, started["id"])
    assert run["status"] == "finished" and run["request"]["hil"] is True
    summary = run["summary"]
    assert summary["hil"] is True and summary["timing"]["samples"] > 5_000
    pure = client.post("/api/v1/simulate", json=flight).json()
    assert abs(summary["range_m"] - pure["range_m"]) < 10.0
    # The reference range is the unit's RM's landing, as the simulation's is its RM's,
    # not where the RM was (metres short, still flying) when the rocket landed.
    assert summary["reference_range_m"] == pytest.approx(pure["reference_range_m"], abs=TOLERANCE_M)
    assert pure["reference_range_m"] - run["series"]["f_reference"][-1] > 1.0
    assert run["series"]["t"][-1] == summary["flight_time_s"]
    with client.websocket_connect(f"/api/v1/runs/{run['id']}/stream?speed=0") as ws:
        while (msg := ws.receive_json())["type"] == "samples":
            pass
    assert msg["type"] == "end" and msg["summary"]["timing"]["mode"] == "lockstep"


def test_a_hil_run_needs_the_loop(client):
    r = client.post("/api/v1/runs", json={"pitch_rad": 0.7, "wind_mps": 5.0, "hil": True})
    assert r.status_code == 422
    assert r.json()["detail"].startswith("correction: a hardware-in-the-loop run needs")


def test_a_run_needs_the_launch_inputs_and_says_which(client):
    r = client.post("/api/v1/runs", json={"correction": True, "wind_mps": 5.0})
    assert r.status_code == 422 and "pitch_rad or range_m" in r.json()["detail"]
    r = client.post("/api/v1/runs", json={"range_m": 11_000.0})
    assert r.status_code == 422 and r.json()["detail"].startswith("wind_mps:")
    assert client.get("/api/v1/runs").json() == []


def test_an_unreachable_range_is_refused_before_the_run_with_the_reason(client):
    r = client.post("/api/v1/runs", json={"range_m": 40_000.0, "wind_mps": 5.0})
    assert r.status_code == 422 and "beyond reach" in r.json()["detail"]
    assert "Error" not in r.json()["detail"]  # a reason, not a class name
    assert client.get("/api/v1/runs").json() == []


def test_runs_are_listed_a_page_at_a_time(client):
    ids = [client.post("/api/v1/runs", json=FLIGHT).json()["id"] for _ in range(5)]
    for run_id in ids:
        wait_for_run(client, run_id)
    page = client.get("/api/v1/runs?limit=2").json()
    assert [r["id"] for r in page] == ids[::-1][:2]
    after = client.get(f"/api/v1/runs?limit=2&before_id={page[-1]['id']}").json()
    assert [r["id"] for r in after] == ids[::-1][2:4]
    assert client.get("/api/v1/runs?limit=201").status_code == 422
    assert len(client.get("/api/v1/runs").json()) == 5  # default 50
    assert client.app.state.runs._done == {}  # nothing kept per finished run


def test_a_crawling_stream_is_refused(client):
    run_id = client.post("/api/v1/runs", json=FLIGHT).json()["id"]
    with client.websocket_connect(f"/api/v1/runs/{run_id}/stream?speed=0.000001") as ws:
        msg = ws.receive_json()
    assert msg["type"] == "error" and msg["detail"].startswith("speed: 0 (at once) or within")


def test_an_error_quotes_only_an_excerpt_of_a_huge_input(client):
    r = client.post(
        "/api/v1/configs", json={"name": "n" * 200_000, "pitch_rad": 0.6, "wind_mps": 5.0}
    )
    assert r.status_code == 422 and len(r.text) < 2_000 and "characters)" in r.json()["detail"]


def test_replays_share_one_encoding_and_are_bounded(client):
    from starlette.websockets import WebSocketDisconnect

    replays = client.app.state.replays
    replays.max_open = 2
    run_id = wait_for_run(client, client.post("/api/v1/runs", json=FLIGHT).json()["id"])["id"]
    with (
        client.websocket_connect(f"/api/v1/runs/{run_id}/stream?speed=0.1") as a,
        client.websocket_connect(f"/api/v1/runs/{run_id}/stream?speed=0.1") as b,
    ):
        assert a.receive_json()["type"] == b.receive_json()["type"] == "samples"
        assert replays.open == 2 and len(replays._replays) == 1  # one encoding for both
        with (
            pytest.raises(WebSocketDisconnect) as info,
            client.websocket_connect(f"/api/v1/runs/{run_id}/stream?speed=0") as c,
        ):
            c.receive_json()
        assert info.value.code == 1013 and "at most 2" in info.value.reason
    deadline = time.monotonic() + 10  # a hang guard: the next paced send is 5 s away
    while replays.open:
        assert time.monotonic() < deadline, "a replay outlived its client"
        time.sleep(0.02)
    with client.websocket_connect(f"/api/v1/runs/{run_id}/stream?speed=0") as ws:
        messages = [ws.receive_json() for _ in range(3)]
        assert [m["type"] for m in messages] == ["samples"] * 3  # a slot again
