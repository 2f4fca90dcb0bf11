"""The correction unit through the API: push, verify what it holds, the state the
server keeps of it, and every way that state goes void."""

import pytest
from fastapi.testclient import TestClient

from app.main import create_app
from app.resources import EXAMPLES_DIR
from app.settings import Settings
from device.client import DeviceClient
from device.params import crc_of, parameters_for
from device.spec import PROTOCOL_VERSION
from sim import FlightConfig, solve_pitch

from ...device.forge import with_crc32
from .conftest import edit, wait_for_run

# The unit itself: each test's server starts its own, just booted.
pytestmark = pytest.mark.fresh_unit

CONFIG = {
    "name": "battery A",
    "range_m": 11_000.0,
    "wind_mps": 14.0,
    "reference_wind_mps": 10.0,
    "correction": True,
}


def device(client):
    return client.get("/api/v1/device").json()


def make_config(client, **changes):
    r = client.post("/api/v1/configs", json={**CONFIG, **changes})
    assert r.status_code == 201, r.text
    return r.json()


def test_status_and_info_of_the_emulated_device(client):
    status = device(client)
    assert status["connected"] and status["emulated"]
    assert status["info"]["board"] == "host-tcp"
    assert status["active_crc32"] is None and status["holds"] is None
    assert status["verified"] is False
    assert client.get("/api/v1/device/info").json()["protocol_version"] == PROTOCOL_VERSION


def test_push_answers_committed_with_the_readback_and_the_unit_holds_it(client):
    r = client.post("/api/v1/device/push", json={"range_m": 11_000.0, "wind_mps": 10.0})
    data = r.json()
    assert r.status_code == 200 and data["committed"] is True and "verified" not in data
    pitch = solve_pitch(11_000.0, 10.0).pitch_rad
    values = parameters_for(FlightConfig(pitch_rad=pitch, wind_mps=10.0), target_range_m=11_000.0)
    assert data["active_crc32"] == f"0x{crc_of(values):08X}"
    assert all(rb["exact"] for rb in data["readback"]) and len(data["readback"]) == len(values)
    assert {rb["name"]: rb["unit"] for rb in data["readback"]}["pitch_rad"] == "rad"
    meanings = {rb["name"]: rb["meaning"] for rb in data["readback"]}
    assert meanings["pitch_rad"] == "launch angle γ0" and "headwind" in meanings["wind_mps[0]"]
    status = device(client)
    assert status["active_crc32"] == data["active_crc32"] and status["verified"] is False
    holds = status["holds"]
    assert holds["config_id"] is None and holds["crc32"] == data["active_crc32"]
    assert holds["pitch_rad"] == pytest.approx(pitch) and holds["target_range_m"] == 11_000.0
    assert holds["reference_wind_mps"] == 10.0
    assert holds["pushed_at"].endswith("+00:00") and holds["verified_at"] is None


def test_without_a_target_the_unit_holds_none_never_zero(client):
    client.post("/api/v1/device/push", json={"pitch_rad": 0.6, "wind_mps": 5.0})
    assert device(client)["holds"]["target_range_m"] is None


def test_verify_checks_the_held_set_without_writing(client):
    config = make_config(client)
    pushed = client.post("/api/v1/device/push", json={"config_id": config["id"]}).json()
    assert pushed["config_state"] == "pushed"
    before = device(client)["active_crc32"]
    r = client.post("/api/v1/device/verify", json={})
    data = r.json()
    assert r.status_code == 200 and data["ok"] is True, data
    assert data["max_deviation_m"] <= 0.1 and data["samples"] > 4_000
    assert data["active_crc32"] == before == pushed["active_crc32"]
    status = device(client)
    assert status["active_crc32"] == before  # nothing was written
    assert status["verified"] is True and status["void_reason"] is None
    assert status["holds"]["config_id"] == config["id"] and status["holds"]["verified_at"]
    stored = client.get(f"/api/v1/configs/{config['id']}").json()
    assert stored["state"] == "verified" and stored["verified_at"]


