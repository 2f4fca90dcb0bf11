import socket
import threading
import time

import pytest
from fastapi.testclient import TestClient

from app.main import create_app
from app.settings import Settings
from device.emulator import start_emulator


@pytest.fixture(scope="session")
def shared_unit():
    """One emulated unit (the host build over TCP) for every API test of a process that
    only needs a unit to answer; a test of the unit itself asks for a fresh one."""
    with start_emulator("host", "tcp") as emulator:
        yield emulator.url


@pytest.fixture
def settings(tmp_path, request):
    """A server of its own (its own database); its unit the shared one, or with
    `@pytest.mark.fresh_unit` the server's own embedded emulator, just booted."""
    fresh = request.node.get_closest_marker("fresh_unit") is not None
    url = None if fresh else request.getfixturevalue("shared_unit")
    return Settings(database_url=f"sqlite:///{tmp_path}/ocs.sqlite3", device_url=url)


@pytest.fixture
def client(settings):
    with TestClient(create_app(settings)) as c:
        yield c


def wait_until_done(client, path, timeout=60.0):
    """GET `path` until its status is no longer 'running' (a run, a study)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        item = client.get(path).json()
        if item["status"] != "running":
            return item
        time.sleep(0.02)
    raise AssertionError(f"{path} still running after {timeout} s")


def wait_for_run(client, run_id):
    return wait_until_done(client, f"/api/v1/runs/{run_id}")


@pytest.fixture
def silent_device():
    """A TCP peer that accepts and never answers: a device that hangs."""
    server = socket.create_server(("127.0.0.1", 0))
    held = []
    stop = threading.Event()

    def accept():
        server.settimeout(0.1)
        while not stop.is_set():
            try:
                held.append(server.accept()[0])
            except TimeoutError:
                continue
            except OSError:  # closed at teardown
                return

    threading.Thread(target=accept, daemon=True).start()
    yield f"socket://127.0.0.1:{server.getsockname()[1]}"
    stop.set()
    server.close()
    for s in held:
        s.close()


def edit(client, config_id, body: dict):
    """PUT /configs/{id} as an editor does: based on the version just read."""
    etag = client.get(f"/api/v1/configs/{config_id}").json().get("etag", "none")
    return client.put(f"/api/v1/configs/{config_id}", json={**body, "based_on": etag})
