"""The server's share of `ocsbench bench`: API latency and the live-stream rate,
measured over real HTTP and WebSocket connections to a server on loopback."""

from __future__ import annotations

import json
import statistics
import tempfile
import threading
import time
import urllib.request
from pathlib import Path

from websockets.sync.client import connect

from ..live import serve_in_thread

STREAM_CLIENTS = 10


def _post_ms(url: str, body: dict, repeat: int) -> float:
    data = json.dumps(body).encode()
    samples = []
    for i in range(repeat + 1):
        request = urllib.request.Request(
            url, data=data, headers={"Content-Type": "application/json"}
        )
        start = time.perf_counter()
        with urllib.request.urlopen(request, timeout=30) as r:
            r.read()
        if i:  # the first one warms up
            samples.append(time.perf_counter() - start)
    return 1e3 * statistics.median(samples)


def _get(url: str) -> dict:
    with urllib.request.urlopen(url, timeout=30) as r:
        return json.loads(r.read())


def _stream_rate(base: str, run_id: int) -> float:
    """Messages per second each of STREAM_CLIENTS clients receives, all at once (speed=0)."""
    ws_url = base.replace("http://", "ws://") + f"/api/v1/runs/{run_id}/stream?speed=0"
    rates: list[float] = []

    def client() -> None:
        with connect(ws_url, max_size=None) as ws:
            start, n = time.perf_counter(), 0
            while json.loads(ws.recv())["type"] == "samples":
                n += 1
            rates.append(n / (time.perf_counter() - start))

    threads = [threading.Thread(target=client) for _ in range(STREAM_CLIENTS)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=60)
    return statistics.median(rates)


def measure_api(repeat: int) -> dict[str, float]:
    with tempfile.TemporaryDirectory() as tmp, serve_in_thread(Path(tmp) / "bench.sqlite3") as base:
        api = base + "/api/v1"
        flight = {
            "pitch_rad": 0.785,
            "wind_mps": 22.0,
            "reference_wind_mps": 10.0,
            "correction": True,
        }
        out = {
            "api_simulate_ms": _post_ms(api + "/simulate", flight, repeat),
            "api_pitch_ms": _post_ms(
                api + "/pitch", {"range_m": 11_000.0, "wind_mps": 10.0}, repeat
            ),
        }
        request = urllib.request.Request(
            api + "/runs",
            data=json.dumps(flight).encode(),
            headers={"Content-Type": "application/json"},
        )
        with urllib.request.urlopen(request, timeout=30) as r:
            run_id = json.loads(r.read())["id"]
        while _get(f"{api}/runs/{run_id}")["status"] == "running":  # time the stream, not the run
            time.sleep(0.02)
        out["stream_updates_per_s"] = _stream_rate(base, run_id)
        out["stream_clients"] = STREAM_CLIENTS
        return out
