"""A fault-injecting link: a loopback TCP proxy that drops, corrupts, delays and
duplicates whole frames, at set rates, reproducibly (seeded).

    with FaultyLink("socket://127.0.0.1:4000", Faults(drop=0.05), seed=1) as link:
        DeviceClient(link.url).push(values)
"""

from __future__ import annotations

import contextlib
import random
import socket
import threading
import time
from dataclasses import dataclass
from urllib.parse import urlparse


@dataclass(frozen=True)
class Faults:
    drop: float = 0.0  # probability a frame vanishes
    corrupt: float = 0.0  # probability one of its bytes is flipped
    duplicate: float = 0.0  # probability it is sent twice
    delay: float = 0.0  # probability it is held back ...
    delay_s: float = 0.03  # ... for this long

    def __post_init__(self) -> None:
        for name in ("drop", "corrupt", "duplicate", "delay"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f"{name}: a probability in [0, 1], got {getattr(self, name)}")


@dataclass
class FaultCounts:
    frames: int = 0
    dropped: int = 0
    corrupted: int = 0
    duplicated: int = 0
    delayed: int = 0


class FaultyLink:
    """Both directions of every connection pass through the fault model."""

    def __init__(self, target_url: str, faults: Faults, seed: int = 0) -> None:
        parsed = urlparse(target_url)
        if parsed.scheme != "socket":
            raise ValueError(f"target_url: a socket://HOST:PORT URL, got {target_url}")
        self._target = (parsed.hostname, parsed.port)
        self.faults = faults
        self.counts = FaultCounts()
        self._rng = random.Random(seed)
        self._lock = threading.Lock()
        self._listener = socket.create_server(("127.0.0.1", 0))
        self._listener.settimeout(0.2)
        self.url = f"socket://127.0.0.1:{self._listener.getsockname()[1]}"
        self._closed = threading.Event()
        self._sockets: list[socket.socket] = []
        threading.Thread(target=self._accept, daemon=True).start()

    def __enter__(self) -> FaultyLink:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        self._closed.set()
        self._listener.close()
        for s in self._sockets:
            # shutdown first: a close() does not wake a thread blocked in recv() on
            # it, and the connection would stay open (the unit answers "busy" then).
            with contextlib.suppress(OSError):
                s.shutdown(socket.SHUT_RDWR)
            with contextlib.suppress(OSError):
                s.close()

    def _accept(self) -> None:
        while not self._closed.is_set():
            try:
                client, _ = self._listener.accept()
            except (TimeoutError, OSError):
                continue
            upstream = socket.create_connection(self._target)
            for s in (client, upstream):
                s.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
                self._sockets.append(s)
            threading.Thread(target=self._pump, args=(client, upstream), daemon=True).start()
            threading.Thread(target=self._pump, args=(upstream, client), daemon=True).start()

    def _decide(self) -> tuple[bool, bool, bool, bool, int]:
        f = self.faults
        with self._lock:
            r = self._rng
            return (
                r.random() < f.drop,
                r.random() < f.corrupt,
                r.random() < f.duplicate,
                r.random() < f.delay,
                r.randrange(1 << 30),
            )

    def _pump(self, src: socket.socket, dst: socket.socket) -> None:
        buffer = bytearray()
        try:
            while not self._closed.is_set():
                data = src.recv(4096)
                if not data:
                    break
                buffer += data
                *frames, rest = buffer.split(b"\x00")
                buffer = bytearray(rest)
                for frame in frames:
                    self._forward(bytes(frame) + b"\x00", dst)
        except OSError:
            pass
        finally:
            for s in (src, dst):
                with contextlib.suppress(OSError):
                    s.shutdown(socket.SHUT_RDWR)

    def _forward(self, frame: bytes, dst: socket.socket) -> None:
        drop, corrupt, duplicate, delay, noise = self._decide()
        with self._lock:
            self.counts.frames += 1
            self.counts.dropped += drop
            self.counts.corrupted += corrupt and not drop
            self.counts.duplicated += duplicate and not drop
            self.counts.delayed += delay and not drop
        if drop:
            return
        if corrupt and len(frame) > 1:
            data = bytearray(frame)
            data[noise % (len(frame) - 1)] ^= 1 << (noise >> 20) % 8 or 1
            frame = bytes(data)
        if delay:
            time.sleep(self.faults.delay_s)
        dst.sendall(frame * (2 if duplicate else 1))
