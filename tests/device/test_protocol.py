import struct

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from device import protocol
from device.spec import MESSAGES, MsgType


@given(st.binary(max_size=600))
def test_cobs_round_trips_and_never_emits_a_zero(data):
    encoded = protocol.cobs_encode(data)
    assert 0 not in encoded
    assert protocol.cobs_decode(encoded) == data


# Known answers, not the module's own output: CRC-16/CCITT-FALSE (poly 0x1021, init
# 0xFFFF, no reflection, no final XOR) has the catalogued check value 0x29B1 for the
# ASCII digits 1-9, 0xB915 for 'A' and 0xE1F0 for one zero byte; nothing shifted in
# leaves the initial value.
CRC16_KNOWN = [
    (b"123456789", 0x29B1),
    (b"", 0xFFFF),
    (b"A", 0xB915),
    (b"\x00", 0xE1F0),
]


@pytest.mark.parametrize(("data", "crc"), CRC16_KNOWN, ids=lambda v: repr(v)[:20])
def test_crc16_known_answers(data, crc):
    assert protocol.crc16(data) == crc


# COBS (Cheshire & Baker): each block is a code byte (1 + the non-zero bytes that follow
# before the next zero) then those bytes; 0xFF is a full block of 254 with no zero after.
# The published examples (Wikipedia's table), with the delimiter left off as here.
_RUN = bytes(range(1, 255))  # 01 02 .. FE: 254 non-zero bytes
COBS_KNOWN = [
    (b"\x00", b"\x01\x01"),
    (b"\x00\x00", b"\x01\x01\x01"),
    (b"\x00\x11\x00", b"\x01\x02\x11\x01"),  # zeros at the start and the end
    (b"\x11\x22\x00\x33", b"\x03\x11\x22\x02\x33"),
    (b"\x11\x22\x33\x44", b"\x05\x11\x22\x33\x44"),
    (b"\x11\x00\x00\x00", b"\x02\x11\x01\x01\x01"),
    (b"\x00" + _RUN, b"\x01\xff" + _RUN + b"\x01"),
    (_RUN + b"\xff", b"\xff" + _RUN + b"\x02\xff"),  # 255 non-zero: a full block, one more
    (bytes(range(2, 256)) + b"\x00", b"\xff" + bytes(range(2, 256)) + b"\x01\x01"),
    (bytes(range(3, 256)) + b"\x00\x01", b"\xfe" + bytes(range(3, 256)) + b"\x02\x01"),
    (b"", b"\x01"),
]


@pytest.mark.parametrize(("data", "encoded"), COBS_KNOWN, ids=lambda v: v[:4].hex())
def test_cobs_known_answers(data, encoded):
    assert protocol.cobs_encode(data) == encoded
    assert protocol.cobs_decode(encoded) == data


def test_cobs_run_of_254_at_the_end():
    """254 non-zero bytes then the end: this encoder (and the firmware's) closes with an
    empty block, 01; the shorter form without it (Wikipedia's) decodes to the same."""
    assert protocol.cobs_encode(_RUN) == b"\xff" + _RUN + b"\x01"
    assert protocol.cobs_decode(b"\xff" + _RUN + b"\x01") == _RUN
    assert protocol.cobs_decode(b"\xff" + _RUN) == _RUN


# A zero code, a block longer than what is left, a zero inside a block.
@pytest.mark.parametrize("bad", [b"\x00", b"\x03\x11", b"\x02\x00", b"\x01\x00\x01"])
def test_cobs_refuses_what_is_not_cobs(bad):
    with pytest.raises(protocol.FrameError, match="COBS"):
        protocol.cobs_decode(bad)


def _example(kind):
    return {
        "u8": 0x0D,
        "u16": 0x0A03,
        "u32": 0x13110003,
        "f64": 1.5e-300,
        "str16": "host-pty",
        "str32": "OCS field",
        "str64": "a pass phrase",
        "b16": bytes(range(16)),
        "b32": bytes(range(1, 33)),
    }[kind]


@pytest.mark.parametrize("msg_type", list(MESSAGES))
def test_every_message_round_trips(msg_type):
    fields = {name: _example(kind) for name, kind in MESSAGES[msg_type]}
    wire = protocol.encode(msg_type, 0xBEEF, **fields)
    assert wire.endswith(b"\x00") and 0 not in wire[:-1]
    msg = protocol.decode(wire[:-1])
    assert (msg.type, msg.request_id, msg.fields) == (msg_type, 0xBEEF, fields)


def test_a_flipped_bit_is_caught_by_the_crc():
    wire = bytearray(protocol.encode(MsgType.PARAM_SET, 1, index=0, value=0.7))
    frame = bytearray(protocol.cobs_decode(bytes(wire[:-1])))
    frame[5] ^= 0x04
    with pytest.raises(protocol.FrameError, match="CRC"):
        protocol.decode(protocol.cobs_encode(bytes(frame)))


@settings(max_examples=2_000)
@given(st.binary(max_size=80))
def test_arbitrary_bytes_never_decode_unless_they_are_a_valid_frame(data):
    try:
        msg = protocol.decode(data)
    except protocol.FrameError:
        return
    # Whatever decoded must be a frame whose CRC holds: re-encoding gives the same bytes.
    raw = protocol.cobs_decode(data)
    (crc,) = struct.unpack_from("<H", raw, len(raw) - 2)
    assert protocol.crc16(raw[:-2]) == crc
    assert protocol.encode(msg.type, msg.request_id, msg.version, **msg.fields)[:-1] == data


def test_frame_reader_splits_on_zero_in_any_chunking():
    a = protocol.encode(MsgType.HELLO, 1)
    b = protocol.encode(MsgType.PARAM_GET, 2, index=3)
    stream = a + b
    reader = protocol.FrameReader()
    frames = []
    for i in range(len(stream)):
        frames += reader.feed(stream[i : i + 1])
    assert [protocol.decode(f).request_id for f in frames] == [1, 2]