def test_a_verification_that_stopped_being_true_is_kept_with_its_reason(client):
    """A page opened later still learns what was verified and why it no longer holds;
    while the unit is verified there is none."""
    config = make_config(client)
    client.post("/api/v1/device/push", json={"config_id": config["id"]})
    assert device(client)["lost_verification"] is None  # pushed, never verified
    verified_at = client.post("/api/v1/device/verify", json={}).json()["verified_at"]
    assert device(client)["lost_verification"] is None  # verified: nothing lost
    edit(client, config["id"], {**CONFIG, "range_m": 10_000.0})
    lost = device(client)["lost_verification"]
    assert lost["config_id"] == config["id"] and lost["config_name"] == CONFIG["name"]
    assert (lost["config_revision"], lost["crc32"]) == (1, config["derived"]["crc32"])
    assert lost["verified_at"] == verified_at and lost["voided_at"] >= verified_at
    assert "was edited after its push" in lost["void_reason"]
    client.post("/api/v1/device/push", json={"config_id": config["id"]})
    client.post("/api/v1/device/verify", json={})
    assert device(client)["lost_verification"] is None  # verified again
    # A link busy for a moment (a HIL run, a long stream) loses no verification.
    link = client.app.state.unit_link
    with link._lock:
        link.holder = "a HIL run"
        try:
            busy = device(client)
        finally:
            link.holder = None
    assert busy["verified"] is False and busy["lost_verification"] is None


def test_editing_a_verified_configuration_voids_it_with_the_reason(client):
    config = make_config(client)
    # (once in CI the configuration was a draft after these: their answers say why)
    r = client.post("/api/v1/device/push", json={"config_id": config["id"]})
    assert r.status_code == 200, r.text
    r = client.post("/api/v1/device/verify", json={})
    assert r.status_code == 200 and r.json()["ok"], r.text
    assert client.get(f"/api/v1/configs/{config['id']}").json()["state"] == "verified"
    renamed = edit(client, config["id"], {**CONFIG, "name": "renamed"})
    assert renamed.json()["state"] == "verified"  # a new name changes nothing on the unit
    edited = edit(client, config["id"], {**CONFIG, "range_m": 10_000.0})  # a new gamma0
    assert edited.json()["state"] == "draft" and edited.json()["revision"] == 2
    status = device(client)
    assert status["verified"] is False and "was edited after its push" in status["void_reason"]
    r = client.post("/api/v1/device/verify", json={})
    assert r.status_code == 409 and "push it again" in r.json()["detail"]


def test_an_edit_outside_the_units_block_keeps_it_verified_and_the_record_says_so(client):
    """The measured wind (the reference wind given) and the loop switch are not in the
    unit's block: a new revision, the same CRC32 — the unit still holds exactly it, so
    it stays verified; the record is of the new revision and names the one pushed."""
    config = make_config(client)
    client.post("/api/v1/device/push", json={"config_id": config["id"]})
    assert client.post("/api/v1/device/verify", json={}).json()["ok"]
    edited = edit(client, config["id"], {**CONFIG, "wind_mps": 3.0}).json()
    assert edited["revision"] == 2 and edited["derived"]["crc32"] == config["derived"]["crc32"]
    assert edited["state"] == "verified"
    status = device(client)
    assert status["verified"] is True
    assert (status["holds"]["config_revision"], status["holds"]["pushed_revision"]) == (2, 1)
    record = client.get(f"/api/v1/configs/{config['id']}/record").json()
    assert (record["config"]["revision"], record["pushed_revision"]) == (2, 1)
    assert record["config"]["wind_mps"] == 3.0  # the launch as it is now
    # Then an edit of the block: void, as any.
    edited = edit(client, config["id"], {**CONFIG, "wind_mps": 3.0, "range_m": 10_000.0}).json()
    assert edited["state"] == "draft" and device(client)["verified"] is False


def test_a_unit_holding_a_set_this_server_did_not_push(client):
    config = make_config(client)
    client.post("/api/v1/device/push", json={"config_id": config["id"]})
    client.post("/api/v1/device/verify", json={})
    url = device(client)["url"]
    with DeviceClient(url) as other:  # another host pushes its own set
        other.push(FlightConfig(pitch_rad=0.5, wind_mps=0.0))
        foreign = f"0x{other.hello().active_crc32:08X}"
    status = device(client)
    assert status["holds"] is None and status["verified"] is False
    assert "did not push" in status["void_reason"] or "something else" in status["void_reason"]
    assert status["active_crc32"] == foreign
    r = client.post("/api/v1/device/verify", json={})
    assert r.status_code == 409 and "cannot account for" in r.json()["detail"]
    assert foreign in r.json()["detail"]
    assert device(client)["active_crc32"] == foreign  # nothing pushed
    stored = client.get(f"/api/v1/configs/{config['id']}").json()
    assert stored["state"] == "void" and stored["void_reason"]


