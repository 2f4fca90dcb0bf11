"""Runs: started at once, flown in a worker thread, stored when done."""

from __future__ import annotations

import asyncio
from concurrent.futures import ThreadPoolExecutor

from sim import Vehicle

from .db import Database
from .flights import run_flight, run_hil_flight
from .schemas import FlightRequest


class RunManager:
    def __init__(self, db: Database, workers: int = 2, on_finished=None) -> None:
        self.db = db
        self._on_finished = on_finished  # (run_id, series) -> None, e.g. the live scene
        self._pool = ThreadPoolExecutor(max_workers=workers, thread_name_prefix="run")
        self._done: dict[int, asyncio.Event] = {}

    def shutdown(self) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)

    def start(self, request: FlightRequest, vehicle: Vehicle, device_link=None) -> int:
        """A simulated run, or with `device_link` a hardware-in-the-loop one."""
        run_id = self.db.create_run({**request.model_dump(), "hil": device_link is not None})
        loop = asyncio.get_running_loop()
        done = self._done[run_id] = asyncio.Event()

        def work() -> None:
            try:
                if device_link is None:
                    summary, series = run_flight(request, vehicle)
                else:
                    summary, series = run_hil_flight(request, vehicle, device_link)
                self.db.finish_run(run_id, summary, series)
                if self._on_finished is not None:
                    self._on_finished(run_id, series)
            except Exception as exc:  # stored with the run, shown to the user
                self.db.fail_run(run_id, f"{type(exc).__name__}: {exc}")
            finally:
                loop.call_soon_threadsafe(done.set)

        self._pool.submit(work)
        return run_id

    async def wait(self, run_id: int) -> None:
        """Until the run is no longer running (returns at once for old runs)."""
        event = self._done.get(run_id)
        if event is not None:
            await event.wait()
