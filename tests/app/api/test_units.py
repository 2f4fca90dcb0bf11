"""Which unit the server uses: the units it finds, and a switch without a restart
that voids what the server knew of the old unit."""

import pytest
from fastapi.testclient import TestClient

from app.main import create_app
from app.settings import Settings
from device.emulator import start_emulator

from .test_unit import device, make_config

# The unit itself: each test's server starts its own, just booted.
pytestmark = pytest.mark.fresh_unit


@pytest.fixture
def client(tmp_path):
    settings = Settings(database_url=f"sqlite:///{tmp_path}/db", device_url=None, mdns_s=0)
    with TestClient(create_app(settings)) as c:
        yield c


@pytest.fixture
def other_unit():
    with start_emulator("host", "tcp") as emu:
        yield emu.url


def test_the_units_list_has_the_emulator_and_says_what_was_not_searched(client):
    found = client.get("/api/v1/device/units").json()
    assert found["emulated"] and found["current"].startswith("socket://127.0.0.1:")
    assert found["units"][0]["kind"] == "emulator" and found["units"][0]["url"] is None
    assert any("mDNS not searched" in n for n in found["notes"])


def test_switching_units_voids_the_verification_and_back(client, other_unit):
    config = make_config(client)
    client.post("/api/v1/device/push", json={"config_id": config["id"]})
    assert client.post("/api/v1/device/verify", json={}).json()["ok"]
    emulator_url = device(client)["url"]
    r = client.put("/api/v1/device/unit", json={"url": other_unit})
    status = r.json()
    assert r.status_code == 200 and status["url"] == other_unit and not status["emulated"]
    assert status["verified"] is False and status["holds"] is None
    stored = client.get(f"/api/v1/configs/{config['id']}").json()
    assert stored["state"] == "void" and "switched to unit " + other_unit in stored["void_reason"]
    listed = client.get("/api/v1/device/units").json()
    assert listed["current"] == other_unit and not listed["emulated"]
    assert client.post("/api/v1/device/push", json={"config_id": config["id"]}).json()["committed"]
    back = client.put("/api/v1/device/unit", json={"url": None}).json()
    assert back["emulated"] and back["url"] != emulator_url  # a new emulator: keeps nothing
    assert back["verified"] is False and back["active_crc32"] is None


@pytest.mark.parametrize(
    ("url", "message"),
    [
        ("http://127.0.0.1:80", "should match pattern"),
        ("socket://127.0.0.1:70000", "port must be in 1..65535"),
        ("socket://[:1]:7", "is not an IPv6 address"),  # (found by schemathesis: a 500)
        ("socket://0..06:250", "is not a host name"),  # (so was this one)
        ("socket://unit.:80", "is not a host name"),
        ("/dev/serial/by-id/..", "without '..'"),
        ("/dev/watchdog", "should match pattern"),  # opening it reboots the machine
        ("/dev/sda", "should match pattern"),
        ("", "should match pattern"),
        ("x" * 400, "at most 300 characters"),
    ],
)
def test_a_bad_unit_url_is_refused_and_the_unit_kept(client, url, message):
    before = device(client)["url"]
    r = client.put("/api/v1/device/unit", json={"url": url})
    assert r.status_code == 422 and message in r.json()["detail"]
    assert device(client)["url"] == before


def test_a_unit_that_does_not_answer_is_not_switched_to(client):
    config = make_config(client)
    client.post("/api/v1/device/push", json={"config_id": config["id"]})
    before = device(client)
    r = client.put("/api/v1/device/unit", json={"url": "socket://127.0.0.1:1"})
    assert r.status_code == 409 and "cannot open socket://127.0.0.1:1" in r.json()["detail"]
    assert "the server still uses the embedded emulator" in r.json()["detail"]
    after = device(client)
    assert after["url"] == before["url"] and after["holds"] == before["holds"]  # nothing lost


@pytest.mark.parametrize("alias", ["{url}", "socket://localhost:{port}", "socket://[::1]:{port}"])
def test_the_server_s_own_emulator_is_not_switched_to(client, alias):
    """Its own URL (by any loopback name): switching to it stopped it, and every
    device call was 503 until a switch back."""
    config = make_config(client)
    client.post("/api/v1/device/push", json={"config_id": config["id"]})
    before = device(client)
    url = before["url"]
    r = client.put(
        "/api/v1/device/unit", json={"url": alias.format(url=url, port=url.rsplit(":", 1)[1])}
    )
    assert r.status_code == 409, r.text
    assert "is the embedded emulator the server already uses" in r.json()["detail"]
    after = device(client)
    assert after["connected"] and after["emulated"] and after["url"] == url
    assert after["holds"] == before["holds"]  # nothing lost, the unit still running
