"""PATCH /runs/{id}: a label and notes beside a run, which itself stays as flown."""

import json
import sqlite3

import pytest
from fastapi.testclient import TestClient

from app.main import create_app

from .conftest import wait_for_run

FLIGHT = {"pitch_rad": 0.785, "wind_mps": 12.0, "correction": True}


@pytest.fixture
def run(client):
    return wait_for_run(client, client.post("/api/v1/runs", json=FLIGHT).json()["id"])


def test_a_label_and_notes_are_kept_beside_the_run_which_stays_as_flown(client, run):
    r = client.patch(
        f"/api/v1/runs/{run['id']}", json={"label": "pad 2, gusty", "notes": "gust at 14 s\nok"}
    )
    assert r.status_code == 200
    assert r.json()["label"] == "pad 2, gusty" and r.json()["series"] is None
    again = client.get(f"/api/v1/runs/{run['id']}").json()
    assert (again["label"], again["notes"]) == ("pad 2, gusty", "gust at 14 s\nok")
    for key in ("request", "summary", "series", "status", "created_at", "finished_at"):
        assert again[key] == run[key], key
    listed = client.get("/api/v1/runs").json()[0]
    assert (listed["label"], listed["notes"]) == ("pad 2, gusty", "gust at 14 s\nok")


def test_a_field_left_out_keeps_its_value_and_an_empty_one_clears_it(client, run):
    url = f"/api/v1/runs/{run['id']}"
    assert run["label"] == "" and run["notes"] == ""
    client.patch(url, json={"label": "first", "notes": "n"})
    assert client.patch(url, json={"notes": "changed"}).json()["label"] == "first"
    cleared = client.patch(url, json={"label": ""}).json()
    assert (cleared["label"], cleared["notes"]) == ("", "changed")
    assert client.get(url).json()["label"] == "" and client.get(url).json()["notes"] == "changed"


@pytest.mark.parametrize(
    ("body", "field", "says"),
    [
        ({}, "label or notes", "give at least one"),
        ({"label": None}, "label", "input should be a valid string (got None)"),
        ({"label": 5}, "label", "string"),
        ({"label": "x" * 81}, "label", "80"),
        ({"label": "a\u202eb"}, "label", "U+202E"),
        ({"label": "a\nb"}, "label", "U+000A"),
        ({"notes": "x" * 2001}, "notes", "2000"),
        ({"notes": "bell\x07"}, "notes", "U+0007"),
        ({"label": "ok", "summary": {}}, "summary", "unknown field"),
        ({"label": "   "}, "label", "only spaces"),
        ({"label": "a\ufffeb"}, "label", "U+FFFE"),
        ({"notes": "x\ufdd0"}, "notes", "U+FDD0"),
    ],
)
def test_bad_notes_are_refused_with_the_field_and_nothing_changes(client, run, body, field, says):
    url = f"/api/v1/runs/{run['id']}"
    client.patch(url, json={"label": "kept", "notes": "kept too"})
    r = client.patch(url, json=body)
    assert r.status_code == 422
    detail = r.json()["detail"]  # the one line a person reads
    assert detail.startswith(field) and says in detail, detail
    after = client.get(url).json()
    assert (after["label"], after["notes"]) == ("kept", "kept too")


def test_notes_on_a_run_that_does_not_exist_are_a_404(client):
    r = client.patch("/api/v1/runs/999", json={"label": "x"})
    assert r.status_code == 404 and "run 999 does not exist" in r.text


def test_a_run_stored_by_an_older_server_is_read_under_todays_names(settings):
    """A database from before labels and the series' renaming: its runs table has no
    label or notes, its series the keys f, f_m, x_m, y_m."""
    with TestClient(create_app(settings)) as client:
        run = wait_for_run(client, client.post("/api/v1/runs", json=FLIGHT).json()["id"])
    old_names = {"x_reference": "x_m", "y_reference": "y_m", "f_rocket": "f", "f_reference": "f_m"}
    series = {old_names.get(k, k): v for k, v in run["series"].items()}
    db = sqlite3.connect(settings.database_path)
    db.execute("UPDATE runs SET series = ?", (json.dumps(series),))
    db.execute("ALTER TABLE runs DROP COLUMN label")
    db.execute("ALTER TABLE runs DROP COLUMN notes")
    db.commit()
    db.close()
    with TestClient(create_app(settings)) as client:
        again = client.get(f"/api/v1/runs/{run['id']}").json()
        assert again["series"] == run["series"]
        assert again["label"] == "" and again["notes"] == ""
        csv_header = client.get(f"/api/v1/runs/{run['id']}/trajectory.csv").text.splitlines()[0]
        assert "f_rocket_m,f_reference_m" in csv_header
        assert client.patch(f"/api/v1/runs/{run['id']}", json={"label": "old"}).status_code == 200