def test_a_set_under_the_pushed_crc32_voids_the_push_and_its_verification(client):
    # Another host stages a different rocket with four bytes chosen so that its CRC32
    # is the pushed set's: the unit activates it (a set is its values), and the
    # server, which knows the set by the unit's count of activations, says so.
    config = make_config(client)
    preview = client.post("/api/v1/device/push/preview", json={"config_id": config["id"]})
    values = {row["name"]: row["write"] for row in preview.json()["parameters"]}
    assert client.post("/api/v1/device/push", json={"config_id": config["id"]}).json()["committed"]
    assert client.post("/api/v1/device/verify", json={}).json()["ok"]
    pushed = device(client)["active_crc32"]
    tampered = with_crc32({**values, "mass_kg": 40.0, "launch_speed_mps": 15.0}, crc_of(values))
    with DeviceClient(device(client)["url"]) as other:
        assert other.push(tampered).committed
    status = device(client)
    assert status["active_crc32"] == pushed  # the same CRC32...
    assert status["verified"] is False and status["holds"] is None  # ...not the same set
    since = "the unit activated another set since the set of configuration #"
    assert since in status["void_reason"]
    stored = client.get(f"/api/v1/configs/{config['id']}").json()
    assert stored["state"] == "void" and "activated another set" in stored["void_reason"]
    again = client.post("/api/v1/device/push/preview", json={"config_id": config["id"]}).json()
    assert again["holds_known"] is False and again["changes"] == len(again["parameters"])
    r = client.post("/api/v1/device/verify", json={})
    assert r.status_code == 409 and "cannot account for" in r.json()["detail"]
    # The operator pushes again: the unit flies the configuration, verified.
    assert client.post("/api/v1/device/push", json={"config_id": config["id"]}).json()["committed"]
    assert client.post("/api/v1/device/verify", json={}).json()["ok"]
    assert device(client)["verified"] is True


def test_another_push_voids_the_earlier_one(client):
    a = make_config(client)
    b = make_config(client, name="battery B", range_m=9_000.0)
    client.post("/api/v1/device/push", json={"config_id": a["id"]})
    client.post("/api/v1/device/verify", json={})
    client.post("/api/v1/device/push", json={"config_id": b["id"]})
    first = client.get(f"/api/v1/configs/{a['id']}").json()
    assert first["state"] == "void" and "replaced on the unit" in first["void_reason"]
    assert client.get(f"/api/v1/configs/{b['id']}").json()["state"] == "pushed"


def test_a_hil_run_restores_the_verified_set(client):
    held = make_config(client)
    other = make_config(client, name="other", range_m=8_000.0)
    client.post("/api/v1/device/push", json={"config_id": held["id"]})
    client.post("/api/v1/device/verify", json={})
    verified_crc = device(client)["active_crc32"]
    run = client.post("/api/v1/runs", json={"config_id": other["id"], "hil": True}).json()
    assert wait_for_run(client, run["id"])["status"] == "finished"
    status = device(client)
    assert status["active_crc32"] == verified_crc and status["verified"] is True
    assert status["holds"]["source"].startswith(f"restored after HIL run {run['id']}")
    assert client.get(f"/api/v1/configs/{held['id']}").json()["state"] == "verified"


def test_a_restored_set_keeps_the_revision_it_was_pushed_from(client):
    """Revision 2 changed only the measured wind (the block as revision 1's): the set
    pushed back after a HIL run is still revision 1's, and the record says so."""
    held = make_config(client)
    other = make_config(client, name="other", range_m=8_000.0)
    client.post("/api/v1/device/push", json={"config_id": held["id"]})
    client.post("/api/v1/device/verify", json={})
    assert edit(client, held["id"], {**CONFIG, "wind_mps": 3.0}).json()["state"] == "verified"
    run = client.post("/api/v1/runs", json={"config_id": other["id"], "hil": True}).json()
    assert wait_for_run(client, run["id"])["status"] == "finished"
    status = device(client)
    assert status["verified"] is True and status["holds"]["source"].startswith("restored")
    assert (status["holds"]["config_revision"], status["holds"]["pushed_revision"]) == (2, 1)
    record = client.get(f"/api/v1/configs/{held['id']}/record").json()
    assert (record["config"]["revision"], record["pushed_revision"]) == (2, 1)


def test_a_hil_run_of_the_held_set_leaves_the_unit_unchanged(client):
    held = make_config(client)
    client.post("/api/v1/device/push", json={"config_id": held["id"]})
    client.post("/api/v1/device/verify", json={})
    push_id = device(client)["holds"]["push_id"]
    run = client.post("/api/v1/runs", json={"config_id": held["id"], "hil": True}).json()
    assert wait_for_run(client, run["id"])["status"] == "finished"
    status = device(client)
    assert status["verified"] is True and status["holds"]["push_id"] == push_id


