"""Soak: `ocsbench serve` under 50 concurrent clients and 10 WebSocket streams on
loopback for OCS_SOAK_S seconds (60 by default), then idle, then 500 WebSockets
opened and dropped at once, then SIGTERM with 20 replays still open.

Asserted: no answer outside what each request may get (no 500, no hang), the
server's RSS within +50 MB of its warmed-up baseline and its thread count back
to the baseline ±2 after 10 s idle, and a prompt shutdown. The figures are
printed and written to tests/artifacts/soak.json (`make soak`; README 'Soak').
"""

from __future__ import annotations

import asyncio
import json
import os
import random
import signal
import threading
import time
from collections import Counter
from pathlib import Path

import httpx
import psutil
import pytest
import websockets

from tests.app.test_cli_serve import start, wait_up

pytestmark = pytest.mark.soak

SOAK_S = float(os.environ.get("OCS_SOAK_S", "60"))
CLIENTS = 50
STREAMS = 10
BURST_SOCKETS = 500
HELD_SOCKETS = 20
IDLE_S = 12.0  # AnyIO retires a worker 10 s after its last job; checked every second
RSS_GROWTH_MB = 50.0
THREAD_SLACK = 2
ARTIFACT = Path(__file__).resolve().parents[1] / "artifacts" / "soak.json"

LAUNCH = {"pitch_rad": 0.785, "wind_mps": 10.0}


def _requests(base: str, rng: random.Random, me: int, n: int):
    """One client's mix: reads, flights, configurations, runs, studies, the unit, and
    bad input of every kind. Each item: (method, path, kwargs, allowed statuses)."""
    cfg = {"name": f"soak {me}-{n}", **LAUNCH, "wind_mps": rng.uniform(-20, 20)}
    ok = {200}
    return rng.choice(
        [
            ("GET", "/api/v1/health", {}, ok),
            ("GET", "/api/v1/vehicle", {}, ok),
            ("GET", "/api/v1/configs", {}, ok),
            ("GET", "/api/v1/runs?limit=20", {}, ok),
            ("GET", "/api/v1/montecarlo", {}, ok),
            ("POST", "/api/v1/simulate", {"json": {**LAUNCH, "correction": True}}, ok),
            ("POST", "/api/v1/pitch", {"json": {"range_m": 9_000.0, "wind_mps": 5.0}}, ok),
            ("POST", "/api/v1/configs", {"json": cfg}, {201}),
            ("POST", "/api/v1/runs", {"json": {**LAUNCH, "correction": True}}, {202}),
            (
                "POST",
                "/api/v1/montecarlo",
                {
                    "json": {
                        "pitch_rad": 0.785,
                        "reference_wind_mps": 10.0,
                        "dispersion": {"flights": 50},
                    }
                },
                {202},
            ),
            # The unit: answered, or refused at once when its queue is full (503).
            ("GET", "/api/v1/device", {}, {200, 503}),
            ("GET", "/api/v1/device/info", {}, {200, 503}),
            ("POST", "/api/v1/device/push/preview", {"json": LAUNCH}, {200, 503}),
            # Bad input: each its one error, never a 5xx.
            ("POST", "/api/v1/simulate", {"json": {"pitch_rad": True}}, {422}),
            ("POST", "/api/v1/configs", {"json": {"name": "x" * 200, **LAUNCH}}, {422}),
            ("POST", "/api/v1/simulate", {"content": b"{", "headers": _json()}, {422}),
            ("POST", "/api/v1/simulate", {"content": b"a=1", "headers": _form()}, {415}),
            ("POST", "/api/v1/simulate", {"content": b"0" * 300_000, "headers": _json()}, {413}),
            ("GET", "/api/v1/health", {"headers": {"Host": "attacker.example"}}, {400}),
            ("POST", "/api/v1/configs", {"json": cfg, "headers": _evil()}, {403}),
            ("GET", f"/api/v1/runs/{rng.randint(10**6, 10**7)}", {}, {404}),
        ]
    )


def _json():
    return {"Content-Type": "application/json"}


def _form():
    return {"Content-Type": "application/x-www-form-urlencoded"}


