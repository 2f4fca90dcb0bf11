"""The live scene: viser on loopback only, relayed at /scene/ behind the token."""

import time

import numpy as np
import pytest
from fastapi.testclient import TestClient
from starlette.websockets import WebSocketDisconnect

from app.main import create_app
from app.scene import (
    AXIS_LABELS_X_M,
    FOV_RAD,
    LABEL_ROWS,
    LABEL_SHARE_X,
    LABEL_SHARE_Z,
    LABEL_STEP_M,
    LABEL_Z_M,
    LEGEND_Z_M,
    MIN_ASPECT,
    UPDATES_PER_S,
    fitted_view,
    label_height,
)
from app.settings import Settings
from tests.live_server import free_port

from .conftest import wait_for_run

pytestmark = pytest.mark.scene  # (viser started: conftest's settings)

TOKEN = "scene-token-for-the-lan-test"


def fly(client) -> dict:
    """One corrected flight, finished (the scene then draws it)."""
    run_id = client.post(
        "/api/v1/runs", json={"pitch_rad": 0.6, "wind_mps": 12.0, "correction": True}
    ).json()["id"]
    return wait_for_run(client, run_id)


def test_the_relay_serves_the_viser_page(client):
    r = client.get("/scene/")
    assert r.status_code == 200 and b"Viser" in r.content


@pytest.mark.parametrize(
    "path", ["/scene/a%20b", "/scene/..%2F..%2Fetc", "/scene/%3Cscript%3E", "/scene/%00"]
)
def test_a_scene_path_that_is_no_asset_is_refused_not_a_500(client, path):
    r = client.get(path)
    assert r.status_code in (400, 404) and "detail" in r.json(), r.text


def test_viser_listens_on_loopback_even_when_the_app_is_on_the_network(tmp_path):
    settings = Settings(
        host="0.0.0.0", token=TOKEN, viser_port=free_port(), database_url=f"sqlite:///{tmp_path}/db"
    )
    with TestClient(create_app(settings)) as c:
        assert c.app.state.scene.server.get_host() == "127.0.0.1"
        assert c.get("/scene/").status_code == 401
        assert c.get(f"/scene/?token={TOKEN}").status_code == 200  # (the link sets the cookie)
        c.cookies.clear()
        with pytest.raises(WebSocketDisconnect) as info, c.websocket_connect("/scene") as ws:
            ws.receive_bytes()
        assert info.value.code == 4401


def test_a_run_grows_in_the_scene_in_chunks(client):
    scene = client.app.state.scene
    run = fly(client)
    run_id = run["id"]
    duration = run["summary"]["flight_time_s"] / 10.0  # played at 10x real time
    deadline = time.monotonic() + duration + 10
    impact = f"/runs/{run_id}/rocket/impact"
    handle = scene.server.scene.get_handle_by_name
    while (first := handle(f"/runs/{run_id}/rocket/growing/0000")) is None:
        assert time.monotonic() < deadline, "the run did not start to grow"
        time.sleep(0.02)
    # Each chunk is its own node while it grows: no update resends the whole path.
    assert len(first.points) < 0.1 * len(run["series"]["t"])
    while handle(impact) is None:
        assert time.monotonic() < deadline, "the run was not drawn"
        time.sleep(0.1)
    chunks = int(duration * UPDATES_PER_S)
    assert scene.updates_sent >= chunks - 1
    # Played, its chunks are one node: a kept run costs two nodes, not hundreds.
    assert handle(f"/runs/{run_id}/rocket/growing/0000") is None
    assert len(handle(f"/runs/{run_id}/rocket/path").points) == len(run["series"]["t"]) - 1
    # Readable in km: labelled axes, a legend, the run's number and range at its impact,
    # and the camera fitted to this flight (a side view of its plane).
    while (label := handle(f"/runs/{run_id}/label")) is None:
        assert time.monotonic() < deadline, "the impact was not labelled"
        time.sleep(0.05)
    assert label.text == f"run {run_id}: {run['summary']['range_m']:,.0f} m"
    assert handle("/axes/range/10").text == "10 km" and handle("/legend").text == "red: the rocket"
    assert handle("/legend-reference").text == "blue: the reference model (RM)"
    camera = scene.server.initial_camera
    flight = (run["summary"]["range_m"], run["summary"]["apogee_m"])
    look_at, position = fitted_view([flight])
    assert camera.look_at == pytest.approx(look_at, rel=1e-6)
    assert camera.position == pytest.approx(position, rel=1e-6)
    assert camera.fov == pytest.approx(FOV_RAD)
    assert client.delete("/api/v1/scene/runs").status_code == 204
    assert scene.server.scene.get_handle_by_name(impact) is None


def test_a_burst_of_runs_draws_on_a_bounded_pool_and_keeps_the_last(client, monkeypatch):
    import threading

    import app.scene as live

    monkeypatch.setattr(live, "KEEP_RUNS", 3)
    scene = client.app.state.scene
    run = wait_for_run(
        client, client.post("/api/v1/runs", json={"pitch_rad": 0.6, "wind_mps": 12.0}).json()["id"]
    )
    series = client.get(f"/api/v1/runs/{run['id']}").json()["series"]
    short = {k: v[:40] for k, v in series.items()}  # 2 s of flight: 0.2 s to draw
    before = threading.active_count()
    played = [scene.play(1000 + i, short) for i in range(60)]
    assert threading.active_count() <= before + live.PLAYERS
    assert played.count(None) >= 60 - live.PLAYERS - live.MAX_WAITING  # not queued forever
    for future in played:
        if future is not None:
            future.result(timeout=60)
    kept = [
        i
        for i in range(1000, 1060)
        if scene.server.scene.get_handle_by_name(f"/runs/{i}/rocket/impact") is not None
    ]
    assert len(kept) == 3 and sorted(scene._runs) == kept  # (in the order they ended)


