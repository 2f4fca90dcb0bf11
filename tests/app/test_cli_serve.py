"""`ocsbench serve`, the command `make run` starts: URLs, token, clean stop."""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import signal
import subprocess
import sys
import time
import urllib.error
import urllib.request
from pathlib import Path

import pytest

from tests.live_server import free_port


def start(
    tmp_path, *args: str, stdout=subprocess.PIPE, env: dict | None = None
) -> tuple[subprocess.Popen, int]:
    exe = shutil.which("ocsbench", path=str(Path(sys.executable).parent))
    port = free_port()
    env = {
        "PATH": str(Path(sys.executable).parent) + ":/usr/bin:/bin",
        "OCS_DATABASE_URL": f"sqlite:///{tmp_path}/serve.sqlite3",
        "OCS_VISER_PORT": str(free_port()),
        **(env or {}),
    }
    proc = subprocess.Popen(
        [exe, "serve", "--port", str(port), *args],
        stdout=stdout,
        stderr=subprocess.STDOUT,
        text=True,
        env=env,
        cwd=tmp_path,
    )
    return proc, port


def get(url: str, token: str | None = None):
    request = urllib.request.Request(
        url, headers={"Authorization": f"Bearer {token}"} if token else {}
    )
    with urllib.request.urlopen(request, timeout=5) as r:
        return r.status, json.loads(r.read())


def wait_up(port: int, token: str | None = None) -> None:
    deadline = time.monotonic() + 30
    while True:
        try:
            get(f"http://127.0.0.1:{port}/api/v1/health", token)
            return
        except urllib.error.HTTPError:
            return  # up, answering (401 off loopback)
        except OSError:
            assert time.monotonic() < deadline, "server did not come up"
            time.sleep(0.1)


def child_pids(pid: int) -> list[int]:
    out = subprocess.run(["pgrep", "-P", str(pid)], capture_output=True, text=True).stdout
    return [int(p) for p in out.split()]


def alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return Path(f"/proc/{pid}/stat").read_text().split()[2] != "Z"


def stop(proc: subprocess.Popen) -> str:
    proc.send_signal(signal.SIGTERM)
    out, _ = proc.communicate(timeout=20)
    # uvicorn shuts down, then re-raises the signal it caught: -SIGTERM after a clean stop.
    assert proc.returncode in (0, -signal.SIGTERM), out
    assert "Application shutdown complete" in out
    return out


@pytest.mark.slow
def test_serve_on_loopback_prints_its_urls_and_stops_cleanly(tmp_path):
    proc, port = start(tmp_path)
    wait_up(port)
    assert get(f"http://127.0.0.1:{port}/api/v1/health") == (200, {"status": "ok"})
    _, device = get(f"http://127.0.0.1:{port}/api/v1/device")
    assert device["connected"] and device["emulated"]
    children = child_pids(proc.pid)
    assert children, "the server started the emulator"
    out = stop(proc)
    assert f"dashboard       http://127.0.0.1:{port}/" in out
    assert "vehicle         122 mm unguided rocket (study, Table 1) (built in)" in out
    assert f"http://127.0.0.1:{port}/scene/" in out and "token" not in out
    time.sleep(0.2)
    assert not [pid for pid in children if alive(pid)], "the emulator outlived the server"


@pytest.mark.slow
def test_serve_on_the_network_generates_and_prints_a_token(tmp_path):
    proc, port = start(tmp_path, "--host", "0.0.0.0")
    try:
        wait_up(port)
        try:
            get(f"http://127.0.0.1:{port}/api/v1/health")
            raise AssertionError("no token needed off loopback")
        except urllib.error.HTTPError as exc:
            assert exc.code == 401
    finally:
        out = stop(proc)
    links = [line.split()[-1] for line in out.splitlines() if line.startswith("dashboard")]
    assert links[0].startswith(f"http://127.0.0.1:{port}/?token=") and len(links) >= 2
    token = links[0].split("?token=")[1]
    assert len(token) >= 24 and all(link.endswith(f"/?token={token}") for link in links)
    # A phone's link (the first LAN address) with its QR code, to scan.
    phone = [line for line in out.splitlines() if line.startswith("on a phone")]
    assert len(phone) == 1 and phone[0].split()[-1] in links[1:]
    assert sum(1 for line in out.splitlines() if "▀" in line or "▄" in line) > 10
    assert out.count(token) == len(links) + 1  # only inside the links


def test_bad_port_is_one_line(tmp_path):
    exe = shutil.which("ocsbench", path=str(Path(sys.executable).parent))
    proc = subprocess.run(
        [exe, "serve", "--port", "70000"], capture_output=True, text=True, timeout=30, cwd=tmp_path
    )
    assert proc.returncode == 2
    assert (
        proc.stderr.strip()
        == "ocsbench serve: error: argument --port: must be in [1, 65535] (got 70000)"
    )


