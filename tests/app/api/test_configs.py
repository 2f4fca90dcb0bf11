from concurrent.futures import ThreadPoolExecutor

import pytest

from app.resources import EXAMPLES_DIR as EXAMPLES
from device.spec import PARAMETERS, PROTOCOL_VERSION

from .conftest import edit
from .problems import assert_at_fields

BODY = {"name": "battery A", "range_m": 11_000.0, "wind_mps": 12.0, "correction": True}


def test_create_list_read_update_delete(client):
    created = client.post("/api/v1/configs", json=BODY)
    assert created.status_code == 201
    config = created.json()
    assert config["name"] == "battery A" and config["range_m"] == 11_000.0
    assert [c["id"] for c in client.get("/api/v1/configs").json()] == [config["id"]]
    assert client.get(f"/api/v1/configs/{config['id']}").json() == config
    updated = edit(client, config["id"], {**BODY, "wind_mps": 4.0})
    assert updated.status_code == 200 and updated.json()["wind_mps"] == 4.0
    assert client.delete(f"/api/v1/configs/{config['id']}").status_code == 204
    assert client.get(f"/api/v1/configs/{config['id']}").status_code == 404


def test_duplicate_name_is_409_and_keeps_the_first(client):
    first = client.post("/api/v1/configs", json=BODY).json()
    r = client.post("/api/v1/configs", json={**BODY, "wind_mps": 1.0})
    assert r.status_code == 409
    assert "battery A" in r.json()["detail"]
    assert client.get(f"/api/v1/configs/{first['id']}").json()["wind_mps"] == 12.0


def test_invalid_config_is_422_and_nothing_is_stored(client):
    r = client.post("/api/v1/configs", json={**BODY, "wind_mps": 99})
    assert r.status_code == 422 and r.json()["detail"].startswith("wind_mps:")
    assert client.get("/api/v1/configs").json() == []


def test_missing_config_is_404(client):
    assert client.get("/api/v1/configs/999").status_code == 404
    assert edit(client, 999, BODY).status_code == 404
    assert client.delete("/api/v1/configs/999").status_code == 404


def test_a_configuration_is_stored_whole_with_its_derived_block(client):
    config = client.post("/api/v1/configs", json=BODY).json()
    assert config["state"] == "draft" and config["revision"] == 1
    assert config["reference_wind_mps"] is None  # stored as given: the measured wind is used
    derived = config["derived"]
    assert derived["pitch_solved"] and derived["reference_wind_mps"] == 12.0
    assert derived["target_range_m"] == 11_000.0
    params = {p["name"]: p["value"] for p in derived["parameters"]}
    assert params["pitch_rad"] == derived["pitch_rad"] and params["target_range_m"] == 11_000.0
    assert derived["crc32"].startswith("0x") and len(derived["crc32"]) == 10


def test_gamma0_with_a_target_keeps_the_target(client):
    body = {"name": "direct", "pitch_rad": 0.55, "target_range_m": 10_500.0, "wind_mps": 5.0}
    config = client.post("/api/v1/configs", json=body).json()
    assert config["target_range_m"] == 10_500.0 and config["range_m"] is None
    assert config["derived"]["target_range_m"] == 10_500.0
    saved_again = edit(client, config["id"], body).json()
    assert saved_again["target_range_m"] == 10_500.0 and saved_again["revision"] == 1


def test_launch_inputs_are_required_and_named(client):
    r = client.post("/api/v1/configs", json={"name": "x", "wind_mps": 5.0})
    assert r.status_code == 422 and r.json()["detail"].startswith("pitch_rad or range_m:")
    r = client.post("/api/v1/configs", json={"name": "x", "range_m": 9_000.0})
    assert r.status_code == 422 and r.json()["detail"].startswith("wind_mps: required")
    r = client.post("/api/v1/configs", json={"name": "x", "range_m": 40_000.0, "wind_mps": 5.0})
    assert r.status_code == 422 and "beyond reach" in r.json()["detail"]
    assert client.get("/api/v1/configs").json() == []


def test_the_launch_record_is_for_a_verified_configuration_only(client):
    config = client.post("/api/v1/configs", json=BODY).json()
    r = client.get(f"/api/v1/configs/{config['id']}/record")
    assert r.status_code == 409 and "draft, not verified" in r.json()["detail"]
    client.post("/api/v1/device/push", json={"config_id": config["id"]})
    assert client.post("/api/v1/device/verify", json={}).json()["ok"]
    record = client.get(f"/api/v1/configs/{config['id']}/record").json()
    assert record["config"]["id"] == config["id"] and record["config"]["state"] == "verified"
    assert record["crc32"] == config["derived"]["crc32"]
    assert abs(record["pitch_deg"] - 30.0) < 5 and len(record["parameters"]) == len(PARAMETERS)
    assert (
        record["unit"]["board"] == "host-tcp"
        and record["unit"]["protocol_version"] == PROTOCOL_VERSION
    )
    assert record["unit"]["active_crc32"] == record["crc32"]
    assert record["verification"]["ok"] and record["verification"]["max_deviation_m"] <= 0.1
    assert record["verified_at"] >= record["pushed_at"]
    edit(client, config["id"], {**BODY, "wind_mps": 1.0})
    r = client.get(f"/api/v1/configs/{config['id']}/record")
    assert r.status_code == 409 and "draft" in r.json()["detail"]


