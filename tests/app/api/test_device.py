import pytest
from fastapi.testclient import TestClient

from app.main import create_app
from app.settings import Settings
from device.params import crc_of, parameters_for
from sim import FlightConfig, solve_pitch


def test_status_and_info_of_the_emulated_device(client):
    status = client.get("/api/v1/device").json()
    assert status["connected"] and status["emulated"]
    assert status["info"]["board"] == "host-tcp"
    assert client.get("/api/v1/device/info").json()["protocol_version"] == 1


def test_push_returns_the_readback_verified(client):
    r = client.post("/api/v1/device/push", json={"range_m": 11_000.0, "wind_mps": 10.0})
    data = r.json()
    assert r.status_code == 200 and data["verified"] is True
    pitch = solve_pitch(11_000.0, 10.0).pitch_rad
    values = parameters_for(FlightConfig(pitch_rad=pitch, wind_mps=10.0), target_range_m=11_000.0)
    assert data["active_crc32"] == f"0x{crc_of(values):08X}"
    assert all(rb["exact"] for rb in data["readback"]) and len(data["readback"]) == len(values)
    assert client.get("/api/v1/device").json()["info"]["active_crc32"] == data["active_crc32"]


def test_verify_against_the_model(client):
    data = client.post("/api/v1/device/verify").json()
    assert data["ok"] is True and data["max_deviation_m"] <= 0.1 and data["samples"] > 5_000


@pytest.fixture
def absent_client(tmp_path):
    settings = Settings(database_url=f"sqlite:///{tmp_path}/db", device_url="socket://127.0.0.1:1")
    with TestClient(create_app(settings)) as c:
        yield c


def test_absent_device_is_503_with_the_reason(absent_client):
    r = absent_client.get("/api/v1/device/info")
    assert r.status_code == 503 and "cannot open socket://127.0.0.1:1" in r.json()["detail"]
    r = absent_client.post("/api/v1/device/push", json={"pitch_rad": 0.7, "wind_mps": 5.0})
    assert r.status_code == 503
    status = absent_client.get("/api/v1/device").json()
    assert status["connected"] is False and "cannot open" in status["error"]


def test_silent_device_is_504(tmp_path, silent_device):
    settings = Settings(database_url=f"sqlite:///{tmp_path}/db", device_url=silent_device)
    with TestClient(create_app(settings)) as c:
        r = c.get("/api/v1/device/info")
    assert r.status_code == 504 and "no answer to HELLO" in r.json()["detail"]