def test_the_self_test_writes_the_calibration_point_and_restores(client):
    held = make_config(client)
    client.post("/api/v1/device/push", json={"config_id": held["id"]})
    crc = device(client)["active_crc32"]
    r = client.post("/api/v1/device/self-test")
    data = r.json()
    assert r.status_code == 200 and data["ok"] is True and data["restored"] is True
    assert data["streamed_crc32"] != crc  # it flew the calibration point
    status = device(client)
    assert status["active_crc32"] == crc and status["verified"] is False  # never verified
    assert data["reference_wind_model"] == "study"
    relative = client.post("/api/v1/device/self-test", json={"wind_model": "relative"}).json()
    assert relative["ok"] is True and relative["reference_wind_model"] == "relative"
    assert relative["streamed_crc32"] not in (crc, data["streamed_crc32"])
    bad = client.post("/api/v1/device/self-test", json={"wind_model": "gusty"})
    assert bad.status_code == 422 and bad.json()["detail"].startswith("wind_model: ")


def test_push_preview_lists_the_changes_before_writing(client):
    a = make_config(client)
    client.post("/api/v1/device/push", json={"config_id": a["id"]})
    before = device(client)["active_crc32"]
    r = client.post(
        "/api/v1/device/push/preview",
        json={"pitch_rad": 0.6, "wind_mps": 14.0, "reference_wind_mps": 10.0},
    )
    preview = r.json()
    assert r.status_code == 200 and preview["holds_known"] is True
    rows = {row["name"]: row for row in preview["parameters"]}
    assert rows["pitch_rad"]["changed"] and rows["pitch_rad"]["write"] == 0.6
    assert rows["pitch_rad"]["holds"] == pytest.approx(a["derived"]["pitch_rad"])
    # gamma0, the target, and the analog span (it follows the reference flight)
    assert rows["analog_span_m"]["changed"] and preview["changes"] == 3
    assert not rows["mass_kg"]["changed"]
    assert device(client)["active_crc32"] == before


def test_push_takes_a_configuration_or_the_fields_not_both(client):
    config = make_config(client)
    r = client.post("/api/v1/device/push", json={"config_id": config["id"], "wind_mps": 3.0})
    assert r.status_code == 422 and r.json()["detail"].startswith("config_id:")
    r = client.post("/api/v1/device/push", json={})
    assert r.status_code == 422
    assert r.json()["detail"].startswith("config_id: required, or the launch fields")
    r = client.post("/api/v1/device/push", json={"wind_mps": 3.0})
    assert r.status_code == 422
    assert "pitch_rad" in r.json()["detail"] and "range_m" in r.json()["detail"]
    r = client.post("/api/v1/device/push", json={"pitch_rad": 0.6})
    assert r.status_code == 422 and r.json()["detail"].startswith("wind_mps:")
    assert device(client)["active_crc32"] is None  # nothing reached the unit


def test_verify_with_nothing_on_the_unit_is_409(client):
    r = client.post("/api/v1/device/verify", json={})
    assert r.status_code == 409 and "no active set" in r.json()["detail"]


def test_a_restarted_unit_voids_the_verification(settings):
    with TestClient(create_app(settings)) as c:
        config = make_config(c)
        c.post("/api/v1/device/push", json={"config_id": config["id"]})
        assert c.post("/api/v1/device/verify", json={}).json()["ok"]
    with TestClient(create_app(settings)) as c:  # the server and its emulator restart
        status = device(c)
        assert status["verified"] is False and status["holds"] is None
        assert "reset or power-cycled" in status["void_reason"]
        stored = c.get(f"/api/v1/configs/{config['id']}").json()
        assert stored["state"] == "void" and "reset or power-cycled" in stored["void_reason"]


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
    assert status["verified"] is False and status["active_crc32"] is None
    assert "does not answer" in status["void_reason"]


@pytest.mark.slow
def test_silent_device_is_504(tmp_path, silent_device):
    settings = Settings(database_url=f"sqlite:///{tmp_path}/db", device_url=silent_device)
    with TestClient(create_app(settings)) as c:
        r = c.get("/api/v1/device/info")
    assert r.status_code == 504 and "no answer to SESSION" in r.json()["detail"]


