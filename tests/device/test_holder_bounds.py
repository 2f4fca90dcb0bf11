"""No peer can freeze the unit (host TCP build, real sockets): a holder that stops
reading costs the unit one write bound, then loses its session to the next host; a
holder that closes mid-write is not waited on. HOLDER_BOUND_S is PROTOCOL.md's."""

from __future__ import annotations

import os
import signal
import socket
import time

import httpx
import pytest

from device import protocol
from device.client import DeviceClient
from device.emulator import start_emulator
from device.spec import HOLDER_BOUND_S, MsgType, StartMode
from tests.live_server import serve

from .test_sessions import LONG, UNSIGNED, push, raw_session

pytestmark = pytest.mark.timing


def cpu_s(pid: int) -> float:
    """User and system CPU time of a process, from /proc."""
    with open(f"/proc/{pid}/stat") as stat:
        fields = stat.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def another_host(url: str) -> tuple[float, float]:
    """Seconds until another host's HELLO is answered (as a guest, a read), and until
    it holds the unit (its SESSION answered)."""
    start = time.monotonic()
    with DeviceClient(url, session=False, timeout_s=0.5, retries=20) as reader:
        reader.hello()
    hello_s = time.monotonic() - start
    with DeviceClient(url, timeout_s=0.5, retries=20) as holder:
        session_s = time.monotonic() - start
        assert holder.status().state.name == "IDLE"
    return hello_s, session_s


def stalled_holder(url: str, requests: bytes) -> socket.socket:
    """Holds the unit, starts a stream, then sends `requests` and never reads."""
    stuck = raw_session(url, rcvbuf=4096)  # its window fills at once
    start = protocol.encode(MsgType.START, 2, mode=int(StartMode.FAST), **UNSIGNED)
    stuck.sendall(start + requests)
    return stuck


@pytest.mark.parametrize(
    "requests",
    [pytest.param(b"".join(protocol.encode(MsgType.STATUS, 10 + i, nonce=bytes(16))
                           for i in range(12)), id="a stream then 12 STATUS"),
     pytest.param(b"".join(protocol.encode(MsgType.HELLO, 100 + i) for i in range(3000)),
                  id="3000 HELLO")],
)  # fmt: skip
def test_a_holder_that_stops_reading_keeps_no_one_waiting(requests):
    with start_emulator("host", "tcp") as emu:
        push(emu.url, LONG)
        stuck = stalled_holder(emu.url, requests)
        try:
            hello_s, session_s = another_host(emu.url)
        finally:
            stuck.close()
    assert hello_s <= HOLDER_BOUND_S, f"another host's HELLO waited {hello_s:.2f} s"
    assert session_s <= HOLDER_BOUND_S + 0.5, f"its session waited {session_s:.2f} s"


def test_a_holder_that_closes_mid_write_is_not_waited_on():
    with start_emulator("host", "tcp") as emu:
        push(emu.url, LONG)
        before = cpu_s(emu.process.pid)
        stuck = stalled_holder(emu.url, b"")
        time.sleep(0.3)  # the unit's writes wait on a full window now
        stuck.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, b"\x01\x00\x00\x00\x00\x00\x00\x00")
        stuck.close()  # (linger 0: a reset, as a host that vanished leaves)
        _, session_s = another_host(emu.url)
        time.sleep(HOLDER_BOUND_S)  # long enough for a busy wait to show
        spent = cpu_s(emu.process.pid) - before
    assert session_s <= HOLDER_BOUND_S, f"the next session waited {session_s:.2f} s"
    assert spent < 1.0, f"the unit spent {spent:.2f} s of CPU on a closed connection"


@pytest.mark.slow
def test_a_unit_paused_while_the_server_polls_it_is_verified_again(tmp_path):
    """SIGSTOP for 9 s with the server polling (as the dashboard does): once resumed,
    the unit serves the next connection within 5 s and the server's state returns to
    verified, nothing having changed."""
    config = {"name": "paused", "range_m": 11_000.0, "wind_mps": 14.0,
              "reference_wind_mps": 10.0, "correction": True}  # fmt: skip
    with (
        start_emulator("host", "tcp") as unit,
        serve(tmp_path / "db.sqlite3", device_url=unit.url) as url,
        httpx.Client(base_url=url + "/api/v1", timeout=30) as api,
    ):
        config_id = api.post("/configs", json=config).json()["id"]
        assert api.post("/device/push", json={"config_id": config_id}).json()["committed"]
        assert api.post("/device/verify", json={}).json()["ok"]
        os.kill(unit.process.pid, signal.SIGSTOP)
        try:
            paused_until = time.monotonic() + 9.0
            while time.monotonic() < paused_until:  # the page's poll, every 2 s
                assert api.get("/device").json()["verified"] is False
                time.sleep(2.0)
        finally:
            os.kill(unit.process.pid, signal.SIGCONT)
        resumed = time.monotonic()
        while not (status := api.get("/device").json())["verified"]:
            assert time.monotonic() - resumed < 5.0, status["void_reason"]
            time.sleep(0.2)
        back_s = time.monotonic() - resumed
    assert back_s < 5.0 and status["holds"]["config_id"] == config_id
