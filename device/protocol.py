"""Wire format: COBS-framed messages with a CRC-16, as defined in `device.spec`.

frame = COBS(version u8 | type u8 | request_id u16 | body | crc16 u16) + 0x00
All numbers little-endian; the CRC is CRC-16/CCITT-FALSE over everything before it.
"""

from __future__ import annotations

import binascii
import struct
from dataclasses import dataclass
from typing import Any

from .spec import (
    FIELD_TYPES,
    FRAME_OVERHEAD,
    MAC_BYTES,
    MAX_BODY,
    MESSAGES,
    PROTOCOL_VERSION,
    TEXT_KINDS,
    MsgType,
    body_format,
)

MAX_FRAME = FRAME_OVERHEAD + MAX_BODY


class FrameError(ValueError):
    """Bytes that are not a valid frame (bad COBS, length, CRC or message body)."""


def cobs_encode(data: bytes) -> bytes:
    out = bytearray()
    block = bytearray()
    for byte in data:
        if byte == 0:
            out.append(len(block) + 1)
            out += block
            block.clear()
        else:
            block.append(byte)
            if len(block) == 254:
                out.append(255)
                out += block
                block.clear()
    out.append(len(block) + 1)
    out += block
    return bytes(out)


def cobs_decode(data: bytes) -> bytes:
    out = bytearray()
    i, n = 0, len(data)
    while i < n:
        code = data[i]
        end = i + code
        if code == 0 or end > n:
            raise FrameError("bad COBS block")
        block = data[i + 1 : end]
        if 0 in block:
            raise FrameError("bad COBS block")
        out += block
        i = end
        if code != 0xFF and i < n:
            out.append(0)
    return bytes(out)


def crc16(data: bytes) -> int:
    return binascii.crc_hqx(data, 0xFFFF)


@dataclass(frozen=True)
class Message:
    type: MsgType
    request_id: int
    fields: dict[str, Any]
    version: int = PROTOCOL_VERSION

    def __getattr__(self, name: str) -> Any:
        try:
            return self.fields[name]
        except KeyError:
            raise AttributeError(name) from None


# COMMIT's and START's pairing fields when nothing signs them (a USB link, an
# unpaired unit): what a raw test frame carries.
UNSIGNED = {"counter": 0, "mac": bytes(MAC_BYTES)}


def body_bytes(msg_type: MsgType, **fields) -> bytes:
    """A message's body: its fields packed as the spec lays them out."""
    names = [name for name, _ in MESSAGES[msg_type]]
    if set(fields) != set(names):
        raise TypeError(f"{msg_type.name} takes {names}, got {sorted(fields)}")
    values = [_to_wire(fields[name], kind) for name, kind in MESSAGES[msg_type]]
    return struct.pack(body_format(msg_type), *values)


def encode(msg_type: MsgType, request_id: int, version: int = PROTOCOL_VERSION, **fields) -> bytes:
    """One message as wire bytes, delimiter included."""
    body = body_bytes(msg_type, **fields)
    frame = struct.pack("<BBH", version, msg_type, request_id & 0xFFFF) + body
    frame += struct.pack("<H", crc16(frame))
    return cobs_encode(frame) + b"\x00"


def decode(encoded: bytes) -> Message:
    """One frame (without its delimiter) to a Message; FrameError if it is not valid."""
    frame = cobs_decode(encoded)
    if len(frame) < FRAME_OVERHEAD or len(frame) > MAX_FRAME:
        raise FrameError(f"frame length {len(frame)}")
    (crc,) = struct.unpack_from("<H", frame, len(frame) - 2)
    if crc16(frame[:-2]) != crc:
        raise FrameError("CRC mismatch")
    version, type_code, request_id = struct.unpack_from("<BBH", frame)
    try:
        msg_type = MsgType(type_code)
    except ValueError:
        raise FrameError(f"unknown message type 0x{type_code:02X}") from None
    body = frame[4:-2]
    fmt = body_format(msg_type)
    if len(body) != struct.calcsize(fmt):
        raise FrameError(f"{msg_type.name} body of {len(body)} bytes")
    values = struct.unpack(fmt, body)
    fields = {
        name: _from_wire(value, kind)
        for (name, kind), value in zip(MESSAGES[msg_type], values, strict=True)
    }
    return Message(msg_type, request_id, fields, version)


def _to_wire(value: Any, kind: str) -> Any:
    if kind in TEXT_KINDS and isinstance(value, str):
        value = value.encode()
    if isinstance(value, bytes) and len(value) > struct.calcsize(FIELD_TYPES[kind][0]):
        # struct would cut it short without a word: a different text or key than meant
        raise ValueError(f"{len(value)} bytes do not fit a {kind} field")
    return value  # (struct pads a shorter one with NULs)


def _from_wire(value: Any, kind: str) -> Any:
    if kind in TEXT_KINDS:
        return printable(value.rstrip(b"\x00").decode(errors="replace"))
    return value


def printable(text: str) -> str:
    """A unit's text with control characters escaped (\\x1b, not ESC): a board name
    is printed to the operator's terminal, where "\\x1b[2J" would clear it."""
    return "".join(
        c if c.isprintable() else f"\\x{ord(c):02x}" if ord(c) < 256 else f"\\u{ord(c):04x}"
        for c in text
    )


class FrameReader:
    """Splits a byte stream into frames at 0x00; oversized garbage is discarded."""

    def __init__(self) -> None:
        self._buffer = bytearray()

    def feed(self, data: bytes) -> list[bytes]:
        self._buffer += data
        *frames, rest = self._buffer.split(b"\x00")
        self._buffer = bytearray(rest[-(2 * MAX_FRAME) :]) if len(rest) > 2 * MAX_FRAME else rest
        return [bytes(f) for f in frames if f]

    def reset(self) -> None:
        self._buffer.clear()