def test_a_configuration_saved_by_an_earlier_version_is_answered_not_a_500(client):
    import json

    db = client.app.state.db
    old = {"pitch_rad": None, "range_m": None, "wind_mps": 10.0, "correction": False}
    db._run(
        "INSERT INTO configs (name, body, created_at, updated_at) VALUES (?, ?, '', '')",
        ("old", json.dumps(old)),
    )
    listed = client.get("/api/v1/configs")
    assert listed.status_code == 200 and listed.json()[0]["derived"] is None
    config_id = listed.json()[0]["id"]
    r = client.post("/api/v1/runs", json={"config_id": config_id})
    assert r.status_code == 409 and "edit and save it" in r.json()["detail"]


def test_a_name_must_be_readable(client):
    for name, why in (
        ("   ", "only spaces"),
        ("a\x00b", "U+0000"),
        ("evil\u202egnp.exe", "U+202E"),
    ):
        r = client.post("/api/v1/configs", json={**BODY, "name": name})
        assert r.status_code == 422 and r.json()["detail"].startswith("name:"), r.text
        assert why in r.json()["detail"]
    assert client.get("/api/v1/configs").json() == []
    assert (
        client.post("/api/v1/configs", json={**BODY, "name": "Batterie Süd – γ 30°"}).status_code
        == 201
    )


def test_a_configuration_saved_under_older_bounds_is_refused_not_a_500(client):
    saved = client.post(
        "/api/v1/configs", json={"name": "old bounds", "pitch_rad": 0.785, "wind_mps": 10.0}
    ).json()
    db = client.app.state.db  # as an earlier version, whose gamma0 went down to 0, stored it
    db._run(
        "UPDATE configs SET body = json_set(body, '$.pitch_rad', 0.01) WHERE id = ?",
        (saved["id"],),
    )
    assert client.get(f"/api/v1/configs/{saved['id']}").status_code == 200
    for path in ("/api/v1/runs", "/api/v1/device/push/preview", "/api/v1/device/push"):
        r = client.post(path, json={"config_id": saved["id"]})
        assert r.status_code == 409, (path, r.text)
        assert "outside today's bounds (pitch_rad: must be in [" in r.json()["detail"]
        assert r.json()["detail"].endswith("edit and save it")
        assert_at_fields(r, "pitch_rad: must be in [")  # (the page marks γ0)


@pytest.mark.parametrize("field", ["wind_mps", "reference_wind_mps", "pitch_rad"])
def test_a_subnormal_number_is_refused_naming_the_field_not_a_500(client, field):
    # (schemathesis found it: the bounds took -2.2e-311, the unit's block did not)
    body = {"name": "tiny", "pitch_rad": 0.7, "wind_mps": 10.0, field: -2.225073858507e-311}
    r = client.post("/api/v1/configs", json=body)
    assert r.status_code == 422
    assert r.json()["detail"] == f"{field}: must be 0 or at least 2.23e-308 in magnitude"
    assert client.get("/api/v1/configs").json() == []


ENG = {"filename": "m122-shaped.eng", "text": (EXAMPLES / "m122-shaped.eng").read_text()}
CSV = {"filename": "cd-122mm.csv", "text": (EXAMPLES / "cd-122mm.csv").read_text()}


