"""What the server does while idle, so a burst leaves nothing behind.

- AnyIO's worker threads (the plain-`def` routes run on them, at most
  `THREADS` at once) retire after 10 s idle, but AnyIO only looks when it is
  handed a job: after a burst of 40 concurrent requests, 40 idle threads stayed
  until the next one. A no-op job every second lets it look.
- What a burst dropped is given back every 5 s: the cyclic garbage collector is
  run (an idle server allocates nothing, so it would not run by itself) and
  glibc's `malloc_trim(0)` returns the free pages, so RSS falls back too.
"""

from __future__ import annotations

import asyncio
import contextlib
import ctypes
import ctypes.util
import gc

from anyio import to_thread

THREADS = 16  # AnyIO's default is 40: on 2 cores more threads only queue on the GIL
TICK_S = 1.0
TRIM_EVERY_TICKS = 5


M_ARENA_MAX = -8  # glibc's mallopt parameter
ARENAS = 2


def _libc_function(name: str):
    """A glibc function, or None elsewhere (macOS, Windows, musl)."""
    lib = ctypes.util.find_library("c")
    if not lib:
        return None
    try:
        return getattr(ctypes.CDLL(lib), name)
    except (OSError, AttributeError):
        return None


def limit_malloc_arenas() -> None:
    """At most ARENAS glibc heaps, before the server starts its threads: by default
    every thread that allocates may get its own (8 per core), and each keeps the
    pages a burst grew."""
    mallopt = _libc_function("mallopt")
    if mallopt is not None:
        mallopt(M_ARENA_MAX, ARENAS)


def _nothing() -> None:
    return None


def _give_back(trim) -> None:
    # A dropped socket leaves reference cycles (its exception's traceback, its
    # tasks); an idle server allocates nothing, so the collector would never run.
    gc.collect()
    if trim is not None:
        trim(0)


class Housekeeping:
    def __init__(self) -> None:
        self._task: asyncio.Task | None = None
        self._trim = _libc_function("malloc_trim")

    def start(self) -> None:
        to_thread.current_default_thread_limiter().total_tokens = THREADS
        self._task = asyncio.get_running_loop().create_task(self._run())

    async def stop(self) -> None:
        if self._task is not None:
            self._task.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await self._task

    async def _run(self) -> None:
        ticks = 0
        while True:
            await asyncio.sleep(TICK_S)
            await to_thread.run_sync(_nothing)  # AnyIO retires workers idle >= 10 s
            ticks += 1
            if ticks % TRIM_EVERY_TICKS == 0:
                await to_thread.run_sync(_give_back, self._trim)
