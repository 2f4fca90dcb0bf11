"""No peer can freeze the unit (real sockets): on the host TCP build a holder that
stops reading costs the unit one write bound, then loses its session to the next
host, and a holder that closes mid-write is not waited on; on the QEMU build (its
UART on a Unix socket, which buffers as little as a UART does) a host that stops
reading costs one write bound, not one per reply. HOLDER_BOUND_S is PROTOCOL.md's."""

from __future__ import annotations

import fcntl
import os
import signal
import socket
import struct
import termios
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
    [
        pytest.param(
            b"".join(protocol.encode(MsgType.STATUS, 10 + i, nonce=bytes(16)) for i in range(12)),
            id="a stream then 12 STATUS",
        ),
        pytest.param(
            b"".join(protocol.encode(MsgType.HELLO, 100 + i) for i in range(3000)), id="3000 HELLO"
        ),
    ],
)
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


PIPELINED = [
    pytest.param(
        b"".join(protocol.encode(MsgType.STATUS, 10 + i, nonce=bytes(16)) for i in range(12)),
        12,
        id="a stream then 12 STATUS",
    ),
    pytest.param(
        b"".join(protocol.encode(MsgType.HELLO, 100 + i) for i in range(3000)),
        3000,
        id="3000 HELLO",
    ),
]


def uart(url: str) -> socket.socket:
    """A raw connection to the QEMU build's UART, 1 s per read."""
    sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    sock.settimeout(1.0)
    sock.connect(url.removeprefix("unix://"))
    return sock


def answer_to(sock: socket.socket, ask, first_id: int, seconds: float, try_s: float = 1.0):
    """Asks `ask(request_id)` as a host does: again on a new id after `try_s` without a
    reply (the unit does not wait on a host that let a frame go: the reply to a request
    parsed before this host has drained what was waiting for it is given up, and a
    host tries again), any try's reply taken; earlier bytes are skipped (frames the
    unit cut short when it gave up on them fail their CRC: they are not replies)."""
    reader, end = protocol.FrameReader(), time.monotonic() + seconds
    tries: set[int] = set()
    next_try = 0.0
    while time.monotonic() < end:
        if time.monotonic() >= next_try:
            request_id = first_id + len(tries)
            tries.add(request_id)
            sock.sendall(b"\x00" + ask(request_id))
            next_try = time.monotonic() + try_s
        try:
            data = sock.recv(65536)
        except TimeoutError:
            continue
        assert data, "the unit's UART closed"
        for frame in reader.feed(data):
            try:
                message = protocol.decode(frame)
            except protocol.FrameError:
                continue
            if message.request_id in tries and message.type != MsgType.SAMPLE:
                return message
    raise AssertionError(f"no answer to {len(tries)} tries within {seconds:g} s")


def queued(sock: socket.socket, request: int) -> int:
    """Bytes in this end's receive queue (FIONREAD) or not yet taken by QEMU (TIOCOUTQ)."""
    return struct.unpack("i", fcntl.ioctl(sock, request, b"\0\0\0\0"))[0]


def until(condition, seconds: float, what: str) -> None:
    end = time.monotonic() + seconds
    while not condition():
        assert time.monotonic() < end, f"{what} within {seconds:g} s"
        time.sleep(0.01)


def taken_s(sock: socket.socket, data: bytes, seconds: float = 120) -> float:
    """Sends `data` and a 0x00 (which may wait in QEMU's UART) and returns the seconds
    until QEMU has taken all of it: the unit reads no request while it waits on a
    frame, so this is how long its loop was held."""
    sent = time.monotonic()
    sock.sendall(data + b"\x00")
    until(lambda: queued(sock, termios.TIOCOUTQ) == 0, seconds, "the requests not taken")
    return time.monotonic() - sent


@pytest.mark.firmware
@pytest.mark.parametrize(("requests", "count"), PIPELINED)
def test_a_qemu_unit_whose_host_stops_reading_waits_once(requests, count):
    """A stream fills the line and nothing is read: the unit gives the stuck frame the
    write bound, ends the stream, and drops the replies after it at once, counted
    (giving each the bound held the unit's loop count x 2 s while nothing was read);
    the host's next request, once it reads again, is answered within the bound. The
    bound is the unit's clock, which runs slow when QEMU is starved of CPU: it is
    measured here, in the same run, as the time the stuck frame held a first HELLO."""
    with start_emulator("qemu", "unix") as emu:
        push(emu.url, LONG)
        sock = uart(emu.url)
        try:
            start = protocol.encode(MsgType.START, 2, mode=int(StartMode.FAST), **UNSIGNED)
            sock.sendall(b"\x00" + start)
            until(lambda: queued(sock, termios.FIONREAD) > 0, 30, "no stream")
            time.sleep(0.2)  # (the line is full within a few frames)
            one_bound_s = taken_s(sock, protocol.encode(MsgType.HELLO, 6))
            # 12 STATUS are parsed at once; 3,000 HELLOs take QEMU a while (0.8 s
            # unloaded, 4 s beside three CPU hogs), where the firmware before held
            # them 6,000 s.
            limit_s = 3 * one_bound_s if count < 100 else 60.0
            held_s = taken_s(sock, requests, seconds=2 * limit_s)
            asked = time.monotonic()
            hello = answer_to(sock, lambda i: protocol.encode(MsgType.HELLO, i), 7000, 60)
            hello_s = time.monotonic() - asked
            status = answer_to(
                sock, lambda i: protocol.encode(MsgType.STATUS, i, nonce=bytes(16)), 8000, 5
            )
        finally:
            sock.close()
    assert held_s <= limit_s, f"{count} replies held the unit {held_s:.2f} s"
    assert hello.type == MsgType.HELLO_REPLY
    assert hello_s <= HOLDER_BOUND_S, f"its next HELLO waited {hello_s:.2f} s"
    assert status.fields["streams_dropped"] >= 1
    # Every reply dropped (the stuck frame, the first HELLO's, then 12 or 3,000).
    assert status.fields["frames_lost"] >= count + 2, status.fields


@pytest.mark.firmware
def test_a_qemu_unit_whose_host_vanishes_mid_stream_answers_the_next():
    """The host closes its end while the unit's UART is full: the next host to connect
    is answered within the holder bound."""
    with start_emulator("qemu", "unix") as emu:
        push(emu.url, LONG)
        sock = uart(emu.url)
        start = protocol.encode(MsgType.START, 2, mode=int(StartMode.FAST), **UNSIGNED)
        sock.sendall(b"\x00" + start)
        time.sleep(0.5)  # the UART's buffer is full within a few frames
        sock.close()
        asked = time.monotonic()
        with DeviceClient(emu.url, timeout_s=0.5, retries=20) as dev:
            state = dev.status().state.name
        next_s = time.monotonic() - asked
    assert next_s <= HOLDER_BOUND_S, f"the next host waited {next_s:.2f} s"
    assert state in ("IDLE", "STREAMING")


@pytest.mark.slow
@pytest.mark.parametrize("target", ["host", "qemu"])
def test_a_unit_paused_while_the_server_polls_it_is_verified_again(tmp_path, target):
    """SIGSTOP for 9 s with the server polling (as the dashboard does): once resumed,
    the unit serves the next connection within 5 s and the server's state returns to
    verified, nothing having changed."""
    config = {
        "name": "paused",
        "range_m": 11_000.0,
        "wind_mps": 14.0,
        "reference_wind_mps": 10.0,
        "correction": True,
    }
    with (
        start_emulator(target, "tcp") as unit,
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
