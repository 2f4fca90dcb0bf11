"""Run replays over WebSocket, shared: each finished run's messages are encoded once
and every socket that replays it sends the same text.

Before, each socket parsed the run's whole series from SQLite and sliced it as it
went: 500 sockets on one run held 500 copies (RSS +310 MB in the soak, kept
after they closed). Now a socket holds an index into one shared tuple of strings;
at most `keep` runs are encoded at a time (least recently replayed dropped first), and at
most `max_open` sockets replay at once — the next is told to try again (close
code 1013), not queued.
"""

from __future__ import annotations

import asyncio
import json
from collections import Counter, OrderedDict
from dataclasses import dataclass

from anyio import to_thread

from .db import Database, RunRow

CHUNK_SAMPLES = 10  # 0.5 s of flight per WebSocket message (at the 0.05 s run step)


@dataclass(frozen=True)
class Replay:
    """One finished run as the stream sends it: (flight seconds, message) per chunk,
    then the end message."""

    chunks: tuple[tuple[float, str], ...]
    end: str


def encode(run: RunRow) -> Replay:
    series = run["series"]
    assert series is not None  # (a finished run, read with its series)
    t, n = series["t"], len(series["t"])
    chunks = []
    for start in range(0, n, CHUNK_SAMPLES):
        stop = min(start + CHUNK_SAMPLES, n - 1)
        body = {k: v[start : start + CHUNK_SAMPLES] for k, v in series.items()}
        chunks.append((t[stop] - t[start], json.dumps({"type": "samples", **body})))
    return Replay(tuple(chunks), json.dumps({"type": "end", "summary": run["summary"]}))


# The sockets one client address may hold open of one kind (a page holds one scene
# and a replay or two): a peer on the WiFi cannot take every slot.
SOCKETS_PER_ADDRESS = 16


class Busy(Exception):
    """Every slot is taken, in all or for this address."""


class Slots:
    """Sockets of one kind (replays, scene relays) open at once: at most `max_open`,
    and SOCKETS_PER_ADDRESS for one client address."""

    def __init__(self, what: str, max_open: int) -> None:
        self.what, self.max_open = what, max_open
        self._by_address: Counter[str] = Counter()

    @property
    def open(self) -> int:
        return self._by_address.total()

    def acquire(self, address: str) -> None:
        """Take a slot for one socket (release it when the socket ends)."""
        if self.open >= self.max_open:
            raise Busy(
                f"{self.open} {self.what} are open (at most {self.max_open}); try again later"
            )
        if self._by_address[address] >= SOCKETS_PER_ADDRESS:
            raise Busy(
                f"{SOCKETS_PER_ADDRESS} {self.what} are open from {address} (at most "
                "that many from one address); try again later"
            )
        self._by_address[address] += 1

    def release(self, address: str) -> None:
        self._by_address[address] -= 1
        if self._by_address[address] <= 0:
            del self._by_address[address]


class ReplayCache(Slots):
    def __init__(self, db: Database, *, keep: int = 8, max_open: int = 100) -> None:
        super().__init__("replays", max_open)
        self._db = db
        self._keep = keep
        self._replays: OrderedDict[int, Replay] = OrderedDict()
        self._loading: dict[int, asyncio.Future[Replay]] = {}

    async def replay(self, run: dict) -> Replay:
        """The finished run's messages, encoded once (off the event loop) and shared."""
        run_id = run["id"]
        if run_id in self._replays:
            self._replays.move_to_end(run_id)
            return self._replays[run_id]
        if run_id not in self._loading:  # one encoding however many sockets ask at once
            self._loading[run_id] = asyncio.ensure_future(self._load(run_id))
        return await asyncio.shield(self._loading[run_id])

    async def _load(self, run_id: int) -> Replay:
        try:
            replay = await to_thread.run_sync(lambda: encode(self._db.get_run(run_id)))
            self._replays[run_id] = replay
            while len(self._replays) > self._keep:
                self._replays.popitem(last=False)
            return replay
        finally:
            del self._loading[run_id]