def test_a_push_checks_the_previewed_block(client):
    config = make_config(client)
    crc = config["derived"]["crc32"]
    edit(client, config["id"], {**CONFIG, "wind_mps": 2.0})
    edited = client.get(f"/api/v1/configs/{config['id']}").json()["derived"]["crc32"]
    assert edited == crc  # the measured wind is not on the unit: the same block
    edit(client, config["id"], {**CONFIG, "range_m": 9_000.0})
    r = client.post("/api/v1/device/push", json={"config_id": config["id"], "expected_crc32": crc})
    assert r.status_code == 409 and "preview it again" in r.json()["detail"]
    assert device(client)["active_crc32"] is None  # nothing written


def test_verify_racing_an_edit_never_comes_back_verified(client, monkeypatch):
    import app.unit

    config = make_config(client)
    client.post("/api/v1/device/push", json={"config_id": config["id"]})
    stream_and_compare = app.unit.compare_active

    def edited_while_streaming(*args):  # the operator edits it while the set streams
        result = stream_and_compare(*args)
        changed = edit(client, config["id"], {**CONFIG, "range_m": 9_500.0})
        assert changed.json()["state"] == "draft"
        return result

    monkeypatch.setattr(app.unit, "compare_active", edited_while_streaming)
    data = client.post("/api/v1/device/verify", json={}).json()
    assert data["ok"] is False and "edited" in data["void_reason"]
    status = device(client)
    assert status["verified"] is False and "edited" in status["void_reason"]


def test_a_unit_that_stops_answering_is_not_verified_anywhere(client):
    config = make_config(client)
    client.post("/api/v1/device/push", json={"config_id": config["id"]})
    assert client.post("/api/v1/device/verify", json={}).json()["ok"]
    emulator = client.app.state.unit_link._emulator
    emulator.process.kill()  # unplugged
    emulator.process.wait()
    status = device(client)
    assert status["connected"] is False and status["verified"] is False
    assert "does not answer" in status["void_reason"]
    stored = client.get(f"/api/v1/configs/{config['id']}").json()
    assert stored["state"] == "void" and "does not answer" in stored["void_reason"]
    r = client.get(f"/api/v1/configs/{config['id']}/record")
    assert r.status_code == 409 and "does not answer" in r.json()["detail"]


def test_a_busy_link_is_said_at_once_not_waited_for(client):
    link = client.app.state.unit_link
    link._lock.acquire()  # as a long verify stream or HIL run holds it
    link.holder = "a verification (streaming the held set)"
    try:
        status = device(client)
    finally:
        link.holder = None
        link._lock.release()
    assert status["verified"] is False and "busy with a verification" in status["void_reason"]
    assert device(client)["void_reason"] is None  # free again: asked, answered


def test_a_refused_push_is_409_and_not_taken_for_silence(client, monkeypatch):
    from device.client import DeviceClient, PushFailed

    config = make_config(client)

    def refused(self, values, **kw):
        raise PushFailed("read-back differs for pitch_rad; nothing committed")

    monkeypatch.setattr(DeviceClient, "push", refused)
    r = client.post("/api/v1/device/push", json={"config_id": config["id"]})
    assert r.status_code == 409 and "read-back differs" in r.json()["detail"]
    assert client.app.state.unit.silent is None
    assert client.get(f"/api/v1/configs/{config['id']}").json()["state"] == "draft"


def test_an_edit_during_the_push_voids_it(client, monkeypatch):
    from device.client import DeviceClient

    config = make_config(client)
    real_push = DeviceClient.push

    def push_while_edited(self, values, **kw):
        result = real_push(self, values, **kw)
        edit(client, config["id"], {**CONFIG, "range_m": 9_000.0})
        return result

    monkeypatch.setattr(DeviceClient, "push", push_while_edited)
    r = client.post("/api/v1/device/push", json={"config_id": config["id"]})
    assert r.status_code == 200 and r.json()["config_state"] == "draft"
    status = device(client)
    assert status["verified"] is False and "during the push" in status["void_reason"]
    assert client.post("/api/v1/device/verify", json={}).status_code == 409


def test_a_unit_that_restarts_with_its_stored_set_is_no_longer_verified(tmp_path):
    """Same CRC32 after a power cycle (the set came back from its flash): only the boot
    count tells, and the verification is void with the reason."""
    from device.emulator import _free_port, start_emulator

    port, flash = _free_port(), tmp_path / "flash.bin"
    settings = Settings(
        database_url=f"sqlite:///{tmp_path}/db", device_url=f"socket://127.0.0.1:{port}"
    )
    with (
        start_emulator("host", "tcp", port=port, storage=flash),
        TestClient(create_app(settings)) as c,
    ):
        config = make_config(c)
        assert c.post("/api/v1/device/push", json={"config_id": config["id"]}).json()["committed"]
        assert c.post("/api/v1/device/verify", json={}).json()["ok"]
        assert device(c)["verified"] is True
        crc = device(c)["active_crc32"]
    with (
        start_emulator("host", "tcp", port=port, storage=flash),
        TestClient(create_app(settings)) as c,
    ):
        status = device(c)
        assert status["active_crc32"] == crc  # it came back with the set
        assert status["verified"] is False and "restarted" in status["void_reason"]
        stored = c.get(f"/api/v1/configs/{config['id']}").json()
        assert stored["state"] == "void" and "push and verify it again" in stored["void_reason"]