def test_a_configuration_with_its_own_curve_files_flies_and_pushes_them(client):
    """The operator's files as JSON text fields: read, flown, kept, on the unit."""
    from app.vehicle_file import load_vehicle
    from sim import solve_pitch

    body = {
        "name": "own curves",
        "range_m": 11_000.0,
        "wind_mps": 10.0,
        "thrust_curve_file": ENG,
        "drag_curve_file": CSV,
        "drag_form_factor": 2.4242008,
    }
    r = client.post("/api/v1/configs", json=body)
    assert r.status_code == 201, r.text
    config = r.json()
    assert config["thrust_curve_file"] == ENG and config["drag_curve_file"] == CSV  # as uploaded
    vehicle = config["derived"]["vehicle"]
    assert vehicle["thrust_curve"]["times_s"][:2] == [0.0, 0.02] and vehicle["thrust_n"] is None
    assert vehicle["drag_curve"]["mach"][-1] == 3.0 and vehicle["drag_form_factor"] == 2.4242008
    example = load_vehicle(EXAMPLES / "rocket-with-curves.toml")
    flown = example.model_copy(
        update={"name": vehicle["name"], "charge_temperature_coefficient_per_k": 0.0}
    )
    assert config["derived"]["pitch_rad"] == pytest.approx(solve_pitch(11e3, 10.0, flown).pitch_rad)
    pushed = client.post("/api/v1/device/push", json={"config_id": config["id"]}).json()
    assert pushed["committed"] is True
    tables = {t["name"]: t for t in pushed["tables"]}
    assert tables["thrust_curve"]["points"] == 10 and tables["drag_curve"]["points"] == 11
    assert tables["thrust_curve"]["exact"] and tables["drag_curve"]["crc32"].startswith("0x")
    verified = client.post("/api/v1/device/verify", json={}).json()
    assert verified["ok"] is True and verified["max_deviation_m"] <= 0.1
    one_off = client.post("/api/v1/simulate", json={"thrust_curve_file": ENG}).json()
    assert one_off["thrust_curve"] is True and one_off["drag_curve"] is False
    files = {k: body[k] for k in ("thrust_curve_file", "drag_curve_file", "drag_form_factor")}
    pitch = client.post("/api/v1/pitch", json={"range_m": 11e3, "wind_mps": 10.0, **files})
    assert pitch.json()["pitch_rad"] == pytest.approx(config["derived"]["pitch_rad"])


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        (
            {"thrust_curve_file": {**ENG, "text": ENG["text"].replace("0.60 24669", "0.10 1")}},
            "thrust_curve_file: m122-shaped.eng: line 9: time 0.1 s is not after 0.2 s",
        ),
        (
            {"thrust_curve_file": {**ENG, "text": ENG["text"].replace("P      20.5", "P      25")}},
            "thrust_curve_file: m122-shaped.eng: the propellant mass 25 kg disagrees",
        ),
        (
            {"drag_curve_file": {**CSV, "text": "mach,cd\n"}},
            "drag_curve_file: cd-122mm.csv: the curve is empty",
        ),
        ({"drag_form_factor": 2.0}, "drag_form_factor: only with drag_curve_file"),
        (
            {"drag_curve_file": CSV, "drag_form_factor": 50.0},
            "drag_form_factor: must be in [0.1, 10] (got 50.0)",
        ),
        ({"thrust_curve_file": {**ENG, "text": "x" * 70_000}}, "thrust_curve_file.text: "),
        ({"thrust_curve_file": {**ENG, "filename": "m\u202e.eng"}}, "thrust_curve_file.filename:"),
    ],
)
def test_a_bad_curve_file_is_a_422_naming_the_field_file_and_line(client, changes, message):
    body = {"name": "bad curves", "range_m": 11_000.0, "wind_mps": 10.0, **changes}
    r = client.post("/api/v1/configs", json=body)
    assert r.status_code == 422 and message in r.json()["detail"], r.text
    assert_at_fields(r, message)
    assert all(c["name"] != "bad curves" for c in client.get("/api/v1/configs").json())


def test_an_edit_of_a_version_changed_since_is_409_with_the_current_one(client):
    """Two editors read the same version: the first edit wins, the second is refused
    with the configuration as it is now, nothing written; sent again based on that
    version, it overwrites."""
    config = client.post("/api/v1/configs", json=BODY).json()
    first = client.put(
        f"/api/v1/configs/{config['id']}",
        json={**BODY, "wind_mps": 4.0, "based_on": config["etag"]},
    )
    assert first.status_code == 200 and first.json()["etag"] != config["etag"]
    second = client.put(
        f"/api/v1/configs/{config['id']}",
        json={**BODY, "wind_mps": 9.0, "based_on": config["etag"]},
    )
    assert second.status_code == 409
    assert second.json()["detail"].startswith(
        f"based_on: configuration {config['id']} (battery A) was changed elsewhere at "
    )
    assert second.json()["current"] == first.json()
    assert client.get(f"/api/v1/configs/{config['id']}").json() == first.json()  # not written
    again = {**BODY, "wind_mps": 9.0, "based_on": first.json()["etag"]}
    overwrite = client.put(f"/api/v1/configs/{config['id']}", json=again)
    assert overwrite.status_code == 200 and overwrite.json()["wind_mps"] == 9.0


def test_an_edit_names_the_version_it_is_based_on(client):
    config = client.post("/api/v1/configs", json=BODY).json()
    r = client.put(f"/api/v1/configs/{config['id']}", json={**BODY, "wind_mps": 4.0})
    assert r.status_code == 422 and r.json()["detail"].startswith("based_on: field required")
    assert client.get(f"/api/v1/configs/{config['id']}").json() == config


def test_concurrent_editors_of_one_version_lose_nothing(tmp_path):
    """80 PUTs from 8 threads, all based on the same version, on a real server: exactly
    one is written, 79 are refused (before, 80 x 200: the last silently won)."""
    import httpx

    from tests.live_server import serve

    with serve(tmp_path / "db.sqlite3", scene=False) as url:
        api = httpx.Client(base_url=url + "/api/v1", timeout=30)
        config = api.post("/configs", json=BODY).json()

        def put(i: int) -> int:
            body = {**BODY, "wind_mps": 1.0 + i / 10, "based_on": config["etag"]}
            return api.put(f"/configs/{config['id']}", json=body).status_code

        with ThreadPoolExecutor(8) as pool:
            codes = list(pool.map(put, range(80)))
        assert sorted(codes) == [200] + [409] * 79
        assert api.get(f"/configs/{config['id']}").json()["revision"] == config["revision"] + 1
