"""Runs: started at once, flown in a worker thread, stored when done."""

from __future__ import annotations

import asyncio
from concurrent.futures import ThreadPoolExecutor

from device.client import DeviceError

from .db import Database
from .flights import run_flight, run_hil_flight
from .launch import Launch
from .schemas import LAUNCH_FIELDS


class RunManager:
    def __init__(self, db: Database, workers: int = 2, on_finished=None) -> None:
        self.db = db
        self._on_finished = on_finished  # (run_id, series) -> None, e.g. the live scene
        self._pool = ThreadPoolExecutor(max_workers=workers, thread_name_prefix="run")
        self._done: dict[int, asyncio.Event] = {}

    def shutdown(self) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)

    def start(self, launch: Launch, config_id: int | None, unit=None) -> int:
        """A simulated run of `launch`, or with `unit` (app.unit.UnitTracker) a
        hardware-in-the-loop one."""
        request = {
            "config_id": config_id,
            "hil": unit is not None,
            **launch.inputs.model_dump(include=set(LAUNCH_FIELDS)),
        }
        run_id = self.db.create_run(request)
        loop = asyncio.get_running_loop()
        done = self._done[run_id] = asyncio.Event()

        def work() -> None:
            try:
                if unit is None:
                    summary, series = run_flight(launch)
                else:
                    summary, series = run_hil_flight(launch, unit, run_id)
                self.db.finish_run(run_id, summary, series)
                if self._on_finished is not None:
                    self._on_finished(run_id, series)
            except (DeviceError, ValueError) as exc:  # a reason the operator can act on
                self.db.fail_run(run_id, str(exc))
            except Exception as exc:  # stored with the run, shown to the user
                self.db.fail_run(run_id, f"internal error ({type(exc).__name__}: {exc})")
            finally:
                loop.call_soon_threadsafe(self._ended, run_id, done)

        self._pool.submit(work)
        return run_id

    def _ended(self, run_id: int, done: asyncio.Event) -> None:
        done.set()  # waiters hold the event; the map forgets it (the database knows)
        self._done.pop(run_id, None)

    async def wait(self, run_id: int) -> None:
        """Until the run is no longer running (returns at once for old runs)."""
        event = self._done.get(run_id)
        if event is not None:
            await event.wait()