def test_a_restart_is_seen_when_the_units_storage_cannot_count_it(tmp_path):
    """Its storage's writes fail (FILE.tmp cannot be created): every boot reports the
    same boot count and, from the record, the same set. The session count, which
    starts again at every boot, tells."""
    from device.emulator import _free_port, start_emulator

    port, flash = _free_port(), tmp_path / "flash.bin"
    url = f"socket://127.0.0.1:{port}"
    settings = Settings(database_url=f"sqlite:///{tmp_path}/db", device_url=url)
    with (
        start_emulator("host", "tcp", port=port, storage=flash),
        TestClient(create_app(settings)) as c,
    ):
        config = make_config(c)
        c.post("/api/v1/device/push", json={"config_id": config["id"]})
    (tmp_path / "flash.bin.tmp").mkdir()  # from now on no write lands
    with (
        start_emulator("host", "tcp", port=port, storage=flash),
        TestClient(create_app(settings)) as c,
    ):
        assert "restarted (boot 2" in device(c)["void_reason"]  # the boot count still moved
        c.post("/api/v1/device/push", json={"config_id": config["id"]})
        assert c.post("/api/v1/device/verify", json={}).json()["ok"]
        with DeviceClient(url, session=False) as unit:
            assert unit.status().boots == 2 and unit.status().storage.name == "WRITE_FAILED"
    with (
        start_emulator("host", "tcp", port=port, storage=flash),
        TestClient(create_app(settings)) as c,
    ):
        with DeviceClient(url, session=False) as unit:
            assert unit.status().boots == 2  # the same count as before this restart
        status = device(c)
        assert status["verified"] is False and "session count went from" in status["void_reason"]


def test_the_server_pushes_and_verifies_a_paired_unit_with_its_key(tmp_path, monkeypatch):
    """OCS_DEVICE_KEY_FILE: the server signs its commits and checks the unit's replies;
    without it, the paired unit refuses the push and nothing is written."""
    from device.emulator import start_emulator
    from device.pairing import new_key_file

    nvs, key_file = tmp_path / "nvs.bin", tmp_path / "unit.key"
    key = new_key_file(key_file)
    with start_emulator("host", "pty", pairing=nvs) as usb, DeviceClient(usb.url) as dev:
        dev.pair(key)
    with start_emulator("host", "tcp", pairing=nvs) as wifi:
        plain = Settings(database_url=f"sqlite:///{tmp_path}/a", device_url=wifi.url)
        with TestClient(create_app(plain)) as c:
            r = c.post("/api/v1/device/push", json={"range_m": 11_000.0, "wind_mps": 10.0})
            assert r.status_code == 409 and "not signed with its key" in r.json()["detail"]
            assert device(c)["active_crc32"] is None
        monkeypatch.setenv("OCS_DEVICE_KEY_FILE", str(key_file))
        keyed = Settings(database_url=f"sqlite:///{tmp_path}/b", device_url=wifi.url)
        with TestClient(create_app(keyed)) as c:
            config = make_config(c)
            assert c.post("/api/v1/device/push", json={"config_id": config["id"]}).json()[
                "committed"
            ]
            assert c.post("/api/v1/device/verify", json={}).json()["ok"]
            assert device(c)["verified"] is True


def _as_an_earlier_table(derived):
    """A derived block as the version before the curve tables stored it (its constant
    motor and Cx as three parameters of their own), and before the wind models."""
    from device.params import EARLIER_TABLES

    derived = {k: v for k, v in derived.items() if k not in ("wind_model", "reference_wind_model")}
    now = {r["name"]: r for r in derived["parameters"]}
    renamed = {
        "thrust_n": "thrust_n[0]",
        "burn_time_s": "thrust_time_s[1]",
        "drag_coefficient": "drag_cd[0]",
        "reference_wind_mps": "wind_mps[0]",
    }
    derived["parameters"] = [
        {**now[renamed.get(name, name)], "name": name, "table": None} for name in EARLIER_TABLES[1]
    ]
    return derived