def _evil():
    return {"Origin": "http://attacker.example"}


def _client_loop(base, me, stop_at, tally, problems):
    rng = random.Random(me)
    n = 0
    with httpx.Client(base_url=base, timeout=30.0) as http:
        while time.monotonic() < stop_at:
            method, path, kwargs, allowed = _requests(base, rng, me, n)
            n += 1
            try:
                if rng.random() < 0.2:  # some clients open a connection per request
                    r = httpx.request(method, base + path, timeout=30.0, **kwargs)
                else:
                    r = http.request(method, path, **kwargs)
            except httpx.HTTPError as e:
                problems.append(f"{method} {path}: {type(e).__name__} {e}")
                continue
            tally[r.status_code] += 1
            if r.status_code not in allowed:
                problems.append(f"{method} {path}: {r.status_code} {r.text[:120]}")
            if r.status_code == 202 and path.endswith("/montecarlo") and rng.random() < 0.5:
                http.delete(f"/api/v1/montecarlo/{r.json()['id']}")  # cancel half of them


async def _stream_loop(ws_base, run_id, stop_at, counts, problems):
    while time.monotonic() < stop_at:
        try:
            async with websockets.connect(f"{ws_base}/api/v1/runs/{run_id}/stream?speed=10") as ws:
                async for _ in ws:
                    counts["messages"] += 1
                    if time.monotonic() > stop_at:
                        break
            counts["streams"] += 1
        except (OSError, websockets.WebSocketException) as e:
            problems.append(f"stream: {type(e).__name__} {e}")
            await asyncio.sleep(0.5)


async def _burst(ws_base, run_id, n):
    """n sockets at once, each left after its first message (as a closing tab)."""

    async def one():
        async with websockets.connect(
            f"{ws_base}/api/v1/runs/{run_id}/stream?speed=0.1", open_timeout=60
        ) as ws:
            try:
                await asyncio.wait_for(ws.recv(), 60)
                return "replayed"
            except websockets.ConnectionClosed as e:
                if e.rcvd is not None and e.rcvd.code == 1013:  # every replay slot taken
                    return "try again later"
                raise

    async def refused_or(one):
        try:
            return await one()
        except websockets.InvalidStatus as e:  # OCS_MAX_CONNECTIONS open already
            if e.response.status_code == 503:
                return "503 at the handshake"
            raise

    results = await asyncio.gather(*(refused_or(one) for _ in range(n)), return_exceptions=True)
    return Counter(r if isinstance(r, str) else repr(r) for r in results)


async def _hold(ws_base, run_id, n):
    """n slow replays kept open (reading) until the server closes them."""

    async def one():
        async with websockets.connect(f"{ws_base}/api/v1/runs/{run_id}/stream?speed=0.1") as ws:
            async for _ in ws:
                pass

    await asyncio.gather(*(one() for _ in range(n)), return_exceptions=True)


def _server_figures(proc: psutil.Process) -> dict:
    return {
        "rss_mb": round(proc.memory_info().rss / 2**20, 1),
        "threads": proc.num_threads(),
        "children": len(proc.children(recursive=True)),
    }


def _warm_up(base: str) -> int:
    """One of every kind of request, so lazily built pools and caches exist before the
    baseline; returns a finished run to stream."""
    with httpx.Client(base_url=base, timeout=60.0) as http:
        for path, body in (
            ("/api/v1/simulate", LAUNCH),
            ("/api/v1/pitch", {"range_m": 9_000.0, "wind_mps": 5.0}),
        ):
            assert http.post(path, json=body).status_code == 200
        # Runs enough at once to bring each fixed pool to its size (runs, scene players).
        runs = [
            http.post("/api/v1/runs", json={**LAUNCH, "correction": True}).json()["id"]
            for _ in range(6)
        ]
        run = runs[0]
        study = http.post(
            "/api/v1/montecarlo",
            json={"pitch_rad": 0.785, "reference_wind_mps": 10.0, "dispersion": {"flights": 50}},
        ).json()["id"]
        http.get("/api/v1/device")
        deadline = time.monotonic() + 120
        while any(
            http.get(p).json()["status"] == "running"
            for p in (*(f"/api/v1/runs/{r}" for r in runs), f"/api/v1/montecarlo/{study}")
        ):
            assert time.monotonic() < deadline, "warm-up did not finish"
            time.sleep(0.2)
    return run


