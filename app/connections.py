"""Connections nobody can hoard: the server's HTTP protocol (uvicorn's h11 one, with
a warden beside it) on a shared field WiFi, or on loopback beside a browser.

A connection is *waiting* while the server waits for a request head (just opened,
or idle between requests) and *working* from a head to the end of its response (a
WebSocket works until it closes). A waiting connection costs the peer nothing, so:

- one waits at most `request_head_timeout_s` for a complete head, whatever bytes
  trickle in meanwhile (a slowloris), then it is closed;
- one address has at most WAITING_PER_ADDRESS connections waiting: one more, and
  its oldest waiting one is closed (a browser reconnects an idle one at no cost);
- past `max_connections` in all, the oldest waiting connection of the address with
  the most waiting goes first, then the oldest of the address holding the most
  (never the newcomer's own address for another's sake): one address cannot lock
  another out. Only when the newcomer's address is itself the one holding the most
  is it refused, with a 503 of the usual JSON shape and security headers.
A connection whose answer is still being sent (bytes in its write buffer) is not
waiting: a slow reader of a large CSV keeps its download. An address is an IPv4
address, or an IPv6 /64 (a peer has a whole /64 to pick addresses from); a peer
with several IPv4 addresses on the WiFi counts as several.
Nothing here reads a request: the token and the Host are the Guard's (guard.py).
"""

from __future__ import annotations

import asyncio
import ipaddress
import json
import time
from collections import Counter

import uvicorn
from uvicorn.protocols.http.h11_impl import H11Protocol

from .guard import SECURITY_HEADERS
from .settings import Settings

WAITING_PER_ADDRESS = 16  # connections one address may have waiting for a head
SWEEP_S = 0.25  # how often waiting connections are checked against their deadline
KEEP_ALIVE_S = 5  # an idle keep-alive connection (uvicorn's own timer, its default)


class Warden:
    """Every open connection of one server: its address, state and since when."""

    def __init__(self, total: int, head_timeout_s: float) -> None:
        self.total, self.head_timeout_s = total, head_timeout_s
        self._open: dict[asyncio.Transport, str] = {}  # in order of opening
        self._waiting: dict[asyncio.Transport, float] = {}  # since when, in order
        self._sweeping = False
        self.closed = 0  # connections closed to bound them (counted)
        self.refused = 0

    def opened(self, transport: asyncio.Transport, address: str) -> bool:
        """A new connection: False if it is refused (the caller answers 503)."""
        self._start_sweeping()
        self._forget_closed()
        if len(self._open) >= self.total and not self._make_room(address):
            self.refused += 1
            return False
        self._open[transport] = address
        self.waiting(transport)
        return True

    def waiting(self, transport: asyncio.Transport) -> None:
        """A head is expected (a new connection, or one idle after a response)."""
        address = self._open.get(transport)
        if address is None:
            return
        self._waiting.pop(transport, None)
        self._waiting[transport] = time.monotonic()
        mine = [t for t in self._idle() if self._open.get(t) == address]
        for oldest in mine[: max(0, len(mine) - WAITING_PER_ADDRESS)]:
            self._close(oldest)

    def working(self, transport: asyncio.Transport) -> None:
        self._waiting.pop(transport, None)

    def lost(self, transport: asyncio.Transport) -> None:
        self._open.pop(transport, None)
        self._waiting.pop(transport, None)

    def _idle(self) -> list[asyncio.Transport]:
        """The waiting connections with nothing left to send, oldest first."""
        return [t for t in self._waiting if not t.get_write_buffer_size()]

    def _make_room(self, newcomer: str) -> bool:
        idle = self._idle()
        if idle:  # the oldest waiting connection of the address most waiting
            counts = Counter(self._open[t] for t in idle)
            most = max(counts, key=counts.__getitem__)
            self._close(next(t for t in idle if self._open[t] == most))
            return True
        counts = Counter(self._open.values())
        hog = max(counts, key=counts.__getitem__)
        if hog == newcomer or counts[hog] <= counts[newcomer]:
            return False
        self._close(next(t for t, a in self._open.items() if a == hog), reset=True)
        return True

    def _close(self, transport: asyncio.Transport, reset: bool = False) -> None:
        self.lost(transport)
        self.closed += 1
        # An idle one is closed (a browser sees it end before it reuses it); a working
        # one of the hog is reset (nothing of its answer is worth flushing).
        if reset:
            transport.abort()
        else:
            transport.close()

    def _forget_closed(self) -> None:
        # An upgraded connection (a WebSocket) is no longer our protocol's: its end
        # is seen here, by its transport.
        for transport in [t for t in self._open if t.is_closing()]:
            self.lost(transport)

    def _start_sweeping(self) -> None:
        if not self._sweeping:
            self._sweeping = True
            asyncio.get_running_loop().call_later(SWEEP_S, self._sweep)

    def _sweep(self) -> None:
        try:
            self._forget_closed()
            now = time.monotonic()
            for transport, since in list(self._waiting.items()):
                if transport.get_write_buffer_size():  # its answer still going out
                    self._waiting[transport] = now
                elif since <= now - self.head_timeout_s:
                    self._close(transport)
        finally:  # (whatever happened, the bound is kept)
            asyncio.get_running_loop().call_later(SWEEP_S, self._sweep)


