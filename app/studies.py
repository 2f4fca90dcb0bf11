"""Studies — Monte Carlo and loop tunings: started at once, flown by a process pool,
stored when done, cancellable between chunks, with a progress that moves inside each
chunk."""

from __future__ import annotations

import itertools
import multiprocessing
import multiprocessing.forkserver
import os
import signal
import threading
import time
from collections.abc import Callable
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from dataclasses import asdict
from typing import Any, Protocol

from sim import FlightConfig
from sim.montecarlo import Dispersion, run_montecarlo
from sim.tuning import SearchSpace, tune

from .db import Database

IN_FLIGHT_PER_WORKER = 2
MAX_CHUNK_FLIGHTS = 2_500  # the server's chunk: ~1 s of one worker (cancel within it)
# The smallest: a chunk's steps cost about the same for 1 flight as for 100 (numpy's
# per-call overhead), so 1,000,000 flights in chunks of 1 took about 11 h.
MIN_CHUNK_FLIGHTS = 100
RETRY_AFTER_S = 10  # when all study slots are taken and no study says its time left
PROGRESS_SLOTS = 64  # chunks in flight whose progress is seen (more: counted when done)
PROGRESS_WRITE_S = 0.1  # a study's progress is written at most this often
MIN_PROGRESS_FOR_ETA = 0.02  # no time left is said before (too few steps to time)


class Cancelled(Exception):
    pass


class TooManyStudies(Exception):
    """All the server's study slots are taken: a 429, retry after `retry_after_s`."""

    def __init__(self, message: str, retry_after_s: int) -> None:
        super().__init__(message)
        self.retry_after_s = retry_after_s


def eta_from(start: tuple[float, float], now: float, progress: float) -> float | None:
    """Seconds left at the pace since the first progress seen, `start` = (time, progress):
    the pool's start-up and a wait for a free worker are not part of the pace."""
    t0, p0 = start
    if progress < MIN_PROGRESS_FOR_ETA or progress >= 1 or progress <= p0:
        return None
    return (now - t0) * (1 - progress) / (progress - p0)


class Slots(Protocol):
    """The progress slots the server shares with its pool (a ctypes array of doubles)."""

    def __getitem__(self, index: int, /) -> float: ...
    def __setitem__(self, index: int, value: float, /) -> None: ...


_slots: Slots | None = None  # in a pool worker: the shared progress of the chunks in flight


def _start_worker(server_pid: int, slots: Slots) -> None:
    global _slots
    _slots = slots
    # A stop of the server (a service manager, `kill -TERM -PGID`, Ctrl-C) reaches its
    # whole process group: the workers leave it to the server, which kills them as it
    # stops. Dying first, they made the study read as a crash (BrokenProcessPool)
    # before the server knew it was stopping.
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    exit_with(server_pid)


def _in_slot(slot: int, fn: Callable[..., Any], *args: Any) -> Any:
    """A chunk (fly_chunk, fly_candidate) in a pool worker, its progress written to
    shared slot `slot` (-1: none)."""

    def report(fraction: float) -> None:
        assert _slots is not None  # (set as the worker started)
        _slots[slot] = fraction

    return fn(*args, progress=report if slot >= 0 else None)


def exit_with(server_pid: int) -> None:
    """In each pool worker: exit within a second of the server's death (kill -9
    included; the pool's own shutdown never runs then)."""

    def watch() -> None:
        while True:
            time.sleep(1.0)
            try:
                os.kill(server_pid, 0)
            except ProcessLookupError:
                os._exit(0)

    threading.Thread(target=watch, daemon=True).start()


def start_pool_server() -> None:
    """Start the study pool's forkserver now, from the main thread, with SIGTERM
    ignored: it keeps that across its exec, and so do the workers it forks. A stop of
    the server's whole process group (a service manager, `kill -TERM -PGID`) then
    leaves the pool to the server's shutdown, which kills it; the forkserver dying
    first broke the pool (its workers' sentinels are its pipes) and the study read
    as a crash. (For the moment this takes, a SIGTERM to the server is ignored.)"""
    previous = signal.signal(signal.SIGTERM, signal.SIG_IGN)
    try:
        multiprocessing.forkserver.ensure_running()
    finally:
        signal.signal(signal.SIGTERM, previous)


def failure_words(exc: BaseException) -> str:
    """Why a study failed, for the person who started it: in words, not a Python
    exception's name."""
    if isinstance(exc, BrokenProcessPool):
        return (
            "a worker process of the server's study pool ended abruptly (killed, or "
            "out of memory): the study was stopped; start it again"
        )
    return f"the simulation failed: {exc}"


