"""The server flies its vehicle file's `[loop]`: what an empty loop field
flies, said by GET /loop and in every `derived.loop`; a field given overrides it; a file
`ocsbench tune --write` wrote is one the server takes."""

from __future__ import annotations

import pytest
from fastapi.testclient import TestClient

from app.cli import main
from app.main import create_app
from app.settings import Settings
from app.vehicle_file import vehicle_toml
from sim import CorrectionLoop, Vehicle

FILE_LOOP = CorrectionLoop(gain_rad_per_m=3e-4, time_constant_s=0.4, alpha_limit_rad=0.06)
LAUNCH = {"name": "c", "range_m": 11_000.0, "wind_mps": 16.0, "reference_wind_mps": 10.0}


def server(tmp_path, loop: CorrectionLoop | None):
    path = tmp_path / "rocket.toml"
    path.write_text(vehicle_toml(Vehicle(), loop))
    settings = Settings(database_url=f"sqlite:///{tmp_path}/db", device_url=None, vehicle_file=path)
    return TestClient(create_app(settings))


def test_an_empty_loop_field_flies_the_files_loop(tmp_path):
    with server(tmp_path, FILE_LOOP) as c:
        assert c.get("/api/v1/loop").json() == FILE_LOOP.model_dump()
        saved = c.post("/api/v1/configs", json=LAUNCH).json()
        assert saved["derived"]["loop"] == FILE_LOOP.model_dump()
        assert saved["gain_rad_per_m"] is None  # the input stays empty: the server's, stated
        own = c.post(
            "/api/v1/configs", json={**LAUNCH, "name": "own k", "gain_rad_per_m": 1e-4}
        ).json()
        assert own["derived"]["loop"] == {**FILE_LOOP.model_dump(), "gain_rad_per_m": 1e-4}
        body = {
            "pitch_rad": 0.785,
            "wind_mps": 22.0,
            "reference_wind_mps": 10.0,
            "correction": True,
        }
        flown = c.post("/api/v1/simulate", json=body).json()
        assert flown["loop"] == FILE_LOOP.model_dump()
        default = c.post("/api/v1/simulate", json={**body, **CorrectionLoop().model_dump()})
        assert abs(default.json()["range_m"] - flown["range_m"]) > 1.0  # another loop flown
        assert c.get("/api/v1/table2").json()["loop"] == FILE_LOOP.model_dump()
        # a study of the configuration flies (and records) the loop it was saved with
        body = {"config_id": saved["id"], "dispersion": {"flights": 20}}
        study = c.post("/api/v1/montecarlo", json=body).json()
        assert c.get(f"/api/v1/montecarlo/{study['id']}").json()["request"]["loop"] == (
            FILE_LOOP.model_dump()
        )


def test_without_a_loop_in_the_file_the_defaults_fly(tmp_path):
    with server(tmp_path, None) as c:
        assert c.get("/api/v1/loop").json() == CorrectionLoop().model_dump()
        saved = c.post("/api/v1/configs", json=LAUNCH).json()
        assert saved["derived"]["loop"] == CorrectionLoop().model_dump()


def test_a_configuration_keeps_its_loop_when_the_server_restarts_with_another(tmp_path):
    with server(tmp_path, FILE_LOOP) as c:
        saved = c.post("/api/v1/configs", json=LAUNCH).json()
    with server(tmp_path, None) as c:  # (the same database, another file)
        again = c.get(f"/api/v1/configs/{saved['id']}").json()
        assert again["derived"]["loop"] == FILE_LOOP.model_dump()
        assert again["derived"]["crc32"] == saved["derived"]["crc32"]


@pytest.mark.slow
def test_the_file_tune_writes_is_one_the_server_flies(tmp_path, capsys):
    written = tmp_path / "tuned.toml"
    assert (
        main(
            [
                "tune",
                "--flights",
                "100",
                "--map-points",
                "2",
                "2",
                "--candidates",
                "5",
                "--workers",
                "1",
                "--write",
                str(written),
            ]
        )
        == 0
    )
    capsys.readouterr()
    from app.vehicle_file import read_vehicle_file

    tuned = read_vehicle_file(written).loop
    settings = Settings(
        database_url=f"sqlite:///{tmp_path}/db", device_url=None, vehicle_file=written
    )
    with TestClient(create_app(settings)) as c:
        assert c.get("/api/v1/loop").json() == tuned.model_dump()