def address_of(client: tuple[str, int] | None) -> str:
    """What one peer is: its IPv4 address, or its IPv6 /64."""
    if not client:
        return "?"
    try:
        ip = ipaddress.ip_address(client[0])
    except ValueError:
        return client[0]
    if isinstance(ip, ipaddress.IPv6Address):
        if ip.ipv4_mapped is not None:
            return str(ip.ipv4_mapped)
        return str(ipaddress.ip_network(f"{ip}/64", strict=False))
    return str(ip)


REFUSED = json.dumps(
    {"detail": "the server has no connection free for this address: retry in a few seconds"}
).encode()


class GuardedH11Protocol(H11Protocol):
    """uvicorn's h11 protocol reporting each connection's state to `warden`."""

    warden: Warden  # set on the subclass made for one server (protocol_for)

    def connection_made(self, transport) -> None:
        super().connection_made(transport)
        if not self.warden.opened(transport, address_of(self.client)):
            head = [
                b"HTTP/1.1 503 Service Unavailable",
                b"content-type: application/json",
                b"connection: close",
                b"retry-after: 5",
                b"content-length: " + str(len(REFUSED)).encode(),
            ]
            head += [name + b": " + value for name, value in SECURITY_HEADERS]
            transport.write(b"\r\n".join(head) + b"\r\n\r\n" + REFUSED)
            transport.close()

    def data_received(self, data: bytes) -> None:
        super().data_received(data)
        upgraded = self.transport.get_protocol() is not self
        if upgraded or (self.cycle is not None and not self.cycle.response_complete):
            self.warden.working(self.transport)

    def on_response_complete(self) -> None:
        super().on_response_complete()
        if self.transport.is_closing():
            return
        upgraded = self.transport.get_protocol() is not self  # (a pipelined upgrade)
        if not upgraded and (self.cycle is None or self.cycle.response_complete):
            self.warden.waiting(self.transport)
        else:  # a pipelined request already under way
            self.warden.working(self.transport)

    def connection_lost(self, exc) -> None:
        super().connection_lost(exc)
        self.warden.lost(self.transport)


def protocol_for(warden: Warden) -> type[GuardedH11Protocol]:
    return type("ServerProtocol", (GuardedH11Protocol,), {"warden": warden})


def server_config(app, settings: Settings, host: str, port: int, **options) -> uvicorn.Config:
    """uvicorn's configuration for this server: its guarded protocol, no limit of its
    own (uvicorn's counts waiting connections: 256 silent peers locked everyone out)."""
    warden = Warden(settings.max_connections, settings.request_head_timeout_s)
    return uvicorn.Config(
        app,
        host=host,
        port=port,
        http=protocol_for(warden),
        limit_concurrency=None,
        timeout_keep_alive=KEEP_ALIVE_S,
        **options,
    )