def test_no_viewer_can_open_a_public_share_tunnel(client):
    """viser's share tunnel would expose the scene past the app's token: the button is
    hidden and a viewer's request for one is refused (no tunnel, no connection)."""
    import app.scene as live

    server = client.app.state.scene.server
    assert server.request_share_url is live._no_share_tunnel  # what a ShareUrlRequest runs
    assert server.request_share_url() is None


def test_a_run_is_hidden_and_shown_again_in_the_scene(client):
    scene = client.app.state.scene
    run = fly(client)
    run_id = run["id"]
    deadline = time.monotonic() + 30
    while not client.get("/api/v1/scene/runs").json():
        assert time.monotonic() < deadline, "the run did not reach the scene"
        time.sleep(0.02)
    listed = client.get("/api/v1/scene/runs").json()
    assert listed == [{"id": run_id, "range_m": run["summary"]["range_m"], "visible": True}]
    node = scene.server.scene.get_handle_by_name(f"/runs/{run_id}")
    r = client.put(f"/api/v1/scene/runs/{run_id}", json={"visible": False})
    assert r.status_code == 200 and node.visible is False
    assert client.get("/api/v1/scene/runs").json()[0]["visible"] is False
    # Its paths, impacts and label are under that one node: all hidden with it.
    while scene.server.scene.get_handle_by_name(f"/runs/{run_id}/label") is None:
        assert time.monotonic() < deadline, "the run was not drawn"
        time.sleep(0.05)
    assert client.put(f"/api/v1/scene/runs/{run_id}", json={"visible": True}).status_code == 200
    assert node.visible is True
    for body, field in (
        ({"visible": 1}, "visible"),
        ({"visible": "no"}, "visible"),
        ({}, "visible"),
        ({"visible": True, "x": 1}, "x"),
    ):
        r = client.put(f"/api/v1/scene/runs/{run_id}", json=body)
        assert r.status_code == 422 and field in r.text, body
    assert node.visible is True
    r = client.put("/api/v1/scene/runs/999", json={"visible": False})
    assert r.status_code == 404 and "run 999 is not in the live scene" in r.text
    client.delete("/api/v1/scene/runs")
    assert client.get("/api/v1/scene/runs").json() == []
    assert client.put(f"/api/v1/scene/runs/{run_id}", json={"visible": True}).status_code == 404


def test_impact_labels_of_near_runs_are_stacked_and_none_climbs_out_of_view():
    """Impacts closer than a label's width (9,0xx and 11,000 m overlapped on a phone):
    each new label on the next row above; far ones on the first; four rows at most."""
    assert label_height(11_000.0, []) == LABEL_Z_M
    assert label_height(11_000.0, [9_021.0]) == LABEL_Z_M + LABEL_STEP_M
    assert label_height(11_000.0, [9_021.0, 10_500.0]) == LABEL_Z_M + 2 * LABEL_STEP_M
    assert label_height(11_000.0, [25_000.0, 3_000.0]) == LABEL_Z_M  # far: no overlap
    heights = {label_height(11_000.0, [11_000.0] * n) for n in range(20)}
    assert len(heights) == LABEL_ROWS and max(heights) < 4_000.0  # under a flight's apogee


def in_view(point, view, aspect=MIN_ASPECT):
    """Where (x, z) of the flight's plane lands in the frame: -1..1 each way."""
    (cx, _, cz), (_, y, _) = view
    tan = np.tan(FOV_RAD / 2)
    return (point[0] - cx) / (-y * tan * aspect), (point[1] - cz) / (-y * tan)


def test_the_view_holds_every_kept_flight_and_its_labels_in_the_narrowest_frame():
    """A 25 km flight, then an 8 km one and one blown behind the launcher: the view of
    the three holds every impact and apogee, the launcher's altitude labels and the
    legend, inside the share the fixed-size labels leave free, at the narrowest frame."""
    flights = [(25_000.0, 9_500.0), (8_000.0, 2_400.0), (-300.0, 600.0)]
    view = fitted_view(flights)
    points = [(r, 0.0) for r, _ in flights] + [(r / 2, a) for r, a in flights]
    points += [(AXIS_LABELS_X_M, 0.0), (0.0, LEGEND_Z_M)]
    points += [(8_000.0, LABEL_Z_M + (LABEL_ROWS - 1) * LABEL_STEP_M)]  # the top label row
    for p in points:
        u, v = in_view(p, view)
        assert abs(u) <= 1 - LABEL_SHARE_X + 1e-9 and abs(v) <= 1 - LABEL_SHARE_Z + 1e-9, p
    # Not a view of the newest alone: that one cut the 25 km flight off.
    assert abs(in_view((25_000.0, 0.0), fitted_view(flights[1:]))[0]) > 1
    # Fitted, not far away: the widest extent fills its share of the frame.
    extents = [in_view(p, view) for p in points]
    assert max(
        max(abs(u) for u, _ in extents) / (1 - LABEL_SHARE_X),
        max(abs(v) for _, v in extents) / (1 - LABEL_SHARE_Z),
    ) == pytest.approx(1.0)