def test_soak(tmp_path):
    log = open(tmp_path / "serve.log", "w")  # noqa: SIM115 - the server's whole life
    proc, port = start(tmp_path, stdout=log)
    base, ws_base = f"http://127.0.0.1:{port}", f"ws://127.0.0.1:{port}"
    try:
        wait_up(port)
        server = psutil.Process(proc.pid)
        run_id = _warm_up(base)
        time.sleep(IDLE_S)  # the warm-up's scene playbacks end, idle threads retire
        before = _server_figures(server)

        tally, problems, counts = Counter(), [], Counter()
        stop_at = time.monotonic() + SOAK_S
        clients = [
            threading.Thread(target=_client_loop, args=(base, i, stop_at, tally, problems))
            for i in range(CLIENTS)
        ]
        for c in clients:
            c.start()
        peak = dict(before)

        async def streams():
            await asyncio.gather(
                *(_stream_loop(ws_base, run_id, stop_at, counts, problems) for _ in range(STREAMS))
            )

        streamer = threading.Thread(target=asyncio.run, args=(streams(),))
        streamer.start()
        while time.monotonic() < stop_at:
            now = _server_figures(server)
            peak = {k: max(peak[k], now[k]) for k in peak}
            time.sleep(1)
        for c in [*clients, streamer]:
            c.join(timeout=120)
            assert not c.is_alive(), "a client hung"
        time.sleep(IDLE_S)
        after = _server_figures(server)

        burst = asyncio.run(_burst(ws_base, run_id, BURST_SOCKETS))
        time.sleep(IDLE_S)
        after_burst = _server_figures(server)

        # SIGTERM with replays still open: they get the grace period, not forever.
        holding = threading.Thread(
            target=asyncio.run, args=(_hold(ws_base, run_id, HELD_SOCKETS),), daemon=True
        )
        holding.start()
        time.sleep(3)
        t0 = time.monotonic()
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=30)  # a hang guard: OCS_SHUTDOWN_GRACE_S is 5 s
        shutdown_s = time.monotonic() - t0
    finally:
        if proc.poll() is None:
            proc.kill()
        log.close()

    figures = {
        "soak_s": SOAK_S,
        "clients": CLIENTS,
        "streams": STREAMS,
        "requests": sum(tally.values()),
        "statuses": dict(sorted(tally.items())),
        "stream_messages": counts["messages"],
        "streams_completed": counts["streams"],
        "before": before,
        "peak": peak,
        "after_idle": after,
        "burst_sockets": BURST_SOCKETS,
        "burst": dict(burst),
        "after_burst": after_burst,
        "held_sockets_at_sigterm": HELD_SOCKETS,
        "shutdown_s": round(shutdown_s, 2),
    }
    ARTIFACT.parent.mkdir(exist_ok=True)
    ARTIFACT.write_text(json.dumps(figures, indent=2) + "\n")
    print("\nsoak:", json.dumps(figures))

    assert not problems, f"{len(problems)} unexpected answers, first: {problems[:5]}"
    assert set(burst) <= {"replayed", "try again later", "503 at the handshake"}, burst
    assert burst["replayed"] >= 100  # the slots (OCS_MAX_STREAMS) all served
    assert sum(tally.values()) > 10 * CLIENTS and counts["streams"] >= STREAMS
    for label, later in (("after the load", after), ("after 500 sockets", after_burst)):
        assert later["rss_mb"] <= before["rss_mb"] + RSS_GROWTH_MB, (label, figures)
        assert abs(later["threads"] - before["threads"]) <= THREAD_SLACK, (label, figures)
    # uvicorn re-raises the SIGTERM it handled: -15 after a clean shutdown.
    assert proc.returncode == -signal.SIGTERM
    assert "Application shutdown complete" in (tmp_path / "serve.log").read_text()
