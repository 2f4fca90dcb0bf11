"""A study cut short says so: a stop of the server (SIGTERM or SIGKILL to its whole
process group, as a service manager or a terminal sends it) leaves it `aborted`
("the server stopped during the study") for the next start, never a crash. (A pool
worker's own death, `failed` in words: tests/app/api/test_montecarlo.py.)"""

from __future__ import annotations

import os
import signal
import subprocess
import time

import httpx
import pytest

from .test_cli_serve import child_pids, start, wait_up

pytestmark = pytest.mark.slow

BIG = {
    "pitch_rad": 0.785,
    "reference_wind_mps": 10.0,
    "dispersion": {"flights": 200_000, "seed": 7, "chunk_flights": 500},
}


def serve_in_its_group(tmp_path) -> tuple[subprocess.Popen, httpx.Client]:
    proc, port = start(tmp_path, stdout=subprocess.DEVNULL)
    wait_up(port)
    return proc, httpx.Client(base_url=f"http://127.0.0.1:{port}/api/v1", timeout=30)


def running_study(api: httpx.Client) -> int:
    study_id = api.post("/montecarlo", json=BIG).json()["id"]
    deadline = time.monotonic() + 60
    while api.get(f"/montecarlo/{study_id}").json()["progress"] <= 0.0:
        assert time.monotonic() < deadline, "the study never progressed"
        time.sleep(0.1)
    return study_id


def study_after_restart(tmp_path, study_id: int) -> dict:
    proc, api = serve_in_its_group(tmp_path)
    try:
        return api.get(f"/montecarlo/{study_id}").json()
    finally:
        api.close()
        proc.terminate()
        proc.wait(timeout=30)


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGKILL], ids=["SIGTERM", "SIGKILL"])
def test_a_stop_of_the_server_s_group_mid_study_is_an_interruption(tmp_path, signum):
    proc, api = serve_in_its_group(tmp_path)
    with api:
        study_id = running_study(api)
        # The group: the server and its pool's workers, as `kill -TERM -PGID` or a
        # service manager stopping it reaches them all at once (the workers first:
        # the order that read as a crash).
        for pid in [*descendants(proc.pid), proc.pid]:
            os.kill(pid, signum)
        proc.wait(timeout=30)
    study = study_after_restart(tmp_path, study_id)
    assert study["status"] == "aborted", study["error"]
    assert study["error"] == "the server stopped during the study"


def descendants(pid: int) -> list[int]:
    out, todo = [], [pid]
    while todo:
        for child in child_pids(todo.pop()):
            out.append(child)
            todo.append(child)
    return out


def cmdline(pid: int) -> str:
    try:
        with open(f"/proc/{pid}/cmdline", "rb") as f:
            return f.read().replace(b"\0", b" ").decode(errors="replace")
    except OSError:
        return ""
