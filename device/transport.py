"""How bytes reach the unit: a serial port (through pyserial's public API only), a
TCP connection or a Unix socket, behind one small interface the client reads with a
deadline.

No `select()` on a serial port's file descriptor and no pyserial private attribute:
Windows' serial backend has neither, and a read must never outlast its caller's
deadline whatever the transport. A serial read waits at most READ_SLICE_S, so the
caller sees its clock again at that rate even when nothing arrives; a read that
finds bytes returns them at once.
"""

from __future__ import annotations

import select
import socket
import time
from typing import Protocol
from urllib.parse import urlsplit

import serial

READ_SLICE_S = 0.02  # the longest one read waits before its caller's deadline is checked
READ_CHUNK = 4096  # the most bytes one read returns: a flood is handled in bounded pieces
# This host's own write bound (the unit's is spec.WRITE_TIMEOUT_S): a unit that stops
# reading fails the write instead of hanging it.
HOST_WRITE_TIMEOUT_S = 1.0
CONNECT_TIMEOUT_S = 3.0
BAUD_RATE = 115200  # the Due's programming port; native USB and TCP ignore it
# pyserial's "readiness to read but returned no data" means an unplugged device, but a
# Linux pseudo-terminal reports it now and then under load with the unit still there
# (the kernel pushes a pty's bytes to its line discipline in a worker of its own):
# a link is lost only after this many such reads in a row, SPURIOUS_PAUSE_S apart.
SPURIOUS_EMPTY_READS = 3
SPURIOUS_PAUSE_S = 0.01


class LinkError(Exception):
    """The link failed or was closed by the other end; the message says which."""


class SerialLike(Protocol):
    """The part of pyserial's public port API this module uses (any OS's backend)."""

    timeout: float | None
    write_timeout: float | None

    @property
    def in_waiting(self) -> int: ...

    def read(self, size: int = 1) -> bytes: ...

    def write(self, data: bytes) -> int | None: ...

    def flush(self) -> None: ...

    def reset_input_buffer(self) -> None: ...

    def close(self) -> None: ...


class SerialLink:
    """A pyserial port: a tty path, COM3, rfc2217://, spy:///dev/tty..., loop://."""

    def __init__(self, port: SerialLike) -> None:
        self._port = port
        self._empty = 0  # "ready, no data" reads in a row
        port.timeout = READ_SLICE_S
        port.write_timeout = HOST_WRITE_TIMEOUT_S

    @classmethod
    def open(cls, url: str) -> SerialLink:
        try:
            return cls(
                serial.serial_for_url(
                    url,
                    baudrate=BAUD_RATE,
                    timeout=READ_SLICE_S,
                    write_timeout=HOST_WRITE_TIMEOUT_S,
                )
            )
        except (serial.SerialException, OSError, ValueError) as exc:
            raise LinkError(str(exc)) from None

    def read(self, wait: bool) -> bytes:
        """What has arrived, up to READ_CHUNK bytes; with `wait`, up to READ_SLICE_S
        for the first byte, else nothing unless bytes are already there."""
        try:
            waiting = self._port.in_waiting
            if not waiting and not wait:
                return b""
            data = self._port.read(max(1, min(waiting, READ_CHUNK)))
        except serial.SerialException as exc:
            if "returned no data" not in str(exc) or self._empty + 1 >= SPURIOUS_EMPTY_READS:
                raise LinkError(str(exc)) from None
            self._empty += 1
            time.sleep(SPURIOUS_PAUSE_S)
            return b""
        except (OSError, ValueError) as exc:
            raise LinkError(str(exc)) from None
        self._empty = 0
        return data

    def write(self, data: bytes) -> None:
        # No flush(): it is tcdrain() on POSIX and a wait on out_waiting on Windows,
        # neither with a timeout; a write with write_timeout hands the bytes over.
        try:
            self._port.write(data)
        except serial.SerialTimeoutException:
            raise LinkError(f"the unit took no bytes for {HOST_WRITE_TIMEOUT_S:g} s") from None
        except (serial.SerialException, OSError, ValueError) as exc:
            raise LinkError(str(exc)) from None

    def discard_input(self) -> None:
        """Drop bytes another program left unread on the port (a serial port keeps them)."""
        try:
            self._port.reset_input_buffer()
        except (serial.SerialException, OSError, ValueError) as exc:
            raise LinkError(str(exc)) from None

    def close(self) -> None:
        self._port.close()


class TcpLink:
    """socket://HOST:PORT, opened here rather than through pyserial so that it can set
    TCP_NODELAY (without it a request/reply round trip costs 50-100 ms)."""

    def __init__(self, url: str) -> None:
        try:  # (urlsplit itself refuses some, e.g. a bracketed host that is no IPv6)
            parts = urlsplit(url)
            host, port = parts.hostname, parts.port
        except ValueError:
            host, port, parts = None, None, None
        if parts is None or not host or port is None or parts.path or parts.query:
            raise LinkError(f"{url}: expected socket://HOST:PORT")
        try:
            self._sock = socket.create_connection((host, port), timeout=CONNECT_TIMEOUT_S)
        except OSError as exc:
            raise LinkError(f"could not connect to {host}:{port}: {exc}") from None
        self._sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self._sock.settimeout(HOST_WRITE_TIMEOUT_S)  # bounds sendall; reads wait in select

    def read(self, wait: bool) -> bytes:
        try:
            ready, _, _ = select.select([self._sock], [], [], READ_SLICE_S if wait else 0)
            if not ready:
                return b""
            data = self._sock.recv(READ_CHUNK)
        except OSError as exc:
            raise LinkError(str(exc)) from None
        if not data:
            raise LinkError("closed by the unit")
        return data

    def write(self, data: bytes) -> None:
        try:
            self._sock.sendall(data)
        except TimeoutError:
            raise LinkError(f"the unit took no bytes for {HOST_WRITE_TIMEOUT_S:g} s") from None
        except OSError as exc:
            raise LinkError(str(exc)) from None

    def discard_input(self) -> None:
        """Nothing to drop: a new connection starts empty."""

    def close(self) -> None:
        self._sock.close()


class UnixLink(TcpLink):
    """unix:///PATH, a stream socket on this machine: how the QEMU build's UART is
    reached when its buffering must stay a UART's (a few hundred bytes, where a
    loopback TCP connection would absorb megabytes)."""

    def __init__(self, url: str) -> None:
        path = url.removeprefix("unix://")
        if not path.startswith("/"):
            raise LinkError(f"{url}: expected unix:///ABSOLUTE/PATH")
        self._sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        self._sock.settimeout(CONNECT_TIMEOUT_S)
        try:
            self._sock.connect(path)
        except OSError as exc:
            self._sock.close()
            raise LinkError(f"could not connect to {path}: {exc}") from None
        self._sock.settimeout(HOST_WRITE_TIMEOUT_S)


Link = SerialLink | TcpLink | UnixLink


def open_link(url: str) -> Link:
    if url.startswith("socket://"):
        return TcpLink(url)
    if url.startswith("unix://"):
        return UnixLink(url)
    return SerialLink.open(url)