def test_a_configuration_of_an_earlier_parameter_table_is_derived_again_and_its_push_void(settings):
    import json

    from app.api.unit import holds_of
    from app.launch import stored_launch
    from app.main import NEW_INPUTS
    from device.spec import PARAMETERS, block_crc32

    with TestClient(create_app(settings)) as c:
        config = make_config(c)
        push_id = c.post("/api/v1/device/push", json={"config_id": config["id"]}).json()["push_id"]
        db = c.app.state.db
        earlier = _as_an_earlier_table(db.get_config(config["id"])["derived"])
        db.set_config_derived(config["id"], earlier)
        launch = db.get_push(push_id)["launch"]
        launch["derived"] = _as_an_earlier_table(launch["derived"])
        # the CRC32 the unit of the earlier table had: its 14 values, in their order
        old_crc = block_crc32([r["value"] for r in launch["derived"]["parameters"]])
        db._run(
            "UPDATE pushes SET launch = ?, crc32 = ? WHERE id = ?",
            (json.dumps(launch), old_crc, push_id),
        )
        inputs = db.get_config(config["id"])["inputs"]
        earlier_inputs = {k: v for k, v in inputs.items() if k not in NEW_INPUTS}
        db.set_config_inputs(config["id"], earlier_inputs)
    with TestClient(create_app(settings)) as c:  # the server after the update
        stored = c.get(f"/api/v1/configs/{config['id']}").json()
        names = [r["name"] for r in stored["derived"]["parameters"]]
        assert names == [p.name for p in PARAMETERS]
        assert stored["derived"]["reference_wind_model"] == "study"
        assert stored["state"] == "void" and "parameter table changed" in stored["void_reason"]
        # The earlier push is history, read as it was: its own rows and CRC, no 500.
        push = c.app.state.db.get_push(push_id)
        assert stored_launch(**push["launch"]).crc32 == old_crc  # recomputed, not read back
        holds = holds_of(push, c.app.state.db)
        assert holds.crc32 == f"0x{old_crc:08X}" and holds.reference_wind_model == "study"
        held = [r.name for r in holds.parameters]
        assert "thrust_n" in held and "thrust_n[0]" not in held  # the earlier table's names
        assert c.get("/api/v1/device").status_code == 200
        # Its inputs now state the model it was flown with: a rename is not an edit.
        assert stored["wind_model"] == "study" and stored["reference_wind_model"] is None
        revision = stored["revision"]
        body = {**CONFIG, "name": "battery A renamed"}
        renamed = edit(c, config["id"], body).json()
        assert renamed["revision"] == revision and renamed["name"] == "battery A renamed"


def test_a_relative_configuration_is_pushed_with_its_code_and_verifies(client):
    config = make_config(client, name="weathercocked", wind_model="relative")
    assert config["wind_model"] == "relative" and config["reference_wind_model"] is None
    assert config["derived"]["reference_wind_model"] == "relative"
    rows = {r["name"]: r["value"] for r in config["derived"]["parameters"]}
    assert rows["reference_wind_model"] == 1.0
    expected = solve_pitch(11_000.0, 10.0, wind_model="relative").pitch_rad
    assert rows["pitch_rad"] == pytest.approx(expected)  # solved under the RM's model
    pushed = client.post("/api/v1/device/push", json={"config_id": config["id"]}).json()
    assert pushed["committed"] is True
    data = client.post("/api/v1/device/verify", json={}).json()
    assert data["ok"] is True and data["reference_wind_model"] == "relative", data
    assert data["max_deviation_m"] <= 0.1
    assert device(client)["holds"]["reference_wind_model"] == "relative"
    # The RM's model alone decides the block: the rocket's is a run's input.
    mixed = make_config(client, name="mixed", wind_model="relative", reference_wind_model="study")
    mixed_rows = {r["name"]: r["value"] for r in mixed["derived"]["parameters"]}
    assert mixed_rows["reference_wind_model"] == 0.0
    assert mixed_rows["pitch_rad"] == pytest.approx(solve_pitch(11_000.0, 10.0).pitch_rad)