def server_chunks(dispersion: Dispersion) -> Dispersion:
    """The server chooses the chunks: small enough to cancel fast and to share, large
    enough to finish (the stored request says what was flown)."""
    chunk = min(max(dispersion.chunk_flights, MIN_CHUNK_FLIGHTS), MAX_CHUNK_FLIGHTS)
    return dispersion.model_copy(update={"chunk_flights": chunk})


class StudyManager:
    def __init__(self, db: Database, workers: int = 2, most_at_once: int = 4) -> None:
        self.db, self.workers, self.most_at_once = db, workers, most_at_once
        self._pool: ProcessPoolExecutor | None = None
        self._cancel: dict[int, threading.Event] = {}
        self._threads: list[threading.Thread] = []
        self._lock = threading.Lock()
        self._stopping = threading.Event()
        self._slots: Slots | None = None  # shared with the workers, made with the pool
        self._free_slots: list[int] = []
        self._pace: dict[int, tuple[float, float]] = {}  # study: its first progress seen
        self._progress: dict[int, float] = {}  # study: its last progress written

    def _executor(self) -> tuple[ProcessPoolExecutor, Slots, list[int]]:
        """The pool, its workers' progress slots and the list of the free ones (a new
        pool comes with its own: a broken pool's chunks never touch them)."""
        with self._lock:
            if self._pool is None:
                # forkserver, not fork: the server has threads (uvicorn, viser, runs), and
                # a forked child can inherit one of their locks held, and hang.
                context = multiprocessing.get_context("forkserver")
                self._slots = context.Array("d", PROGRESS_SLOTS, lock=False)
                self._free_slots = list(range(PROGRESS_SLOTS))
                self._pool = ProcessPoolExecutor(
                    self.workers,
                    mp_context=context,
                    initializer=_start_worker,
                    initargs=(os.getpid(), self._slots),
                )
            assert self._slots is not None  # (made with the pool)
            return self._pool, self._slots, self._free_slots

    def _replace_pool(self, broken: ProcessPoolExecutor) -> None:
        """A worker died (killed, out of memory): the next study gets a new pool and
        new slots (the old pool's chunks cannot write to them any more)."""
        with self._lock:
            if self._pool is broken:
                self._pool = None
        broken.shutdown(wait=False, cancel_futures=True)

    def shutdown(self) -> None:
        """Stop now: the studies still running are left for the next start to mark
        aborted; the chunks in flight are killed, not waited for."""
        self._stopping.set()
        for event in list(self._cancel.values()):
            event.set()
        if self._pool is not None:
            workers = list(getattr(self._pool, "_processes", {}).values())
            self._pool.shutdown(wait=False, cancel_futures=True)
            for process in workers:
                process.kill()  # (they ignore SIGTERM: see _start_worker)
        for thread in self._threads:
            thread.join(timeout=10)

    def start(self, config: FlightConfig, dispersion: Dispersion, request: dict) -> int:
        """A Monte Carlo study of `dispersion` around `config`."""
        dispersion = server_chunks(dispersion)

        def fly(mapper) -> dict:
            return asdict(run_montecarlo(config, dispersion, mapper))

        return self._begin("montecarlo", request, fly, dispersion.flights)

    def start_tuning(
        self,
        config: FlightConfig,
        dispersion: Dispersion,
        objective: str,
        space: SearchSpace,
        request: dict,
    ) -> int:
        """A tuning of `config.loop` over `dispersion`'s cases (sim.tuning.tune); its
        chunks are the Monte Carlo's, so a study of the tuned loop re-finds its objective."""
        dispersion = server_chunks(dispersion)

        def fly(mapper) -> dict:
            return tune(config, dispersion, objective, space, mapper).document()

        return self._begin("tuning", request, fly, space.most_flights(dispersion.flights))

    def _begin(self, kind: str, request: dict, fly, flights: int) -> int:
        with self._lock:  # (the check and the taking of a slot are one step)
            if len(self._cancel) >= self.most_at_once:
                raise TooManyStudies(
                    f"studies: {len(self._cancel)} are running, the most this server flies "
                    f"at once (OCS_MAX_RUNNING_STUDIES): retry when one ends, or cancel one",
                    self._soonest_end_s(),
                )
            study_id = self.db.create_study(kind, request)
            cancel = self._cancel[study_id] = threading.Event()
        thread = threading.Thread(
            target=self._work, args=(study_id, fly, flights, cancel), daemon=True
        )
        self._threads = [t for t in self._threads if t.is_alive()] + [thread]
        try:
            thread.start()
        except RuntimeError as exc:  # (no thread to be had)
            self._not_started(study_id, exc)
            raise
        return study_id

    def _not_started(self, study_id: int, exc: Exception) -> None:
        """A study that could not start: its slot given back, stored as failed."""
        self._cancel.pop(study_id, None)
        self.db.end_study(study_id, "failed", error=failure_words(exc))

    def _soonest_end_s(self) -> int:
        """Whole seconds until the first running study should end, at its pace so far
        (RETRY_AFTER_S when none says yet)."""
        now, left = time.monotonic(), []
        for study_id, start in list(self._pace.items()):
            if (eta := eta_from(start, now, self._progress.get(study_id, 0.0))) is not None:
                left.append(eta)
        return max(1, round(min(left))) if left else RETRY_AFTER_S

    def eta_s(self, study_id: int, progress: float) -> float | None:
        """Seconds left for a study this server runs, at its pace so far; None before
        MIN_PROGRESS_FOR_ETA, or for a study it does not run."""
        start = self._pace.get(study_id)
        return None if start is None else eta_from(start, time.monotonic(), progress)

    def cancel(self, study_id: int) -> bool:
        event = self._cancel.get(study_id)
        if event is None:
            return False
        event.set()
        return True

    def _work(self, study_id, fly, flights: int, cancel: threading.Event) -> None:
        """`fly(ordered_map)` -> the result stored; `flights`: the work it can take, for
        the progress (a tuning that stops early jumps to done)."""
        try:
            pool, slots, free = self._executor()
        except Exception as exc:  # (no pool)
            self._not_started(study_id, exc)
            return

        def take_slot() -> int:
            with self._lock:
                slot = free.pop() if free else -1  # none free: counted when it returns
            if slot >= 0:
                slots[slot] = 0.0
            return slot

        def release(slot: int) -> None:
            if slot >= 0:
                with self._lock:
                    free.append(slot)

        futures: list[tuple[Future, int, int]] = []  # (future, slot, flights), in order
        done, written = 0, [0.0, -1.0]  # flights of the chunks returned; (time, value)

        def report() -> None:
            # The chunks returned, and the share of each one in flight that is flown.
            partial = sum(slots[s] * n for _, s, n in futures if s >= 0)
            value = min((done + partial) / flights, 1.0)
            now = time.monotonic()
            if value > written[1] and now - written[0] >= PROGRESS_WRITE_S:
                self.db.study_progress(study_id, value)
                self._progress[study_id] = value
                written[:] = [now, value]
                if value > 0:
                    self._pace.setdefault(study_id, (now, value))

        def submit(fn, args) -> None:
            # (the study's chunk function, flown in a worker reporting to a slot)
            slot = take_slot()
            try:
                future = pool.submit(_in_slot, slot, fn, *args)
            except BaseException:  # (a broken or shut-down pool)
                release(slot)
                raise
            futures.append((future, slot, args[-1]))

        def ordered_map(fn, *columns):
            # A sliding window: at most IN_FLIGHT_PER_WORKER chunks a worker are
            # submitted at once, whatever the study's size, so memory stays bounded,
            # a cancel is seen after the chunks in flight, and studies take turns.
            nonlocal done
            pending = iter(zip(*columns))
            window = self.workers * IN_FLIGHT_PER_WORKER
            for args in itertools.islice(pending, window):
                submit(fn, args)
            while futures:
                future, slot, flights = futures[0]
                while not future.done():
                    if cancel.wait(0.1):
                        raise Cancelled
                    report()
                futures.pop(0)
                release(slot)
                done += flights
                report()
                yield future.result()
                for args in itertools.islice(pending, 1):
                    submit(fn, args)

        ended: tuple[str, dict | None, str | None] | None  # (status, result, error)
        try:
            ended = ("finished", fly(ordered_map), None)
        except Exception as exc:
            if self._stopping.is_set():  # the server is stopping: it stays 'running'
                ended = None  # for the next start to mark aborted, as any interrupted run
            elif isinstance(exc, Cancelled):
                ended = ("cancelled", None, "cancelled by the user")
            else:  # stored with the study, shown to the user
                ended = ("failed", None, failure_words(exc))
                if isinstance(exc, BrokenProcessPool):
                    self._replace_pool(pool)
        finally:
            self._pace.pop(study_id, None)
            self._progress.pop(study_id, None)
            for future, slot, _ in futures:
                future.cancel()
                # A slot is free again once its chunk cannot write to it any more.

                def released(_: Future[Any], slot: int = slot) -> None:
                    release(slot)

                future.add_done_callback(released)
            self._cancel.pop(study_id, None)
        # Stored once its slot is free: whoever sees it ended may start the next study.
        if ended is not None:
            status, result, error = ended
            self.db.end_study(study_id, status, result, error=error)
