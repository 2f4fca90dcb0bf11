"""After a burst the server's worker threads are bounded and go away again."""

import threading
import time

import httpx
import pytest

from app import housekeeping
from tests.live_server import serve


def _workers() -> int:
    return sum(t.name == "AnyIO worker thread" for t in threading.enumerate())


@pytest.mark.slow
def test_a_burst_uses_a_bounded_pool_whose_threads_retire(tmp_path):
    with serve(tmp_path / "db.sqlite3") as base:
        baseline = _workers()
        peak = 0

        def simulate():
            with httpx.Client(timeout=60) as http:
                http.post(f"{base}/api/v1/simulate", json={"pitch_rad": 0.7, "wind_mps": 5.0})

        clients = [threading.Thread(target=simulate) for _ in range(40)]
        for c in clients:
            c.start()
        while any(c.is_alive() for c in clients):
            peak = max(peak, _workers())
            time.sleep(0.01)
        assert peak <= housekeeping.THREADS  # AnyIO's default would be 40
        assert peak > baseline + 2  # the burst did use the pool
        deadline = time.monotonic() + 20  # AnyIO retires a worker 10 s after its last job
        while _workers() > baseline + 1:  # + the housekeeping tick's own worker
            assert time.monotonic() < deadline, f"{_workers()} workers still there"
            time.sleep(0.2)
