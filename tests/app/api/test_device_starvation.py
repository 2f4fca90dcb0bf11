"""A silent unit cannot stall the server: device calls wait on their own worker
with a bounded queue (503 at once beyond it); /health and the token check never
wait for it. Over real HTTP: many concurrent clients."""

from __future__ import annotations

import threading
import time

import httpx
import pytest

from tests.live_server import serve


@pytest.mark.slow
@pytest.mark.timing
def test_a_silent_unit_does_not_starve_the_api(tmp_path, silent_device):
    with serve(tmp_path / "db.sqlite3", device_url=silent_device) as url:
        results: list[tuple[int, float]] = []

        def device_info() -> None:
            start = time.monotonic()
            with httpx.Client(timeout=120) as c:
                code = c.get(url + "/api/v1/device/info").status_code
            results.append((code, time.monotonic() - start))

        threads = [threading.Thread(target=device_info) for _ in range(40)]
        for t in threads:
            t.start()
        time.sleep(0.5)  # the calls are in: the worker holds one, the queue the next
        start = time.monotonic()
        with httpx.Client(timeout=60) as c:
            assert c.get(url + "/api/v1/health").status_code == 200
        health_s = time.monotonic() - start
        for t in threads:
            t.join(timeout=120)
    codes = [code for code, _ in results]
    slowest = max(seconds for _, seconds in results)
    assert len(results) == 40
    assert codes.count(503) >= 25  # beyond the queue: refused at once, not queued
    assert set(codes) <= {503, 504}
    assert health_s < slowest / 5, (health_s, slowest)  # /health did not wait for the unit