@pytest.mark.slow
def test_a_server_flying_a_rocket_with_curves_pushes_and_verifies_them(tmp_path):
    """`serve --vehicle` (OCS_VEHICLE_FILE): the example vehicle's thrust and drag
    curves reach every configuration, the unit's tables and the verification."""

    from app.vehicle_file import load_vehicle

    example = EXAMPLES_DIR / "rocket-with-curves.toml"
    settings = Settings(
        database_url=f"sqlite:///{tmp_path}/ocs.sqlite3", device_url=None, vehicle_file=example
    )
    vehicle = load_vehicle(example)
    with TestClient(create_app(settings)) as c:
        answered = c.get("/api/v1/vehicle").json()
        assert answered["thrust_curve"]["times_s"][-1] == 1.75
        assert answered["drag_curve"]["mach"][-1] == 3.0 and answered["drag_coefficient"] is None
        config = make_config(c, name="shaped motor")
        assert config["derived"]["vehicle"]["name"] == vehicle.name
        expected = solve_pitch(11_000.0, 10.0, vehicle).pitch_rad  # under its own curves
        assert config["derived"]["pitch_rad"] == pytest.approx(expected)
        rows = {r["name"]: r for r in config["derived"]["parameters"]}
        assert rows["thrust_points"]["value"] == 10.0 and rows["drag_points"]["value"] == 11.0
        assert rows["thrust_n[2]"]["table"] == "thrust_curve" and rows["pitch_rad"]["table"] is None
        pushed = c.post("/api/v1/device/push", json={"config_id": config["id"]}).json()
        assert pushed["committed"] is True
        folded = [rb for rb in pushed["readback"] if rb["table"] == "drag_curve"]
        assert len(folded) == 121 and all(rb["exact"] for rb in folded)
        verified = c.post("/api/v1/device/verify", json={}).json()
        assert verified["ok"] is True and verified["max_deviation_m"] <= 0.1, verified
        assert device(c)["verified"] is True
        # A warm charge (35 °C, c = 0.003/K: s = 1.06) is another configuration: its own
        # gamma0 and motor table, flown by the rocket and the RM alike.
        warm = make_config(c, name="warm charge", charge_temperature_c=35.0)
        assert warm["charge_temperature_c"] == 35.0
        assert warm["derived"]["charge_temperature_c"] == 35.0
        solved = solve_pitch(11_000.0, 10.0, vehicle, charge_temperature_c=35.0).pitch_rad
        assert warm["derived"]["pitch_rad"] == pytest.approx(solved)
        assert abs(solved - expected) > 1e-4
        times = {r["name"]: r["value"] for r in warm["derived"]["parameters"]}
        assert times["thrust_time_s[9]"] == pytest.approx(1.75 / 1.06)
        assert c.post("/api/v1/device/push", json={"config_id": warm["id"]}).json()["committed"]
        verified = c.post("/api/v1/device/verify", json={}).json()
        assert verified["ok"] is True and verified["max_deviation_m"] <= 0.1, verified
        pitch = c.post(
            "/api/v1/pitch",
            json={"range_m": 11_000.0, "wind_mps": 10.0, "charge_temperature_c": 35.0},
        ).json()
        assert pitch["pitch_rad"] == pytest.approx(solved) and pitch["charge_temperature_c"] == 35.0
        flown = c.post("/api/v1/simulate", json={"charge_temperature_c": -20.0}).json()
        assert flown["charge_temperature_c"] == -20.0
        assert flown["range_m"] != pytest.approx(
            c.post("/api/v1/simulate", json={}).json()["range_m"]
        )
        # Out of the bounds, or a motor it would make too fast: one line naming the field.
        r = c.post("/api/v1/configs", json={**CONFIG, "name": "x", "charge_temperature_c": 200.0})
        assert r.status_code == 422 and r.json()["detail"].startswith("charge_temperature_c:")


def test_a_vehicle_file_the_server_cannot_use_is_one_line(tmp_path):
    (tmp_path / "v.toml").write_text('thrust_curve = "missing.eng"\n')
    with pytest.raises(ValueError, match=r"vehicle_file.*thrust_curve: no such file"):
        Settings(database_url=f"sqlite:///{tmp_path}/ocs.sqlite3", vehicle_file=tmp_path / "v.toml")


def test_a_verify_in_the_moment_before_a_same_block_edit_is_carried_still_verifies(client):
    """Between an edit's write and the carry of its push, a verify sees a newer revision
    of the same block: the unit still holds exactly it, so it is not voided."""
    config = make_config(client)
    client.post("/api/v1/device/push", json={"config_id": config["id"]})
    db = client.app.state.db
    row = db.get_config(config["id"])
    db.update_config(
        config["id"],
        row["name"],
        {**row["inputs"], "wind_mps": 3.0, "notes": ""},
        row["derived"],
        row["etag"],
    )  # written as an edit is, its push not carried yet
    r = client.post("/api/v1/device/verify", json={}).json()
    assert r["ok"], r
