"""No peer can hoard the server's connections (`ocsbench serve`, real sockets): silent
connections, half-sent heads, trickled bodies and open replay sockets from one
address leave the operator's request answered, on loopback (the same address) and
on the network (another address, with the token). Another loopback address
(127.0.0.2) stands in for another device on the WiFi."""

from __future__ import annotations

import contextlib
import json
import socket
import time
import urllib.error
import urllib.request

import pytest
from websockets.exceptions import ConnectionClosed
from websockets.sync.client import connect as ws_connect

from .test_cli_serve import start, stop, wait_up

pytestmark = pytest.mark.slow
TOKEN = "a-field-token-of-32-characters-00"
FLIGHT = {"pitch_rad": 0.785, "wind_mps": 10.0}
ATTACKER = "127.0.0.2"


def request(port: int, path: str, token: str | None = None, body: dict | None = None):
    """(status, JSON) of one request from 127.0.0.1, within 5 s."""
    headers = {"Content-Type": "application/json"} if body is not None else {}
    if token:
        headers["Authorization"] = f"Bearer {token}"
    data = None if body is None else json.dumps(body).encode()
    r = urllib.request.Request(f"http://127.0.0.1:{port}{path}", data=data, headers=headers)
    try:
        with urllib.request.urlopen(r, timeout=5) as answer:
            return answer.status, json.loads(answer.read())
    except urllib.error.HTTPError as exc:
        return exc.code, json.loads(exc.read())


def peer(port: int, source: str) -> socket.socket:
    s = socket.create_connection(("127.0.0.1", port), timeout=5, source_address=(source, 0))
    s.setblocking(False)
    return s


def closed_by_server(s: socket.socket) -> bool:
    try:
        return s.recv(65536) == b""
    except BlockingIOError:
        return False
    except OSError:  # a reset
        return True


@pytest.fixture(params=["loopback", "network"])
def server(request, tmp_path):
    """(port, token, the attacker's source address) of a running server."""
    if request.param == "loopback":
        proc, port = start(tmp_path, env={"OCS_SCENE": "false"})
        token, source = None, "127.0.0.1"
    else:
        proc, port = start(
            tmp_path, "--host", "0.0.0.0", env={"OCS_TOKEN": TOKEN, "OCS_SCENE": "false"}
        )
        token, source = TOKEN, ATTACKER
    try:
        wait_up(port, token)
        yield port, token, source
    finally:
        stop(proc)


def test_silent_and_half_sent_connections_leave_the_operator_answered(server):
    port, token, source = server
    held = [peer(port, source) for _ in range(300)]  # connected, sending nothing
    for _ in range(260):  # a head begun, never ended
        s = peer(port, source)
        s.send(b"GET /api/v1/health HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Slow: ")
        held.append(s)
    try:
        started = time.monotonic()
        assert request(port, "/api/v1/health", token)[0] == 200
        answered_s = time.monotonic() - started
        assert request(port, "/api/v1/configs", token)[0] == 200
    finally:
        for s in held:
            s.close()
    print(f"answered in {answered_s * 1000:.0f} ms beside 560 hoarded connections")


def test_open_replay_sockets_from_one_address_are_bounded(server):
    port, token, source = server
    status, run = request(port, "/api/v1/runs", token, FLIGHT)
    assert status == 202
    deadline = time.monotonic() + 30
    while request(port, f"/api/v1/runs/{run['id']}", token)[1]["status"] == "running":
        assert time.monotonic() < deadline
        time.sleep(0.1)
    query = f"speed=0.1{'&token=' + token if token else ''}"
    url = f"ws://127.0.0.1:{port}/api/v1/runs/{run['id']}/stream?{query}"
    sockets, refused = [], 0
    try:
        for _ in range(300):
            ws = ws_connect(
                url,
                sock=socket.create_connection(("127.0.0.1", port), source_address=(source, 0)),
                open_timeout=5,
            )
            try:
                ws.recv(timeout=5)  # its first samples: a replay open
                sockets.append(ws)
            except ConnectionClosed as exc:
                assert exc.rcvd.code == 1013 and "from one address" in exc.rcvd.reason
                refused += 1
        assert len(sockets) == 16 and refused == 284
        assert request(port, "/api/v1/health", token)[0] == 200
    finally:
        for ws in sockets:
            ws.close()