@pytest.mark.slow
def test_a_vehicle_file_the_server_cannot_read_is_one_line_before_it_starts(tmp_path):
    exe = shutil.which("ocsbench", path=str(Path(sys.executable).parent))
    (tmp_path / "rocket.toml").write_text('thrust_curve = "m.eng"\n')
    (tmp_path / "m.eng").write_text("M 122 1800 P 20.5 32 X\n0.5 10\n0.4 20\n")
    proc = subprocess.run(
        [exe, "serve", "--vehicle", "rocket.toml"],
        capture_output=True,
        text=True,
        timeout=30,
        cwd=tmp_path,
    )
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1, proc.stderr
    assert "vehicle_file: " in proc.stderr and "m.eng: line 3: time 0.4 s" in proc.stderr


@pytest.mark.slow
def test_a_token_set_in_ocs_token_is_never_echoed(tmp_path, monkeypatch):
    secret = "my-own-field-token-0123456789"
    monkeypatch.setenv("OCS_TOKEN", secret)
    exe = shutil.which("ocsbench", path=str(Path(sys.executable).parent))
    port = free_port()
    env = {
        "PATH": str(Path(sys.executable).parent) + ":/usr/bin:/bin",
        "OCS_TOKEN": secret,
        "OCS_DATABASE_URL": f"sqlite:///{tmp_path}/serve.sqlite3",
        "OCS_VISER_PORT": str(free_port()),
    }
    proc = subprocess.Popen(
        [exe, "serve", "--host", "0.0.0.0", "--port", str(port)],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        env=env,
        cwd=tmp_path,
    )
    try:
        wait_up(port, secret)
        assert get(f"http://127.0.0.1:{port}/api/v1/health", secret)[0] == 200
        # the token in every form a request can carry it: logged by uvicorn's access
        # log (whole lines), the token never
        encoded = "".join(f"%{b:02X}" for b in secret.encode())  # every byte escaped
        forms = [
            f"token={secret}",
            f"tok%65n={secret}",
            f"TOKEN={secret}",
            f"token=x&token={secret}",
            f"token={encoded}",
            f"q={secret}",
        ]
        for query in forms:  # (TOKEN= and q= are not the token: 401)
            with contextlib.suppress(urllib.error.HTTPError):
                urllib.request.urlopen(f"http://127.0.0.1:{port}/api/v1/health?{query}").read()
        for path in (f"/api/v1/runs/{secret}", f"/{encoded}"):  # in the path: 422/404
            with contextlib.suppress(urllib.error.HTTPError):
                urllib.request.urlopen(f"http://127.0.0.1:{port}{path}?token={secret}").read()
    finally:
        out = stop(proc)
    assert "not shown" in out
    assert "(add ?token=YOUR_OCS_TOKEN)" in out  # the phone's link says where it goes
    lines = out.splitlines()
    for form in (secret, encoded, encoded.lower(), secret[4:-4]):
        assert not [line for line in lines if form in line], f"{form} logged"
    assert "Logging error" not in out and "Traceback" not in out
    access = [line for line in lines if '"GET /api/v1/health?' in line]
    assert len(access) == len(forms), out  # each request's line, whole
    assert all("[redacted]" in line for line in access)


@pytest.mark.slow
def test_kill_9_leaves_no_worker_or_emulator_behind(tmp_path):
    import psutil

    proc, port = start(tmp_path)
    wait_up(port)
    body = json.dumps(
        {"pitch_rad": 0.785, "reference_wind_mps": 10.0, "dispersion": {"flights": 400_000}}
    ).encode()
    request = urllib.request.Request(
        f"http://127.0.0.1:{port}/api/v1/montecarlo",
        data=body,
        headers={"Content-Type": "application/json"},
    )
    study = json.loads(urllib.request.urlopen(request, timeout=30).read())
    deadline = time.monotonic() + 60
    while get(f"http://127.0.0.1:{port}/api/v1/montecarlo/{study['id']}")[1]["progress"] == 0:
        assert time.monotonic() < deadline, "the study did not start"
        time.sleep(0.2)
    descendants = psutil.Process(proc.pid).children(recursive=True)
    assert len(descendants) >= 3  # the emulator, the forkserver, the workers
    proc.kill()  # kill -9: no shutdown code runs
    proc.wait(timeout=10)
    _, alive_ = psutil.wait_procs(descendants, timeout=10)
    assert not alive_, f"left running after kill -9: {[p.cmdline()[:3] for p in alive_]}"


@pytest.mark.slow
def test_idle_connections_at_the_limit_make_room_for_a_request(tmp_path):
    """OCS_MAX_CONNECTIONS idle peers (connected, sending nothing): the next request is
    served, the oldest idle peer closed to make room (uvicorn's own limit answered
    503 to everyone while they stayed: app/connections.py)."""
    import socket

    proc, port = start(tmp_path, env={"OCS_MAX_CONNECTIONS": "16"})
    held = []
    try:
        wait_up(port)
        for _ in range(16):
            held.append(socket.create_connection(("127.0.0.1", port), timeout=5))
        time.sleep(0.5)
        assert get(f"http://127.0.0.1:{port}/api/v1/health")[0] == 200
        held[0].settimeout(5)
        with contextlib.suppress(ConnectionResetError):  # (a reset, or an end)
            assert held[0].recv(1) == b""  # closed to make room
    finally:
        for s in held:
            s.close()
        stop(proc)
