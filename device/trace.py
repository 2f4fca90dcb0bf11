"""A traffic dump: one line per frame, on every transport.

    0.001234 > HELLO #1 {} | 02 01 01 ... 00
    0.001876 < HELLO_REPLY #1 {protocol_version: 2, ...} | ...
    0.052100 < bad frame (CRC mismatch) | 05 33 ...

Time in seconds since the link opened, `>` host to unit, `<` unit to host, the
decoded message with its request id and fields, then the frame's bytes in hex.
The file is bounded: after MAX_LINES lines it says so and stops (a flooding peer
cannot fill the disk). Secrets never reach it: the key (PAIR) and the WiFi
password (WIFI) are written as `[redacted]`, and those frames' bytes too.
"""

from __future__ import annotations

import time
from typing import TextIO

from .protocol import Message
from .spec import MsgType

MAX_LINES = 100_000
SECRETS = {MsgType.PAIR: ("key",), MsgType.WIFI: ("password",)}


class Trace:
    def __init__(self, out: TextIO, max_lines: int = MAX_LINES) -> None:
        self._out = out
        self._start = time.monotonic()
        self._lines = 0
        self._max = max_lines

    def frame(self, direction: str, raw: bytes, msg: Message | None, error: str = "") -> None:
        if self._lines > self._max:
            return
        self._lines += 1
        stamp = f"{time.monotonic() - self._start:.6f}"
        if self._lines > self._max:
            self._out.write(f"{stamp} trace stopped after {self._max} lines\n")
        else:
            what = _describe(msg) if msg is not None else f"bad frame ({error})"
            secret = msg is not None and msg.type in SECRETS
            shown = f"[{len(raw)} bytes redacted]" if secret else raw.hex(" ")
            self._out.write(f"{stamp} {direction} {what} | {shown}\n")
        self._out.flush()


def _describe(msg: Message) -> str:
    hidden = SECRETS.get(msg.type, ())
    fields = ", ".join(
        f"{name}: {'[redacted]' if name in hidden else repr(value)}"
        for name, value in msg.fields.items()
    )
    return f"{msg.type.name} #{msg.request_id} {{{fields}}}"