def test_a_peer_gets_a_bounded_time_to_send_its_head_and_its_body(tmp_path):
    proc, port = start(tmp_path, env={"OCS_SCENE": "false", "OCS_REQUEST_HEAD_TIMEOUT_S": "2"})
    try:
        wait_up(port)
        silent = peer(port, "127.0.0.1")
        trickle = peer(port, "127.0.0.1")  # a slowloris: a byte of its head at a time
        body = peer(port, "127.0.0.1")
        body.send(
            b"POST /api/v1/pitch HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: "
            b'application/json\r\nContent-Length: 100\r\n\r\n{"range_m": '
        )
        deadline = time.monotonic() + 15
        while not (closed_by_server(silent) and closed_by_server(trickle)):
            assert time.monotonic() < deadline, "a connection with no head is still open"
            with contextlib.suppress(OSError):  # (closed meanwhile: a reset)
                trickle.send(b"G")
            time.sleep(0.3)
        body.setblocking(True)
        body.settimeout(10)
        answer = body.recv(65536).decode()
        assert answer.startswith("HTTP/1.1 408 ")
        assert "body: not received whole within 2 s (OCS_REQUEST_HEAD_TIMEOUT_S)" in answer
        assert "x-content-type-options: nosniff" in answer.lower()
    finally:
        stop(proc)


def test_one_address_holding_every_connection_cannot_lock_out_another(tmp_path):
    """At OCS_MAX_CONNECTIONS, each held by a request under way from one address
    (a body not sent yet), another address's request is served (the holder's oldest
    goes); the holder's own next connection is the one refused, with a JSON 503."""
    proc, port = start(
        tmp_path,
        "--host",
        "0.0.0.0",
        env={"OCS_TOKEN": TOKEN, "OCS_SCENE": "false", "OCS_MAX_CONNECTIONS": "16"},
    )
    held = []
    try:
        wait_up(port, TOKEN)
        head = (
            b"POST /api/v1/pitch HTTP/1.1\r\nHost: 127.0.0.1\r\nAuthorization: Bearer "
            + TOKEN.encode()
            + b"\r\nContent-Type: application/json\r\n"
            b"Content-Length: 100\r\n\r\n"
        )
        for _ in range(16):
            s = peer(port, ATTACKER)
            s.send(head)
            held.append(s)
        time.sleep(0.5)  # (their heads read: 16 requests under way)
        assert request(port, "/api/v1/health", TOKEN)[0] == 200
        assert any(closed_by_server(s) for s in held)  # one of the holder's made room
        assert request(port, "/api/v1/health", TOKEN)[0] == 200
        # Every connection held by it again, its own next one is refused. (A head not
        # read yet is a waiting connection the newcomer may take the place of: then
        # the holder fills it again and tries once more.)
        answer = ""
        for _ in range(10):
            refill = peer(port, ATTACKER)
            refill.send(head)
            held.append(refill)
            time.sleep(0.3)
            own = peer(port, ATTACKER)
            own.setblocking(True)
            own.settimeout(1.0)
            try:
                answer = own.recv(65536).decode()
            except TimeoutError:
                answer = ""  # admitted: there was room
            own.close()
            if answer:
                break
        assert answer.startswith("HTTP/1.1 503 ") and "x-content-type-options: nosniff" in answer
        assert json.loads(answer.split("\r\n\r\n", 1)[1])["detail"].startswith(
            "the server has no connection free for this address"
        )
    finally:
        for s in held:
            s.close()
        stop(proc)


def test_a_slow_reader_keeps_its_download(tmp_path):
    """A trajectory read slowly, over more than the head bound: the connection waits
    for its next request once the answer is written, but what is on its way is not
    thrown away (a reset discarded it)."""
    proc, port = start(tmp_path, env={"OCS_SCENE": "false", "OCS_REQUEST_HEAD_TIMEOUT_S": "1"})
    try:
        wait_up(port)
        _, run = request(port, "/api/v1/runs", None, FLIGHT)
        deadline = time.monotonic() + 30
        while request(port, f"/api/v1/runs/{run['id']}")[1]["status"] == "running":
            assert time.monotonic() < deadline
            time.sleep(0.1)
        s = socket.socket()
        s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
        s.connect(("127.0.0.1", port))
        s.sendall(
            f"GET /api/v1/runs/{run['id']}/trajectory.csv HTTP/1.1\r\n"
            "Host: 127.0.0.1\r\n\r\n".encode()
        )
        s.settimeout(10)
        data, started = b"", time.monotonic()
        while True:
            piece = s.recv(1024)
            if not piece:
                break
            data += piece
            head, _, body = data.partition(b"\r\n\r\n")
            length = [
                int(line.split(b":")[1])
                for line in head.split(b"\r\n")
                if line.lower().startswith(b"content-length:")
            ]
            if length and len(body) >= length[0]:
                break
            time.sleep(0.02)  # a slow reader: 1 KB every 20 ms (133 KB in about 3 s)
        read_s = time.monotonic() - started
        s.close()
    finally:
        stop(proc)
    assert length and len(body) == length[0], f"{len(body)} of {length} bytes"
    assert read_s > 1.0, f"read in {read_s:.2f} s: not slower than the head bound"
